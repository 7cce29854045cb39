// DisturbanceObserver on the simulated robot: SimulatedBase is the truth (with an external force
// or a wall), the observer sees what the base controller sees: each wheel's speed from its
// encoder's tick difference over the control period (2048 counts per motor revolution · 20 gear,
// config/can.yaml, so the quantisation is real) and the voltages the bridges applied.
#include "diff_drive_can/core/control/disturbance_observer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "diff_drive_can/core/control/speed_limiter.h"
#include "diff_drive_can/core/control/wheel_speed_controller.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/simulation/simulated_base.h"

using namespace diff_drive_can;

namespace {

constexpr double kCountsPerRev = 2048;  // motor side, config/can.yaml
constexpr double kPeriod = 0.01;        // [s] control_rate 100 Hz, config/base_controller.yaml
constexpr int kInnerSteps = 10;         // the simulator's 1 ms steps per period
const std::array<BridgeMode, 2> kDrive{{BridgeMode::drive, BridgeMode::drive}};

/// The loop of the base controller around the simulated robot: limiter, feed-forward + PI,
/// 10 simulator steps with E held, the encoders read, the observer updated.
class ObservedRobot {
 public:
  explicit ObservedRobot(const TwistLimiterParameters& limits = TwistLimiterParameters())
      : sim_(p_, kCountsPerRev),
        observer_(p_, DisturbanceObserverParameters()),
        controller_(p_, WheelSpeedControllerParameters()),
        limiter_(limits),
        ticks_(sim_.encoderTicks()) {
    observer_.updateFromWheelSpeeds(W_meas_, Eigen::Vector2d::Zero(), kPeriod);  // baseline
  }

  /// One control period towards V_target [m/s, rad/s]; `motors_at_zero` drives 0 V instead.
  void period(const Eigen::Vector2d& V_target, bool motors_at_zero = false) {
    const Eigen::Vector2d V_ref = limiter_.limit(V_target, kPeriod);
    const Eigen::Vector2d E =
        motors_at_zero ? Eigen::Vector2d::Zero()
                       : controller_.update(V_ref, limiter_.acceleration(), W_meas_, kPeriod).E;
    for (int i = 0; i < kInnerSteps; ++i) {
      sim_.step(kDrive, E, kPeriod / kInnerSteps);
      if (std::isnan(contact_time_) && sim_.wallForce().norm() > 0) {
        contact_time_ = t_ + (i + 1) * kPeriod / kInnerSteps;
      }
    }
    t_ += kPeriod;
    const std::array<int32_t, 2> ticks = sim_.encoderTicks();
    for (int i = 0; i < 2; ++i) {  // wrap-safe difference of int32 counters
      const auto delta =
          static_cast<int32_t>(static_cast<uint32_t>(ticks[i]) - static_cast<uint32_t>(ticks_[i]));
      W_meas_(i) = delta / (sim_.ticksPerRadian(i) * kPeriod);
    }
    ticks_ = ticks;
    EXPECT_EQ(observer_.updateFromWheelSpeeds(W_meas_, sim_.appliedVoltage(), kPeriod),
              DisturbanceObserverStatus::ok);
  }

  SimulatedBase& sim() { return sim_; }
  const Eigen::Vector2d& estimate() const { return observer_.estimate(); }
  double time() const { return t_; }                    ///< [s]
  double contactTime() const { return contact_time_; }  ///< first wall contact [s], NaN: none
  const RobotParameters& parameters() const { return p_; }

