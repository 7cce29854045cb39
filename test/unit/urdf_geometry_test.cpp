// Geometry, sign factors and wheel model from the URDF: the package's urdf/diff_drive_can.urdf
// (b = 0.30 m, r = 0.05 m, the seed's differential-drive matrices), the full transform chain,
// the joint-axis sign, and one error per kind of bad URDF, each naming the offending joint.
// The URDF's inertials are checked in urdf_inertials_test.
#include "diff_drive_can/config/urdf_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_parameters.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::deg;
using diff_drive_can::test::kMachineTol;
using diff_drive_can::test::uniform;

namespace {

constexpr double kUrdfTol = 1e-9;  ///< URDF numbers are decimal text: exact to ~1e-15, π/2 to 1e-16

const char* kRight = "right_wheel_joint";
const char* kLeft = "left_wheel_joint";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string packageUrdf() { return readFile(PACKAGE_SOURCE_DIR "/urdf/diff_drive_can.urdf"); }

std::string cylinder(double radius, double length) {
  std::ostringstream s;
  s << "<cylinder radius=\"" << radius << "\" length=\"" << length << "\"/>";
  return s.str();
}

/// A minimal differential drive: base_footprint → base_link (z = 0.05) → two wheels; each
/// field is the URDF text of that attribute.
struct TestRobot {
  std::string base_rpy = "0 0 0";
  std::string right_type = "continuous", left_type = "continuous";
  std::string right_xyz = "0 -0.15 0", left_xyz = "0 0.15 0";
  std::string right_rpy = "0 0 0", left_rpy = "0 0 0";
  std::string right_axis = "0 1 0", left_axis = "0 1 0";
  std::string right_collision_rpy = "1.5707963267948966 0 0";
  std::string left_collision_rpy = "1.5707963267948966 0 0";
  std::string right_geometry = cylinder(0.05, 0.03), left_geometry = cylinder(0.05, 0.03);
  bool left_collision = true;
  std::string extra;  ///< more links and joints

  std::string wheel(const std::string& side, const std::string& type, const std::string& xyz,
                    const std::string& rpy, const std::string& axis,
                    const std::string& collision_rpy, const std::string& geometry,
                    bool collision) const {
    std::ostringstream s;
    s << "<joint name=\"" << side << "_wheel_joint\" type=\"" << type << "\">"
      << "<parent link=\"base_link\"/><child link=\"" << side << "_wheel\"/>"
      << "<origin xyz=\"" << xyz << "\" rpy=\"" << rpy << "\"/><axis xyz=\"" << axis << "\"/>"
      << "</joint><link name=\"" << side << "_wheel\">";
    if (collision) {
      s << "<collision><origin xyz=\"0 0 0\" rpy=\"" << collision_rpy << "\"/><geometry>"
        << geometry << "</geometry></collision>";
    }
    s << "</link>";
    return s.str();
  }

