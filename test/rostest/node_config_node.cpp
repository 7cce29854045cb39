// Rostest: the nodes' parameter readers (node_config.h, drive_geometry_config.h) against a
// real parameter server. The test sets the parameters itself (ros::param::set), each case in
// a namespace of its own, and captures what the readers log through a rosconsole appender:
// every value read is echoed with "(default)" when it was not given; every refusal is one
// FATAL in the format of parameter_check.h, "<full key> = <value> must be <rule>", naming the
// resolved key the user can edit.
#include <gtest/gtest.h>
#include <ros/console.h>
#include <ros/ros.h>

#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "diff_drive_can/ros/drive_geometry_config.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

constexpr double kTol = 1e-12;  // values that pass through the server unchanged

/// Collects the messages of one level and above that rosconsole prints.
class Capture : public ros::console::LogAppender {
 public:
  void log(ros::console::Level level, const char* str, const char*, const char*, int) override {
    std::lock_guard<std::mutex> lock(mutex_);
    (level == ros::console::levels::Fatal ? fatal_ : info_).emplace_back(str);
  }
  std::vector<std::string> fatal() {
    std::lock_guard<std::mutex> lock(mutex_);
    return fatal_;
  }
  std::vector<std::string> info() {
    std::lock_guard<std::mutex> lock(mutex_);
    return info_;
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    fatal_.clear();
    info_.clear();
  }

 private:
  std::mutex mutex_;
  std::vector<std::string> fatal_, info_;
};

Capture& capture() {
  static Capture c;
  return c;
}

bool contains(const std::vector<std::string>& lines, const std::string& line) {
  for (const std::string& l : lines)
    if (l == line) return true;
  return false;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class NodeConfig : public ::testing::Test {
 protected:
  void SetUp() override { capture().clear(); }
};

}  // namespace

TEST_F(NodeConfig, ReadParamReturnsTheGivenValueOrTheDefaultAndEchoesIt) {
  ros::param::set("/read/count", 7);
  ros::param::set("/read/name", std::string("vcan1"));
  ros::param::set("/read/gain", 2.5);
  const ros::NodeHandle nh("/read");
  EXPECT_EQ(readParam(nh, "count", 3), 7);
  EXPECT_EQ(readParam<std::string>(nh, "name", "can0"), "vcan1");
  EXPECT_DOUBLE_EQ(readParam(nh, "gain", 1.0), 2.5);
  EXPECT_DOUBLE_EQ(readParam(nh, "absent", 0.25), 0.25);
  const std::vector<std::string> info = capture().info();
  EXPECT_TRUE(contains(info, "/read/count = 7"));
  EXPECT_TRUE(contains(info, "/read/name = vcan1"));
  EXPECT_TRUE(contains(info, "/read/gain = 2.5"));
  EXPECT_TRUE(contains(info, "/read/absent = 0.25 (default)"));
  EXPECT_TRUE(capture().fatal().empty());
}

TEST_F(NodeConfig, ReadPositiveRefusesWithOneMessageNamingTheFullKey) {
  ros::param::set("/positive/negative", -1.5);
  ros::param::set("/positive/zero", 0.0);
  ros::param::set("/positive/fine", 0.02);
  const ros::NodeHandle nh("/positive");
  double v = 0;
  EXPECT_TRUE(readPositive(nh, "fine", 1.0, v));
  EXPECT_DOUBLE_EQ(v, 0.02);
  EXPECT_TRUE(readPositive(nh, "absent", 0.1, v));  // the default, itself positive
  EXPECT_DOUBLE_EQ(v, 0.1);
  EXPECT_TRUE(capture().fatal().empty());

  EXPECT_FALSE(readPositive(nh, "negative", 1.0, v));
  EXPECT_EQ(capture().fatal(), std::vector<std::string>{"/positive/negative = -1.5 must be > 0"});
  capture().clear();
  EXPECT_FALSE(readPositive(nh, "zero", 1.0, v));
  EXPECT_EQ(capture().fatal(), std::vector<std::string>{"/positive/zero = 0 must be > 0"});
  capture().clear();
  // zero_ok: 0 passes, a negative value is refused with the ≥ rule.
  EXPECT_TRUE(readNonNegative(nh, "zero", 1.0, v));
  EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(readNonNegative(nh, "negative", 1.0, v));
  EXPECT_EQ(capture().fatal(), std::vector<std::string>{"/positive/negative = -1.5 must be >= 0"});
}

