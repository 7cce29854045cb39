// Differential-drive kinematics of the seed ("Modelo cinemático de um robô móvel com
// acionamento diferencial"):
//   V = ᵛT_W·W,  W = [ω_D ω_E]ᵀ (right, left),  V = [v ω]ᵀ,
//   ᵛT_W = [[r_D/2, r_E/2], [r_D/b, −r_E/b]],  ᵂT_V = (ᵛT_W)⁻¹,
//   q' = ᑫT_V·V with ᑫT_V = [[cosθ, 0], [sinθ, 0], [0, 1]],
//   forward kinematics q' = ᑫT_V·ᵛT_W·W.
#pragma once

#include <Eigen/Dense>

namespace diff_drive_can {

/// Wheel geometry of a differential drive. D = right ("direita"), E = left ("esquerda").
struct DiffDriveGeometry {
  double r_D = 0.05;  ///< right wheel radius r_D [m]
  double r_E = 0.05;  ///< left wheel radius r_E [m]
  double b = 0.30;    ///< wheel separation b, contact point to contact point [m]
};

/// ᵛT_W: wheel speeds W [rad/s] to body twist V = [v ω]ᵀ [m/s, rad/s].
Eigen::Matrix2d T_VW(const DiffDriveGeometry& g);

/// ᵂT_V = (ᵛT_W)⁻¹ = [[1/r_D, b/(2 r_D)], [1/r_E, −b/(2 r_E)]]: body twist to wheel speeds.
Eigen::Matrix2d T_WV(const DiffDriveGeometry& g);

/// ᑫT_V(θ) = [[cosθ, 0], [sinθ, 0], [0, 1]]: body twist V to configuration rate q'.
Eigen::Matrix<double, 3, 2> T_qV(double theta);

/// ∂ᑫT_V/∂θ = [[−sinθ, 0], [cosθ, 0], [0, 0]], so that (ᑫT_V)' = ∂ᑫT_V/∂θ · θ'.
Eigen::Matrix<double, 3, 2> dT_qV_dtheta(double theta);

/// V = ᵛT_W·W.
Eigen::Vector2d bodyFromWheel(const DiffDriveGeometry& g, const Eigen::Vector2d& W);

/// W = ᵂT_V·V.
Eigen::Vector2d wheelFromBody(const DiffDriveGeometry& g, const Eigen::Vector2d& V);

/// Forward kinematics q' = ᑫT_V(θ)·ᵛT_W·W
///   = [cosθ(r_D ω_D + r_E ω_E)/2, sinθ(r_D ω_D + r_E ω_E)/2, (r_D ω_D − r_E ω_E)/b]ᵀ.
Eigen::Vector3d configurationRateFromWheel(const DiffDriveGeometry& g, double theta,
                                           const Eigen::Vector2d& W);

/// Wheel-speed ratio for a turning radius r (seed): ω_E/ω_D = [(r − b/2)·r_D]/[(r + b/2)·r_E].
/// @param turning_radius r = v/ω [m], positive turning left; undefined at r = −b/2.
double wheelSpeedRatioLeftOverRight(const DiffDriveGeometry& g, double turning_radius);

}  // namespace diff_drive_can
