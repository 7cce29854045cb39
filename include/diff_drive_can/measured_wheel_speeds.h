// The control loop's measurement W_meas: the exact mean wheel speeds over a short window of
// kernel-stamped encoder samples (Odometry's window twist mapped through ᵂT_V), and how far
// that mean lags the latest sample. A baseline sample (restart, lapsed heartbeat) restarts
// the window instead of integrating a jump.
//   W_meas = ᵂT_V·[v ω]ᵀ,  v, ω: Odometry::linear(), angular(),  lag = Odometry::twistDelay().
// Pure: stamps are passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <cstdint>

#include "diff_drive_can/diff_drive_kinematics.h"
#include "diff_drive_can/odometry.h"
#include "diff_drive_can/wheel_angle_feed.h"

namespace diff_drive_can {

class MeasuredWheelSpeeds {
 public:
  /// geometry: r_D, r_E, b [m]; window_s: averaging window [s], > 0 (checked at start-up).
  MeasuredWheelSpeeds(const DiffDriveGeometry& geometry, double window_s);

  /// One sample of both wheels: unwrapped wheel angles phi = [φ_D φ_E] [rad] at stamp_ns
  /// [ns, any clock, the same for every sample]. baseline: the angles do not continue the
  /// previous ones (restart), the window restarts from this sample.
  void addSample(const Eigen::Vector2d& phi, int64_t stamp_ns, bool baseline);

  Eigen::Vector2d speeds() const;  ///< W_meas [rad/s] (right, left); 0 before two samples
  double lag() const;              ///< [s] the window mean lags the latest sample by this

 private:
  DiffDriveGeometry geometry_;
  Odometry window_;
  WheelAngleFeed feed_;
};

}  // namespace diff_drive_can
