// identification_benchmark: closing the loop on the simulated robot, ROS-free. The base
// controller's loop (TwistLimiter → WheelSpeedController → SimulatedBase at 100 Hz; W_meas from
// quantised encoder counts over 20 ms, its lag predicted as base_controller does) drives a 15 s
// test profile three times: with robot.yaml's own M_V, B_V (the simulated robot's true model),
// with M_V 50 % too large and B_V 50 % too small, and with the M_V, B_V that identify() finds
// from a 40 s multi-sine run of the same robot (excited and scaled with a robot.yaml whose body
// values are 50 % off). Prints the wheel-speed tracking error of each, with the PI on and
// feed-forward only.
// Usage: identification_benchmark [robot.yaml]
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "diff_drive_can/diff_drive_kinematics.h"
#include "diff_drive_can/excitation.h"
#include "diff_drive_can/identification.h"
#include "diff_drive_can/robot_dynamics.h"
#include "diff_drive_can/simulated_base.h"
#include "diff_drive_can/speed_limiter.h"
#include "diff_drive_can/wheel_speed_controller.h"

using namespace diff_drive_can;

namespace {

constexpr double kCountsPerRev = 2048;  // config/can.yaml
constexpr double kModelStep = 1e-3;     // [s] motor_sim's inner rate
constexpr int kStepsPerPeriod = 10;     // 100 Hz control (config/base_controller.yaml)
constexpr int kWindowPeriods = 2;       // measured_velocity_window 0.02 s
constexpr double kProfileStep = 1.5;    // [s] per target of the test profile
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

TwistLimiterParameters baseControllerLimits() {  // config/base_controller.yaml
  TwistLimiterParameters l;
  l.linear.has_velocity_limits = l.angular.has_velocity_limits = true;
  l.linear.has_acceleration_limits = l.angular.has_acceleration_limits = true;
  l.linear.max_velocity = 0.6;
  l.linear.min_velocity = -0.6;
  l.linear.max_acceleration = 0.8;
  l.linear.min_acceleration = -0.8;
  l.angular.max_velocity = 2.0;
  l.angular.min_velocity = -2.0;
  l.angular.max_acceleration = 3.0;
  l.angular.min_acceleration = -3.0;
  l.preserve_turning_radius = true;
  return l;
}

struct Tracking {
  double rms = 0, max = 0;  ///< |W_ref − W| over both wheels [rad/s]
};

Tracking track(const RobotParameters& truth, const Eigen::Matrix2d& M, const Eigen::Matrix2d& B,
               bool open_loop) {
  SimulatedBase sim(truth, kCountsPerRev);
  WheelSpeedControllerParameters pi;
  pi.open_loop = open_loop;
  WheelSpeedController controller(truth, pi);
  controller.setDynamics(M, B);
  TwistLimiter limiter(baseControllerLimits());
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  const Eigen::Matrix2d T_wv = T_WV(truth.geometry);
  const double dt = kStepsPerPeriod * kModelStep;
  std::vector<Eigen::Vector2d> phi;  // encoder angles at each period
  Tracking t;
  double sum = 0;
  long n = 0;
  const long periods = std::lround(kProfile.size() * kProfileStep / dt);
  for (long k = 0; k < periods; ++k) {
    const auto ticks = sim.encoderTicks();
    phi.emplace_back(ticks[0] / sim.ticksPerRadian(0), ticks[1] / sim.ticksPerRadian(1));
    // The window mean lags by half the window: predicted with V'_ref, as base_controller does.
    const double window = kWindowPeriods * dt;
    const Eigen::Vector2d W_meas =
        phi.size() > kWindowPeriods
            ? Eigen::Vector2d((phi.back() - phi[phi.size() - 1 - kWindowPeriods]) / window +
                              T_wv * limiter.acceleration() * (0.5 * window))
            : Eigen::Vector2d::Zero();
    const Eigen::Vector2d V_ref =
        limiter.limit(kProfile[static_cast<std::size_t>(k * dt / kProfileStep)], dt);
    const WheelSpeedControllerOutput out =
        controller.update(V_ref, limiter.acceleration(), W_meas, dt);
    for (int i = 0; i < kStepsPerPeriod; ++i) sim.step(drive, out.E, kModelStep);
    const Eigen::Vector2d e = out.W_ref - sim.wheelSpeeds();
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
  const VoltageExcitation excitation(ExcitationParameters(), design_model);
  SimulatedBase sim(truth, kCountsPerRev);
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  Eigen::Vector2d E = Eigen::Vector2d::Zero();
  for (long i = 0; i * kModelStep < 40.0; ++i) {
    const double t = i * kModelStep;
    if (i % kStepsPerPeriod == 0) {
      E = excitation.voltage(t);
      voltages.push_back({t, E});
    }
    if (i % 5 == 0) {  // 200 Hz feedback
      const auto ticks = sim.encoderTicks();
      encoders.push_back(
          {t, Eigen::Vector2d(ticks[0] / sim.ticksPerRadian(0), ticks[1] / sim.ticksPerRadian(1))});
    }
    sim.step(drive, E, kModelStep);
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
  std::printf("wheel-speed tracking error |W_ref - W| over the %.0f s profile [rad/s]\n",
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
