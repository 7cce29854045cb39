// The URDF's inertials against the seed's dynamic model. The seed's J_V = diag(m, J_θ) holds
// for a robot whose centre of mass is on the axle centre; m is the mass of the whole robot and
// J_θ its moment of inertia about the vertical through the axle centre (the seed: "massa do
// robô", "momento de inércia do robô"), wheels included; the wheels' spin about their axles is
// not in J_θ (nor in the seed's J_W, the rotor's). The URDF's links are summed here by the
// parallel-axis theorem at zero joint angles, with every joint and inertial rotation applied,
// and compared with config/robot.yaml's body/mass and body/inertia.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/model/robot_parameters.h"

using namespace diff_drive_can;

namespace {

constexpr double kMassTol = 1e-9;      ///< [kg], URDF masses are decimal text
constexpr double kPositionTol = 1e-9;  ///< [m]
constexpr double kInertiaTol = 1e-9;   ///< [kg·m²]

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

/// Pose of `link` in the root link's frame at zero joint angles.
Eigen::Isometry3d rootFromLink(const urdf::ModelInterface& model, urdf::LinkConstSharedPtr link) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (; link->parent_joint; link = model.getLink(link->parent_joint->parent_link_name)) {
    T = toIsometry(link->parent_joint->parent_to_joint_origin_transform) * T;
  }
  return T;
}

/// Mass properties of all links in the root frame (z up).
struct MassProperties {
  double mass = 0.0;                                       ///< Σm [kg]
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        ///< Σm·p/Σm [m]
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();  ///< Σm·p [kg·m]
  /// Σ over links of (R·I·Rᵀ)_zz + m·(x² + y²): yaw inertia about the root's z axis [kg·m²].
  double yaw_inertia_about_origin = 0.0;

  /// Yaw inertia about the vertical through (x, y) [m], by the parallel-axis theorem per link:
  /// Σ I_zz + m·((x_i − x)² + (y_i − y)²) = J_O − 2·(x·Σm·x_i + y·Σm·y_i) + Σm·(x² + y²).
  double yawInertiaAbout(const Eigen::Vector2d& p) const {
    return yaw_inertia_about_origin - 2.0 * p.dot(first_moment.head<2>()) + mass * p.squaredNorm();
  }
};

MassProperties massProperties(const urdf::ModelInterface& model) {
  MassProperties mp;
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  for (const auto& link : links) {
    if (!link->inertial) continue;
    const urdf::Inertial& in = *link->inertial;
    const Eigen::Isometry3d T = rootFromLink(model, link) * toIsometry(in.origin);
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Matrix3d I_root = T.linear() * I * T.linear().transpose();
    const Eigen::Vector3d p = T.translation();
    mp.mass += in.mass;
    mp.first_moment += in.mass * p;
    mp.yaw_inertia_about_origin += I_root(2, 2) + in.mass * p.head<2>().squaredNorm();
  }
  if (mp.mass > 0.0) mp.centre = mp.first_moment / mp.mass;
  return mp;
}

/// Midpoint of the two drive joints' origins in the root frame: the axle centre [m].
Eigen::Vector2d axleCentre(const urdf::ModelInterface& model) {
  const auto origin = [&](const char* joint) {
    const urdf::JointConstSharedPtr j = model.getJoint(joint);
    EXPECT_TRUE(j) << joint;
    if (!j) return Eigen::Vector3d(NAN, NAN, NAN);
    return Eigen::Vector3d(rootFromLink(model, model.getLink(j->child_link_name)).translation());
  };
  return (0.5 * (origin("right_wheel_joint") + origin("left_wheel_joint"))).head<2>();
}

/// The seed's model for these inertials: Σm = m, the centre of mass on the axle centre, and
/// the yaw inertia about the axle centre = J_θ.
testing::AssertionResult matchesSeedModel(const urdf::ModelInterface& model,
                                          const RobotParameters& yaml) {
  const MassProperties mp = massProperties(model);
  const Eigen::Vector2d axle = axleCentre(model);
  const Eigen::Vector2d offset = mp.centre.head<2>() - axle;
  const double J = mp.yawInertiaAbout(axle);
  std::ostringstream what;  // 6 significant digits
  what << "mass " << mp.mass << " kg (robot.yaml " << yaml.mass << "), centre of mass at ("
       << offset.x() << ", " << offset.y() << ") m from the axle centre (seed: 0), J about the "
       << "axle centre " << J << " kg·m² (robot.yaml J_θ " << yaml.inertia << ")";
  const bool ok = std::abs(mp.mass - yaml.mass) <= kMassTol && offset.norm() <= kPositionTol &&
                  std::abs(J - yaml.inertia) <= kInertiaTol;
  return (ok ? testing::AssertionSuccess() : testing::AssertionFailure()) << what.str();
}

