// ᵛT_W, ᵂT_V, ᑫT_V and the differential drive's forward kinematics (seed, "Modelo cinemático").
#include "diff_drive_can/core/model/diff_drive_kinematics.h"

#include <cmath>

namespace diff_drive_can {

Eigen::Matrix2d T_VW(const DiffDriveGeometry& g) {
  Eigen::Matrix2d T;
  T << g.r_D / 2.0, g.r_E / 2.0, g.r_D / g.b, -g.r_E / g.b;
  return T;
}

Eigen::Matrix2d T_WV(const DiffDriveGeometry& g) {
  // Closed-form inverse of ᵛT_W (det = −r_D r_E / b).
  Eigen::Matrix2d T;
  T << 1.0 / g.r_D, g.b / (2.0 * g.r_D), 1.0 / g.r_E, -g.b / (2.0 * g.r_E);
  return T;
}

Eigen::Matrix<double, 3, 2> T_qV(double theta) {
  Eigen::Matrix<double, 3, 2> T;
  T << std::cos(theta), 0.0, std::sin(theta), 0.0, 0.0, 1.0;
  return T;
}

Eigen::Matrix<double, 3, 2> dT_qV_dtheta(double theta) {
  Eigen::Matrix<double, 3, 2> T;
  T << -std::sin(theta), 0.0, std::cos(theta), 0.0, 0.0, 0.0;
  return T;
}

Eigen::Vector2d bodyFromWheel(const DiffDriveGeometry& g, const Eigen::Vector2d& W) {
  return T_VW(g) * W;
}

Eigen::Vector2d wheelFromBody(const DiffDriveGeometry& g, const Eigen::Vector2d& V) {
  return T_WV(g) * V;
}

Eigen::Vector3d configurationRateFromWheel(const DiffDriveGeometry& g, double theta,
                                           const Eigen::Vector2d& W) {
  return T_qV(theta) * T_VW(g) * W;
}

double wheelSpeedRatioLeftOverRight(const DiffDriveGeometry& g, double turning_radius) {
  return ((turning_radius - g.b / 2.0) * g.r_D) / ((turning_radius + g.b / 2.0) * g.r_E);
}

}  // namespace diff_drive_can
