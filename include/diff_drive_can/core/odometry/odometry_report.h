// What odometry publishes for each wheel_states sample, decided without ROS: the pose's stamp,
// the twist and the 6×6 covariances of nav_msgs/Odometry, row-major over
// [x y z roll pitch yaw] (pose) and [v_x v_y v_z ω_x ω_y ω_z] (twist).
//   Stamp: the sample's, except while the pose is held (a wheel missing, OdometryStatus::held):
//     the held pose is the one at the last integrated sample, so it keeps that sample's stamp;
//     a held pose under a new stamp would claim that the robot stood still meanwhile.
//   Twist: V = ᵛT_W·W from each wheel's WheelSpeedEstimator (timed by its controller's counter
//     clock) after an integrated sample with both wheels' speeds valid; else Odometry's window
//     twist. Held: the twist is not known (its variance kUnobservedVariance).
//   Covariance: the propagated x, y, θ (with cross terms) and v, ω; kUnobservedVariance for
//     what wheel odometry does not observe (z, roll, pitch; v_z, ω_x, ω_y);
//     kLateralSpeedVariance for v_y (zero by the sliding constraint). A fixed diagonal given
//     (6 entries, ~pose_covariance_diagonal / ~twist_covariance_diagonal) replaces the matrix.
// Pure: no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

#include "diff_drive_can/core/odometry/odometry.h"

namespace diff_drive_can {

/// The variance of a quantity wheel odometry does not observe [m², rad², (m/s)², (rad/s)²]:
/// large enough that a fusion filter (robot_localization) takes it as unknown, finite so that
/// the matrix stays usable.
constexpr double kUnobservedVariance = 1e6;
/// The variance of the lateral speed v_y [(m/s)²]: zero by the sliding constraint, small but
/// positive so that the matrix stays positive definite.
constexpr double kLateralSpeedVariance = 1e-9;

struct OdometryReport {
  int64_t stamp_ns = 0;                         ///< [ns] the pose's and twist's stamp
  Eigen::Vector2d V = Eigen::Vector2d::Zero();  ///< [v ω] [m/s, rad/s]
  bool twist_known = true;  ///< false while the pose is held: v, ω get kUnobservedVariance
};

/// The report after `status` (from WheelAngleFeed::add) of the sample stamped sample_stamp_ns
/// [ns]; W [rad/s] the wheels' timed speeds (right, left) and W_valid whether both hold one.
OdometryReport odometryReport(const Odometry& odometry, OdometryStatus status,
                              int64_t sample_stamp_ns, const Eigen::Vector2d& W, bool W_valid);

/// The pose covariance: P (poseCovariance()) on x, y, yaw, kUnobservedVariance on z, roll,
/// pitch; or the fixed diagonal when it has 6 entries (empty: none).
std::array<double, 36> reportedPoseCovariance(const Eigen::Matrix3d& P,
                                              const std::vector<double>& fixed_diagonal);

/// The twist covariance: Q (twistCovariance()) on v_x, ω_z, kLateralSpeedVariance on v_y,
/// kUnobservedVariance on v_z, ω_x, ω_y; or the fixed diagonal when it has 6 entries. When
/// !twist_known, v_x and ω_z get kUnobservedVariance (also over a fixed diagonal).
std::array<double, 36> reportedTwistCovariance(const Eigen::Matrix2d& Q, bool twist_known,
                                               const std::vector<double>& fixed_diagonal);

}  // namespace diff_drive_can
