// UMBmark's whole benchmark as a control policy: n squares clockwise, then n counter-clockwise
// (umbmark.h), each driven by SquareDriver from where the previous one stopped, and each run's
// end error measured against a true pose (the simulator's ground_truth, or a tracker):
//   ε = R(θ_true,0)ᵀ·(p_true − p_true,0) − R(θ_odom,0)ᵀ·(p_odom − p_odom,0)   [m],
// both displacements in their own start frames (the robot starts each run facing where it
// truly faces, whatever its odometry believes). One control period at a time; pure.
#pragma once

#include <Eigen/Dense>

#include "diff_drive_can/core/control/square_driver.h"
#include "diff_drive_can/core/odometry/umbmark.h"

namespace diff_drive_can {

class UmbmarkSequence {
 public:
  /// side_length L [m] > 0, runs_per_direction n ≥ 1. @pre driver.validate() is empty.
  UmbmarkSequence(double side_length, int runs_per_direction,
                  const SquareDriverParameters& driver = SquareDriverParameters());

  /// One control period of dt [s]: the odometry's and the true pose [x y θ] [m, m, rad], each
  /// in its own frame → cmd_vel [v ω] [m/s, rad/s]; zero once done().
  Eigen::Vector2d step(const Eigen::Vector3d& odometry, const Eigen::Vector3d& truth, double dt);

  bool done() const { return run_ >= 2 * runs_per_direction_; }
  /// The run being driven, 0..2n−1 (2n when done), and its direction.
  int run() const { return run_; }
  SquareDirection direction() const;
  /// The end errors measured so far.
  const UmbmarkRuns& runs() const { return runs_; }

 private:
  double side_length_;
  int runs_per_direction_;
  SquareDriverParameters params_;
  int run_ = 0;
  bool started_ = false;  ///< the current run's start poses are taken
  Eigen::Vector3d odometry_start_ = Eigen::Vector3d::Zero(), truth_start_ = Eigen::Vector3d::Zero();
  SquareDriver driver_;
  UmbmarkRuns runs_;
};

}  // namespace diff_drive_can
