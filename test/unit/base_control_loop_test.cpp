// BaseControlLoop: every branch of one control period (timeout, NaN, standstill, a lost
// controller and its return, saturation, the forward prediction of the measurement), with the
// expected numbers derived from the limiter and PI laws in the comments; garbage measurements at
// every transition (the reference stays inside the limits), and the runaway brake.
#include "diff_drive_can/core/control/base_control_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::kMachineTol;

namespace {

constexpr double kDt = 0.01;      ///< control period [s] (100 Hz)
constexpr double kAccel = 0.8;    ///< linear/x acceleration limit [m/s²]
constexpr double kTimeout = 0.5;  ///< cmd_vel_timeout [s]
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// config/base_controller.yaml's loop: |a| ≤ 0.8 m/s², 3 rad/s²; kp 0.5, ki 5; 0.5 s timeout.
BaseControlLoopParameters parameters() {
  BaseControlLoopParameters p;
  p.limits.linear.has_velocity_limits = true;
  p.limits.linear.max_velocity = 0.6;
  p.limits.linear.min_velocity = -0.6;
  p.limits.linear.has_acceleration_limits = true;
  p.limits.linear.max_acceleration = kAccel;
  p.limits.linear.min_acceleration = -kAccel;
  p.limits.angular.has_acceleration_limits = true;
  p.limits.angular.max_acceleration = 3.0;
  p.limits.angular.min_acceleration = -3.0;
  p.cmd_vel_timeout = kTimeout;
  p.standstill_speed = 0.05;
  return p;
}

/// The default robot: r_D = r_E = 0.05 m, b = 0.3 m, 12 V supply.
RobotParameters robot() { return RobotParameters(); }

/// A fresh command v [m/s], ω [rad/s], both controllers online, the robot at rest.
BaseControlInput command(double v, double w, double age = 0.0) {
  BaseControlInput in;
  in.V_target = Eigen::Vector2d(v, w);
  in.has_command = true;
  in.command_age = age;
  in.controllers_online = {{true, true}};
  in.dt = kDt;
  return in;
}

}  // namespace

TEST(BaseControlLoopParameters, ValidateNamesTheKey) {
  EXPECT_TRUE(parameters().validate().empty());
  BaseControlLoopParameters p = parameters();
  p.cmd_vel_timeout = -1.0;
  p.standstill_speed = 0.0;
  p.limits.linear.max_velocity = kNaN;
  p.controller.kp = -1.0;
  const std::vector<std::string> e = p.validate();
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0], "cmd_vel_timeout = -1 must be >= 0 (0: never times out)");
  EXPECT_EQ(e[1], "standstill_speed = 0 must be > 0");
  EXPECT_EQ(e[2], "linear/x/max_velocity = nan must be finite");
  EXPECT_EQ(e[3], "wheel_speed_controller/kp = -1 must be >= 0");
  // With the node's namespace as prefix every key is the one the user edits.
  const std::vector<std::string> named = p.validate("/base_controller/");
  ASSERT_EQ(named.size(), 4u);
  EXPECT_EQ(named[2], "/base_controller/linear/x/max_velocity = nan must be finite");
  EXPECT_EQ(named[3], "/base_controller/wheel_speed_controller/kp = -1 must be >= 0");
  p = parameters();
  p.cmd_vel_timeout = 0.0;  // 0 disables the timeout: valid
  EXPECT_TRUE(p.validate().empty());
}

TEST(BaseControlLoop, NoCommandYetIsATimedOutZeroTargetWithoutATimeoutEvent) {
  BaseControlLoop loop(robot(), parameters());
  BaseControlInput in = command(0.3, 0.0);
  in.has_command = false;  // V_target is ignored
  const BaseControlOutput out = loop.step(in);
  EXPECT_TRUE(out.timed_out);
  EXPECT_FALSE(out.events.timed_out);  // nothing timed out: there was no command
  EXPECT_TRUE(out.V_ref.isZero());
  EXPECT_EQ(out.state, BaseControlState::standstill);  // zero target, at rest
  EXPECT_TRUE(out.enable);
  EXPECT_TRUE(out.E.isZero());
  EXPECT_TRUE(out.events.came_online);
}

