// robot_description + drive/* → DriveGeometry (see drive_geometry_config.h).
#include "diff_drive_can/ros/drive_geometry_config.h"

#include <cmath>

#include "diff_drive_can/config/urdf_geometry.h"
#include "diff_drive_can/ros/node_config.h"

namespace diff_drive_can {

bool loadDriveGeometry(const ros::NodeHandle& nh, DriveGeometry& out) {
  const ros::NodeHandle drive(nh, "drive");
  out.right_joint = readParam<std::string>(drive, "right_wheel", "right_wheel_joint");
  out.left_joint = readParam<std::string>(drive, "left_wheel", "left_wheel_joint");
  UrdfOptions options;
  options.base_frame = readParam<std::string>(drive, "base_frame_id", "base_link");

  std::string urdf_xml;
  if (!nh.getParam("robot_description", urdf_xml)) {
    ROS_FATAL_STREAM(nh.resolveName("robot_description")
                     << " is not set: load the robot's URDF (urdf/diff_drive_can.urdf)");
    return false;
  }
  const UrdfDiffDriveCheck check =
      checkDifferentialDrive(urdf_xml, out.right_joint, out.left_joint, options);
  if (!check.ok()) {
    ROS_FATAL_STREAM("robot_description: " << check.message);
    return false;
  }
  const UrdfDiffDriveGeometry& g = check.model.drive;
  out.geometry = g.geometry;
  out.right_joint_to_seed = g.right.joint_to_seed;
  out.left_joint_to_seed = g.left.joint_to_seed;
  ROS_INFO(
      "robot_description: b = %.4f m, r_D = %.4f m, r_E = %.4f m, joint signs %+g/%+g, "
      "degree of mobility %d",
      g.geometry.b, g.geometry.r_D, g.geometry.r_E, out.right_joint_to_seed, out.left_joint_to_seed,
      check.mobility.delta_m);

  double separation = 0, radius = 0, separation_mult = 1, radius_mult = 1, right_mult = 1,
         left_mult = 1;
  bool ok = readNonNegative(drive, "wheel_separation", 0.0, separation);
  ok = readNonNegative(drive, "wheel_radius", 0.0, radius) && ok;
  ok = readPositive(drive, "wheel_separation_multiplier", 1.0, separation_mult) && ok;
  ok = readPositive(drive, "wheel_radius_multiplier", 1.0, radius_mult) && ok;
  ok = readPositive(drive, "right_wheel_radius_multiplier", 1.0, right_mult) && ok;
  ok = readPositive(drive, "left_wheel_radius_multiplier", 1.0, left_mult) && ok;
  if (!ok) return false;
  if (separation > 0) out.geometry.b = separation;
  if (radius > 0) out.geometry.r_D = out.geometry.r_E = radius;
  out.geometry.b *= separation_mult;
  out.geometry.r_D *= radius_mult * right_mult;
  out.geometry.r_E *= radius_mult * left_mult;
  ROS_INFO("drive geometry used: b = %.4f m, r_D = %.4f m, r_E = %.4f m", out.geometry.b,
           out.geometry.r_D, out.geometry.r_E);
  return true;
}

}  // namespace diff_drive_can
