// Differential-drive geometry and the seed's wheel model read from a URDF (urdfdom, no ROS).
// All poses are taken at zero joint angles and expressed in the base frame, which must be the
// seed's robot frame: x forward, y left, z up (vertical).
//
//   b          distance between the two contact points (wheel centres projected on the ground
//              plane), from the full transform chain base → … → wheel joint → collision origin
//   r_D, r_E   radius of the wheel link's collision cylinder (or sphere)
//   joint_to_seed   ω_seed = joint_to_seed·q̇_joint, the seed's ω_D, ω_E being positive when
//              that wheel drives the robot forward: a wheel spinning at q̇ about its joint axis a
//              moves its centre at q̇·a × (r·ẑ) = q̇·r·[a_y, −a_x, 0], so joint_to_seed = sign(a_y)
//              (+1 for axis 0 1 0, −1 for 0 −1 0).
//
// The wheel model (robot_constraints.h) from the URDF: the two drive joints as fixed standard
// wheels with ψ = φ+α along their joint axes (so the model's ω_r is the joint velocity; for
// urdf/diff_drive_can.urdf φ = ∓90°, α = 180°/0°, the seed's example), and every other
// wheel-like link as a support (see wheelModelFromUrdf()). checkDifferentialDrive() then
// demands δ_m = 2 with no sliding constraint beyond the drive axle's.
// Every function returns a status and a message naming the offending joint or link; none
// throws. Start-up only (parses, allocates).
#pragma once

#include <urdf_model/model.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_constraints.h"
#include "diff_drive_can/core/model/wheel_constraints.h"

