// The physical parameters of the seed's model ("Modelo dinâmico de um robô móvel"): wheel
// geometry (r_D, r_E, b), rigid body (m, J_θ, β_L, β_θ), the two DC motors (1/ρ, K, J, β,
// motor-shaft values) with their gearboxes, and the supply voltage. Loaded once at start-up
// from config/*.yaml (or the ROS parameter server, same key paths) and validated.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

/// One DC motor with its gearbox, values on the motor shaft (datasheet values).
struct MotorParameters {
  double resistance = 2.0;           ///< armature resistance 1/ρ [Ω]
  double torque_constant = 0.02;     ///< K, torque [N·m/A] = back-EMF constant [V·s/rad]
  double rotor_inertia = 1.0e-5;     ///< J, rotor inertia [kg·m²]
  double viscous_friction = 1.0e-5;  ///< β, viscous friction [N·m·s/rad]
  double gear_ratio = 20.0;          ///< motor revolutions per wheel revolution [-]
};

/// Seed's per-wheel motor constants referred to the wheel axle through the gear ratio N:
/// ρ = 1/R, K_W = N·K, J_W = N²·J, β_W = N²·β.
struct WheelMotor {
  double rho;   ///< armature conductance ρ [S]
  double K;     ///< wheel-side torque / back-EMF constant [N·m/A]
  double J;     ///< wheel-side rotor inertia [kg·m²]
  double beta;  ///< wheel-side viscous friction [N·m·s/rad]
};
WheelMotor wheelSideMotor(const MotorParameters& m);

struct RobotParameters {
  DiffDriveGeometry geometry;
  double mass = 5.0;      ///< m [kg]
  double inertia = 0.10;  ///< J_θ about the vertical axis through the wheel axle centre [kg·m²]
  double linear_friction = 0.5;    ///< β_L [N·s/m]
  double angular_friction = 0.05;  ///< β_θ [N·m·s/rad]
  MotorParameters motor_right;     ///< motor D
  MotorParameters motor_left;      ///< motor E
  double supply_voltage = 12.0;    ///< |E| limit [V]

  /// One message per invalid parameter, naming it `prefix` + its key path
  /// ("config/robot.yaml: body/mass = 0 must be > 0", parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// Looks up a number by key path ("body/mass"); returns false when the key is absent.
using ParameterLookup = std::function<bool(const std::string& key, double& value)>;

/// Reads every key listed in doc/parameters.md from `lookup`; absent keys keep the default.
/// `used` (optional) receives "key = value" for each parameter, for the start-up log.
RobotParameters loadRobotParameters(const ParameterLookup& lookup,
                                    std::vector<std::string>* used = nullptr);

}  // namespace diff_drive_can