TEST_F(NodeConfig, ANamespacedHandleGivesTheNamespacedKey) {
  ros::param::set("/robot1/base_controller/dt", -0.01);
  const ros::NodeHandle robot("/robot1");
  const ros::NodeHandle node(robot, "base_controller");
  EXPECT_EQ(keyPrefix(ros::NodeHandle("/")), "/");
  EXPECT_EQ(keyPrefix(robot), "/robot1/");
  EXPECT_EQ(keyPrefix(robot, "can"), "/robot1/can/");
  EXPECT_EQ(keyPrefix(node), "/robot1/base_controller/");
  // The private handle: the node's own name.
  EXPECT_EQ(keyPrefix(ros::NodeHandle("~")), ros::this_node::getName() + "/");
  double v = 0;
  EXPECT_FALSE(readPositive(node, "dt", 0.01, v));
  EXPECT_EQ(capture().fatal(),
            std::vector<std::string>{"/robot1/base_controller/dt = -0.01 must be > 0"});
}

TEST_F(NodeConfig, ReportInvalidLogsOneFatalPerMessage) {
  EXPECT_TRUE(reportInvalid({}));
  EXPECT_TRUE(capture().fatal().empty());
  const std::vector<std::string> errors{"/a = 1 must be < 0", "/b = 2 must be < 0"};
  EXPECT_FALSE(reportInvalid(errors));
  EXPECT_EQ(capture().fatal(), errors);
}

TEST_F(NodeConfig, LoadCanLinkDefaultsAndGivenValues) {
  ros::param::set("/link_ok/can/interface", std::string("vcan1"));
  ros::param::set("/link_ok/can/left_node_id", 5);
  ros::param::set("/link_ok/can/feedback_timeout", 0.05);
  ros::param::set("/link_ok/encoder/counts_per_revolution", 512.0);
  MotorDriverConfig c;
  double counts_per_rev = 0;
  ASSERT_TRUE(loadCanLink(ros::NodeHandle("/link_ok"), c, counts_per_rev));
  EXPECT_EQ(c.interface, "vcan1");
  EXPECT_EQ(c.right_node_id, 1);  // MotorDriverConfig's default
  EXPECT_EQ(c.left_node_id, 5);
  EXPECT_NEAR(c.heartbeat_timeout, 0.35, kTol);  // default
  EXPECT_NEAR(c.feedback_timeout, 0.05, kTol);
  EXPECT_DOUBLE_EQ(counts_per_rev, 512.0);
  EXPECT_TRUE(capture().fatal().empty());
  EXPECT_TRUE(contains(capture().info(), "/link_ok/can/right_node_id = 1 (default)"));
  // Nothing under the namespace: every default, encoder 2048 counts.
  MotorDriverConfig d;
  ASSERT_TRUE(loadCanLink(ros::NodeHandle("/link_empty"), d, counts_per_rev));
  EXPECT_EQ(d.interface, "can0");
  EXPECT_EQ(d.left_node_id, 2);
  EXPECT_DOUBLE_EQ(counts_per_rev, 2048.0);
  EXPECT_TRUE(capture().fatal().empty());
}

TEST_F(NodeConfig, LoadCanLinkWithNodeIdZeroGivesExactlyOneMessage) {
  ros::param::set("/link_bad/can/right_node_id", 0);
  MotorDriverConfig c;
  double counts_per_rev = 0;
  EXPECT_FALSE(loadCanLink(ros::NodeHandle("/link_bad"), c, counts_per_rev));
  // One setting, one check, one message (MotorDriverConfig::validate, with SocketCan's).
  EXPECT_EQ(capture().fatal(),
            std::vector<std::string>{"/link_bad/can/right_node_id = 0 must be in 1..127"});
}

TEST_F(NodeConfig, LoadCanLinkReportsEveryBadKeyOnce) {
  ros::param::set("/link_two/can/left_node_id", 128);
  ros::param::set("/link_two/encoder/counts_per_revolution", -4.0);
  MotorDriverConfig c;
  double counts_per_rev = 0;
  EXPECT_FALSE(loadCanLink(ros::NodeHandle("/link_two"), c, counts_per_rev));
  const std::vector<std::string> fatal = capture().fatal();
  EXPECT_EQ(fatal.size(), 2u);
  EXPECT_TRUE(contains(fatal, "/link_two/can/left_node_id = 128 must be in 1..127"));
  EXPECT_TRUE(contains(fatal, "/link_two/encoder/counts_per_revolution = -4 must be > 0"));
}