TEST(BaseControlLoop, FreshCommandRampsAtTheAccelerationLimit) {
  // v_k = v_{k−1} + clamp(0.3 − v_{k−1}, −a·dt, a·dt): 0.008, 0.016, ... m/s; ω stays 0.
  BaseControlLoop loop(robot(), parameters());
  for (int k = 1; k <= 10; ++k) {
    const BaseControlOutput out = loop.step(command(0.3, 0.0));
    EXPECT_NEAR(out.V_ref(0), k * kAccel * kDt, kMachineTol);
    EXPECT_EQ(out.V_ref(1), 0.0);
    EXPECT_EQ(out.state, BaseControlState::driving);
    EXPECT_TRUE(out.enable);
    EXPECT_FALSE(out.brake[0] || out.brake[1]);
    EXPECT_FALSE(out.timed_out);
    // W_ref = ᵂT_V·V_ref: both wheels v/r = 0.008·k/0.05 = 0.16·k rad/s.
    EXPECT_NEAR(out.controller.W_ref(0), 0.16 * k, kMachineTol);
    EXPECT_NEAR(out.controller.W_ref(1), 0.16 * k, kMachineTol);
    EXPECT_TRUE(out.E == out.controller.E);
  }
}

TEST(BaseControlLoop, CommandOlderThanTheTimeoutRampsDownAndReportsOnce) {
  BaseControlLoop loop(robot(), parameters());
  for (int k = 0; k < 10; ++k) loop.step(command(0.3, 0.0, 0.1));  // V_ref = 10·0.008 = 0.08
  // Exactly at the timeout the command still counts (age ≤ cmd_vel_timeout).
  BaseControlOutput out = loop.step(command(0.3, 0.0, kTimeout));
  EXPECT_FALSE(out.timed_out);
  EXPECT_NEAR(out.V_ref(0), 0.088, kMachineTol);
  // Past it: target 0, the limiter ramps down at a·dt: 0.088 − 0.008 = 0.080 m/s, still
  // enabled and closing the loop (no jump to 0, no coasting).
  out = loop.step(command(0.3, 0.0, kTimeout + 1e-6));
  EXPECT_TRUE(out.timed_out);
  EXPECT_TRUE(out.events.timed_out);
  EXPECT_NEAR(out.V_ref(0), 0.080, kMachineTol);
  EXPECT_EQ(out.state, BaseControlState::driving);
  EXPECT_TRUE(out.enable);
  out = loop.step(command(0.3, 0.0, kTimeout + kDt));
  EXPECT_TRUE(out.timed_out);
  EXPECT_FALSE(out.events.timed_out);  // the transition is reported once
  EXPECT_NEAR(out.V_ref(0), 0.072, kMachineTol);
  EXPECT_EQ(loop.status().timeouts, 1u);
  // A fresh command again: followed from where the ramp is, 0.072 + 0.008.
  out = loop.step(command(0.3, 0.0, 0.0));
  EXPECT_FALSE(out.timed_out);
  EXPECT_NEAR(out.V_ref(0), 0.080, kMachineTol);
}

TEST(BaseControlLoop, ZeroTimeoutNeverTimesOut) {
  BaseControlLoopParameters p = parameters();
  p.cmd_vel_timeout = 0.0;
  BaseControlLoop loop(robot(), p);
  const BaseControlOutput out = loop.step(command(0.3, 0.0, 1e6));  // 11.6 days old
  EXPECT_FALSE(out.timed_out);
  EXPECT_NEAR(out.V_ref(0), kAccel * kDt, kMachineTol);
}

