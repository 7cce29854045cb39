// The stamp, twist and covariances odometry publishes (odometry_report.h).
#include "diff_drive_can/core/odometry/odometry_report.h"

#include <algorithm>

namespace diff_drive_can {

namespace {

/// Replaces `m` by diag(fixed_diagonal) when it has its 6 entries.
void applyFixedDiagonal(std::array<double, 36>& m, const std::vector<double>& fixed_diagonal) {
  if (fixed_diagonal.size() != 6) return;
  m.fill(0.0);
  for (int i = 0; i < 6; ++i) m[7 * i] = fixed_diagonal[i];
}

}  // namespace

OdometryReport odometryReport(const Odometry& odometry, OdometryStatus status,
                              int64_t sample_stamp_ns, const Eigen::Vector2d& W, bool W_valid) {
  OdometryReport r;
  r.stamp_ns = sample_stamp_ns;
  r.V = Eigen::Vector2d(odometry.linear(), odometry.angular());
  if (status == OdometryStatus::updated && W_valid) {
    r.V = bodyFromWheel(odometry.parameters().geometry, W);
  }
  if (status == OdometryStatus::held) {
    r.stamp_ns = std::max<int64_t>(odometry.stamp(), 0);
    r.twist_known = false;
  }
  return r;
}

std::array<double, 36> reportedPoseCovariance(const Eigen::Matrix3d& P,
                                              const std::vector<double>& fixed_diagonal) {
  std::array<double, 36> m{};
  const int idx[3] = {0, 1, 5};  // x, y, yaw
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[6 * idx[i] + idx[j]] = P(i, j);
  }
  for (int i : {2, 3, 4}) m[7 * i] = kUnobservedVariance;  // z, roll, pitch
  applyFixedDiagonal(m, fixed_diagonal);
  return m;
}

std::array<double, 36> reportedTwistCovariance(const Eigen::Matrix2d& Q, bool twist_known,
                                               const std::vector<double>& fixed_diagonal) {
  std::array<double, 36> m{};
  const int idx[2] = {0, 5};  // v_x, ω_z
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) m[6 * idx[i] + idx[j]] = Q(i, j);
  }
  for (int i : {2, 3, 4}) m[7 * i] = kUnobservedVariance;  // v_z, ω_x, ω_y
  m[7 * 1] = kLateralSpeedVariance;                        // v_y
  applyFixedDiagonal(m, fixed_diagonal);
  if (!twist_known) {
    for (int i : idx) m[7 * i] = kUnobservedVariance;
  }
  return m;
}

}  // namespace diff_drive_can
