// Wheel angles to Odometry increments with baselines (see wheel_angle_feed.h).
#include "diff_drive_can/core/odometry/wheel_angle_feed.h"

namespace diff_drive_can {

OdometryStatus WheelAngleFeed::add(Odometry& odometry, const Eigen::Vector2d& phi, int64_t stamp_ns,
                                   bool baseline, bool both_online) {
  if (!phi.allFinite()) return OdometryStatus::non_finite_input;
  OdometryStatus status = OdometryStatus::baseline_set;
  if (baseline || !odometry.hasBaseline()) {
    odometry.setBaseline(stamp_ns);
    holding_ = false;
  } else if (!both_online) {
    holding_ = true;  // last_phi_ stays: the gap is integrated whole when both are back
    return OdometryStatus::held;
  } else {
    holding_ = false;
    status = odometry.update(phi(0) - last_phi_(0), phi(1) - last_phi_(1), stamp_ns);
  }
  last_phi_ = phi;
  return status;
}

}  // namespace diff_drive_can
