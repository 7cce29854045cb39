// W_meas from encoder samples through Odometry's window twist (see measured_wheel_speeds.h).
#include "diff_drive_can/measured_wheel_speeds.h"

namespace diff_drive_can {

namespace {

OdometryParameters windowParameters(const DiffDriveGeometry& geometry, double window_s) {
  OdometryParameters p;
  p.geometry = geometry;
  p.velocity_window = window_s;
  return p;
}

}  // namespace

MeasuredWheelSpeeds::MeasuredWheelSpeeds(const DiffDriveGeometry& geometry, double window_s)
    : geometry_(geometry), window_(windowParameters(geometry, window_s)) {}

void MeasuredWheelSpeeds::addSample(const Eigen::Vector2d& phi, int64_t stamp_ns, bool baseline) {
  feed_.add(window_, phi, stamp_ns, baseline);
}

Eigen::Vector2d MeasuredWheelSpeeds::speeds() const {
  return wheelFromBody(geometry_, Eigen::Vector2d(window_.linear(), window_.angular()));
}

double MeasuredWheelSpeeds::lag() const { return window_.twistDelay(); }

}  // namespace diff_drive_can
