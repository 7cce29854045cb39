// Rostest: with cmd_vel_timeout = 0 the last command holds when cmd_vel falls silent (the
// timeout is disabled explicitly, never by accident), and frame ids configured with a leading
// '/' are published without it.
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cmath>
#include <mutex>

#include "../support/guest_timeout.h"
#include "rostest_helpers.h"

using diff_drive_can::test::waitFor;

namespace {
using diff_drive_can::test::kGuestTimeout;
}

TEST(TimeoutDisabled, LastCommandHoldsWhenCmdVelFallsSilent) {
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::mutex mutex;
  nav_msgs::Odometry odom, truth;
  ros::Subscriber odom_sub =
      nh.subscribe<nav_msgs::Odometry>("odom", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> l(mutex);
        odom = *m;
      });
  ros::Subscriber truth_sub = nh.subscribe<nav_msgs::Odometry>(
      "ground_truth", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> l(mutex);
        truth = *m;
      });
  auto get = [&](nav_msgs::Odometry& o) {
    std::lock_guard<std::mutex> l(mutex);
    return o;
  };
  ros::Publisher cmd = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10, true);  // latched
  ASSERT_TRUE(
      waitFor([&] { return !get(odom).header.frame_id.empty() && cmd.getNumSubscribers() > 0; },
              kGuestTimeout));
  EXPECT_EQ(get(odom).header.frame_id, "odom");
  EXPECT_EQ(get(odom).child_frame_id, "base_footprint");

  geometry_msgs::Twist t;
  t.linear.x = 0.2;
  cmd.publish(t);  // one message, then silence
  ASSERT_TRUE(waitFor([&] { return get(truth).twist.twist.linear.x > 0.19; }, kGuestTimeout));
  // 2 s of silence is four times the default timeout: the robot still drives at 0.2 m/s.
  const ros::WallTime silent = ros::WallTime::now();
  ASSERT_FALSE(waitFor([&] { return get(truth).twist.twist.linear.x < 0.15; }, 2.0))
      << "stopped after " << (ros::WallTime::now() - silent).toSec() << " s of silence";
  t.linear.x = 0.0;
  cmd.publish(t);
  EXPECT_TRUE(
      waitFor([&] { return std::abs(get(truth).twist.twist.linear.x) < 1e-3; }, kGuestTimeout));
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "timeout_disabled_test");
  return RUN_ALL_TESTS();
}