TEST(BaseControlLoop, NonFiniteCommandIsAStopAndTheNextFiniteOneIsFollowed) {
  BaseControlLoop loop(robot(), parameters());
  for (int k = 0; k < 10; ++k) loop.step(command(0.3, 0.0));  // V_ref = 0.08
  // NaN in v: target 0, ramp down 0.08 → 0.072 exactly like a timeout, E finite.
  BaseControlOutput out = loop.step(command(kNaN, 0.5));
  EXPECT_TRUE(out.command_not_finite);
  EXPECT_FALSE(out.timed_out);
  EXPECT_NEAR(out.V_ref(0), 0.072, kMachineTol);
  EXPECT_EQ(out.V_ref(1), 0.0);  // ω = 0.5 of the same message is not obeyed either
  EXPECT_TRUE(out.E.allFinite());
  EXPECT_TRUE(out.enable);
  // +inf in ω: the same.
  out = loop.step(command(0.1, kInf));
  EXPECT_TRUE(out.command_not_finite);
  EXPECT_NEAR(out.V_ref(0), 0.064, kMachineTol);
  EXPECT_EQ(out.V_ref(1), 0.0);
  EXPECT_EQ(loop.status().non_finite_steps, 2u);
  // A finite command: 0.064 + 0.008.
  out = loop.step(command(0.3, 0.0));
  EXPECT_FALSE(out.command_not_finite);
  EXPECT_NEAR(out.V_ref(0), 0.072, kMachineTol);
}

TEST(BaseControlLoop, StandstillZeroesTheIntegratorsOnlyBelowTheStandstillSpeed) {
  BaseControlLoop loop(robot(), parameters());
  // Rolling at 0.06 rad/s > standstill_speed with a zero target: the PI brakes the wheels.
  // V_ref = 0 and V'_ref = 0 give E_ff = 0; e = 0 − 0.06; k_i·e·dt = 5·(−0.06)·0.01 = −0.003 V;
  // E = k_p·e + k_i·∫e = 0.5·(−0.06) − 0.003 = −0.033 V per wheel.
  BaseControlInput in = command(0.0, 0.0);
  in.W_meas = Eigen::Vector2d(0.06, 0.06);
  BaseControlOutput out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::driving);
  EXPECT_NEAR(out.E(0), -0.033, kMachineTol);
  EXPECT_NEAR(out.E(1), -0.033, kMachineTol);
  EXPECT_NEAR(out.controller.integrator(0), -0.003, kMachineTol);
  // Below it (0.04 rad/s): rest. 0 V, still enabled, integrators zero (not −0.003 − ...).
  in.W_meas = Eigen::Vector2d(0.04, -0.04);
  out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::standstill);
  EXPECT_TRUE(out.E.isZero());
  EXPECT_TRUE(out.enable);
  EXPECT_TRUE(out.controller.integrator.isZero());
  // Rolling again: the integrator starts from 0, so it is −0.003 V after one period again.
  in.W_meas = Eigen::Vector2d(0.06, 0.06);
  out = loop.step(in);
  EXPECT_NEAR(out.controller.integrator(0), -0.003, kMachineTol);
}

TEST(BaseControlLoop, ZeroTargetWhileTheReferenceStillRampsIsNotStandstill) {
  BaseControlLoop loop(robot(), parameters());
  for (int k = 0; k < 10; ++k) loop.step(command(0.3, 0.0));   // V_ref = 0.08
  const BaseControlOutput out = loop.step(command(0.0, 0.0));  // wheels read 0 (W_meas = 0)
  EXPECT_NEAR(out.V_ref(0), 0.072, kMachineTol);
  EXPECT_EQ(out.state, BaseControlState::driving);
}

TEST(BaseControlLoop, LossReactionIsParsedFromItsTwoNames) {
  LossReaction r = LossReaction::coast;
  EXPECT_TRUE(parseLossReaction("brake", r));
  EXPECT_EQ(r, LossReaction::brake);
  EXPECT_TRUE(parseLossReaction("coast", r));
  EXPECT_EQ(r, LossReaction::coast);
  EXPECT_FALSE(parseLossReaction("Brake", r));  // no guessing: the YAML says one of the two
  EXPECT_FALSE(parseLossReaction("", r));
  EXPECT_EQ(r, LossReaction::coast);  // unchanged by a refusal
  EXPECT_STREQ(toString(LossReaction::brake), "brake");
  EXPECT_EQ(BaseControlLoopParameters().on_controller_loss, LossReaction::brake);  // default
}

