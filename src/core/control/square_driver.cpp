// UMBmark's square driven by odometry (square_driver.h).
#include "diff_drive_can/core/control/square_driver.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

double clampAbs(double value, double limit) { return std::clamp(value, -limit, limit); }

}  // namespace

std::vector<std::string> SquareDriverParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("linear_speed", linear_speed);
  c.positive("angular_speed", angular_speed);
  c.positive("distance_gain", distance_gain);
  c.positive("heading_gain", heading_gain);
  c.nonNegative("cross_track_gain", cross_track_gain);
  c.positive("position_tolerance", position_tolerance);
  c.positive("heading_tolerance", heading_tolerance);
  c.nonNegative("settle_time", settle_time);
  return c.errors();
}

SquareDriver::SquareDriver(const std::array<SquareSegment, 8>& segments,
                           const Eigen::Vector3d& start, const SquareDriverParameters& params)
    : segments_(segments), start_(start), params_(params) {}

Eigen::Vector3d SquareDriver::inStartFrame(const Eigen::Vector3d& pose) const {
  const double c = std::cos(start_.z()), s = std::sin(start_.z());
  const Eigen::Vector2d d = pose.head<2>() - start_.head<2>();
  return Eigen::Vector3d(c * d.x() + s * d.y(), -s * d.x() + c * d.y(),
                         wrapAngle(pose.z() - start_.z()));
}

Eigen::Vector2d SquareDriver::step(const Eigen::Vector3d& pose, double dt) {
  if (done_) return Eigen::Vector2d::Zero();
  const Eigen::Vector3d p = inStartFrame(pose);
  const int n = static_cast<int>(segments_.size());
  while (segment_ < n) {
    const SquareSegment& seg = segments_[segment_];
    if (seg.kind == SquareSegment::Kind::turn) {
      const double e = wrapAngle(seg.goal.z() - p.z());
      if (std::abs(e) >= params_.heading_tolerance) {
        return Eigen::Vector2d(0.0, clampAbs(params_.heading_gain * e, params_.angular_speed));
      }
    } else {
      // The leg's heading is its goal's (a turn changes it, a leg does not).
      const double psi = seg.goal.z();
      const Eigen::Vector2d u(std::cos(psi), std::sin(psi)), left(-u.y(), u.x());
      const Eigen::Vector2d to_goal = seg.goal.head<2>() - p.head<2>();
      const double d = to_goal.dot(u);
      if (std::abs(d) >= params_.position_tolerance) {
        const double offset = -to_goal.dot(left);
        const double omega =
            params_.heading_gain * wrapAngle(psi - p.z()) - params_.cross_track_gain * offset;
        return Eigen::Vector2d(clampAbs(params_.distance_gain * d, params_.linear_speed),
                               clampAbs(omega, params_.angular_speed));
      }
    }
    ++segment_;
  }
  settled_ += dt;
  done_ = settled_ >= params_.settle_time;
  return Eigen::Vector2d::Zero();
}

}  // namespace diff_drive_can
