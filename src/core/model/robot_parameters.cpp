// Loading and validation of the seed model's parameters (RobotParameters).
#include "diff_drive_can/core/model/robot_parameters.h"

#include <sstream>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

WheelMotor wheelSideMotor(const MotorParameters& m) {
  const double N = m.gear_ratio;
  return WheelMotor{1.0 / m.resistance, N * m.torque_constant, N * N * m.rotor_inertia,
                    N * N * m.viscous_friction};
}

namespace {

// Every key path with whether zero is physical (friction, inertia of a massless rotor).
template <typename F>
void forEachEntry(F f) {
  const char* motor_keys[2] = {"motors/right/", "motors/left/"};
  f("geometry/wheel_radius_right", false);
  f("geometry/wheel_radius_left", false);
  f("geometry/wheel_separation", false);
  f("body/mass", false);
  f("body/inertia", false);
  f("body/linear_friction", true);
  f("body/angular_friction", true);
  for (int i = 0; i < 2; ++i) {
    const std::string p = motor_keys[i];
    f((p + "resistance").c_str(), false);
    f((p + "torque_constant").c_str(), false);
    f((p + "rotor_inertia").c_str(), true);
    f((p + "viscous_friction").c_str(), true);
    f((p + "gear_ratio").c_str(), false);
  }
  f("supply_voltage", false);
}

double* fieldFor(RobotParameters& p, const std::string& key) {
  if (key == "geometry/wheel_radius_right") return &p.geometry.r_D;
  if (key == "geometry/wheel_radius_left") return &p.geometry.r_E;
  if (key == "geometry/wheel_separation") return &p.geometry.b;
  if (key == "body/mass") return &p.mass;
  if (key == "body/inertia") return &p.inertia;
  if (key == "body/linear_friction") return &p.linear_friction;
  if (key == "body/angular_friction") return &p.angular_friction;
  if (key == "supply_voltage") return &p.supply_voltage;
  for (int i = 0; i < 2; ++i) {
    const std::string prefix = i == 0 ? "motors/right/" : "motors/left/";
    if (key.compare(0, prefix.size(), prefix) != 0) continue;
    MotorParameters& m = i == 0 ? p.motor_right : p.motor_left;
    const std::string name = key.substr(prefix.size());
    if (name == "resistance") return &m.resistance;
    if (name == "torque_constant") return &m.torque_constant;
    if (name == "rotor_inertia") return &m.rotor_inertia;
    if (name == "viscous_friction") return &m.viscous_friction;
    if (name == "gear_ratio") return &m.gear_ratio;
  }
  return nullptr;
}

}  // namespace

std::vector<std::string> RobotParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  RobotParameters copy = *this;
  forEachEntry([&](const char* key, bool may_be_zero) {
    const double v = *fieldFor(copy, key);
    may_be_zero ? c.nonNegative(key, v) : c.positive(key, v);
  });
  return c.errors();
}

RobotParameters loadRobotParameters(const ParameterLookup& lookup, std::vector<std::string>* used) {
  RobotParameters p;
  forEachEntry([&](const char* key, bool) {
    double* field = fieldFor(p, key);
    double value = *field;
    const bool given = lookup(key, value);
    *field = value;
    if (used) {
      std::ostringstream line;
      line << key << " = " << value << (given ? "" : " (default)");
      used->push_back(line.str());
    }
  });
  return p;
}

}  // namespace diff_drive_can