TEST(BaseControlLoop, LostControllerBrakesBothByDefault) {
  BaseControlLoop loop(robot(), parameters());
  BaseControlOutput out;
  for (int k = 0; k < 10; ++k) out = loop.step(command(0.3, 0.0));
  // The left controller goes offline: 0 V, Enable = 0 and Brake = 1 to both (the right one
  // hears us; the left one may, else its watchdog brakes it).
  BaseControlInput in = command(0.3, 0.0);
  in.controllers_online = {{true, false}};
  out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::offline);
  EXPECT_FALSE(out.enable);
  EXPECT_TRUE(out.brake[0] && out.brake[1]);
  EXPECT_TRUE(out.E.isZero());
  // Back online: driving again, no Brake.
  out = loop.step(command(0.3, 0.0));
  EXPECT_EQ(out.state, BaseControlState::driving);
  EXPECT_TRUE(out.enable);
  EXPECT_FALSE(out.brake[0] || out.brake[1]);
}

TEST(BaseControlLoop, LostControllerCoastsWhenConfiguredThenRestartsFromRest) {
  BaseControlLoopParameters params = parameters();
  params.on_controller_loss = LossReaction::coast;
  BaseControlLoop loop(robot(), params);
  BaseControlOutput out;
  for (int k = 0; k < 10; ++k) out = loop.step(command(0.3, 0.0));  // V_ref = 0.08
  EXPECT_FALSE(out.controller.integrator.isZero());
  // The left controller goes offline: 0 V with Enable = 0 to both (coast), no Brake.
  BaseControlInput in = command(0.3, 0.0);
  in.controllers_online = {{true, false}};
  out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::offline);
  EXPECT_TRUE(out.events.went_offline);
  EXPECT_FALSE(out.enable);
  EXPECT_FALSE(out.brake[0] || out.brake[1]);
  EXPECT_TRUE(out.E.isZero());
  EXPECT_TRUE(out.V_ref.isZero());
  out = loop.step(in);
  EXPECT_FALSE(out.events.went_offline);  // reported once
  EXPECT_EQ(out.state, BaseControlState::offline);
  in.controllers_online = {{false, true}};  // the other one: still offline
  EXPECT_EQ(loop.step(in).state, BaseControlState::offline);
  EXPECT_EQ(loop.status().offline_events, 1u);
  EXPECT_EQ(loop.status().offline_steps, 3u);
  // Both back: the limiter restarts from the measured motion (bumpless), here a robot that
  // rolled out to v = r·ω = 0.05·0.16 = 0.008 m/s: V_ref = 0.008 + a·dt = 0.016 (not 0.088, the
  // reference before the loss, nor 0.008 from rest), and the integrators from 0:
  // W_ref = ᵂT_V·[0.016 0]ᵀ = 0.016/0.05 = 0.32 rad/s against W_meas = 0.16 (no lag given):
  // e = 0.16 rad/s, integrated once: k_i·e·dt = 5·0.16·0.01 = 0.008 V.
  in = command(0.3, 0.0);
  in.W_meas = Eigen::Vector2d(0.16, 0.16);  // ᵂT_V·[0.008 0]ᵀ
  out = loop.step(in);
  EXPECT_TRUE(out.events.came_online);
  EXPECT_EQ(out.state, BaseControlState::driving);
  EXPECT_TRUE(out.enable);
  EXPECT_NEAR(out.V_ref(0), 0.008 + kAccel * kDt, kMachineTol);
  EXPECT_NEAR(out.controller.integrator(0), 0.008, kMachineTol);
  EXPECT_NEAR(out.controller.integrator(1), 0.008, kMachineTol);
}

TEST(BaseControlLoop, OfflineFromTheStartHasNoTransition) {
  BaseControlLoop loop(robot(), parameters());
  BaseControlInput in = command(0.3, 0.0);
  in.controllers_online = {{false, false}};
  const BaseControlOutput out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::offline);
  EXPECT_FALSE(out.events.went_offline);  // never was online
  EXPECT_FALSE(out.enable);
  EXPECT_EQ(loop.status().offline_events, 0u);
}

