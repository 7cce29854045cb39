// The drive geometry the nodes use: b, r_D, r_E read from `robot_description` (urdfdom, see
// urdf_geometry.h) with the wheel joint names of `drive/`, checked with the seed's wheel model
// to be a differential drive, then overridden and calibrated by `drive/` parameters.
#pragma once

#include <ros/ros.h>

#include <string>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

struct DriveGeometry {
  DiffDriveGeometry geometry;  ///< r_D, r_E, b used by the controller and odometry [m]
  std::string right_joint, left_joint;
  double right_joint_to_seed = 1.0;  ///< ω_D = this · joint velocity (URDF axis sign), ±1
  double left_joint_to_seed = 1.0;   ///< ω_E = this · joint velocity
};

/// False (after ROS_FATAL naming the joint, link or parameter) when the URDF is missing or
/// not a differential drive, or a value is zero, negative or not finite.
bool loadDriveGeometry(const ros::NodeHandle& nh, DriveGeometry& out);

}  // namespace diff_drive_can
