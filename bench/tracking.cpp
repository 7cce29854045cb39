// Tracking, feed-forward against PI: the base controller's loop on motor_sim's
// robot (ClosedLoopSimulation: BaseControlLoop at 100 Hz, SimulatedBase at 1 kHz behind two
// SimulatedMotorControllers, quantised encoders at 200 Hz, the 20 ms measurement window) follows
// a chirp and a square-wave cmd_vel within config/base_controller.yaml's limits, in three modes
// with the same gains (kp 0.5 V·s/rad, ki 5 V/rad):
//   feed-forward + PI  E = sat(E_ff + k_p·e + k_i·∫e dt)   (as shipped)
//   PI only            E = sat(k_p·e + k_i·∫e dt)          (feed_forward = false)
//   feed-forward only  E = sat(E_ff)                       (open_loop = true)
// with E_ff = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·(M_V·V'_ref + B_V·V_ref) from the simulated robot's own model.
// Error per wheel: e = W_ref − W at each control instant, the reference the loop steers to
// against the true wheel speed. Simulated time: deterministic, the same numbers on any machine.
// Prints RMS and max error per wheel and the ratios; --json and --csv write them and the time
// series for bench/make_report.py; --quick runs 4 s signals (checks that it runs).
//
// Usage: bench_tracking [--quick] [--robot robot.yaml] [--json FILE] [--csv FILE]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"

using namespace diff_drive_can;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kChirpF0 = 0.1;       ///< chirp start frequency [Hz]
constexpr double kChirpF1 = 3.0;       ///< chirp end frequency [Hz]
constexpr double kChirpV = 0.4;        ///< chirp amplitude, linear [m/s] (limit 0.6)
constexpr double kChirpOmega = 1.5;    ///< chirp amplitude, angular [rad/s] (limit 2.0)
constexpr double kAccelMargin = 0.9;   ///< chirp's peak acceleration ≤ this × the limit
constexpr double kSquareV = 0.4;       ///< square wave, linear [m/s]
constexpr double kSquareOmega = 1.0;   ///< square wave, angular [rad/s]
constexpr double kSquarePeriod = 4.0;  ///< [s]
constexpr double kTargetRatio = 5.0;   ///< PI only / feed-forward + PI RMS: the target ratio

struct Signal {
  const char* name;
  double duration;  ///< [s]
  /// cmd_vel at t [m/s, rad/s]
  Eigen::Vector2d (*at)(const BaseControlLoopParameters& limits, double duration, double t);
};

/// Linear chirp kChirpF0 → kChirpF1 over the duration, phase 2π(f0·t + (f1 − f0)·t²/(2T)); the
/// amplitude shrinks above the corner where A·2πf would exceed kAccelMargin·(acceleration
/// limit), so that the limiter passes the chirp and W_ref is the chirp itself.
Eigen::Vector2d chirp(const BaseControlLoopParameters& p, double duration, double t) {
  const double f = kChirpF0 + (kChirpF1 - kChirpF0) * t / duration;
  const double phase = 2 * kPi * (kChirpF0 * t + 0.5 * (kChirpF1 - kChirpF0) * t * t / duration);
  const double a_v =
      std::min(kChirpV, kAccelMargin * p.limits.linear.max_acceleration / (2 * kPi * f));
  const double a_w =
      std::min(kChirpOmega, kAccelMargin * p.limits.angular.max_acceleration / (2 * kPi * f));
  return Eigen::Vector2d(a_v, a_w) * std::sin(phase);
}

/// ±(kSquareV, kSquareOmega), the first half period positive; the limiter ramps each edge.
Eigen::Vector2d square(const BaseControlLoopParameters&, double, double t) {
  const double sign = std::fmod(t, kSquarePeriod) < 0.5 * kSquarePeriod ? 1.0 : -1.0;
  return sign * Eigen::Vector2d(kSquareV, kSquareOmega);
}

struct Mode {
  const char* name;
  bool feed_forward, open_loop;
};
const Mode kModes[] = {{"feed-forward + PI", true, false},
                       {"PI only", false, false},
                       {"feed-forward only", true, true}};

struct Result {
  Eigen::Vector2d rms = Eigen::Vector2d::Zero();  ///< per wheel [rad/s]
  Eigen::Vector2d max = Eigen::Vector2d::Zero();  ///< per wheel [rad/s]
  std::vector<ClosedLoopSample> samples;
};

Result run(const RobotParameters& robot, const Signal& signal, const Mode& mode) {
  BaseControlLoopParameters loop;  // config/base_controller.yaml's values
  loop.controller.feed_forward = mode.feed_forward;
  loop.controller.open_loop = mode.open_loop;
  ClosedLoopSimulation sim(robot, robot, loop);
  Result r;
  const long periods = std::lround(signal.duration / sim.controlPeriod());
  for (long k = 0; k < periods; ++k) {
    r.samples.push_back(sim.step(signal.at(loop, signal.duration, sim.time())));
    const Eigen::Vector2d e = r.samples.back().W_ref - r.samples.back().W;
    r.rms += e.cwiseAbs2();
    r.max = r.max.cwiseMax(e.cwiseAbs());
  }
  r.rms = (r.rms / static_cast<double>(periods)).cwiseSqrt();
  return r;
}

