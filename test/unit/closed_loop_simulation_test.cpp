// ClosedLoopSimulation: its parameters and their checks against config/base_controller.yaml,
// exact simulated time, the command path through the frames (1 mV), standstill from rest,
// tracking of a constant twist, and determinism.
#include "diff_drive_can/closed_loop_simulation.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "diff_drive_can/diff_drive_kinematics.h"

using namespace diff_drive_can;

namespace {

constexpr double kVoltageLsb = 1e-3;  ///< command frame resolution [V] (doc/can_protocol.md)
constexpr double kDecodeTol = 1e-12;  ///< raw·LSB against round(E/LSB)·LSB [V]
constexpr double kSettledTol = 0.02;  ///< |W_ref − W| after 3 s of a constant twist [rad/s]

void expectAxis(const YAML::Node& n, const SpeedLimiterParameters& p, const std::string& axis) {
  SCOPED_TRACE(axis);
  EXPECT_EQ(n["has_velocity_limits"].as<bool>(), p.has_velocity_limits);
  EXPECT_EQ(n["max_velocity"].as<double>(), p.max_velocity);
  EXPECT_EQ(n["min_velocity"].as<double>(), p.min_velocity);
  EXPECT_EQ(n["has_acceleration_limits"].as<bool>(), p.has_acceleration_limits);
  EXPECT_EQ(n["max_acceleration"].as<double>(), p.max_acceleration);
  EXPECT_EQ(n["min_acceleration"].as<double>(), p.min_acceleration);
  EXPECT_EQ(n["has_jerk_limits"].as<bool>(), p.has_jerk_limits);
  EXPECT_EQ(n["max_jerk"].as<double>(), p.max_jerk);
  EXPECT_EQ(n["min_jerk"].as<double>(), p.min_jerk);
}

}  // namespace

TEST(ClosedLoopSimulationParameters, AreTheShippedConfiguration) {
  const YAML::Node y = YAML::LoadFile(PACKAGE_SOURCE_DIR "/config/base_controller.yaml");
  const BaseControlLoopParameters p = baseControllerYamlParameters();
  EXPECT_TRUE(p.validate().empty());
  expectAxis(y["linear"]["x"], p.limits.linear, "linear/x");
  expectAxis(y["angular"]["z"], p.limits.angular, "angular/z");
  EXPECT_EQ(y["preserve_turning_radius"].as<bool>(), p.limits.preserve_turning_radius);
  EXPECT_EQ(y["wheel_speed_controller"]["kp"].as<double>(), p.controller.kp);
  EXPECT_EQ(y["wheel_speed_controller"]["ki"].as<double>(), p.controller.ki);
  EXPECT_EQ(y["wheel_speed_controller"]["open_loop"].as<bool>(), p.controller.open_loop);
  EXPECT_TRUE(p.controller.feed_forward);
  EXPECT_EQ(y["cmd_vel_timeout"].as<double>(), p.cmd_vel_timeout);
  EXPECT_EQ(y["standstill_speed"].as<double>(), p.standstill_speed);
  EXPECT_EQ(y["on_controller_loss"].as<std::string>(), toString(p.on_controller_loss));

  const ClosedLoopSimulationParameters s;
  EXPECT_EQ(y["control_rate"].as<double>(), s.control_rate);
  EXPECT_EQ(y["measured_velocity_window"].as<double>(), s.measured_velocity_window);
  const YAML::Node can = YAML::LoadFile(PACKAGE_SOURCE_DIR "/config/can.yaml");
  EXPECT_EQ(can["encoder"]["counts_per_revolution"].as<double>(), s.encoder_counts_per_rev);
  EXPECT_EQ(can["can"]["right_node_id"].as<int>(), s.right_node_id);
  EXPECT_EQ(can["can"]["left_node_id"].as<int>(), s.left_node_id);
}

TEST(ClosedLoopSimulationParameters, ValidateNamesTheOffendingParameter) {
  ClosedLoopSimulationParameters s;
  EXPECT_TRUE(s.validate().empty());
  s.feedback_rate = 300.0;  // 1000/300 model steps per feedback period: not whole
  auto e = s.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "feedback_rate = 300 must be a divisor of inner_rate = 1000");
  s = ClosedLoopSimulationParameters();
  s.measured_velocity_window = 0.0;
  e = s.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "measured_velocity_window = 0 must be > 0");
}

TEST(ClosedLoopSimulation, TimeIsWholeControlPeriods) {
  // 1000 periods of 10 model steps of 1e6 ns: exactly 10 s, no accumulated rounding.
  ClosedLoopSimulation sim(RobotParameters(), RobotParameters(), baseControllerYamlParameters());
  EXPECT_EQ(sim.controlPeriod(), 0.01);
  for (int k = 0; k < 1000; ++k) {
    const ClosedLoopSample s = sim.step(Eigen::Vector2d(0.2, 0.0));
    ASSERT_EQ(s.t, 1e-9 * (k * 10000000LL));
  }
  EXPECT_EQ(sim.time(), 10.0);
}

TEST(ClosedLoopSimulation, ZeroCommandFromRestIsStandstill) {
  ClosedLoopSimulation sim(RobotParameters(), RobotParameters(), baseControllerYamlParameters());
  for (int k = 0; k < 50; ++k) {
    const ClosedLoopSample s = sim.step(Eigen::Vector2d::Zero());
    EXPECT_EQ(s.state, BaseControlState::standstill);
    EXPECT_EQ(s.E, Eigen::Vector2d::Zero());
  }
  EXPECT_EQ(sim.base().twist(), Eigen::Vector2d::Zero());
}

TEST(ClosedLoopSimulation, TheVoltageSentIsTheFramesAndTracksAConstantTwist) {
  // The model receives E through encodeCommand: rounded to the frame's 1 mV. After 3 s of
  // (0.3 m/s, 0.5 rad/s), within the limits, the wheels run at W_ref = ᵂT_V·V_ref.
  const RobotParameters p;
  ClosedLoopSimulation sim(p, p, baseControllerYamlParameters());
  const Eigen::Vector2d V(0.3, 0.5);
  ClosedLoopSample s;
  for (int k = 0; k < 300; ++k) {
    s = sim.step(V);
    ASSERT_EQ(s.state, BaseControlState::driving);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(sim.base().appliedVoltage()(i), std::round(s.E(i) / kVoltageLsb) * kVoltageLsb,
                  kDecodeTol);
    }
  }
  EXPECT_TRUE(s.V_ref.isApprox(V, 1e-12));
  EXPECT_TRUE(s.W_ref.isApprox(wheelFromBody(p.geometry, V), 1e-12));
  EXPECT_LT((s.W_ref - s.W).cwiseAbs().maxCoeff(), kSettledTol);
  EXPECT_LT((s.W_meas - s.W).cwiseAbs().maxCoeff(), kSettledTol);
}

TEST(ClosedLoopSimulation, IsDeterministic) {
  const RobotParameters p;
  ClosedLoopSimulation a(p, p, baseControllerYamlParameters()),
      b(p, p, baseControllerYamlParameters());
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d V(0.5 * std::sin(0.05 * k), std::cos(0.03 * k));
    const ClosedLoopSample sa = a.step(V), sb = b.step(V);
    ASSERT_EQ(sa.E, sb.E);
    ASSERT_EQ(sa.W, sb.W);
  }
}