urdf::ModelInterfaceSharedPtr parse(const std::string& xml) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  EXPECT_TRUE(model);
  return model;
}

/// A robot of point-like links on fixed joints: base_footprint → base_link (z = 0.05) → the
/// two drive joints at y = ∓0.15 m and `extra`.
std::string robotXml(const std::string& base_inertial, const std::string& wheel_inertial,
                     const std::string& extra = "") {
  std::ostringstream s;
  s << "<robot name='r'><link name='base_footprint'/>"
    << "<joint name='j0' type='fixed'><parent link='base_footprint'/><child link='base_link'/>"
    << "<origin xyz='0 0 0.05'/></joint><link name='base_link'>" << base_inertial << "</link>";
  for (const char* side : {"right", "left"}) {
    s << "<joint name='" << side << "_wheel_joint' type='continuous'><parent link='base_link'/>"
      << "<child link='" << side << "_wheel'/><origin xyz='0 "
      << (std::string(side) == "right" ? "-0.15" : "0.15") << " 0'/><axis xyz='0 1 0'/></joint>"
      << "<link name='" << side << "_wheel'>" << wheel_inertial << "</link>";
  }
  s << extra << "</robot>";
  return s.str();
}

std::string inertial(const std::string& xyz, const std::string& rpy, double mass, double ixx,
                     double iyy, double izz) {
  std::ostringstream s;
  s << "<inertial><origin xyz='" << xyz << "' rpy='" << rpy << "'/><mass value='" << mass
    << "'/><inertia ixx='" << ixx << "' ixy='0' ixz='0' iyy='" << iyy << "' iyz='0' izz='" << izz
    << "'/></inertial>";
  return s.str();
}

}  // namespace

TEST(UrdfInertials, PackageUrdfMatchesTheSeedModelOfRobotYaml) {
  // urdf/diff_drive_can.urdf against config/robot.yaml: m = 5.0 kg, centre of mass on the
  // axle centre, J_θ = 0.10 kg·m² (the URDF's header comment derives the sums).
  const urdf::ModelInterfaceSharedPtr model =
      parse(readFile(PACKAGE_SOURCE_DIR "/urdf/diff_drive_can.urdf"));
  ASSERT_TRUE(model);
  ASSERT_EQ(model->getRoot()->name, "base_footprint");
  const RobotParameters yaml = loadRobotParametersFromYaml(PACKAGE_SOURCE_DIR "/config/robot.yaml");
  EXPECT_TRUE(matchesSeedModel(*model, yaml));
  // base_footprint is under the axle centre: the seed's robot frame.
  EXPECT_NEAR(axleCentre(*model).norm(), 0.0, kPositionTol);
}

TEST(UrdfInertials, TheWheelsSpinInertiaIsSmallBesideTheReflectedMotorInertia) {
  // Neglected by the seed (doc/model.md): each wheel's inertia about its own axle, here the
  // solid cylinder's m·r²/2 = 0.3·0.05²/2 = 3.75e-4 kg·m², against J_W = N²·J = 20²·1e-5 =
  // 4e-3 kg·m²: 9.4 %. The axle is the wheel link's y axis (joint axis 0 1 0, unrotated).
  const urdf::ModelInterfaceSharedPtr model =
      parse(readFile(PACKAGE_SOURCE_DIR "/urdf/diff_drive_can.urdf"));
  ASSERT_TRUE(model);
  const RobotParameters yaml = loadRobotParametersFromYaml(PACKAGE_SOURCE_DIR "/config/robot.yaml");
  for (const char* wheel : {"right_wheel", "left_wheel"}) {
    const urdf::LinkConstSharedPtr link = model->getLink(wheel);
    ASSERT_TRUE(link && link->inertial) << wheel;
    EXPECT_NEAR(link->inertial->iyy, 0.3 * 0.05 * 0.05 / 2, kInertiaTol) << wheel;
    const MotorParameters& motor =
        std::string(wheel) == "right_wheel" ? yaml.motor_right : yaml.motor_left;
    const double J_W = motor.gear_ratio * motor.gear_ratio * motor.rotor_inertia;
    EXPECT_LT(link->inertial->iyy / J_W, 0.10) << wheel;
  }
}

