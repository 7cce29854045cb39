// The nodes' setting checks outside the core structs' own validate() (node_config.h), without
// a master: base_controller's measured-velocity window, realtime priority and supply voltage,
// odometry's frame ids. One message per invalid setting, in parameter_check.h's format with
// the key the user edits; none for a valid one.
#include <gtest/gtest.h>

#include <limits>

#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST(BaseControllerSettings, MeasuredVelocityWindowAndSamples) {
  BaseControllerSettings c;
  EXPECT_TRUE(c.validateMeasured("/base_controller/").empty());  // the defaults
  c.measured.window = 0.0;
  c.measured.min_samples = 1;
  const auto errors = c.validateMeasured("/base_controller/");
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].rfind("/base_controller/measured_velocity_window = 0 must be", 0), 0u)
      << errors[0];
  // 2..kCapacity (128): the ring holds at most that many.
  EXPECT_EQ(errors[1], "/base_controller/measured_velocity_min_samples = 1 must be in 2..128");
  c.measured.window = 0.02;
  c.measured.min_samples = 129;
  ASSERT_EQ(c.validateMeasured("/").size(), 1u);
  c.measured.min_samples = 128;
  EXPECT_TRUE(c.validateMeasured("/").empty());
}

TEST(BaseControllerSettings, RealtimePriority) {
  BaseControllerSettings c;
  EXPECT_TRUE(c.validateRealtimePriority("/ns/base_controller/", 99).empty());  // 0: off
  c.realtime_priority = 99;
  EXPECT_TRUE(c.validateRealtimePriority("/ns/base_controller/", 99).empty());
  // The rostest startup_bad_realtime_priority looks for this text.
  c.realtime_priority = 150;
  const auto errors = c.validateRealtimePriority("/bad_priority/base_controller/", 99);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "/bad_priority/base_controller/realtime_priority = 150 must be in 0..99");
  c.realtime_priority = -1;
  EXPECT_EQ(c.validateRealtimePriority("/", 99).size(), 1u);
}

TEST(BaseControllerSettings, SupplyVoltageFitsTheProtocol) {
  BaseControllerSettings c;
  c.robot.supply_voltage = protocol::kMaxCommandVoltage;  // 32.767 V: the largest allowed
  EXPECT_TRUE(c.validateSupplyVoltage("/robot_model/").empty());
  c.robot.supply_voltage = 48.0;
  const auto errors = c.validateSupplyVoltage("/robot_model/");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("/robot_model/supply_voltage = 48 must be <= 32.767", 0), 0u)
      << errors[0];
  EXPECT_NE(errors[0].find("the CAN protocol's largest command voltage"), std::string::npos);
  // Not finite: loadRobotModel's message, not a second one here.
  c.robot.supply_voltage = kNaN;
  EXPECT_TRUE(c.validateSupplyVoltage("/robot_model/").empty());
}

TEST(BaseControllerSettings, ControlModelTakesTheDriveGeometry) {
  BaseControllerSettings c;
  c.robot.mass = 12.0;
  c.drive.geometry.r_D = 0.071;
  c.drive.geometry.b = 0.42;
  const RobotParameters m = c.controlModel();
  EXPECT_EQ(m.mass, 12.0);
  EXPECT_EQ(m.geometry.r_D, 0.071);
  EXPECT_EQ(m.geometry.b, 0.42);
}

TEST(OdometrySettings, FrameIds) {
  OdometrySettings c;
  EXPECT_TRUE(c.validateFrames("/odometry/").empty());  // odom, base_footprint
  c.base_frame = "odom";
  auto errors = c.validateFrames("/odometry/");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0],
            "/odometry/base_frame_id = 'odom' must be other than /odometry/odom_frame_id");
  // Empty ones: one message each, and no "other than" on top.
  c.odom_frame = "";
  c.base_frame = "";
  errors = c.validateFrames("/odometry/");
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0], "/odometry/odom_frame_id = '' must be a frame id");
  EXPECT_EQ(errors[1], "/odometry/base_frame_id = '' must be a frame id");
}
