// Efforts of the seed ("Esforços motores"):
//   F_V = [f_L τ_θ]ᵀ = ((ᵛT_W)ᵀ)⁻¹·τ = (ᵂT_V)ᵀ·τ,   τ = [τ_D τ_E]ᵀ wheel torques,
//   F = [f_x f_y τ_θ]ᵀ = ᑫT_V·F_V,                 τ = (ᵛT_W)ᵀ·(ᑫT_V)ᵀ·F,
//   power P_q = Fᵀ·q' equals P_W = τᵀ·W.
#pragma once

#include <Eigen/Dense>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

/// F_V = ((ᵛT_W)ᵀ)⁻¹·τ: wheel torques τ [N·m] to body effort [f_L N, τ_θ N·m].
Eigen::Vector2d bodyEffortFromWheelTorque(const DiffDriveGeometry& g, const Eigen::Vector2d& tau);

/// τ = (ᵛT_W)ᵀ·F_V: body effort to wheel torques [N·m].
Eigen::Vector2d wheelTorqueFromBodyEffort(const DiffDriveGeometry& g, const Eigen::Vector2d& F_V);

/// F = ᑫT_V(θ)·F_V: body effort to configuration-space effort [f_x N, f_y N, τ_θ N·m].
Eigen::Vector3d configurationEffortFromBodyEffort(double theta, const Eigen::Vector2d& F_V);

/// τ = (ᵛT_W)ᵀ·(ᑫT_V(θ))ᵀ·F: configuration-space effort to wheel torques [N·m].
Eigen::Vector2d wheelTorqueFromConfigurationEffort(const DiffDriveGeometry& g, double theta,
                                                   const Eigen::Vector3d& F);

}  // namespace diff_drive_can