 private:
  RobotParameters p_;
  SimulatedBase sim_;
  DisturbanceObserver observer_;
  WheelSpeedController controller_;
  TwistLimiter limiter_;
  std::array<int32_t, 2> ticks_;
  Eigen::Vector2d W_meas_ = Eigen::Vector2d::Zero();
  double t_ = 0.0;
  double contact_time_ = std::numeric_limits<double>::quiet_NaN();
};

/// The yaml's limits (config/base_controller.yaml): 0.6 m/s at 0.8 m/s², 2 rad/s at 3 rad/s².
TwistLimiterParameters yamlLimits() {
  TwistLimiterParameters limits;
  limits.linear = SpeedLimiterParameters::symmetric(0.6, 0.8, 5.0);
  limits.angular = SpeedLimiterParameters::symmetric(2.0, 3.0, 5.0);
  return limits;
}

/// A 20 N push along x for 1 s after 0.5 s at rest; returns the estimate's F_x 100 ms into the
/// push and checks the whole second.
double pushWhileStanding(bool motors_at_zero, const char* label) {
  constexpr double kPush = 20.0;  // [N]
  constexpr double kWithinTenPercent = 0.1 * kPush;
  ObservedRobot robot;
  for (int k = 0; k < 50; ++k) robot.period(Eigen::Vector2d::Zero(), motors_at_zero);
  EXPECT_EQ(robot.estimate().norm(), 0.0) << "at rest the encoders do not move";
  robot.sim().setExternalForce(Eigen::Vector2d(kPush, 0.0));
  double at_100ms = 0.0, worst_after_100ms = 0.0, worst_torque = 0.0;
  for (int k = 1; k <= 100; ++k) {
    robot.period(Eigen::Vector2d::Zero(), motors_at_zero);
    if (k == 10) at_100ms = robot.estimate()(0);
    if (k >= 10)
      worst_after_100ms = std::max(worst_after_100ms, std::abs(robot.estimate()(0) - kPush));
    worst_torque = std::max(worst_torque, std::abs(robot.estimate()(1)));
  }
  const double v_end = robot.sim().twist()(0);
  robot.sim().setExternalForce(Eigen::Vector2d::Zero());
  for (int k = 0; k < 30; ++k) robot.period(Eigen::Vector2d::Zero(), motors_at_zero);
  const double after_release = robot.estimate()(0);
  std::printf(
      "%s: F_x estimate %.2f N at 100 ms (true 20 N), |error| <= %.2f N from 100 ms to 1 s, "
      "|tau_z| <= %.3f N·m, v at 1 s %.4f m/s, 300 ms after release %.2f N\n",
      label, at_100ms, worst_after_100ms, worst_torque, v_end, after_release);
  EXPECT_NEAR(at_100ms, kPush, kWithinTenPercent);
  EXPECT_LT(worst_after_100ms, kWithinTenPercent);
  EXPECT_LT(worst_torque, 0.1);  // [N·m]
  // 300 ms after the release: 20 N·e^(−0.3·33.3) ≈ 1 mN, plus the model's discretisation.
  EXPECT_NEAR(after_release, 0.0, 0.5);
  return at_100ms;
}

}  // namespace

