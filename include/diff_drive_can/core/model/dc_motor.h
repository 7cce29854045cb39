// DC-motor equations of the seed ("Dinâmica de atuadores (motores CC)"), per wheel, in
// wheel-side quantities (see wheelSideMotor):
//   electrical  E = ρ⁻¹·i + K_W·W   ⇒  i = ρ·(E − K_W·W)
//   mechanical  K_W·i = J_W·W' + β_W·W + τ
//   combined    τ = −J_W·W' − (ρ·K_W² + β_W)·W + ρ·K_W·E
#pragma once

#include <Eigen/Dense>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Diagonal matrices ρ [S], K_W [N·m/A], J_W [kg·m²], β_W [N·m·s/rad] for W = [ω_D ω_E]ᵀ.
struct WheelMotorMatrices {
  Eigen::Matrix2d rho, K_W, J_W, beta_W;
};
WheelMotorMatrices wheelMotorMatrices(const RobotParameters& p);

/// Electrical equation solved for the current: i = ρ·(E − K_W·W) [A].
Eigen::Vector2d motorCurrent(const WheelMotorMatrices& m, const Eigen::Vector2d& E,
                             const Eigen::Vector2d& W);

/// Mechanical equation solved for the load torque: τ = K_W·i − J_W·W' − β_W·W [N·m].
Eigen::Vector2d motorLoadTorque(const WheelMotorMatrices& m, const Eigen::Vector2d& i,
                                const Eigen::Vector2d& W, const Eigen::Vector2d& W_dot);

/// Voltage that drives current i at speed W: E = ρ⁻¹·i + K_W·W [V].
Eigen::Vector2d motorVoltage(const WheelMotorMatrices& m, const Eigen::Vector2d& i,
                             const Eigen::Vector2d& W);

}  // namespace diff_drive_can
