// ROS parameters → validated configuration structs for the nodes (see node_config.h).
#include "diff_drive_can/ros/node_config.h"

#include <sched.h>

#include <cmath>
#include <sstream>

#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/model/ticks_per_radian.h"
#include "diff_drive_can/core/parameter_check.h"
#include "diff_drive_can/core/protocol/feedback_plausibility.h"

namespace diff_drive_can {

namespace {

/// Reads one axis' limits (`axis`/has_velocity_limits, …) into p, logging each value; the
/// values are checked afterwards, by TwistLimiterParameters::validate().
void readAxisLimits(const ros::NodeHandle& pnh, const std::string& axis,
                    SpeedLimiterParameters& p) {
  const ros::NodeHandle n(pnh, axis);
  // min_* default to −max_* as read; a max that is itself invalid (and reported) leaves the
  // struct's default, so that one bad setting gives one message.
  const auto negated = [](double max, bool ok, double fallback) { return ok ? -max : fallback; };
  p.has_velocity_limits = readParam(n, "has_velocity_limits", p.has_velocity_limits);
  p.max_velocity = readParam(n, "max_velocity", p.max_velocity);
  p.min_velocity =
      readParam(n, "min_velocity", negated(p.max_velocity, p.max_velocity >= 0.0, p.min_velocity));
  p.has_acceleration_limits = readParam(n, "has_acceleration_limits", p.has_acceleration_limits);
  p.max_acceleration = readParam(n, "max_acceleration", p.max_acceleration);
  p.min_acceleration =
      readParam(n, "min_acceleration",
                negated(p.max_acceleration, p.max_acceleration > 0.0, p.min_acceleration));
  p.has_jerk_limits = readParam(n, "has_jerk_limits", p.has_jerk_limits);
  p.max_jerk = readParam(n, "max_jerk", p.max_jerk);
  p.min_jerk = readParam(n, "min_jerk", negated(p.max_jerk, p.max_jerk > 0.0, p.min_jerk));
}

std::string stripLeadingSlash(std::string frame) {
  while (!frame.empty() && frame.front() == '/') frame.erase(0, 1);
  return frame;
}

/// Reads an optional 6-element covariance diagonal; empty vector when not given.
bool readDiagonal(const ros::NodeHandle& pnh, const std::string& name, std::vector<double>& d) {
  d.clear();
  if (!pnh.hasParam(name)) return true;
  ParameterCheck c(keyPrefix(pnh));
  if (!pnh.getParam(name, d) || d.size() != 6) {
    XmlRpc::XmlRpcValue given;
    pnh.getParam(name, given);
    std::ostringstream text;
    text << given;
    c.fail(name, text.str(), "a list of 6 numbers");
  } else {
    for (std::size_t i = 0; i < d.size(); ++i) {
      c.nonNegative(name + "[" + std::to_string(i) + "]", d[i]);
    }
  }
  if (!reportInvalid(c.errors())) return false;
  ROS_INFO_STREAM(pnh.resolveName(name) << " given: fixed covariance instead of propagated");
  return true;
}

}  // namespace

std::string keyPrefix(const ros::NodeHandle& nh, const std::string& sub) {
  std::string ns = nh.getNamespace();
  if (ns.empty() || ns.back() != '/') ns += '/';
  return sub.empty() ? ns : ns + sub + "/";
}

bool reportInvalid(const std::vector<std::string>& errors) {
  for (const std::string& e : errors) ROS_FATAL_STREAM(e);
  return errors.empty();
}

bool readPositive(const ros::NodeHandle& nh, const std::string& name, double default_value,
                  double& value) {
  value = readParam(nh, name, default_value);
  ParameterCheck c(keyPrefix(nh));
  c.positive(name, value);
  return reportInvalid(c.errors());
}

bool readNonNegative(const ros::NodeHandle& nh, const std::string& name, double default_value,
                     double& value) {
  value = readParam(nh, name, default_value);
  ParameterCheck c(keyPrefix(nh));
  c.nonNegative(name, value);
  return reportInvalid(c.errors());
}

bool loadRobotModel(const ros::NodeHandle& nh, RobotParameters& p) {
  const ros::NodeHandle model(nh, "robot_model");
  ParameterCheck types(keyPrefix(model));
  std::vector<std::string> used;
  p = loadRobotParameters(
      [&](const std::string& key, double& value) {
        if (!model.hasParam(key)) return false;
        if (model.getParam(key, value)) return true;
        int as_int = 0;
        if (model.getParam(key, as_int)) {
          value = as_int;
          return true;
        }
        XmlRpc::XmlRpcValue given;
        model.getParam(key, given);
        std::ostringstream text;
        text << "'" << given << "'";
        types.fail(key, text.str(), "a number");
        return false;
      },
      &used);
  for (const std::string& line : used) ROS_INFO_STREAM(keyPrefix(model) << line);
  // A key that is not a number kept its (valid) default: one message for it, from `types`.
  const bool types_ok = reportInvalid(types.errors());
  return reportInvalid(p.validate(keyPrefix(model))) && types_ok;
}

bool loadIdentifiedDynamics(const ros::NodeHandle& nh, bool& present, Eigen::Matrix2d& M_V,
                            Eigen::Matrix2d& B_V) {
  const ros::NodeHandle model(nh, "robot_model");
  present = model.hasParam("identified");
  if (!present) {
    ROS_INFO_STREAM(model.resolveName("identified") << ": absent, M_V and B_V from robot_model");
    return true;
  }
  std::vector<double> M_list, B_list;
  if (!model.getParam("identified/M_V", M_list) || !model.getParam("identified/B_V", B_list)) {
    ROS_FATAL_STREAM(model.resolveName("identified")
                     << " needs M_V and B_V, each a list of 4 numbers (row-major)");
    return false;
  }
  const auto errors =
      identifiedDynamics(M_list, B_list, M_V, B_V, model.resolveName("identified") + "/");
  for (const std::string& e : errors) ROS_FATAL_STREAM("invalid identified model: " << e);
  if (!errors.empty()) return false;
  ROS_INFO_STREAM(model.resolveName("identified")
                  << "/M_V = [" << M_V(0, 0) << ", " << M_V(0, 1) << ", " << M_V(1, 0) << ", "
                  << M_V(1, 1) << "], B_V = [" << B_V(0, 0) << ", " << B_V(0, 1) << ", "
                  << B_V(1, 0) << ", " << B_V(1, 1)
                  << "]: these override the M_V, B_V computed from robot_model");
  return true;
}

bool loadEncoder(const ros::NodeHandle& nh, double& counts_per_rev) {
  return readPositive(nh, "encoder/counts_per_revolution", 2048.0, counts_per_rev);
}

bool loadCanLink(const ros::NodeHandle& nh, MotorDriverConfig& c, double& counts_per_rev) {
  const ros::NodeHandle can(nh, "can");
  c.interface = readParam<std::string>(can, "interface", c.interface);
  c.right_node_id = readParam(can, "right_node_id", c.right_node_id);
  c.left_node_id = readParam(can, "left_node_id", c.left_node_id);
  c.heartbeat_timeout = readParam(can, "heartbeat_timeout", c.heartbeat_timeout);
  c.feedback_timeout = readParam(can, "feedback_timeout", c.feedback_timeout);
  const bool encoder_ok = loadEncoder(nh, counts_per_rev);
  return reportInvalid(c.validate(keyPrefix(can))) && encoder_ok;
}

bool loadLoopParameters(const ros::NodeHandle& pnh, BaseControlLoopParameters& p) {
  p.cmd_vel_timeout = readParam(pnh, "cmd_vel_timeout", p.cmd_vel_timeout);
  p.standstill_speed = readParam(pnh, "standstill_speed", p.standstill_speed);
  p.stop_time = readParam(pnh, "stop_time", p.stop_time);
  readAxisLimits(pnh, "linear/x", p.limits.linear);
  readAxisLimits(pnh, "angular/z", p.limits.angular);
  p.limits.preserve_turning_radius =
      readParam(pnh, "preserve_turning_radius", p.limits.preserve_turning_radius);
  p.controller.kp = readParam(pnh, "wheel_speed_controller/kp", p.controller.kp);
  p.controller.ki = readParam(pnh, "wheel_speed_controller/ki", p.controller.ki);
  p.controller.open_loop =
      readParam(pnh, "wheel_speed_controller/open_loop", p.controller.open_loop);
  ParameterCheck reaction(keyPrefix(pnh));
  const std::string loss =
      readParam<std::string>(pnh, "on_controller_loss", toString(p.on_controller_loss));
  if (!parseLossReaction(loss, p.on_controller_loss)) {
    reaction.fail("on_controller_loss", "'" + loss + "'", "brake or coast");
  }
  if (!reportInvalid(reaction.errors()) | !reportInvalid(p.validate(keyPrefix(pnh)))) return false;
  if (p.cmd_vel_timeout == 0.0) ROS_WARN("base_controller: cmd_vel_timeout = 0: timeout disabled");
  return true;
}

RobotParameters BaseControllerSettings::controlModel() const {
  RobotParameters model = robot;
  model.geometry = drive.geometry;
  return model;
}

std::vector<std::string> BaseControllerSettings::validateMeasured(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("measured_velocity_window", measured.window);
  c.inRange("measured_velocity_min_samples", measured.min_samples, 2,
            static_cast<int64_t>(WheelSpeedEstimator::kCapacity));
  return c.errors();
}

std::vector<std::string> BaseControllerSettings::validateRealtimePriority(const std::string& prefix,
                                                                          int max_priority) const {
  ParameterCheck c(prefix);
  c.inRange("realtime_priority", realtime_priority, 0, max_priority);
  return c.errors();
}

std::vector<std::string> BaseControllerSettings::validateSupplyVoltage(
    const std::string& prefix) const {
  ParameterCheck c(prefix);
  if (std::isfinite(robot.supply_voltage)) {  // otherwise loadRobotModel reported it
    c.atMost("supply_voltage", robot.supply_voltage, protocol::kMaxCommandVoltage,
             "the CAN protocol's largest command voltage");
  }
  return c.errors();
}

bool loadBaseControllerSettings(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                                BaseControllerSettings& c) {
  bool ok = loadRobotModel(nh, c.robot);
  ok = loadCanLink(nh, c.link, c.counts_per_rev) && ok;
  // Feedback plausibility (doc/faults.md): no wheel turns faster than max_speed_factor × its
  // motor's no-load speed at the supply voltage.
  double max_speed_factor = 1.5;
  ok = readPositive(nh, "can/max_speed_factor", 1.5, max_speed_factor) && ok;
  if (ok) {
    c.link.max_ticks_per_second = maxEncoderTickRate(c.robot, c.counts_per_rev, max_speed_factor);
    ROS_INFO("base_controller: feedback above %.0f tick/s (%.2f x no-load speed) is rejected",
             c.link.max_ticks_per_second, max_speed_factor);
  }
  ok = loadDriveGeometry(nh, c.drive) && ok;
  ok = loadIdentifiedDynamics(nh, c.identified, c.M_identified, c.B_identified) && ok;
  ok = readPositive(pnh, "control_rate", c.control_rate, c.control_rate) && ok;
  c.measured.window = readParam(pnh, "measured_velocity_window", c.measured.window);
  c.measured.min_samples = readParam(pnh, "measured_velocity_min_samples", c.measured.min_samples);
  c.measured.gap = c.link.feedback_timeout;  // a wheel silent this long is offline: a gap
  ok = reportInvalid(c.validateMeasured(keyPrefix(pnh))) && ok;
  c.publish_cmd = readParam(pnh, "publish_cmd", c.publish_cmd);
  c.realtime_priority = readParam(pnh, "realtime_priority", 0);
  ok = loadLoopParameters(pnh, c.loop) && ok;
  ok = reportInvalid(
           c.validateRealtimePriority(keyPrefix(pnh), sched_get_priority_max(SCHED_FIFO))) &&
       ok;
  return reportInvalid(c.validateSupplyVoltage(keyPrefix(nh, "robot_model"))) && ok;
}

std::vector<std::string> OdometrySettings::validateFrames(const std::string& prefix) const {
  ParameterCheck frames(prefix);
  frames.require("odom_frame_id", "'" + odom_frame + "'", !odom_frame.empty(), "a frame id");
  frames.require("base_frame_id", "'" + base_frame + "'", !base_frame.empty(), "a frame id");
  if (frames.ok()) {
    frames.require("base_frame_id", "'" + base_frame + "'", odom_frame != base_frame,
                   "other than " + frames.key("odom_frame_id"));
  }
  return frames.errors();
}

bool loadOdometrySettings(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                          OdometrySettings& c) {
  bool ok = loadRobotModel(nh, c.robot);
  ok = loadCanLink(nh, c.link, c.counts_per_rev) && ok;
  ok = loadDriveGeometry(nh, c.drive) && ok;
  OdometryParameters& params = c.odometry;
  params.geometry = c.drive.geometry;
  // velocity_window and slip_variance_rate are checked with the rest by params.validate().
  params.velocity_window = readParam(pnh, "velocity_window", params.velocity_window);
  params.slip_variance_rate = readParam(pnh, "slip_variance_rate", params.slip_variance_rate);
  c.odom_frame = stripLeadingSlash(readParam<std::string>(pnh, "odom_frame_id", c.odom_frame));
  c.base_frame = stripLeadingSlash(readParam<std::string>(pnh, "base_frame_id", c.base_frame));
  c.enable_tf = readParam(pnh, "enable_odom_tf", c.enable_tf);
  ok = readNonNegative(pnh, "path_period", c.path_period, c.path_period) && ok;
  c.path_length = readParam(pnh, "path_length", c.path_length);
  ok = readDiagonal(pnh, "pose_covariance_diagonal", c.pose_cov) && ok;
  ok = readDiagonal(pnh, "twist_covariance_diagonal", c.twist_cov) && ok;
  ok = reportInvalid(c.validateFrames(keyPrefix(pnh))) && ok;
  if (ok) {  // from robot_model/ and encoder/: when they were reported it stays 0, unchecked
    const TicksPerRadian tpr(c.robot, c.counts_per_rev);
    params.encoder_resolution = 0.5 * (1.0 / tpr.right + 1.0 / tpr.left);
  }
  // The geometry comes from drive/ (checked above); velocity_window and slip_variance_rate
  // are checked here, once.
  ok = reportInvalid(params.validate(keyPrefix(pnh))) && ok;
  if (!ok) return false;
  // The twist's estimators: over the same window; a wheel silent for feedback_timeout restarts.
  c.speed.window = params.velocity_window;
  c.speed.gap = c.link.feedback_timeout;
  ROS_INFO(
      "odometry: twist over a %.3f s window of each wheel's samples on its controller's "
      "counter clock, i.e. delayed by about %.3f s",
      params.velocity_window, params.velocity_window / 2);
  return true;
}

}  // namespace diff_drive_can
