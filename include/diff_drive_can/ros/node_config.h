// ROS parameter reading shared by the nodes: every value read is logged with the value used,
// every invalid value is one ROS_FATAL naming the parameter by its resolved key, in the one
// format of parameter_check.h ("/robot1/can/right_node_id = 0 must be in 1..127"); the node
// then exits with status 1. Each setting is checked once, by its struct's validate().
// The robot model lives under `robot_model/` (config/robot.yaml) and the CAN link under
// `can/` and `encoder/` (config/can.yaml), both in the robot's namespace. Each node's
// settings are read by one loader here (loadBaseControllerSettings, loadOdometrySettings).
#pragma once

#include <ros/ros.h>

#include <string>
#include <vector>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/wheel_speed_estimator.h"
#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/odometry/odometry.h"
#include "diff_drive_can/ros/drive_geometry_config.h"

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

/// Reads a double that must be > 0; false (and ROS_FATAL) otherwise.
bool readPositive(const ros::NodeHandle& nh, const std::string& name, double default_value,
                  double& value);
/// Reads a double that must be ≥ 0 (0 meaning "none" or "from elsewhere" where the parameter
/// says so); false (and ROS_FATAL) otherwise.
bool readNonNegative(const ros::NodeHandle& nh, const std::string& name, double default_value,
                     double& value);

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

/// ~cmd_vel_timeout, ~standstill_speed, ~stop_time, ~linear/x/*, ~angular/z/*,
/// ~preserve_turning_radius, ~wheel_speed_controller/*, ~on_controller_loss, each logged;
/// false (one FATAL per key, named with the node's namespace) when invalid.
bool loadLoopParameters(const ros::NodeHandle& pnh, BaseControlLoopParameters& p);

/// Everything base_controller reads at start-up.
struct BaseControllerSettings {
  RobotParameters robot;   ///< robot_model/*
  MotorDriverConfig link;  ///< can/*
  DriveGeometry drive;     ///< robot_description + drive/*
  BaseControlLoopParameters loop;
  double counts_per_rev = 0;    ///< encoder/counts_per_revolution
  double control_rate = 100.0;  ///< ~control_rate [Hz] (config/base_controller.yaml's)
  /// ~measured_velocity_window [s], ~measured_velocity_min_samples; gap = can/feedback_timeout
  WheelSpeedEstimatorParameters measured;
  bool publish_cmd = true;    ///< ~publish_cmd (config/base_controller.yaml's)
  int realtime_priority = 0;  ///< ~realtime_priority: SCHED_FIFO 1..99 of the socket thread; 0 off
  /// robot_model/identified (doc/identification.md): M_V, B_V that override robot_model's.
  bool identified = false;
  Eigen::Matrix2d M_identified = Eigen::Matrix2d::Zero(), B_identified = Eigen::Matrix2d::Zero();

  /// The loop's model: the drive geometry (URDF, calibrated), robot_model's masses and motors.
  RobotParameters controlModel() const;

  /// ~measured_velocity_window > 0 and ~measured_velocity_min_samples in
  /// 2..WheelSpeedEstimator::kCapacity; one message each, prefix the node's namespace.
  std::vector<std::string> validateMeasured(const std::string& prefix) const;
  /// ~realtime_priority in 0..max_priority (sched_get_priority_max(SCHED_FIFO): 99 on Linux).
  std::vector<std::string> validateRealtimePriority(const std::string& prefix,
                                                    int max_priority) const;
  /// robot_model/supply_voltage at most the CAN protocol's largest command voltage, prefix
  /// robot_model's namespace; a non-finite one is loadRobotModel's to report (not repeated).
  std::vector<std::string> validateSupplyVoltage(const std::string& prefix) const;
};

/// Reads base_controller's settings once and logs every value; false (after a FATAL per bad
/// value) when any is refused.
bool loadBaseControllerSettings(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                                BaseControllerSettings& c);

/// Everything odometry reads at start-up.
struct OdometrySettings {
  RobotParameters robot;      ///< robot_model/*: the gear ratios, encoder ticks → wheel angle
  MotorDriverConfig link;     ///< can/*: feedback_timeout, a wheel's gap
  DriveGeometry drive;        ///< robot_description + drive/*
  double counts_per_rev = 0;  ///< encoder/counts_per_revolution
  /// ~velocity_window [s], ~slip_variance_rate; the geometry from drive/, encoder_resolution
  /// from robot_model/ and encoder/.
  OdometryParameters odometry;
  /// The twist's WheelSpeedEstimators: window = ~velocity_window, gap = can/feedback_timeout.
  WheelSpeedEstimatorParameters speed;
  std::string odom_frame = "odom";            ///< ~odom_frame_id, leading '/' stripped
  std::string base_frame = "base_footprint";  ///< ~base_frame_id, leading '/' stripped
  bool enable_tf = true;                      ///< ~enable_odom_tf
  double path_period = 0.1;  ///< ~path_period [s] between poses of `odom_path`; 0: no trail
  int path_length = 3000;    ///< ~path_length: poses kept in the trail
  /// ~pose_covariance_diagonal, ~twist_covariance_diagonal: 6 entries ≥ 0, or empty (none).
  std::vector<double> pose_cov, twist_cov;

  /// Both frame ids not empty and different; one message each, prefix the node's namespace.
  std::vector<std::string> validateFrames(const std::string& prefix) const;
};

/// Reads odometry's settings once and logs every value; false (after a FATAL per bad value)
/// when any is refused.
bool loadOdometrySettings(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                          OdometrySettings& c);

}  // namespace diff_drive_can