TEST_F(NodeConfig, LoadRobotModelRefusesANegativeMassAndANonNumber) {
  ros::param::set("/model_bad/robot_model/body/mass", -5.0);
  ros::param::set("/model_bad/robot_model/body/inertia", std::string("heavy"));
  ros::param::set("/model_bad/robot_model/geometry/wheel_separation", 1);  // an int is a number
  RobotParameters p;
  EXPECT_FALSE(loadRobotModel(ros::NodeHandle("/model_bad"), p));
  EXPECT_DOUBLE_EQ(p.geometry.b, 1.0);
  const std::vector<std::string> fatal = capture().fatal();
  EXPECT_EQ(fatal.size(), 2u);
  EXPECT_TRUE(contains(fatal, "/model_bad/robot_model/body/mass = -5 must be > 0"));
  EXPECT_TRUE(contains(fatal, "/model_bad/robot_model/body/inertia = 'heavy' must be a number"));
}

TEST_F(NodeConfig, LoadDriveGeometryFromThePackageUrdf) {
  const std::string urdf = readFile(std::string(PACKAGE_SOURCE_DIR) + "/urdf/diff_drive_can.urdf");
  ASSERT_FALSE(urdf.empty());
  ros::param::set("/geometry_ok/robot_description", urdf);
  DriveGeometry g;
  ASSERT_TRUE(loadDriveGeometry(ros::NodeHandle("/geometry_ok"), g));
  EXPECT_TRUE(capture().fatal().empty());
  // The URDF's wheel joints at y = ∓0.15 m: b = 0.30 m; wheel cylinders of radius 0.05 m.
  EXPECT_NEAR(g.geometry.b, 0.30, kTol);
  EXPECT_NEAR(g.geometry.r_D, 0.05, kTol);
  EXPECT_NEAR(g.geometry.r_E, 0.05, kTol);
  EXPECT_EQ(g.right_joint, "right_wheel_joint");
  EXPECT_EQ(g.left_joint, "left_wheel_joint");
  EXPECT_TRUE(contains(capture().info(),
                       "/geometry_ok/drive/right_wheel = right_wheel_joint "
                       "(default)"));

  // drive/ overrides and calibrates: b = 0.32·1.1 = 0.352 m; r_D = 0.05·0.9·1.02 = 0.0459 m,
  // r_E = 0.05·0.9·1 = 0.045 m.
  ros::param::set("/geometry_cal/robot_description", urdf);
  ros::param::set("/geometry_cal/drive/wheel_separation", 0.32);
  ros::param::set("/geometry_cal/drive/wheel_separation_multiplier", 1.1);
  ros::param::set("/geometry_cal/drive/wheel_radius_multiplier", 0.9);
  ros::param::set("/geometry_cal/drive/right_wheel_radius_multiplier", 1.02);
  ASSERT_TRUE(loadDriveGeometry(ros::NodeHandle("/geometry_cal"), g));
  EXPECT_NEAR(g.geometry.b, 0.32 * 1.1, kTol);
  EXPECT_NEAR(g.geometry.r_D, 0.05 * 0.9 * 1.02, kTol);
  EXPECT_NEAR(g.geometry.r_E, 0.05 * 0.9, kTol);
}

