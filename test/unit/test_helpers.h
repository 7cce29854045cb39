// Shared helpers of the unit tests: random physical parameters and states, named tolerances.
#pragma once

#include <cmath>
#include <random>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {
namespace test {

constexpr double kMachineTol = 1e-12;  ///< identities that hold to rounding error
constexpr int kRandomTrials = 200;

/// Degrees to radians, for angles written as in the seed (φ = −90°, α = 180°).
constexpr double deg(double degrees) { return degrees * M_PI / 180.0; }

inline std::mt19937& rng() {
  static std::mt19937 gen(20261213);
  return gen;
}
inline double uniform(double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng());
}

/// Random but physical robot: positive radii, masses, motor constants; friction ≥ 0.
inline RobotParameters randomRobot() {
  RobotParameters p;
  p.geometry.r_D = uniform(0.02, 0.2);
  p.geometry.r_E = uniform(0.02, 0.2);
  p.geometry.b = uniform(0.1, 1.0);
  p.mass = uniform(1.0, 100.0);
  p.inertia = uniform(0.01, 10.0);
  p.linear_friction = uniform(0.0, 5.0);
  p.angular_friction = uniform(0.0, 1.0);
  for (MotorParameters* m : {&p.motor_right, &p.motor_left}) {
    m->resistance = uniform(0.1, 10.0);
    m->torque_constant = uniform(0.005, 0.2);
    m->rotor_inertia = uniform(0.0, 1e-4);
    m->viscous_friction = uniform(0.0, 1e-4);
    m->gear_ratio = uniform(1.0, 50.0);
  }
  p.supply_voltage = uniform(6.0, 48.0);
  return p;
}

}  // namespace test
}  // namespace diff_drive_can
