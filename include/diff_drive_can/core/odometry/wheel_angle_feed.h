// Absolute wheel angles → Odometry: the encoder samples carry unwrapped wheel angles φ_D, φ_E
// [rad]; Odometry integrates increments Δφ = φ_k − φ_{k−1}. A baseline sample (the first, or a
// restart: the angles do not continue the previous ones) only sets Odometry's baseline, so a
// restart never makes the pose jump. A non-finite sample is skipped and the next one
// integrates from the last finite angles, so no distance is lost. While either wheel is
// missing (its controller offline, its feedback late or implausible) nothing is integrated:
// one wheel alone would turn the pose that the other's missing motion would have balanced.
// When both are back, the whole gap is one increment from the absolute angles, so the motion
// during it is kept (exact for a constant-curvature gap, e.g. driving straight).
// Pure: stamps are passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <cstdint>

#include "diff_drive_can/core/odometry/odometry.h"

namespace diff_drive_can {

class WheelAngleFeed {
 public:
  /// One sample phi = [φ_D φ_E] [rad] at stamp_ns [ns] into `odometry`; its status.
  /// both_online: both wheels' samples are current (else held, unless a baseline).
  OdometryStatus add(Odometry& odometry, const Eigen::Vector2d& phi, int64_t stamp_ns,
                     bool baseline, bool both_online = true);
  /// A gap is being held (a sample came with a wheel missing since the last integration).
  bool holding() const { return holding_; }

 private:
  Eigen::Vector2d last_phi_ = Eigen::Vector2d::Zero();  ///< [rad]
  bool holding_ = false;
};

}  // namespace diff_drive_can
