// Robot dynamics of the seed ("Dinâmica do robô" and "Forma linear em parâmetros"):
//   Newton/Euler  F_V = J_V·V' + β_V·V,  J_V = diag(m, J_θ), β_V = diag(β_L, β_θ)
//   model in V    τ_V = M_V·V' + B_V·V
//                 M_V = J_V + (ᵂT_V)ᵀ·J_W·ᵂT_V
//                 B_V = β_V + (ᵂT_V)ᵀ·(ρ·K_W² + β_W)·ᵂT_V
//                 τ_V = (ᵂT_V)ᵀ·ρ·K_W·E  ⇔  E = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·τ_V
//   model in q    τ_q = M_q·q'' + B_q·q',  M_q = ᑫT_V·M_V·(ᑫT_V)ᵀ, B_q = ᑫT_V·B_V·(ᑫT_V)ᵀ,
//                 τ_q = ᑫT_V·τ_V
//   linear in P   τ_V = Φ_V·P, τ_q = Φ_q·P = ᑫT_V·Φ_V·P, P = [M11 M12 M22 B11 B12 B22]ᵀ
#pragma once

#include <Eigen/Dense>

#include "diff_drive_can/core/model/dc_motor.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Phi_VMatrix = Eigen::Matrix<double, 2, 6>;
using Phi_qMatrix = Eigen::Matrix<double, 3, 6>;

/// J_V = diag(m, J_θ).
Eigen::Matrix2d J_V(const RobotParameters& p);
/// β_V = diag(β_L, β_θ).
Eigen::Matrix2d beta_V(const RobotParameters& p);
/// M_V = J_V + (ᵂT_V)ᵀ·J_W·ᵂT_V, symmetric positive definite [kg, kg·m, kg·m²].
Eigen::Matrix2d M_V(const RobotParameters& p);
/// B_V = β_V + (ᵂT_V)ᵀ·(ρ·K_W² + β_W)·ᵂT_V, symmetric positive definite.
Eigen::Matrix2d B_V(const RobotParameters& p);
/// (ᵂT_V)ᵀ·ρ·K_W: the input matrix from voltages E to generalised effort τ_V.
Eigen::Matrix2d voltageToTauV(const RobotParameters& p);

/// τ_V = (ᵂT_V)ᵀ·ρ·K_W·E [N, N·m].
Eigen::Vector2d tauVFromVoltage(const RobotParameters& p, const Eigen::Vector2d& E);
/// E = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·τ_V [V].
Eigen::Vector2d voltageFromTauV(const RobotParameters& p, const Eigen::Vector2d& tau_V);
/// τ_V = M_V·V' + B_V·V (inverse dynamics in V).
Eigen::Vector2d tauVFromMotion(const RobotParameters& p, const Eigen::Vector2d& V,
                               const Eigen::Vector2d& V_dot);

/// M_q(θ) = ᑫT_V·M_V·(ᑫT_V)ᵀ (3×3, rank 2).
Eigen::Matrix3d M_q(const RobotParameters& p, double theta);
/// B_q(θ) = ᑫT_V·B_V·(ᑫT_V)ᵀ (3×3, rank 2).
Eigen::Matrix3d B_q(const RobotParameters& p, double theta);

/// Φ_V = [Φ_Vm Φ_Vb], Φ_Vm = [[v', ω', 0], [0, v', ω']], Φ_Vb = [[v, ω, 0], [0, v, ω]].
Phi_VMatrix Phi_V(const Eigen::Vector2d& V, const Eigen::Vector2d& V_dot);
/// Φ_q = ᑫT_V(θ)·Φ_V.
Phi_qMatrix Phi_q(double theta, const Eigen::Vector2d& V, const Eigen::Vector2d& V_dot);
/// P = [M11 M12 M22 B11 B12 B22]ᵀ from M_V and B_V.
Vector6d parameterVector(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V);
/// The name of P_j, j in 0..5: "M11", "M12", "M22", "B11", "B12", "B22".
const char* parameterName(int j);

/// Steady state of the state equation under constant E (V' = 0):
/// V = B_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W·E.
Eigen::Vector2d steadyStateTwist(const RobotParameters& p, const Eigen::Vector2d& E);

}  // namespace diff_drive_can
