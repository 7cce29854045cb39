// UMBmark's runs in sequence (umbmark_sequence.h).
#include "diff_drive_can/core/control/umbmark_sequence.h"

#include <cmath>

namespace diff_drive_can {

namespace {

/// R(θ₀)ᵀ·(p − p₀): the position of `pose` in the frame of `start` [m].
Eigen::Vector2d displacementInFrame(const Eigen::Vector3d& start, const Eigen::Vector3d& pose) {
  const double c = std::cos(start.z()), s = std::sin(start.z());
  const Eigen::Vector2d d = pose.head<2>() - start.head<2>();
  return Eigen::Vector2d(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
}

}  // namespace

UmbmarkSequence::UmbmarkSequence(double side_length, int runs_per_direction,
                                 const SquareDriverParameters& driver)
    : side_length_(side_length),
      runs_per_direction_(runs_per_direction),
      params_(driver),
      driver_(umbmarkSquare(side_length, SquareDirection::clockwise), Eigen::Vector3d::Zero(),
              driver) {}

SquareDirection UmbmarkSequence::direction() const {
  return run_ < runs_per_direction_ ? SquareDirection::clockwise
                                    : SquareDirection::counter_clockwise;
}

Eigen::Vector2d UmbmarkSequence::step(const Eigen::Vector3d& odometry, const Eigen::Vector3d& truth,
                                      double dt) {
  if (done()) return Eigen::Vector2d::Zero();
  if (!started_) {
    odometry_start_ = odometry;
    truth_start_ = truth;
    driver_ = SquareDriver(umbmarkSquare(side_length_, direction()), odometry, params_);
    started_ = true;
  }
  const Eigen::Vector2d cmd_vel = driver_.step(odometry, dt);
  if (driver_.done()) {
    const Eigen::Vector2d error =
        displacementInFrame(truth_start_, truth) - displacementInFrame(odometry_start_, odometry);
    (direction() == SquareDirection::clockwise ? runs_.clockwise : runs_.counter_clockwise)
        .push_back(error);
    ++run_;
    started_ = false;
  }
  return cmd_vel;
}

}  // namespace diff_drive_can