namespace diff_drive_can {

enum class UrdfStatus {
  ok,
  parse_error,             ///< urdfdom cannot read the text
  bad_base_frame,          ///< the base frame is not a link of the URDF
  missing_joint,           ///< a drive joint is not in the URDF
  bad_joint_type,          ///< a drive joint is not continuous or revolute
  not_rigid,               ///< a joint between the base and a drive wheel is not fixed
  no_wheel_geometry,       ///< the wheel link has no collision cylinder or sphere
  bad_wheel_size,          ///< radius or width ≤ 0 or not finite
  bad_wheel_geometry,      ///< cylinder not along the joint axis, or not centred on it
  bad_axis,                ///< zero, not horizontal, not parallel to the other wheel or base y
  not_coaxial,             ///< the two wheels are not on one axle
  swapped_wheels,          ///< the right wheel is not on the −y side of the left one
  not_on_ground,           ///< the two wheels do not touch the same ground plane
  not_differential_drive,  ///< another wheel binds the chassis: δ_m ≠ 2
};
const char* toString(UrdfStatus status);

struct UrdfOptions {
  std::string base_frame;  ///< the robot frame; empty: the URDF's root link
  /// On alignments [m] and unit vectors [-] (1 mm, ≈0.06°: accepts rpy written as 1.5708),
  /// and the relative rank tolerance of checkDifferentialDrive()'s mobility.
  double tolerance = 1e-3;
  double ground_tolerance = 0.005;  ///< a link touches the ground when its lowest point is
                                    ///< within this of the drive wheels' contact plane [m]
};

/// Status, message and the name of the offending joint or link.
struct UrdfResult {
  UrdfStatus status = UrdfStatus::ok;
  std::string message;    ///< empty when ok
  std::string offending;  ///< joint or link named in the message
  bool ok() const { return status == UrdfStatus::ok; }
};

/// One drive wheel as read from the URDF, in the base frame at zero joint angles.
struct UrdfWheel {
  std::string joint;                                 ///< joint name
  std::string link;                                  ///< wheel (child) link
  double radius = 0.0;                               ///< collision cylinder/sphere radius [m]
  double width = 0.0;                                ///< cylinder length, 0 for a sphere [m]
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< wheel centre (collision origin) [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();   ///< unit joint axis [-]
  double joint_to_seed = 1.0;                        ///< ω_seed = joint_to_seed·q̇_joint, ±1
};

struct UrdfDiffDriveGeometry : UrdfResult {
  std::string base_frame;      ///< the frame everything is expressed in
  UrdfWheel right;             ///< D
  UrdfWheel left;              ///< E
  DiffDriveGeometry geometry;  ///< r_D, r_E [m] and b [m]
  /// Midpoint of the two contact points in the base frame [m]: the origin of the seed's
  /// differential-drive model (T_VW, T_qV); (0, 0) when the base frame sits on the axle.
  Eigen::Vector2d axle_centre = Eigen::Vector2d::Zero();
  double ground_z = 0.0;  ///< height of the contact plane in the base frame [m]
};

/// Reads the drive geometry and sign factors. Checks, naming the joint or link: joint
/// present, continuous/revolute, rigidly attached to the base, non-zero horizontal axis,
/// collision cylinder (along the axis, centred on it) or sphere with radius and width > 0,
/// the two axes parallel, the wheels coaxial with the axle along base y, right at −y,
/// both touching one ground plane.
UrdfDiffDriveGeometry diffDriveGeometryFromUrdf(const urdf::ModelInterface& model,
                                                const std::string& right_joint,
                                                const std::string& left_joint,
                                                const UrdfOptions& options = UrdfOptions());
UrdfDiffDriveGeometry diffDriveGeometryFromUrdf(const std::string& urdf_xml,
                                                const std::string& right_joint,
                                                const std::string& left_joint,
                                                const UrdfOptions& options = UrdfOptions());

/// The wheel list of the seed's model read from the URDF.
struct UrdfWheelModel : UrdfResult {
  UrdfOptions options;               ///< used to build it
  UrdfDiffDriveGeometry drive;       ///< the two drive wheels
  std::vector<Wheel> wheels;         ///< [0] right, [1] left, then the supports
  std::vector<std::string> sources;  ///< joint (or link) each wheel comes from
};

/// The drive joints become fixed standard wheels (ω_r measured, ψ along the joint axis, so
/// their ω_r is the joint velocity), as the ideal coaxial pair the geometry checks accepted:
/// contacts at axle_centre ∓ (b/2)·ŷ, ψ = ±90°. Other links whose first collision cylinder or
/// sphere is wheel-like — the link or its joint named "caster"/"castor", a sphere touching the
/// ground plane, or a cylinder touching it on a continuous/revolute joint — become supports (ω_r
/// not measured), named by their parent joint:
///   sphere, or a cylinder that cannot roll (fixed joint, axis not horizontal) → spherical
///   rolling cylinder with a vertical continuous/revolute swivel joint above it → castor, d =
///     signed offset of the contact from the swivel axis along e_roll (d = 0: steered standard)
///   rolling cylinder without a swivel, named caster/castor → spherical (swivel not modelled)
///   rolling cylinder without a swivel → fixed standard wheel
/// Links attached to the base through a drive joint (hubs, tyres) are skipped.
UrdfWheelModel wheelModelFromUrdf(const urdf::ModelInterface& model, const std::string& right_joint,
                                  const std::string& left_joint,
                                  const UrdfOptions& options = UrdfOptions());
UrdfWheelModel wheelModelFromUrdf(const std::string& urdf_xml, const std::string& right_joint,
                                  const std::string& left_joint,
                                  const UrdfOptions& options = UrdfOptions());

/// The model checked as a differential drive: two coaxial fixed wheels (the geometry checks),
/// δ_m = 2 and no wheel adds a sliding row outside the drive axle's [0 1 0] (a fixed wheel
/// turned 90°, a steered wheel without castor offset, …). The error names that wheel's joint.
struct UrdfDiffDriveCheck : UrdfResult {
  UrdfWheelModel model;
  Mobility mobility;  ///< of model.wheels (empty when the model could not be built)
};

UrdfDiffDriveCheck checkDifferentialDrive(const UrdfWheelModel& model);
UrdfDiffDriveCheck checkDifferentialDrive(const std::string& urdf_xml,
                                          const std::string& right_joint,
                                          const std::string& left_joint,
                                          const UrdfOptions& options = UrdfOptions());

}  // namespace diff_drive_can
