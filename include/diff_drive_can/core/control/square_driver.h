// Drives UMBmark's square (umbmark.h) by the robot's own odometry, one control period at a
// time: the odometry pose in, cmd_vel out. The square's goals are in the start frame (the pose
// at construction). On a leg, along the line from the previous goal with heading ψ:
//   v = clamp(k_s·d, ±linear_speed),  d = (goal − p)·[cos ψ sin ψ]  (distance still to go)
//   ω = clamp(k_θ·wrap(ψ − θ) − k_y·e,  ±angular_speed),  e = (p − goal)·[−sin ψ cos ψ]
// (e the offset to the left of the line); the leg ends when |d| < position_tolerance. In a
// turn, v = 0 and ω = clamp(k_θ·wrap(θ_goal − θ), ±angular_speed) until
// |wrap(θ_goal − θ)| < heading_tolerance. After the last turn it sends zero for settle_time,
// then done(): the robot is at rest where its odometry says the square closes.
// Pure: dt passed in, no clocks.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

#include "diff_drive_can/core/odometry/umbmark.h"

namespace diff_drive_can {

struct SquareDriverParameters {
  double linear_speed = 0.4;         ///< cruise |v| on a leg [m/s], > 0
  double angular_speed = 1.0;        ///< cruise |ω| [rad/s], > 0
  double distance_gain = 1.5;        ///< k_s: v per metre still to go [1/s], > 0
  double heading_gain = 2.0;         ///< k_θ: ω per radian of heading error [1/s], > 0
  double cross_track_gain = 2.0;     ///< k_y: ω per metre off the line [rad/(m·s)], ≥ 0
  double position_tolerance = 1e-3;  ///< a leg ends within this of its goal [m], > 0
  double heading_tolerance = 1e-3;   ///< a turn ends within this of its goal [rad], > 0
  double settle_time = 1.0;          ///< zero command after the last turn [s], ≥ 0

  /// One message per invalid parameter, named `prefix` + key (parameter_check.h).
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

class SquareDriver {
 public:
  /// start: the odometry pose [x y θ] the square starts from [m, m, rad].
  /// @pre params.validate() is empty.
  SquareDriver(const std::array<SquareSegment, 8>& segments, const Eigen::Vector3d& start,
               const SquareDriverParameters& params = SquareDriverParameters());

  /// One control period of dt [s] with the odometry pose [x y θ] [m, m, rad]: cmd_vel
  /// [v ω] [m/s, rad/s]; zero once done().
  Eigen::Vector2d step(const Eigen::Vector3d& pose, double dt);

  bool done() const { return done_; }
  /// The segment being driven, 0..7; 8 while settling and when done.
  int segment() const { return segment_; }
  /// The odometry pose in the start frame [m, m, rad].
  Eigen::Vector3d inStartFrame(const Eigen::Vector3d& pose) const;

 private:
  std::array<SquareSegment, 8> segments_;
  Eigen::Vector3d start_;
  SquareDriverParameters params_;
  int segment_ = 0;
  double settled_ = 0.0;  ///< time spent settling [s]
  bool done_ = false;
};

}  // namespace diff_drive_can