TEST(BaseControlLoop, SaturatedWheelIsClippedToTheSupplyWithoutWindingUp) {
  // The wheels read −100 rad/s against W_ref = +0.16 rad/s: e ≈ 100 rad/s, k_p·e ≈ 50 V > 12 V.
  // E = +supply_voltage = 12 V per wheel, saturated; the integrator step k_i·e·dt > 0 would push
  // further, so it is skipped (conditional integration): ∫ stays 0.
  BaseControlLoop loop(robot(), parameters());
  BaseControlInput in = command(0.3, 0.0);
  in.W_meas = Eigen::Vector2d(-100.0, -100.0);
  BaseControlOutput out = loop.step(in);
  EXPECT_EQ(out.E(0), robot().supply_voltage);
  EXPECT_EQ(out.E(1), robot().supply_voltage);
  EXPECT_TRUE(out.saturated[0]);
  EXPECT_TRUE(out.saturated[1]);
  EXPECT_TRUE(out.controller.integrator.isZero());
  // Only the right wheel saturated: the left reads its setpoint.
  in.W_meas = Eigen::Vector2d(-100.0, 0.32);  // W_ref = 2·0.16 in the second period
  out = loop.step(in);
  EXPECT_TRUE(out.saturated[0]);
  EXPECT_FALSE(out.saturated[1]);
  EXPECT_LT(std::abs(out.E(1)), robot().supply_voltage);
  EXPECT_EQ(loop.status().saturated_steps[0], 2u);
  EXPECT_EQ(loop.status().saturated_steps[1], 1u);
}

TEST(BaseControlLoop, MeasurementIsPredictedByTheReferenceAccelerationTimesItsLag) {
  BaseControlLoop loop(robot(), parameters());
  loop.step(command(0.3, 0.0));  // V_ref = 0.008 m/s, V'_ref = (0.8 m/s², 0)
  // Ŵ = W_meas + ᵂT_V·V'_ref·lag = (0.1, 0.1) + (0.8/0.05)·0.01 = 0.1 + 0.16 = 0.26 rad/s.
  BaseControlInput in = command(0.3, 0.0);
  in.W_meas = Eigen::Vector2d(0.1, 0.1);
  in.W_meas_lag = Eigen::Vector2d::Constant(0.01);
  const BaseControlOutput out = loop.step(in);
  EXPECT_NEAR(out.W_meas(0), 0.26, kMachineTol);
  EXPECT_NEAR(out.W_meas(1), 0.26, kMachineTol);
  // The PI acts on the prediction: e = W_ref − Ŵ = 0.32 − 0.26 = 0.06 rad/s.
  EXPECT_NEAR(out.controller.error(0), 0.06, kMachineTol);
  // Turning in place: V'_ref = (0, 3 rad/s²) after one period; ᵂT_V·(0, 3)·0.01 =
  // (±b/(2r)·3·0.01) = ±(0.3/0.1)·0.03 = ±0.09 rad/s (right +, left −).
  BaseControlLoop turning(robot(), parameters());
  turning.step(command(0.0, 1.0));
  in = command(0.0, 1.0);
  in.W_meas_lag = Eigen::Vector2d::Constant(0.01);
  const BaseControlOutput t = turning.step(in);
  EXPECT_NEAR(t.W_meas(0), 0.09, kMachineTol);
  EXPECT_NEAR(t.W_meas(1), -0.09, kMachineTol);
}

