// ROS parameter reading shared by the nodes: every value read is logged with the value used,
// every invalid value is one ROS_FATAL naming the parameter by its resolved key, in the one
// format of parameter_check.h ("/robot1/can/right_node_id = 0 must be in 1..127"); the node
// then exits with status 1. Each setting is checked once, by its struct's validate().
// The robot model lives under `robot_model/` (config/robot.yaml) and the CAN link under
// `can/` and `encoder/` (config/can.yaml), both in the robot's namespace.
#pragma once

#include <ros/ros.h>

#include <string>
#include <vector>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Reads `name` from nh, logs "name = value" (or "(default)"), returns it.
template <typename T>
T readParam(const ros::NodeHandle& nh, const std::string& name, const T& default_value) {
  T value = default_value;
  const bool given = nh.getParam(name, value);
  ROS_INFO_STREAM(nh.resolveName(name) << " = " << value << (given ? "" : " (default)"));
  return value;
}

/// The resolved namespace of nh (+ "sub/") as a key prefix for validate(): "/", "/robot1/can/".
std::string keyPrefix(const ros::NodeHandle& nh, const std::string& sub = "");

/// One ROS_FATAL per message (validate()'s output); true when there is none.
bool reportInvalid(const std::vector<std::string>& errors);

/// Reads a double that must be > 0 (or ≥ 0 when zero_ok); false (and ROS_FATAL) otherwise.
bool readPositive(const ros::NodeHandle& nh, const std::string& name, double default_value,
                  double& value, bool zero_ok = false);

/// robot_model/* → RobotParameters, validated. False (after ROS_FATAL per error) when invalid.
bool loadRobotModel(const ros::NodeHandle& nh, RobotParameters& p);

/// robot_model/identified/M_V and B_V (optional, the `identified:` block `identify` writes):
/// present = false when absent. False (after ROS_FATAL per problem) when present but invalid.
bool loadIdentifiedDynamics(const ros::NodeHandle& nh, bool& present, Eigen::Matrix2d& M_V,
                            Eigen::Matrix2d& B_V);

/// encoder/counts_per_revolution (counts per MOTOR revolution, > 0).
bool loadEncoder(const ros::NodeHandle& nh, double& counts_per_rev);

/// can/* → MotorDriverConfig and encoder/counts_per_revolution (loadEncoder), validated.
bool loadCanLink(const ros::NodeHandle& nh, MotorDriverConfig& config, double& counts_per_rev);

}  // namespace diff_drive_can