TEST(DisturbanceObserver, StatusesAndBaseline) {
  RobotParameters p;
  DisturbanceObserver observer(p, DisturbanceObserverParameters());
  const Eigen::Vector2d V(0.1, 0.2), E(1.0, 2.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(observer.update(Eigen::Vector2d(nan, 0), E, kPeriod),
            DisturbanceObserverStatus::invalid_input);
  EXPECT_EQ(observer.update(V, E, 0.0), DisturbanceObserverStatus::invalid_input);
  EXPECT_EQ(observer.update(V, E, kPeriod), DisturbanceObserverStatus::baseline_set);
  EXPECT_EQ(observer.update(V, Eigen::Vector2d(1.0, nan), kPeriod),
            DisturbanceObserverStatus::invalid_input);
  EXPECT_EQ(observer.update(V, E, kPeriod), DisturbanceObserverStatus::ok);
  observer.reset();
  EXPECT_EQ(observer.estimate().norm(), 0.0);
  EXPECT_EQ(observer.update(V, E, kPeriod), DisturbanceObserverStatus::baseline_set);

  DisturbanceObserverParameters bad;
  bad.bandwidth_linear = 0.0;
  ASSERT_EQ(bad.validate().size(), 1u);
  EXPECT_EQ(bad.validate()[0], "disturbance_observer/bandwidth_linear = 0 must be > 0");
}

TEST(DisturbanceObserver, ExplainedMotionReadsZeroAndAStepIsAFirstOrderLag) {
  // Exact V samples (no encoder): with the model's own motion, d_k is zero up to the trapezoid's
  // error on B_V·V; a constant τ_ext makes r follow r_k = τ_ext·(1 − e^(−k·K_O·dt)), e.g.
  // 63.2 % after 1/K_O = 30 ms (3 periods) and 96.4 % after 100 ms.
  RobotParameters p;
  SimulatedBase sim(p, kCountsPerRev);
  DisturbanceObserver observer(p, DisturbanceObserverParameters());
  const Eigen::Vector2d E(6.0, 4.0);
  observer.update(sim.twist(), E, kPeriod);
  double worst = 0.0;
  for (int k = 0; k < 100; ++k) {
    for (int i = 0; i < kInnerSteps; ++i) sim.step(kDrive, E, kPeriod / kInnerSteps);
    observer.update(sim.twist(), sim.appliedVoltage(), kPeriod);
    worst = std::max(worst, observer.estimate().cwiseAbs().maxCoeff());
  }
  // Trapezoid error: B11·dt²·|v''|/12, |v''| ≤ v_ss·λ² = 0.59·8.26² ≈ 40 m/s³ at the start of
  // the 6/4 V step: 67.7·1e-4·40/12 ≈ 0.02 N, falling with e^(−8.26·t).
  EXPECT_LT(worst, 0.1);  // [N]
  const Eigen::Vector2d F(10.0, -1.0);
  sim.setExternalForce(F);
  for (int k = 1; k <= 10; ++k) {
    for (int i = 0; i < kInnerSteps; ++i) sim.step(kDrive, E, kPeriod / kInnerSteps);
    observer.update(sim.twist(), sim.appliedVoltage(), kPeriod);
    if (k == 3 || k == 10) {
      const double expected = 1.0 - std::exp(-k * kPeriod / 0.03);
      EXPECT_NEAR(observer.estimate()(0) / F(0), expected, 0.01) << k << " periods";
      EXPECT_NEAR(observer.estimate()(1) / F(1), expected, 0.01) << k << " periods";
    }
  }
}

TEST(DisturbanceObserver, PushWhileStandingReadWithinTenPercentAfter100ms) {
  // The truth is 20 N along x from t = 0.5 s to 1.5 s. Held by the PI (V_ref = 0) the robot
  // barely moves and the motors take the push; at 0 V it rolls off at up to
  // 20/B11 = 20/67.7 = 0.295 m/s (time constant 0.121 s). Either way the estimate is the first-
  // order lag 20·(1 − e^(−t·33.3)) = 19.3 N at 100 ms, less the period's delay of the encoders.
  pushWhileStanding(false, "push, PI holding zero");
  pushWhileStanding(true, "push, motors at 0 V");
}

TEST(DisturbanceObserver, NoFalseEstimateOnAnAccelerationLimitedDrive) {
  // No external force. 0 → 0.6 m/s at 0.8 m/s² (0.75 s), cruise, then a turn to 2 rad/s at
  // 3 rad/s² (0.67 s) on top, then a stop. What is left is the encoders' half-period lag of
  // V (the period's mean speed): at a change Δa of the acceleration, one period's d_k misses
  // M·Δa/2 (8.2·0.8/2 = 3.3 N) and r takes a = 1 − e^(−1/3) = 28 % of it, about 0.9 N; and the
  // quantisation, σ_r ≈ K_O·M11·σ_v ≈ 33·8.2·2.2e-4 m/s ≈ 0.06 N (doc/observer.md).
  ObservedRobot robot(yamlLimits());
  constexpr double kFewNewtons = 3.0;       // [N]
  constexpr double kFewNewtonMetres = 0.3;  // [N·m]: 2 N at each wheel's lever b/2 = 0.15 m
  double worst_force = 0.0, worst_torque = 0.0;
  double cruise_sum = 0.0, cruise_sum_sq = 0.0;
  int cruise_n = 0;
  for (int k = 0; k < 500; ++k) {
    const double t = k * kPeriod;
    const Eigen::Vector2d target = t < 2.0   ? Eigen::Vector2d(0.6, 0.0)
                                   : t < 4.0 ? Eigen::Vector2d(0.6, 2.0)
                                             : Eigen::Vector2d::Zero();
    robot.period(target);
    worst_force = std::max(worst_force, std::abs(robot.estimate()(0)));
    worst_torque = std::max(worst_torque, std::abs(robot.estimate()(1)));
    if (t > 1.2 && t < 2.0) {  // cruise at 0.6 m/s: only the quantisation is left
      cruise_sum += robot.estimate()(0);
      cruise_sum_sq += robot.estimate()(0) * robot.estimate()(0);
      ++cruise_n;
    }
  }
  const double cruise_mean = cruise_sum / cruise_n;
  const double cruise_sigma = std::sqrt(cruise_sum_sq / cruise_n - cruise_mean * cruise_mean);
  std::printf(
      "drive without force: max |F_x| %.3f N, max |tau_z| %.4f N·m; cruise at 0.6 m/s: "
      "F_x mean %.4f N, sigma %.4f N\n",
      worst_force, worst_torque, cruise_mean, cruise_sigma);
  EXPECT_LT(worst_force, kFewNewtons);
  EXPECT_LT(worst_torque, kFewNewtonMetres);
}

TEST(DisturbanceObserver, WallHitAt0_3MetresPerSecondIsDetectedWithin60ms) {
  // Drive at 0.3 m/s (limited to 0.8 m/s²) into a wall at x = 0.5 m: 0.375 s of ramp cover
  // 0.056 m, the other 0.444 m take 1.48 s, so contact at about 1.85 s. The wall stops the robot
  // within about 20 ms (ω_n ≈ 78 rad/s): its momentum 8.2·0.3 = 2.5 N·s goes in ~120 N, so one
  // period's d_k is ~100 N and a = 28 % of it crosses the threshold in the first period after
  // contact. The PI then pushes up to the stall force of 12 V, 96 N. The threshold, 10 N, is
  // over three times test (b)'s worst false estimate and half a 20 N step (doc/observer.md:
  // ln2/K_O = 21 ms, plus up to 15 ms of sampling and encoder lag, for a step).
  constexpr double kThreshold = 10.0;  // [N]
  constexpr double kDeadline = 0.060;  // [s]
  constexpr double kWallX = 0.5;       // [m]
  ObservedRobot robot(yamlLimits());
  SimulatedWall wall;
  wall.x = kWallX;
  robot.sim().setWall(wall);
  double detected = std::numeric_limits<double>::quiet_NaN();
  double peak = 0.0;
  bool false_alarm = false;
  while (robot.time() < 3.0) {
    robot.period(Eigen::Vector2d(0.3, 0.0));
    const double magnitude = std::abs(robot.estimate()(0));
    if (std::isnan(robot.contactTime()) && magnitude > kThreshold) false_alarm = true;
    if (!std::isnan(robot.contactTime())) {
      peak = std::max(peak, magnitude);
      if (std::isnan(detected) && magnitude > kThreshold) detected = robot.time();
    }
  }
  ASSERT_FALSE(std::isnan(robot.contactTime())) << "the robot never reached the wall";
  ASSERT_FALSE(std::isnan(detected)) << "the wall was never detected";
  const double delay = detected - robot.contactTime();
  std::printf(
      "wall at 0.3 m/s: contact at %.3f s, |F_x| > %.0f N at %.3f s: %.0f ms after "
      "contact; peak |F_x| estimate %.1f N; at rest: estimate %.1f N, wall %.1f N, "
      "x − x_wall %.2f mm\n",
      robot.contactTime(), kThreshold, detected, 1e3 * delay, peak, robot.estimate()(0),
      robot.sim().wallForce()(0), 1e3 * (robot.sim().state()(2) - kWallX));
  EXPECT_FALSE(false_alarm);
  EXPECT_LE(delay, kDeadline);
  // Pressed against the wall, the estimate is the wall's force (it pushes back, F_x < 0).
  EXPECT_NEAR(robot.estimate()(0), robot.sim().wallForce()(0), 0.05 * kThreshold);
}

TEST(DisturbanceObserver, A20NewtonStepWhileDrivingCrossesHalfWithinTheDerivedDelay) {
  // doc/observer.md's budget for a step: the threshold at half the step is crossed ln2/K_O =
  // 0.69·30 ms = 21 ms after the step reaches the observer, which is at most one period (the
  // next sample) plus half a period (the period-mean speed) = 15 ms late: 36 ms at most. Here
  // the step starts on a period boundary, so it is seen after the half period, 26 ms, i.e. at
  // the third sample (30 ms). A 20 N pull against a robot cruising at 0.3 m/s, the PI fighting.
  constexpr double kStep = -20.0;          // [N]
  constexpr double kDerivedBound = 0.036;  // [s]
  ObservedRobot robot(yamlLimits());
  while (robot.time() < 1.5) robot.period(Eigen::Vector2d(0.3, 0.0));
  const double before = robot.estimate()(0);
  const double t_step = robot.time();
  robot.sim().setExternalForce(Eigen::Vector2d(kStep, 0.0));
  double detected = std::numeric_limits<double>::quiet_NaN();
  while (robot.time() < t_step + 0.2 && std::isnan(detected)) {
    robot.period(Eigen::Vector2d(0.3, 0.0));
    if (robot.estimate()(0) < 0.5 * kStep) detected = robot.time();
  }
  ASSERT_FALSE(std::isnan(detected));
  std::printf(
      "20 N step while driving at 0.3 m/s: estimate before %.3f N, |F_x| > 10 N %.0f ms "
      "after the step (derived bound %.0f ms)\n",
      before, 1e3 * (detected - t_step), 1e3 * kDerivedBound);
  EXPECT_LT(std::abs(before), 1.0);
  EXPECT_LE(detected - t_step, kDerivedBound + 1e-9);
}