TEST(BaseControlLoop, LowerVelocityLimitBetweenPeriodsRampsDownFromTheReferenceWithoutAJump) {
  // At V_ref = 0.5 m/s (0.5/0.008 = 62.5: the 63rd period lands on 0.5 exactly) the limit drops
  // to 0.3 m/s between two periods. The limiter keeps its state: the next period is
  // 0.5 − a·dt = 0.492 (not 0.3), then −0.008 per period: 0.3 after 0.2/0.008 = 25 periods.
  BaseControlLoop loop(robot(), parameters());
  BaseControlOutput out;
  for (int k = 0; k < 63; ++k) out = loop.step(command(0.5, 0.0));
  ASSERT_EQ(out.V_ref(0), 0.5);
  BaseControlLoopParameters p = parameters();
  p.limits.linear.max_velocity = 0.3;
  p.limits.linear.min_velocity = -0.3;
  loop.setParameters(p);
  EXPECT_EQ(loop.parameters().limits.linear.max_velocity, 0.3);
  for (int k = 1; k <= 25; ++k) {
    out = loop.step(command(0.5, 0.0));
    EXPECT_NEAR(out.V_ref(0), 0.5 - k * kAccel * kDt, 1e-9) << k;
  }
  out = loop.step(command(0.5, 0.0));
  EXPECT_NEAR(out.V_ref(0), 0.3, kMachineTol);
  EXPECT_EQ(loop.status().steps, 63u + 26u);  // the counters are not reset either
}

TEST(BaseControlLoop, NewGainsBetweenPeriodsKeepTheIntegratorVoltage) {
  // Rolling at 0.06 rad/s with a zero target (the standstill case's numbers): e = −0.06 rad/s,
  // ∫ after one period = k_i·e·dt = −0.003 V. Then k_p 0.5 → 1, k_i 5 → 10: the integrator
  // keeps its −0.003 V and adds 10·(−0.06)·0.01 = −0.006 V; E = 1·(−0.06) − 0.009 = −0.069 V.
  BaseControlLoop loop(robot(), parameters());
  BaseControlInput in = command(0.0, 0.0);
  in.W_meas = Eigen::Vector2d(0.06, 0.06);
  BaseControlOutput out = loop.step(in);
  ASSERT_NEAR(out.controller.integrator(0), -0.003, kMachineTol);
  BaseControlLoopParameters p = parameters();
  p.controller.kp = 1.0;
  p.controller.ki = 10.0;
  loop.setParameters(p);
  out = loop.step(in);
  EXPECT_NEAR(out.controller.integrator(0), -0.009, kMachineTol);
  EXPECT_NEAR(out.E(0), -0.069, kMachineTol);
  // open_loop on: integrators zeroed and held, E = E_ff = 0 (V_ref = V'_ref = 0).
  p.controller.open_loop = true;
  loop.setParameters(p);
  out = loop.step(in);
  EXPECT_TRUE(out.controller.integrator.isZero());
  EXPECT_TRUE(out.E.isZero());
}

TEST(BaseControlLoop, ShorterTimeoutBetweenPeriodsAppliesToTheNextPeriod) {
  // A command 0.3 s old is fresh under 0.5 s and timed out (once) under 0.2 s.
  BaseControlLoop loop(robot(), parameters());
  BaseControlOutput out = loop.step(command(0.3, 0.0, 0.3));
  EXPECT_FALSE(out.timed_out);
  BaseControlLoopParameters p = parameters();
  p.cmd_vel_timeout = 0.2;
  loop.setParameters(p);
  out = loop.step(command(0.3, 0.0, 0.3));
  EXPECT_TRUE(out.timed_out);
  EXPECT_TRUE(out.events.timed_out);
  EXPECT_EQ(loop.status().timeouts, 1u);
}