  std::string xml() const {
    std::ostringstream s;
    s << "<?xml version=\"1.0\"?><robot name=\"test_robot\"><link name=\"base_footprint\"/>"
      << "<joint name=\"base_footprint_joint\" type=\"fixed\"><parent link=\"base_footprint\"/>"
      << "<child link=\"base_link\"/><origin xyz=\"0 0 0.05\" rpy=\"" << base_rpy << "\"/>"
      << "</joint><link name=\"base_link\"/>"
      << wheel("right", right_type, right_xyz, right_rpy, right_axis, right_collision_rpy,
               right_geometry, true)
      << wheel("left", left_type, left_xyz, left_rpy, left_axis, left_collision_rpy, left_geometry,
               left_collision)
      << extra << "</robot>";
    return s.str();
  }
};

/// A continuous wheel joint `name` on base_link at `xyz` with `axis`, cylinder along the axis.
std::string extraWheel(const std::string& name, const std::string& xyz, const std::string& axis,
                       const std::string& collision_rpy, double radius) {
  std::ostringstream s;
  s << "<joint name=\"" << name << "_joint\" type=\"continuous\"><parent link=\"base_link\"/>"
    << "<child link=\"" << name << "\"/><origin xyz=\"" << xyz << "\" rpy=\"0 0 0\"/>"
    << "<axis xyz=\"" << axis << "\"/></joint><link name=\"" << name << "\"><collision>"
    << "<origin xyz=\"0 0 0\" rpy=\"" << collision_rpy << "\"/><geometry>" << cylinder(radius, 0.02)
    << "</geometry></collision></link>";
  return s.str();
}

/// A castor behind the axle: swivel (vertical axis) at (x_swivel, 0), wheel `trail` metres
/// further along x, radius 0.02 m touching the ground (base_link is 0.05 m up).
std::string castor(double x_swivel, double trail) {
  std::ostringstream s;
  s << "<joint name=\"caster_swivel_joint\" type=\"continuous\"><parent link=\"base_link\"/>"
    << "<child link=\"caster_swivel\"/><origin xyz=\"" << x_swivel << " 0 -0.01\"/>"
    << "<axis xyz=\"0 0 1\"/></joint><link name=\"caster_swivel\"/>"
    << "<joint name=\"caster_wheel_joint\" type=\"continuous\"><parent link=\"caster_swivel\"/>"
    << "<child link=\"caster_wheel\"/><origin xyz=\"" << trail << " 0 -0.02\"/>"
    << "<axis xyz=\"0 1 0\"/></joint><link name=\"caster_wheel\"><collision>"
    << "<origin rpy=\"1.5707963267948966 0 0\"/><geometry>" << cylinder(0.02, 0.01)
    << "</geometry></collision></link>";
  return s.str();
}

void expectError(const UrdfResult& r, UrdfStatus status, const std::string& joint) {
  EXPECT_EQ(r.status, status) << toString(r.status) << ": " << r.message;
  EXPECT_EQ(r.offending, joint) << r.message;
  EXPECT_NE(r.message.find("'" + joint + "'"), std::string::npos) << r.message;
}

}  // namespace

TEST(UrdfGeometry, PackageUrdfMatchesRobotYaml) {
  const std::string xml = packageUrdf();
  ASSERT_FALSE(xml.empty());
  const UrdfDiffDriveGeometry g = diffDriveGeometryFromUrdf(xml, kRight, kLeft);
  ASSERT_TRUE(g.ok()) << g.message;
  EXPECT_EQ(g.base_frame, "base_footprint");
  // config/robot.yaml: r_D = r_E = 0.05 m, b = 0.30 m.
  const RobotParameters yaml = loadRobotParametersFromYaml(PACKAGE_SOURCE_DIR "/config/robot.yaml");
  EXPECT_NEAR(g.geometry.b, 0.30, kUrdfTol);
  EXPECT_NEAR(g.geometry.r_D, 0.05, kUrdfTol);
  EXPECT_NEAR(g.geometry.r_E, 0.05, kUrdfTol);
  EXPECT_NEAR(g.geometry.b, yaml.geometry.b, kUrdfTol);
  EXPECT_NEAR(g.geometry.r_D, yaml.geometry.r_D, kUrdfTol);
  EXPECT_NEAR(g.geometry.r_E, yaml.geometry.r_E, kUrdfTol);
  EXPECT_NEAR(g.right.width, 0.03, kUrdfTol);
  EXPECT_NEAR(g.axle_centre.norm(), 0.0, kUrdfTol);
  EXPECT_NEAR(g.ground_z, 0.0, kUrdfTol);  // base_footprint lies on the ground
  // Both axes 0 1 0: positive joint velocity drives forward on both sides.
  EXPECT_EQ(g.right.joint_to_seed, 1.0);
  EXPECT_EQ(g.left.joint_to_seed, 1.0);
  EXPECT_TRUE(g.right.axis.isApprox(Eigen::Vector3d::UnitY(), kUrdfTol));
}