TEST_F(NodeConfig, LoadDriveGeometryRefusesABrokenUrdf) {
  DriveGeometry g;
  // Absent: one message naming the resolved key.
  EXPECT_FALSE(loadDriveGeometry(ros::NodeHandle("/geometry_absent"), g));
  ASSERT_EQ(capture().fatal().size(), 1u);
  EXPECT_EQ(capture().fatal()[0].rfind("/geometry_absent/robot_description is not set", 0), 0u)
      << capture().fatal()[0];
  capture().clear();

  // A robot without the wheel joints: one message naming the missing joint.
  ros::param::set("/geometry_no_wheels/robot_description",
                  readFile(std::string(PACKAGE_SOURCE_DIR) + "/test/rostest/no_wheel_joints.urdf"));
  EXPECT_FALSE(loadDriveGeometry(ros::NodeHandle("/geometry_no_wheels"), g));
  ASSERT_EQ(capture().fatal().size(), 1u);
  EXPECT_EQ(capture().fatal()[0],
            "robot_description: joint 'right_wheel_joint' not found in URDF robot 'no_wheels'");
  capture().clear();

  // Not XML at all.
  ros::param::set("/geometry_garbage/robot_description", std::string("<robot name='x'"));
  EXPECT_FALSE(loadDriveGeometry(ros::NodeHandle("/geometry_garbage"), g));
  ASSERT_EQ(capture().fatal().size(), 1u);
  EXPECT_EQ(capture().fatal()[0].rfind("robot_description: URDF not readable", 0), 0u)
      << capture().fatal()[0];
  capture().clear();

  // A good URDF with a negative radius override: the drive/ key, in the one format.
  ros::param::set("/geometry_neg/robot_description",
                  readFile(std::string(PACKAGE_SOURCE_DIR) + "/urdf/diff_drive_can.urdf"));
  ros::param::set("/geometry_neg/drive/wheel_radius", -0.05);
  EXPECT_FALSE(loadDriveGeometry(ros::NodeHandle("/geometry_neg"), g));
  EXPECT_EQ(capture().fatal(),
            std::vector<std::string>{"/geometry_neg/drive/wheel_radius = -0.05 must be >= 0"});
}

TEST_F(NodeConfig, LoadIdentifiedDynamicsAbsentValidAndNotPositiveDefinite) {
  bool present = true;
  Eigen::Matrix2d M, B;
  EXPECT_TRUE(loadIdentifiedDynamics(ros::NodeHandle("/ident_absent"), present, M, B));
  EXPECT_FALSE(present);

  // A valid block (row-major): M_V = diag(5 kg, 0.1 kg·m²), B_V symmetric with a small
  // coupling, both SPD (B: 0.5·0.05 − 0.01² = 0.0249 > 0).
  ros::param::set("/ident_ok/robot_model/identified/M_V", std::vector<double>{5.0, 0.0, 0.0, 0.1});
  ros::param::set("/ident_ok/robot_model/identified/B_V",
                  std::vector<double>{0.5, 0.01, 0.01, 0.05});
  ASSERT_TRUE(loadIdentifiedDynamics(ros::NodeHandle("/ident_ok"), present, M, B));
  EXPECT_TRUE(present);
  EXPECT_DOUBLE_EQ(M(0, 0), 5.0);
  EXPECT_DOUBLE_EQ(M(1, 1), 0.1);
  EXPECT_DOUBLE_EQ(M(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(B(0, 1), 0.01);
  EXPECT_DOUBLE_EQ(B(1, 0), 0.01);
  EXPECT_DOUBLE_EQ(B(1, 1), 0.05);
  EXPECT_TRUE(capture().fatal().empty());

  // Symmetric but indefinite: [[1 2] [2 1]] has the eigenvalues 3 and −1.
  ros::param::set("/ident_bad/robot_model/identified/M_V", std::vector<double>{1.0, 2.0, 2.0, 1.0});
  ros::param::set("/ident_bad/robot_model/identified/B_V",
                  std::vector<double>{0.5, 0.0, 0.0, 0.05});
  EXPECT_FALSE(loadIdentifiedDynamics(ros::NodeHandle("/ident_bad"), present, M, B));
  EXPECT_TRUE(present);
  EXPECT_EQ(capture().fatal(),
            std::vector<std::string>{
                "invalid identified model: /ident_bad/robot_model/identified/M_V is not "
                "positive definite"});
  capture().clear();

  // Present but incomplete: one message saying what it needs.
  ros::param::set("/ident_half/robot_model/identified/M_V",
                  std::vector<double>{5.0, 0.0, 0.0, 0.1});
  EXPECT_FALSE(loadIdentifiedDynamics(ros::NodeHandle("/ident_half"), present, M, B));
  ASSERT_EQ(capture().fatal().size(), 1u);
  EXPECT_EQ(capture().fatal()[0],
            "/ident_half/robot_model/identified needs M_V and B_V, each a list of 4 numbers "
            "(row-major)");
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "node_config_test");
  ros::NodeHandle nh;  // starts the node (the master is rostest's)
  ros::console::register_appender(&capture());
  const int result = RUN_ALL_TESTS();
  ros::console::deregister_appender(&capture());
  return result;
}