namespace {

/// The limits with both velocity limits on (0.6 m/s, 2 rad/s, as base_controller.yaml).
BaseControlLoopParameters limitedParameters() {
  BaseControlLoopParameters p = parameters();
  p.limits.angular.has_velocity_limits = true;
  p.limits.angular.max_velocity = 2.0;
  p.limits.angular.min_velocity = -2.0;
  p.limits.preserve_turning_radius = true;
  return p;
}

/// The largest |W_ref| the limits allow: (|v|max + |ω|max·b/2)/r = (0.6 + 2·0.15)/0.05 = 18 rad/s.
double wheelSpeedBound(const BaseControlLoopParameters& p) {
  const DiffDriveGeometry g = robot().geometry;
  return (p.limits.linear.max_velocity + p.limits.angular.max_velocity * g.b / 2) /
         std::min(g.r_D, g.r_E);
}

/// Measurements a broken link could deliver: the gap's displacement over a short window, the
/// opposite sign, NaN, infinity.
std::vector<Eigen::Vector2d> garbageMeasurements() {
  return {Eigen::Vector2d(152.0, -26.0), Eigen::Vector2d(-152.0, 152.0), Eigen::Vector2d(1e6, 1e6),
          Eigen::Vector2d(kNaN, 3.0), Eigen::Vector2d(kInf, -kInf)};
}

void expectWithinLimits(const BaseControlOutput& out, double bound, const std::string& what) {
  EXPECT_LE(out.controller.W_ref.cwiseAbs().maxCoeff(), bound + 1e-9) << what;
  EXPECT_TRUE(out.controller.W_ref.allFinite()) << what;
  EXPECT_LE(std::abs(out.V_ref(0)), 0.6 + 1e-12) << what;
  EXPECT_LE(std::abs(out.V_ref(1)), 2.0 + 1e-12) << what;
}

}  // namespace

TEST(BaseControlLoop, GarbageMeasurementWhenComingBackOnlineKeepsTheReferenceInsideTheLimits) {
  // Driving at 0.3 m/s, the left controller goes offline, and comes back with a measurement
  // that is an artefact. The reference restarts from the measured motion, clamped into the
  // limits; every period's |W_ref| stays ≤ 18 rad/s.
  const BaseControlLoopParameters p = limitedParameters();
  const double bound = wheelSpeedBound(p);
  ASSERT_NEAR(bound, 18.0, 1e-12);
  for (const Eigen::Vector2d& garbage : garbageMeasurements()) {
    BaseControlLoop loop(robot(), p);
    for (int k = 0; k < 100; ++k) loop.step(command(0.3, 0.0));
    BaseControlInput in = command(0.3, 0.0);
    in.controllers_online = {{true, false}};
    for (int k = 0; k < 60; ++k) loop.step(in);
    in.controllers_online = {{true, true}};
    in.W_meas = garbage;
    for (int k = 0; k < 200; ++k) {
      const BaseControlOutput out = loop.step(in);
      expectWithinLimits(out, bound, "back online, period " + std::to_string(k));
      if (k == 0) {
        EXPECT_TRUE(out.events.came_online);
      }
    }
  }
}

TEST(BaseControlLoop, AWheelWithoutAMeasurementCountsAsOffline) {
  // Online controllers, but the left wheel's estimator has no speed yet (the first samples
  // after a gap): the loss reaction, and the loop comes online only with the measurement.
  BaseControlLoop loop(robot(), limitedParameters());
  BaseControlInput in = command(0.3, 0.0);
  in.W_meas_valid = {{true, false}};
  BaseControlOutput out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::offline);
  EXPECT_TRUE(out.brake[0] && out.brake[1]);
  in.W_meas_valid = {{true, true}};
  out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::driving);
  EXPECT_TRUE(out.events.came_online);
}

TEST(BaseControlLoop, GarbageMeasurementAfterATimeoutAndANewCommandKeepsTheReferenceInside) {
  const BaseControlLoopParameters p = limitedParameters();
  const double bound = wheelSpeedBound(p);
  for (const Eigen::Vector2d& garbage : garbageMeasurements()) {
    BaseControlLoop loop(robot(), p);
    for (int k = 0; k < 100; ++k) loop.step(command(0.5, 1.0));
    BaseControlInput stale = command(0.5, 1.0, 0.6);  // older than the 0.5 s timeout
    stale.W_meas = garbage;
    for (int k = 0; k < 50; ++k) expectWithinLimits(loop.step(stale), bound, "timed out");
    BaseControlInput fresh = command(-0.6, -2.0);
    fresh.W_meas = garbage;
    for (int k = 0; k < 200; ++k) expectWithinLimits(loop.step(fresh), bound, "new command");
  }
}

