// Effort maps of the seed ("Esforços motores"): τ ↔ F_V ↔ F.
#include "diff_drive_can/core/model/efforts.h"

namespace diff_drive_can {

Eigen::Vector2d bodyEffortFromWheelTorque(const DiffDriveGeometry& g, const Eigen::Vector2d& tau) {
  return T_VW(g).transpose().inverse() * tau;
}

Eigen::Vector2d wheelTorqueFromBodyEffort(const DiffDriveGeometry& g, const Eigen::Vector2d& F_V) {
  return T_VW(g).transpose() * F_V;
}

Eigen::Vector3d configurationEffortFromBodyEffort(double theta, const Eigen::Vector2d& F_V) {
  return T_qV(theta) * F_V;
}

Eigen::Vector2d wheelTorqueFromConfigurationEffort(const DiffDriveGeometry& g, double theta,
                                                   const Eigen::Vector3d& F) {
  return T_VW(g).transpose() * T_qV(theta).transpose() * F;
}

}  // namespace diff_drive_can