int usage(const char* why) {
  std::fprintf(stderr,
               "bench_tracking: %s\nusage: bench_tracking [--quick] [--robot robot.yaml] "
               "[--json FILE] [--csv FILE]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string robot_yaml, json_path, csv_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if ((a == "--robot" || a == "--json" || a == "--csv") && i + 1 < argc) {
      (a == "--robot" ? robot_yaml : a == "--json" ? json_path : csv_path) = argv[++i];
    } else {
      return usage(("unknown argument '" + a + "'").c_str());
    }
  }
  RobotParameters robot;
  if (!robot_yaml.empty()) {
    try {
      robot = loadRobotParametersFromYaml(robot_yaml);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_tracking: %s\n", e.what());
      return 1;
    }
  }
  const Signal signals[] = {{"chirp", quick ? 4.0 : 20.0, chirp},
                            {"square", quick ? 4.0 : 3 * kSquarePeriod, square}};

  FILE* json = json_path.empty() ? nullptr : std::fopen(json_path.c_str(), "w");
  FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if ((!json_path.empty() && !json) || (!csv_path.empty() && !csv)) {
    std::perror("bench_tracking: fopen");
    return 1;
  }
  const BaseControlLoopParameters gains;  // config/base_controller.yaml's values
  if (json) {
    std::fprintf(
        json,
        "{\n  \"robot\": \"%s\",\n  \"counts_per_wheel_rev\": %g,\n  \"kp\": %g,\n  \"ki\": %g,\n  "
        "\"target_ratio\": %g,\n"
        "  \"chirp\": {\"f0_hz\": %g, \"f1_hz\": %g, \"v\": %g, \"omega\": %g, "
        "\"accel_margin\": %g},\n  \"square\": {\"v\": %g, \"omega\": %g, \"period_s\": %g},\n"
        "  \"rows\": [\n",
        robot_yaml.empty() ? "RobotParameters() defaults" : robot_yaml.c_str(),
        ClosedLoopSimulationParameters().encoder_counts_per_rev * robot.motor_right.gear_ratio,
        gains.controller.kp, gains.controller.ki, kTargetRatio, kChirpF0, kChirpF1, kChirpV,
        kChirpOmega, kAccelMargin, kSquareV, kSquareOmega, kSquarePeriod);
  }
  if (csv) std::fprintf(csv, "signal,mode,t,W_ref_right,W_ref_left,W_right,W_left\n");
  std::printf("wheel-speed error W_ref - W [rad/s], kp %g, ki %g\n", gains.controller.kp,
              gains.controller.ki);
  std::printf("  %-7s %-18s %10s %10s %10s %10s %16s\n", "signal", "mode", "RMS right", "RMS left",
              "max right", "max left", "RMS / ff + PI");
  bool first = true, met = true;
  for (const Signal& s : signals) {
    Eigen::Vector2d rms_ff_pi = Eigen::Vector2d::Zero();
    for (const Mode& m : kModes) {
      const Result r = run(robot, s, m);
      if (m.feed_forward && !m.open_loop) rms_ff_pi = r.rms;
      const Eigen::Vector2d ratio = r.rms.cwiseQuotient(rms_ff_pi);
      if (!m.feed_forward) met = met && ratio.minCoeff() >= kTargetRatio;
      std::printf("  %-7s %-18s %10.4f %10.4f %10.4f %10.4f %7.1f %7.1f\n", s.name, m.name,
                  r.rms(0), r.rms(1), r.max(0), r.max(1), ratio(0), ratio(1));
      if (json) {
        std::fprintf(json,
                     "%s    {\"signal\": \"%s\", \"duration_s\": %g, \"mode\": \"%s\", "
                     "\"rms_radps\": [%.6e, %.6e], \"max_radps\": [%.6e, %.6e], "
                     "\"ratio_to_ff_pi\": [%.4f, %.4f]}",
                     first ? "" : ",\n", s.name, s.duration, m.name, r.rms(0), r.rms(1), r.max(0),
                     r.max(1), ratio(0), ratio(1));
        first = false;
      }
      if (csv) {
        for (const ClosedLoopSample& c : r.samples) {
          std::fprintf(csv, "%s,%s,%.3f,%.6f,%.6f,%.6f,%.6f\n", s.name, m.name, c.t, c.W_ref(0),
                       c.W_ref(1), c.W(0), c.W(1));
        }
      }
    }
  }
  std::printf("target: PI only >= %g x the RMS of feed-forward + PI on both wheels: %s\n",
              kTargetRatio, met ? "met" : "missed");
  if (json) {
    std::fprintf(json, "\n  ]\n}\n");
    std::fclose(json);
  }
  if (csv) std::fclose(csv);
  return 0;
}