TEST(BaseControlLoop, GarbageMeasurementAcrossAReconfigurationKeepsTheReferenceInside) {
  // Lower limits between two periods: the reference ramps down from the old ones (no jump),
  // so it stays within the old limits' bound, and within the new one once the ramp is over
  // ((0.6 − 0.3)/0.8 = 0.375 s, (2 − 1)/3 = 0.33 s: 38 periods).
  const BaseControlLoopParameters p = limitedParameters();
  BaseControlLoopParameters lower = p;
  lower.limits.linear.max_velocity = 0.3;
  lower.limits.linear.min_velocity = -0.3;
  lower.limits.angular.max_velocity = 1.0;
  lower.limits.angular.min_velocity = -1.0;
  for (const Eigen::Vector2d& garbage : garbageMeasurements()) {
    BaseControlLoop loop(robot(), p);
    for (int k = 0; k < 200; ++k) loop.step(command(0.6, 0.0));
    loop.setParameters(lower);
    BaseControlInput in = command(0.6, 2.0);
    in.W_meas = garbage;
    for (int k = 0; k < 200; ++k) {
      const BaseControlOutput out = loop.step(in);
      const double bound = k < 38 ? wheelSpeedBound(p) : wheelSpeedBound(lower);
      EXPECT_LE(out.controller.W_ref.cwiseAbs().maxCoeff(), bound + 1e-9) << k;
    }
  }
}

TEST(BaseControlLoop, WheelsThatKeepTurningAfterTheStopAreBrakedAsARunaway) {
  // V_ref = 0 from the first period; the measured wheels keep turning at 5 rad/s. After
  // stop_time (0.5 s) the check starts; 0.1 s later the speed has not fallen by 10 %: runaway,
  // Brake = 1 and 0 V to both, one event. Once the measurement is below standstill: at rest.
  BaseControlLoopParameters p = limitedParameters();
  BaseControlLoop loop(robot(), p);
  BaseControlInput in = command(0.0, 0.0);
  in.W_meas = Eigen::Vector2d(5.0, -5.0);
  int first_runaway = -1;
  BaseControlOutput out;
  for (int k = 0; k < 80; ++k) {
    out = loop.step(in);
    if (out.events.runaway) {
      EXPECT_EQ(first_runaway, -1);
      first_runaway = k;
    }
  }
  // Period k ends at (k+1)·dt: the check starts after period 50 (0.51 s > 0.5 s), compares
  // 0.1 s (10 periods) later, in period 60.
  EXPECT_EQ(first_runaway, 60);
  EXPECT_EQ(out.state, BaseControlState::runaway);
  EXPECT_TRUE(out.brake[0] && out.brake[1]);
  EXPECT_FALSE(out.enable);
  EXPECT_TRUE(out.E.isZero());
  EXPECT_EQ(loop.status().runaway_events, 1u);
  in.W_meas = Eigen::Vector2d(0.01, 0.0);
  out = loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::standstill);
  // A NaN measurement at a zero reference never counts as decaying.
  BaseControlLoop nan_loop(robot(), p);
  in.W_meas = Eigen::Vector2d(kNaN, 0.0);
  for (int k = 0; k < 80; ++k) out = nan_loop.step(in);
  EXPECT_EQ(out.state, BaseControlState::runaway);
}

TEST(BaseControlLoop, MotionThatDecaysAfterTheStopIsNoRunaway) {
  // A heavy robot rolling out: the measured speed falls by 20 % every 0.1 s (slower than the
  // stop time, faster than the 10 % the check requires): never a runaway.
  BaseControlLoop loop(robot(), limitedParameters());
  BaseControlInput in = command(0.0, 0.0);
  double w = 10.0;
  for (int k = 0; k < 300; ++k) {
    in.W_meas = Eigen::Vector2d(w, w);
    const BaseControlOutput out = loop.step(in);
    EXPECT_NE(out.state, BaseControlState::runaway) << k;
    w *= std::pow(0.8, 0.1);  // ×0.8 per 10 periods
  }
  EXPECT_EQ(loop.status().runaway_events, 0u);
}