TEST(UrdfGeometry, PackageUrdfGivesTheSeedsDifferentialDriveModel) {
  const UrdfDiffDriveCheck check = checkDifferentialDrive(packageUrdf(), kRight, kLeft);
  ASSERT_TRUE(check.ok()) << check.message;
  const std::vector<Wheel>& wheels = check.model.wheels;
  ASSERT_EQ(wheels.size(), 3u);  // right, left, caster
  // Seed: φ_D = −90°, α_D = 180°, l_D = b/2; φ_E = 90°, α_E = 0°, l_E = b/2.
  EXPECT_EQ(wheels[0].type, WheelType::fixed_standard);
  EXPECT_NEAR(wheels[0].l, 0.15, kUrdfTol);
  EXPECT_NEAR(wheels[0].phi, deg(-90), kUrdfTol);
  EXPECT_NEAR(std::cos(wheels[0].alpha), -1.0, kUrdfTol);  // α = ±180°
  EXPECT_NEAR(wheels[1].phi, deg(90), kUrdfTol);
  EXPECT_NEAR(wheels[1].alpha, 0.0, kUrdfTol);
  // The ball caster: a spherical wheel 0.17 m behind (φ = 180°), r = 0.025 m, not measured.
  EXPECT_EQ(check.model.sources[2], "caster_wheel_joint");
  EXPECT_EQ(wheels[2].type, WheelType::spherical);
  EXPECT_NEAR(wheels[2].l, 0.17, kUrdfTol);
  EXPECT_NEAR(std::abs(wheels[2].phi), deg(180), kUrdfTol);
  EXPECT_NEAR(wheels[2].r, 0.025, kUrdfTol);
  EXPECT_FALSE(wheels[2].omega_r_measured);

  // The seed's matrices: J_q = [[1,0,b/2],[1,0,−b/2]], C_q = [[0,1,0],[0,1,0]], J_ω = r·I.
  const RobotConstraints rc = robotConstraints(wheels);
  Eigen::MatrixXd J_q(2, 3), C_q(2, 3);
  J_q << 1, 0, 0.15, 1, 0, -0.15;
  C_q << 0, 1, 0, 0, 1, 0;
  EXPECT_NEAR((rc.J_q - J_q).norm(), 0.0, kUrdfTol);
  EXPECT_NEAR((rc.C_q - C_q).norm(), 0.0, kUrdfTol);
  EXPECT_NEAR((rc.J_omega - 0.05 * Eigen::Matrix2d::Identity()).norm(), 0.0, kUrdfTol);
  EXPECT_EQ(check.mobility.delta_m, 2);
  EXPECT_EQ(check.mobility.delta_s, 0);
  // Forward kinematics F = [[r/2, r/2], [0, 0], [r/b, −r/b]] = [[0.025, 0.025], [0, 0],
  // [1/6, −1/6]].
  const ForwardKinematicsMap map = forwardKinematicsMap(wheels);
  ASSERT_EQ(map.status, KinematicsStatus::ok);
  Eigen::MatrixXd F(3, 2);
  F << 0.025, 0.025, 0, 0, 1.0 / 6, -1.0 / 6;
  EXPECT_NEAR((map.F - F).norm(), 0.0, kUrdfTol);
}

TEST(UrdfGeometry, PositiveJointVelocityDrivesForward) {
  // q̇ = +1 rad/s on both joints of the package URDF: ᴿx' = r·1 = 0.05 m/s, no turn.
  const UrdfWheelModel m = wheelModelFromUrdf(packageUrdf(), kRight, kLeft);
  ASSERT_TRUE(m.ok()) << m.message;
  const ForwardKinematics fk = forwardKinematics(m.wheels, 0.0, Eigen::Vector2d(1.0, 1.0));
  EXPECT_NEAR(fk.q_dot_robot(0), 0.05, kUrdfTol);
  EXPECT_NEAR(fk.q_dot_robot(2), 0.0, kUrdfTol);
}

TEST(UrdfGeometry, RightAxisMinusYFlipsItsSignFactor) {
  TestRobot robot;
  robot.right_axis = "0 -1 0";
  const UrdfWheelModel m = wheelModelFromUrdf(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(m.ok()) << m.message;
  EXPECT_EQ(m.drive.right.joint_to_seed, -1.0);
  EXPECT_EQ(m.drive.left.joint_to_seed, 1.0);
  EXPECT_NEAR(m.drive.geometry.b, 0.30, kUrdfTol);
  // The wheel model follows the joint axis (ψ_D = −90° → α_D = 0°), so its ω_r is the joint
  // velocity; the geometry path goes through the sign factor. Both give the same q'.
  EXPECT_NEAR(m.wheels[0].alpha, 0.0, kUrdfTol);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d q_joint(uniform(-20, 20), uniform(-20, 20));
    const double theta = uniform(-M_PI, M_PI);
    const Eigen::Vector2d W(m.drive.right.joint_to_seed * q_joint(0),
                            m.drive.left.joint_to_seed * q_joint(1));
    const ForwardKinematics fk = forwardKinematics(m.wheels, theta, q_joint);
    EXPECT_TRUE(fk.q_dot.isApprox(configurationRateFromWheel(m.drive.geometry, theta, W), 1e-9));
  }
  EXPECT_TRUE(checkDifferentialDrive(m).ok());
}

