// Conversions between BaseControllerConfig (cfg/BaseController.cfg) and the loop's parameter
// set, and the reconfigure names of its keys (loop_reconfigure.h).
#include "diff_drive_can/loop_reconfigure.h"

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

void toFields(const SpeedLimiterParameters& p, const AxisFields& f) {
  f.has_velocity_limits = p.has_velocity_limits;
  f.max_velocity = p.max_velocity;
  f.min_velocity = p.min_velocity;
  f.has_acceleration_limits = p.has_acceleration_limits;
  f.max_acceleration = p.max_acceleration;
  f.min_acceleration = p.min_acceleration;
  f.has_jerk_limits = p.has_jerk_limits;
  f.max_jerk = p.max_jerk;
  f.min_jerk = p.min_jerk;
}

SpeedLimiterParameters fromFields(const AxisFields& f) {
  SpeedLimiterParameters p;
  p.has_velocity_limits = f.has_velocity_limits;
  p.max_velocity = f.max_velocity;
  p.min_velocity = f.min_velocity;
  p.has_acceleration_limits = f.has_acceleration_limits;
  p.max_acceleration = f.max_acceleration;
  p.min_acceleration = f.min_acceleration;
  p.has_jerk_limits = f.has_jerk_limits;
  p.max_jerk = f.max_jerk;
  p.min_jerk = f.min_jerk;
  return p;
}

}  // namespace

BaseControllerConfig toConfig(const BaseControlLoopParameters& p) {
  BaseControllerConfig c = BaseControllerConfig::__getDefault__();
  toFields(p.limits.linear, linearX(c));
  toFields(p.limits.angular, angularZ(c));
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
  p.limits.linear = fromFields(linearX(c));
  p.limits.angular = fromFields(angularZ(c));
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

}  // namespace diff_drive_can
