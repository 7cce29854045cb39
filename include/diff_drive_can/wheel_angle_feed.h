// Absolute wheel angles → Odometry: the encoder samples carry unwrapped wheel angles φ_D, φ_E
// [rad]; Odometry integrates increments Δφ = φ_k − φ_{k−1}. A baseline sample (the first, or a
// restart: the angles do not continue the previous ones) only sets Odometry's baseline, so a
// restart never makes the pose jump. A non-finite sample is skipped and the next one
// integrates from the last finite angles, so no distance is lost.
// Pure: stamps are passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <cstdint>

#include "diff_drive_can/odometry.h"

namespace diff_drive_can {

class WheelAngleFeed {
 public:
  /// One sample phi = [φ_D φ_E] [rad] at stamp_ns [ns] into `odometry`; its status.
  OdometryStatus add(Odometry& odometry, const Eigen::Vector2d& phi, int64_t stamp_ns,
                     bool baseline);

 private:
  Eigen::Vector2d last_phi_ = Eigen::Vector2d::Zero();  ///< [rad]
};

}  // namespace diff_drive_can