TEST(UrdfGeometry, FullTransformChainIsUsed) {
  // Joints rotated by roll −90° with axis 0 0 1 (the other common URDF style): the axis is
  // R_x(−90°)·ẑ = +ŷ in the base, the cylinder (along the joint's z) needs no rotation.
  TestRobot robot;
  robot.right_rpy = robot.left_rpy = "-1.5707963267948966 0 0";
  robot.right_axis = robot.left_axis = "0 0 1";
  robot.right_collision_rpy = robot.left_collision_rpy = "0 0 0";
  UrdfDiffDriveGeometry g = diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(g.ok()) << g.message;
  EXPECT_EQ(g.right.joint_to_seed, 1.0);
  EXPECT_EQ(g.left.joint_to_seed, 1.0);
  EXPECT_NEAR(g.geometry.b, 0.30, kUrdfTol);

  // base_link turned 180° about z on base_footprint: in the base frame the "right" joint
  // (y = −0.15 in base_link) sits at y = +0.15 — only the full chain sees that.
  robot = TestRobot{};
  robot.base_rpy = "0 0 3.141592653589793";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::swapped_wheels,
              kRight);
  // Expressed in base_link itself the same robot is fine, with the ground 0.05 m below.
  UrdfOptions in_base_link;
  in_base_link.base_frame = "base_link";
  g = diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft, in_base_link);
  ASSERT_TRUE(g.ok()) << g.message;
  EXPECT_NEAR(g.ground_z, -0.05, kUrdfTol);

  // Wheels at x = 0.1 and y = ±0.2 on an intermediate fixed link: b = 0.4, axle centre x = 0.1.
  robot = TestRobot{};
  robot.right_xyz = "0.1 -0.2 0";
  robot.left_xyz = "0.1 0.2 0";
  g = diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(g.ok()) << g.message;
  EXPECT_NEAR(g.geometry.b, 0.4, kUrdfTol);
  EXPECT_TRUE(g.axle_centre.isApprox(Eigen::Vector2d(0.1, 0.0), kUrdfTol));
}

TEST(UrdfGeometry, RoundedAnglesOfATypicalUrdfAreAccepted) {
  // rpy written as 1.5708 (3.7e-6 rad off π/2) and a mirrored left wheel (yaw 3.1416, axis
  // 0 −1 0 → R_z(3.1416)·[0 −1 0] ≈ [−7e-6, 1, 0] = +ŷ in the base: joint_to_seed = +1) are
  // within the default 1e-3 tolerance; the model then holds the ideal coaxial pair, so δ_m = 2.
  TestRobot robot;
  robot.right_collision_rpy = robot.left_collision_rpy = "1.5708 0 0";
  robot.left_rpy = "0 0 3.1416";
  robot.left_axis = "0 -1 0";
  const UrdfDiffDriveCheck check = checkDifferentialDrive(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(check.ok()) << check.message;
  EXPECT_EQ(check.model.drive.left.joint_to_seed, 1.0);
  EXPECT_NEAR(check.model.drive.geometry.b, 0.30, 1e-9);
  EXPECT_EQ(check.mobility.delta_m, 2);
  EXPECT_NEAR(check.model.wheels[1].alpha, 0.0, kMachineTol);
  // With a strict tolerance the 3.7e-6 rad misalignment of the cylinders is refused.
  UrdfOptions strict;
  strict.tolerance = 1e-7;
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft, strict),
              UrdfStatus::bad_wheel_geometry, kRight);
}

