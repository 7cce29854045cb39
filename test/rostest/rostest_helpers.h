// Helpers of the rostest nodes: waiting on conditions with deadlines (sized for
// user-mode-linux, where each roscpp hand-off costs milliseconds), never fixed sleeps.
#pragma once

#include <ros/ros.h>

#include <functional>

namespace diff_drive_can {
namespace test {

/// Spins (the test's AsyncSpinner does the callbacks) until pred() or the wall-clock timeout.
inline bool waitFor(const std::function<bool()>& pred, double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < deadline) {
    if (pred()) return true;
    ros::WallDuration(0.005).sleep();
  }
  return pred();
}

}  // namespace test
}  // namespace diff_drive_can
