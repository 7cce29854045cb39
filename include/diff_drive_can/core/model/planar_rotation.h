// Frames of the seed ("Relação de velocidades no referencial fixo no robô e no referencial
// inercial global"): q' = ᴵR_R(θ)·ᴿq' and ᴿq' = ᴿR_I(θ)·q' with ᴿR_I = (ᴵR_R)⁻¹ = (ᴵR_R)ᵀ.
#pragma once

#include <Eigen/Dense>

namespace diff_drive_can {

/// ᴵR_R(θ) = [[cosθ, −sinθ, 0], [sinθ, cosθ, 0], [0, 0, 1]]: robot-frame velocity to inertial.
/// @param theta heading θ [rad]
Eigen::Matrix3d inertialFromRobot(double theta);

/// ᴿR_I(θ) = (ᴵR_R(θ))ᵀ = (ᴵR_R(θ))⁻¹: inertial velocity q' to robot-frame ᴿq'.
/// @param theta heading θ [rad]
Eigen::Matrix3d robotFromInertial(double theta);

}  // namespace diff_drive_can
