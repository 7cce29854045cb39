// identification_benchmark: closing the loop on the simulated robot, ROS-free. The base
// controller's loop (ClosedLoopSimulation: BaseControlLoop at 100 Hz on SimulatedBase behind two
// SimulatedMotorControllers; W_meas from quantised encoder counts at 200 Hz over 20 ms, its lag
// predicted as base_controller does) drives a 15 s test profile three times: with robot.yaml's
// own M_V, B_V (the simulated robot's true model), with M_V 50 % too large and B_V 50 % too
// small, and with the M_V, B_V that identify() finds from a 40 s multi-sine run of the same robot
// (excited and scaled with a robot.yaml whose body values are 50 % off). Prints the wheel-speed
// tracking error of each (W_ref − W at the control instants), with the PI on and feed-forward
// only.
// Usage: identification_benchmark [robot.yaml]
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"
#include "diff_drive_can/core/simulation/simulated_base.h"

using namespace diff_drive_can;

namespace {

constexpr double kProfileStep = 1.5;  // [s] per target of the test profile
const std::array<Eigen::Vector2d, 10> kProfile{{{0.5, 0.0},
                                                {0.5, 1.5},
                                                {-0.3, 0.0},
                                                {0.0, -2.0},
                                                {0.6, 1.0},
                                                {0.0, 0.0},
                                                {-0.5, -1.0},
                                                {0.2, 2.0},
                                                {0.4, -1.5},
                                                {0.0, 0.0}}};

struct Tracking {
  double rms = 0, max = 0;  ///< |W_ref − W| over both wheels [rad/s]
};

Tracking track(const RobotParameters& truth, const Eigen::Matrix2d& M, const Eigen::Matrix2d& B,
               bool open_loop) {
  BaseControlLoopParameters loop;  // config/base_controller.yaml's values
  loop.controller.open_loop = open_loop;
  ClosedLoopSimulation sim(truth, truth, loop);
  sim.setDynamics(M, B);
  Tracking t;
  double sum = 0;
  long n = 0;
  const long periods = std::lround(kProfile.size() * kProfileStep / sim.controlPeriod());
  for (long k = 0; k < periods; ++k) {
    const ClosedLoopSample s =
        sim.step(kProfile[static_cast<std::size_t>(sim.time() / kProfileStep)]);
    const Eigen::Vector2d e = s.W_ref - s.W;
    sum += e.squaredNorm();
    n += 2;
    t.max = std::max(t.max, e.cwiseAbs().maxCoeff());
  }
  t.rms = std::sqrt(sum / n);
  return t;
}

/// 40 s of the multi-sine, recorded as motor_sim delivers it (see identification_test.cpp).
void excite(const RobotParameters& truth, const RobotParameters& design_model,
            std::vector<EncoderSample>& encoders, std::vector<VoltageSample>& voltages) {
  const ClosedLoopSimulationParameters rates;        // motor_sim's and base_controller's
  const double model_step = 1.0 / rates.inner_rate;  // [s]
  const long steps_per_period = std::lround(rates.inner_rate / rates.control_rate);     // 10
  const long steps_per_feedback = std::lround(rates.inner_rate / rates.feedback_rate);  // 5
  const VoltageExcitation excitation(ExcitationParameters(), design_model);
  SimulatedBase sim(truth, rates.encoder_counts_per_rev);
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  Eigen::Vector2d E = Eigen::Vector2d::Zero();
  for (long i = 0; i * model_step < 40.0; ++i) {
    const double t = i * model_step;
    if (i % steps_per_period == 0) {
      E = excitation.voltage(t);
      voltages.push_back({t, E});
    }
    if (i % steps_per_feedback == 0) {
      const auto ticks = sim.encoderTicks();
      encoders.push_back(
          {t, Eigen::Vector2d(ticks[0] / sim.ticksPerRadian(0), ticks[1] / sim.ticksPerRadian(1))});
    }
    sim.step(drive, E, model_step);
  }
}

}  // namespace

int main(int argc, char** argv) {
  RobotParameters truth;
  if (argc > 1) truth = loadRobotParametersFromYaml(argv[1]);
  const Eigen::Matrix2d M_true = M_V(truth), B_true = B_V(truth);
  const Eigen::Matrix2d M_wrong = 1.5 * M_true, B_wrong = 0.5 * B_true;
  // A robot.yaml with the wrong body: what a user would excite and scale with.
  RobotParameters wrong = truth;
  wrong.mass *= 1.5;
  wrong.inertia *= 1.5;
  wrong.linear_friction *= 0.5;
  wrong.angular_friction *= 0.5;

  std::vector<EncoderSample> encoders;
  std::vector<VoltageSample> voltages;
  excite(truth, wrong, encoders, voltages);
  const IdentificationResult r = identify(encoders, voltages, wrong, IdentificationParameters());
  if (r.fit.status != IdentificationStatus::ok) {
    std::fprintf(stderr, "identification_benchmark: %s\n", r.fit.message.c_str());
    return 1;
  }
  const Vector6d P_true = parameterVector(M_true, B_true);
  std::printf("P = [M11 M12 M22 B11 B12 B22]\n");
  std::printf("  true        %8.4f %8.4f %8.4f %8.3f %8.4f %8.4f\n", P_true(0), P_true(1),
              P_true(2), P_true(3), P_true(4), P_true(5));
  const Vector6d P_wrong = parameterVector(M_wrong, B_wrong);
  std::printf("  50 %% off    %8.4f %8.4f %8.4f %8.3f %8.4f %8.4f\n", P_wrong(0), P_wrong(1),
              P_wrong(2), P_wrong(3), P_wrong(4), P_wrong(5));
  std::printf(
      "  identified  %8.4f %8.4f %8.4f %8.3f %8.4f %8.4f   (cond %.1f, validation R2 %.5f "
      "%.5f)\n\n",
      r.fit.P(0), r.fit.P(1), r.fit.P(2), r.fit.P(3), r.fit.P(4), r.fit.P(5),
      r.fit.condition_number, r.validation.fit.r_squared(0), r.validation.fit.r_squared(1));
  std::printf(
      "wheel-speed tracking error |W_ref - W| at the control instants over the %.0f s profile "
      "[rad/s]\n",
      kProfile.size() * kProfileStep);
  std::printf("  %-30s %12s %12s %14s %14s\n", "feed-forward model", "PI: RMS", "PI: max",
              "ff only: RMS", "ff only: max");
  const struct {
    const char* name;
    Eigen::Matrix2d M, B;
  } cases[] = {{"true M_V, B_V", M_true, B_true},
               {"M_V x1.5, B_V x0.5 (50 % off)", M_wrong, B_wrong},
               {"identified", r.fit.M_V, r.fit.B_V}};
  for (const auto& c : cases) {
    const Tracking pi = track(truth, c.M, c.B, false), ff = track(truth, c.M, c.B, true);
    std::printf("  %-30s %12.4f %12.4f %14.4f %14.4f\n", c.name, pi.rms, pi.max, ff.rms, ff.max);
  }
  return 0;
}