TEST(UrdfInertials, ParallelAxisSumWithRotatedJointsAndInertials) {
  // One extra link on a fixed joint at xyz (0.1, 0.2, 0.3), yaw 90°, its inertial at (0.1, 0, 0)
  // in the link frame with roll 90°: m = 2 kg, ixx = 0.01, iyy = 0.02, izz = 0.03.
  //  Centre: (0.1, 0.2) + R_z(90°)·(0.1, 0) = (0.1, 0.3) m.
  //  Orientation R = R_z(90°)·R_x(90°); the yaw inertia about its own centre is
  //  (R·I·Rᵀ)_zz = Σ_k R_zk²·I_k, and the third row of R is ẑᵀ·R_z·R_x = ẑᵀ·R_x = [0 1 0]
  //  (the link's y axis is vertical): iyy = 0.02.
  //  About the root z axis: 0.02 + 2·(0.1² + 0.3²) = 0.02 + 0.2 = 0.22 kg·m².
  // The base and the wheels have no inertials here.
  const std::string extra =
      "<joint name='jx' type='fixed'><parent link='base_link'/><child link='x'/>"
      "<origin xyz='0.1 0.2 0.3' rpy='0 0 1.5707963267948966'/></joint><link name='x'>" +
      inertial("0.1 0 0", "1.5707963267948966 0 0", 2.0, 0.01, 0.02, 0.03) + "</link>";
  const urdf::ModelInterfaceSharedPtr model = parse(robotXml("", "", extra));
  ASSERT_TRUE(model);
  const MassProperties mp = massProperties(*model);
  EXPECT_NEAR(mp.mass, 2.0, kMassTol);
  EXPECT_TRUE(mp.centre.isApprox(Eigen::Vector3d(0.1, 0.3, 0.05 + 0.3), 1e-12)) << mp.centre;
  EXPECT_NEAR(mp.yaw_inertia_about_origin, 0.22, 1e-12);
  // About (0.1, 0.3), its own centre: only the 0.02 remains.
  EXPECT_NEAR(mp.yawInertiaAbout(Eigen::Vector2d(0.1, 0.3)), 0.02, 1e-12);
}

TEST(UrdfInertials, ACentreOfMassBehindTheAxleFailsTheComparison) {
  // The package URDF before it matched the seed: body 4.3 kg at x = −0.05 m (izz 0.072415),
  // wheels 2 × 0.3 kg at y = ∓0.15 m (izz 0.00021), caster 0.1 kg at x = −0.17 m (izz 2.5e-5).
  //  Σm = 5.0 kg and J about the axle centre = 0.072415 + 4.3·0.05² + 2·(0.00021 + 0.3·0.15²)
  //  + 2.5e-5 + 0.1·0.17² = 0.083165 + 0.01392 + 0.002915 = 0.1 kg·m², as robot.yaml says, but
  //  the centre of mass is at x = (4.3·(−0.05) + 0.1·(−0.17))/5.0 = −0.0464 m: not the seed's.
  const std::string caster =
      "<joint name='caster_joint' type='fixed'><parent link='base_link'/>"
      "<child link='caster'/><origin xyz='-0.17 0 -0.025'/></joint><link name='caster'>" +
      inertial("0 0 0", "0 0 0", 0.1, 2.5e-5, 2.5e-5, 2.5e-5) + "</link>";
  const urdf::ModelInterfaceSharedPtr model =
      parse(robotXml(inertial("-0.05 0 0.06", "0 0 0", 4.3, 0.029, 0.0445, 0.072415),
                     inertial("0 0 0", "0 0 0", 0.3, 0.00021, 0.000375, 0.00021), caster));
  ASSERT_TRUE(model);
  const MassProperties mp = massProperties(*model);
  EXPECT_NEAR(mp.mass, 5.0, kMassTol);
  EXPECT_NEAR(mp.centre.x(), -0.0464, 1e-12);
  EXPECT_NEAR(mp.centre.y(), 0.0, 1e-12);
  EXPECT_NEAR(mp.yawInertiaAbout(axleCentre(*model)), 0.1, 1e-12);
  const RobotParameters yaml = loadRobotParametersFromYaml(PACKAGE_SOURCE_DIR "/config/robot.yaml");
  const testing::AssertionResult match = matchesSeedModel(*model, yaml);
  EXPECT_FALSE(match);
  EXPECT_NE(std::string(match.message()).find("(-0.0464, 0) m from the axle centre"),
            std::string::npos)
      << match.message();
}
