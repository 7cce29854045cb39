// One default per setting: the core structs' defaults are the values config/*.yaml ships
// (base_controller.yaml, can.yaml, robot.yaml), so the simulation, the bench and the tools,
// which take the defaults, run what a robot launched with the shipped files runs.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/wheel_speed_estimator.h"
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"

using namespace diff_drive_can;

namespace {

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

TEST(ShippedConfiguration, BaseControllerYamlIsTheStructDefaults) {
  // One default per setting: the core structs' defaults are config/*.yaml's values.
  const YAML::Node y = YAML::LoadFile(PACKAGE_SOURCE_DIR "/config/base_controller.yaml");
  const BaseControlLoopParameters p;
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
  EXPECT_EQ(y["measured_velocity_window"].as<double>(), WheelSpeedEstimatorParameters().window);
}

TEST(ShippedConfiguration, CanYamlIsTheDriverAndSimulationDefaults) {
  const YAML::Node can = YAML::LoadFile(PACKAGE_SOURCE_DIR "/config/can.yaml");
  const MotorDriverConfig d;
  EXPECT_EQ(can["can"]["interface"].as<std::string>(), d.interface);
  EXPECT_EQ(can["can"]["right_node_id"].as<int>(), d.right_node_id);
  EXPECT_EQ(can["can"]["left_node_id"].as<int>(), d.left_node_id);
  EXPECT_EQ(can["can"]["heartbeat_timeout"].as<double>(), d.heartbeat_timeout);
  EXPECT_EQ(can["can"]["feedback_timeout"].as<double>(), d.feedback_timeout);
  EXPECT_EQ(can["can"]["feedback_timeout"].as<double>(), WheelSpeedEstimatorParameters().gap);
  const ClosedLoopSimulationParameters s;
  EXPECT_EQ(can["encoder"]["counts_per_revolution"].as<double>(), s.encoder_counts_per_rev);
  EXPECT_EQ(can["can"]["right_node_id"].as<int>(), s.right_node_id);
  EXPECT_EQ(can["can"]["left_node_id"].as<int>(), s.left_node_id);
}

TEST(ShippedConfiguration, RobotYamlIsTheModelDefaults) {
  // Every key loadRobotParameters reads, once from robot.yaml and once with nothing given
  // (the struct's defaults): the same value for each.
  std::vector<std::string> from_yaml, defaults;
  loadRobotParametersFromYaml(PACKAGE_SOURCE_DIR "/config/robot.yaml", &from_yaml);
  loadRobotParameters([](const std::string&, double&) { return false; }, &defaults);
  auto value = [](const std::string& line) {
    const std::size_t eq = line.find(" = ");
    return std::make_pair(line.substr(0, eq), std::stod(line.substr(eq + 3)));
  };
  std::map<std::string, double> yaml_values, default_values;
  for (const std::string& l : from_yaml) yaml_values.insert(value(l));
  for (const std::string& l : defaults) default_values.insert(value(l));
  ASSERT_GT(default_values.size(), 15u);
  for (const auto& kv : default_values) {
    const auto it = yaml_values.find(kv.first);
    if (it == yaml_values.end()) continue;  // a key robot.yaml leaves to the default
    EXPECT_EQ(it->second, kv.second) << kv.first;
  }
}
