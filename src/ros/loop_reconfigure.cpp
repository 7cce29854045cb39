// Conversions between BaseControllerConfig (cfg/BaseController.cfg) and the loop's parameter
// set, the reconfigure names of its keys, the decision on a request and the server
// (loop_reconfigure.h).
#include "diff_drive_can/ros/loop_reconfigure.h"

#include <sstream>

namespace diff_drive_can {

namespace {

/// One axis' fields of BaseControllerConfig (linear_x_* or angular_z_*), by reference.
struct AxisFields {
  bool& has_velocity_limits;
  double& max_velocity;
  double& min_velocity;
  bool& has_acceleration_limits;
  double& max_acceleration;
  double& min_acceleration;
  bool& has_jerk_limits;
  double& max_jerk;
  double& min_jerk;
};

AxisFields linearX(BaseControllerConfig& c) {
  return {
      c.linear_x_has_velocity_limits,     c.linear_x_max_velocity,     c.linear_x_min_velocity,
      c.linear_x_has_acceleration_limits, c.linear_x_max_acceleration, c.linear_x_min_acceleration,
      c.linear_x_has_jerk_limits,         c.linear_x_max_jerk,         c.linear_x_min_jerk};
}

AxisFields angularZ(BaseControllerConfig& c) {
  return {c.angular_z_has_velocity_limits,
          c.angular_z_max_velocity,
          c.angular_z_min_velocity,
          c.angular_z_has_acceleration_limits,
          c.angular_z_max_acceleration,
          c.angular_z_min_acceleration,
          c.angular_z_has_jerk_limits,
          c.angular_z_max_jerk,
          c.angular_z_min_jerk};
}

/// Copies one axis' nine limits between a SpeedLimiterParameters and an AxisFields, in either
/// direction (the two have the same field names; AxisFields writes through its references).
template <typename From, typename To>
void copyLimits(const From& from, To&& to) {
  to.has_velocity_limits = from.has_velocity_limits;
  to.max_velocity = from.max_velocity;
  to.min_velocity = from.min_velocity;
  to.has_acceleration_limits = from.has_acceleration_limits;
  to.max_acceleration = from.max_acceleration;
  to.min_acceleration = from.min_acceleration;
  to.has_jerk_limits = from.has_jerk_limits;
  to.max_jerk = from.max_jerk;
  to.min_jerk = from.min_jerk;
}

}  // namespace

BaseControllerConfig toConfig(const BaseControlLoopParameters& p) {
  BaseControllerConfig c = BaseControllerConfig::__getDefault__();
  copyLimits(p.limits.linear, linearX(c));
  copyLimits(p.limits.angular, angularZ(c));
  c.preserve_turning_radius = p.limits.preserve_turning_radius;
  c.kp = p.controller.kp;
  c.ki = p.controller.ki;
  c.open_loop = p.controller.open_loop;
  c.cmd_vel_timeout = p.cmd_vel_timeout;
  c.standstill_speed = p.standstill_speed;
  return c;
}

BaseControlLoopParameters fromConfig(const BaseControllerConfig& config) {
  BaseControllerConfig c = config;
  BaseControlLoopParameters p;
  copyLimits(linearX(c), p.limits.linear);
  copyLimits(angularZ(c), p.limits.angular);
  p.limits.preserve_turning_radius = c.preserve_turning_radius;
  p.controller.kp = c.kp;
  p.controller.ki = c.ki;
  p.controller.open_loop = c.open_loop;
  p.cmd_vel_timeout = c.cmd_vel_timeout;
  p.standstill_speed = c.standstill_speed;
  return p;
}

std::string reconfigureName(const std::string& startup_key) {
  for (const char* group : {"linear/x/", "angular/z/"}) {
    const std::string g(group);
    if (startup_key.compare(0, g.size(), g) == 0) {
      std::string name = g.substr(0, g.size() - 1) + "_" + startup_key.substr(g.size());
      name[name.find('/')] = '_';
      return name;
    }
  }
  const std::string pi = "wheel_speed_controller/";
  if (startup_key.compare(0, pi.size(), pi) == 0) return startup_key.substr(pi.size());
  return startup_key;
}

std::vector<std::string> validateReconfigured(const BaseControlLoopParameters& p) {
  // validate("") words each message "<start-up key> = <value> must be <rule>".
  std::vector<std::string> messages = p.validate("");
  for (std::string& m : messages) {
    const size_t end = m.find(" = ");
    m = reconfigureName(m.substr(0, end)) + m.substr(end);
  }
  return messages;
}

std::string describe(const BaseControlLoopParameters& p) {
  std::ostringstream s;
  const auto axis = [&](const char* name, const SpeedLimiterParameters& a) {
    s << name << "_has_velocity_limits = " << a.has_velocity_limits << ", " << name
      << "_min_velocity = " << a.min_velocity << ", " << name
      << "_max_velocity = " << a.max_velocity << ", " << name
      << "_has_acceleration_limits = " << a.has_acceleration_limits << ", " << name
      << "_min_acceleration = " << a.min_acceleration << ", " << name
      << "_max_acceleration = " << a.max_acceleration << ", " << name
      << "_has_jerk_limits = " << a.has_jerk_limits << ", " << name << "_min_jerk = " << a.min_jerk
      << ", " << name << "_max_jerk = " << a.max_jerk << ", ";
  };
  axis("linear_x", p.limits.linear);
  axis("angular_z", p.limits.angular);
  s << "preserve_turning_radius = " << p.limits.preserve_turning_radius
    << ", kp = " << p.controller.kp << ", ki = " << p.controller.ki
    << ", open_loop = " << p.controller.open_loop << ", cmd_vel_timeout = " << p.cmd_vel_timeout
    << ", standstill_speed = " << p.standstill_speed;
  return s.str();
}

ReconfigureOutcome LoopReconfigureRequests::handle(BaseControllerConfig& config,
                                                   std::string& text) {
  BaseControlLoopParameters candidate = fromConfig(config);
  candidate.on_controller_loss = in_effect_.on_controller_loss;  // a start-up parameter
  const std::vector<std::string> errors = validateReconfigured(candidate);
  text.clear();
  if (!errors.empty()) {
    for (const std::string& e : errors) text += (text.empty() ? "" : "; ") + e;
    config = toConfig(in_effect_);
    return ReconfigureOutcome::refused;
  }
  config = toConfig(candidate);
  const std::string values = describe(candidate);
  if (started_ && values == describe(in_effect_)) return ReconfigureOutcome::unchanged;
  in_effect_ = candidate;
  buffer_.publish(candidate);
  text = values;
  const bool first = !started_;
  started_ = true;
  return first ? ReconfigureOutcome::first : ReconfigureOutcome::reconfigured;
}

LoopReconfigure::LoopReconfigure(const ros::NodeHandle& pnh,
                                 const BaseControlLoopParameters& in_effect,
                                 ParameterDoubleBuffer<BaseControlLoopParameters>& buffer)
    : requests_(in_effect, buffer), spinner_(1, &queue_) {
  ros::NodeHandle nh(pnh);
  nh.setCallbackQueue(&queue_);
  server_.reset(new dynamic_reconfigure::Server<BaseControllerConfig>(mutex_, nh));
  {
    // The server starts from the cfg's defaults (or stale ~linear_x_* keys of an earlier
    // run): show the loaded set before the first callback instead.
    boost::recursive_mutex::scoped_lock lock(mutex_);
    server_->updateConfig(toConfig(requests_.inEffect()));
  }
  server_->setCallback([this](BaseControllerConfig& c, uint32_t) { onRequest(c); });
  spinner_.start();
}

LoopReconfigure::~LoopReconfigure() { spinner_.stop(); }

void LoopReconfigure::onRequest(BaseControllerConfig& config) {
  std::string text;
  const ReconfigureOutcome outcome = requests_.handle(config, text);
  if (outcome == ReconfigureOutcome::refused) {
    ROS_WARN("base_controller: reconfiguration refused, the values in effect are kept: %s",
             text.c_str());
  } else if (outcome != ReconfigureOutcome::unchanged) {
    ROS_INFO("base_controller: %s from the next control period: %s",
             outcome == ReconfigureOutcome::reconfigured ? "reconfigured" : "live parameters",
             text.c_str());
  }
}

}  // namespace diff_drive_can