TEST(UrdfGeometry, RadiusFromASphere) {
  TestRobot robot;
  robot.right_geometry = "<sphere radius=\"0.06\"/>";
  robot.right_xyz = "0 -0.15 0.01";  // centre 0.06 m above the ground, like the left's 0.05
  const UrdfDiffDriveGeometry g = diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(g.ok()) << g.message;
  EXPECT_NEAR(g.geometry.r_D, 0.06, kUrdfTol);
  EXPECT_NEAR(g.right.width, 0.0, kUrdfTol);
  EXPECT_NEAR(g.geometry.r_E, 0.05, kUrdfTol);
}

TEST(UrdfGeometryErrors, MissingJoint) {
  expectError(diffDriveGeometryFromUrdf(packageUrdf(), "right_whel_joint", kLeft),
              UrdfStatus::missing_joint, "right_whel_joint");
}

TEST(UrdfGeometryErrors, ZeroAndNegativeRadius) {
  TestRobot robot;
  robot.left_geometry = cylinder(0.0, 0.03);
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_wheel_size,
              kLeft);
  robot.left_geometry = cylinder(-0.05, 0.03);
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_wheel_size,
              kLeft);
}

TEST(UrdfGeometryErrors, WheelsNotCoaxial) {
  TestRobot robot;
  robot.left_xyz = "0.05 0.15 0";  // 5 cm ahead of the right wheel's axle
  const UrdfDiffDriveGeometry g = diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft);
  expectError(g, UrdfStatus::not_coaxial, kLeft);
  EXPECT_NE(g.message.find("0.05 m off the axle"), std::string::npos) << g.message;
}

TEST(UrdfGeometryErrors, AxisNotParallelToTheAxle) {
  // Left wheel toed in by 10° (joint yawed, cylinder along the joint axis).
  TestRobot robot;
  robot.left_rpy = "0 0 0.17453292519943295";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_axis, kLeft);
  // Both wheels yawed 90°: coaxial, but the axle runs along x.
  robot = TestRobot{};
  robot.right_rpy = robot.left_rpy = "0 0 1.5707963267948966";
  robot.right_xyz = "0.15 0 0";
  robot.left_xyz = "-0.15 0 0";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_axis, kRight);
  // Right wheel cambered by 0.2 rad: axis not horizontal.
  robot = TestRobot{};
  robot.right_rpy = "0.2 0 0";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_axis, kRight);
  // Zero axis.
  robot = TestRobot{};
  robot.right_axis = "0 0 0";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_axis, kRight);
}

TEST(UrdfGeometryErrors, CylinderNotAlongTheJointAxis) {
  TestRobot robot;
  robot.right_collision_rpy = "0 0 0";  // cylinder standing upright
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_wheel_geometry,
              kRight);
}

TEST(UrdfGeometryErrors, JointTypeGeometryBaseChainAndParse) {
  TestRobot robot;
  robot.right_type = "fixed";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::bad_joint_type,
              kRight);
  robot = TestRobot{};
  robot.left_collision = false;
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::no_wheel_geometry,
              kLeft);
  robot = TestRobot{};
  robot.left_geometry = "<box size=\"0.1 0.1 0.03\"/>";
  expectError(diffDriveGeometryFromUrdf(robot.xml(), kRight, kLeft), UrdfStatus::no_wheel_geometry,
              kLeft);
  // base_footprint → base_link is floating: the wheels need not stay where the URDF puts them.
  std::string xml = TestRobot{}.xml();
  xml.replace(xml.find("type=\"fixed\""), 12, "type=\"floating\"");
  expectError(diffDriveGeometryFromUrdf(xml, kRight, kLeft), UrdfStatus::not_rigid,
              "base_footprint_joint");
  UrdfOptions options;
  options.base_frame = "chassis";
  expectError(diffDriveGeometryFromUrdf(TestRobot{}.xml(), kRight, kLeft, options),
              UrdfStatus::bad_base_frame, "chassis");
  EXPECT_EQ(diffDriveGeometryFromUrdf("<robot", kRight, kLeft).status, UrdfStatus::parse_error);
  // Right and left joint names exchanged.
  expectError(diffDriveGeometryFromUrdf(TestRobot{}.xml(), kLeft, kRight),
              UrdfStatus::swapped_wheels, kLeft);
}

