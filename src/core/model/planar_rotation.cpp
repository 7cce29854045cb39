// ᴵR_R(θ) and ᴿR_I(θ) of the seed's frame relation q' = ᴵR_R·ᴿq'.
#include "diff_drive_can/core/model/planar_rotation.h"

#include <cmath>

namespace diff_drive_can {

Eigen::Matrix3d inertialFromRobot(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

Eigen::Matrix3d robotFromInertial(double theta) { return inertialFromRobot(theta).transpose(); }

}  // namespace diff_drive_can