TEST(UrdfDifferentialDriveCheck, AcceptsThePackageUrdf) {
  const UrdfDiffDriveCheck check = checkDifferentialDrive(packageUrdf(), kRight, kLeft);
  EXPECT_TRUE(check.ok()) << check.message;
  EXPECT_EQ(check.mobility.delta_m, 2);
}

TEST(UrdfDifferentialDriveCheck, ThirdFixedWheelTurned90DegreesIsRefused) {
  // A front wheel at x = 0.12 m rolling about x (turned 90°): contact (0.12, 0), ψ = 0 →
  // sliding row [1 0 0]; with the axle's [0 1 0] rank C_1 = 2, δ_m = 1.
  TestRobot robot;
  robot.extra =
      extraWheel("front_wheel", "0.12 0 -0.025", "1 0 0", "0 1.5707963267948966 0", 0.025);
  const UrdfDiffDriveCheck check = checkDifferentialDrive(robot.xml(), kRight, kLeft);
  expectError(check, UrdfStatus::not_differential_drive, "front_wheel_joint");
  EXPECT_EQ(check.mobility.delta_m, 1);
  EXPECT_NE(check.message.find("δ_m = 1"), std::string::npos) << check.message;
}

TEST(UrdfDifferentialDriveCheck, ThirdWheelOnTheAxleIsAccepted) {
  // A free wheel at the axle centre rolling about y adds the same row [0 1 0]: still δ_m = 2.
  TestRobot robot;
  robot.extra = extraWheel("middle_wheel", "0 0 0", "0 1 0", "1.5707963267948966 0 0", 0.05);
  const UrdfDiffDriveCheck check = checkDifferentialDrive(robot.xml(), kRight, kLeft);
  EXPECT_TRUE(check.ok()) << check.message;
  ASSERT_EQ(check.model.wheels.size(), 3u);
  EXPECT_EQ(check.model.wheels[2].type, WheelType::fixed_standard);
  EXPECT_FALSE(check.model.wheels[2].omega_r_measured);
}

TEST(UrdfDifferentialDriveCheck, SwivelCastorIsAFreeSupport) {
  // Swivel at x = −0.17 m, wheel trailing 0.02 m behind it: A = (−0.17, 0), P = (−0.19, 0),
  // ψ = 90° → e_roll = [1, 0], d = (P − A)·e_roll = −0.02 m.
  TestRobot robot;
  robot.extra = castor(-0.17, -0.02);
  const UrdfDiffDriveCheck check = checkDifferentialDrive(robot.xml(), kRight, kLeft);
  ASSERT_TRUE(check.ok()) << check.message;
  ASSERT_EQ(check.model.wheels.size(), 3u);
  const Wheel& c = check.model.wheels[2];
  EXPECT_EQ(check.model.sources[2], "caster_wheel_joint");
  EXPECT_EQ(c.type, WheelType::castor);
  EXPECT_NEAR(c.d, -0.02, kUrdfTol);
  EXPECT_NEAR(c.l, 0.19, kUrdfTol);
  EXPECT_EQ(check.mobility.delta_m, 2);
}

TEST(UrdfDifferentialDriveCheck, SwivelWheelWithoutOffsetBindsTheChassis) {
  // d = 0: a steered standard wheel at (−0.17, 0) held at α = −90°: sliding row
  // [cos 90°, sin 90°, 0.17·sin(−90°)] = [0 1 −0.17], outside span{[0 1 0]} → refused.
  TestRobot robot;
  robot.extra = castor(-0.17, 0.0);
  const UrdfDiffDriveCheck check = checkDifferentialDrive(robot.xml(), kRight, kLeft);
  expectError(check, UrdfStatus::not_differential_drive, "caster_wheel_joint");
  ASSERT_EQ(check.model.wheels.size(), 3u);
  EXPECT_EQ(check.model.wheels[2].type, WheelType::steered_standard);
}

TEST(UrdfDifferentialDriveCheck, ErrorsOfTheGeometryPassThrough) {
  expectError(checkDifferentialDrive(packageUrdf(), kRight, "left_joint"),
              UrdfStatus::missing_joint, "left_joint");
}
