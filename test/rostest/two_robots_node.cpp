// Rostest: two namespaced robots on vcan0 and vcan1 under one roscore do not interfere.
// Commanding robot1 moves robot1 only (and vice versa); each odometry follows its own ground
// truth and carries its own frame ids.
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
constexpr double kStillTol = 1e-4;  // [m] a robot that was not commanded does not move
constexpr double kOdomTol = 0.01;   // [m] odometry vs its own ground truth

struct Robot {
  std::string ns;
  std::mutex mutex;
  nav_msgs::Odometry odom, truth;
  ros::Subscriber odom_sub, truth_sub;
  ros::Publisher cmd;
  void start(ros::NodeHandle& nh) {
    odom_sub = nh.subscribe<nav_msgs::Odometry>(ns + "/odom", 10,
                                                [this](const nav_msgs::Odometry::ConstPtr& m) {
                                                  std::lock_guard<std::mutex> l(mutex);
                                                  odom = *m;
                                                });
    truth_sub = nh.subscribe<nav_msgs::Odometry>(ns + "/ground_truth", 10,
                                                 [this](const nav_msgs::Odometry::ConstPtr& m) {
                                                   std::lock_guard<std::mutex> l(mutex);
                                                   truth = *m;
                                                 });
    cmd = nh.advertise<geometry_msgs::Twist>(ns + "/cmd_vel", 10);
  }
  nav_msgs::Odometry getOdom() {
    std::lock_guard<std::mutex> l(mutex);
    return odom;
  }
  nav_msgs::Odometry getTruth() {
    std::lock_guard<std::mutex> l(mutex);
    return truth;
  }
  void drive(double v, double w, double seconds) {
    ros::WallRate rate(50);
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
    while (ros::ok() && ros::WallTime::now() < end) {
      geometry_msgs::Twist t;
      t.linear.x = v;
      t.angular.z = w;
      cmd.publish(t);
      rate.sleep();
    }
  }
  double yaw(const nav_msgs::Odometry& o) {
    return 2 * std::atan2(o.pose.pose.orientation.z, o.pose.pose.orientation.w);
  }
};

}  // namespace

TEST(TwoRobots, CommandingOneRobotNeverMovesTheOther) {
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  Robot r1, r2;
  r1.ns = "robot1";
  r2.ns = "robot2";
  r1.start(nh);
  r2.start(nh);
  ASSERT_TRUE(waitFor(
      [&] {
        return !r1.getOdom().header.frame_id.empty() && !r2.getOdom().header.frame_id.empty() &&
               !r1.getTruth().header.frame_id.empty() && !r2.getTruth().header.frame_id.empty();
      },
      kGuestTimeout));
  EXPECT_EQ(r1.getOdom().header.frame_id, "robot1/odom");
  EXPECT_EQ(r1.getOdom().child_frame_id, "robot1/base_footprint");
  EXPECT_EQ(r2.getOdom().header.frame_id, "robot2/odom");

  for (Robot* moving : {&r1, &r2}) {
    Robot* still = moving == &r1 ? &r2 : &r1;
    const auto still0 = still->getTruth();
    const auto move0 = moving->getTruth();
    const auto odom0 = moving->getOdom();
    moving->drive(0.3, moving == &r1 ? 0.0 : 0.6, 3.0);
    moving->drive(0.0, 0.0, 1.5);  // stop and settle
    const auto still1 = still->getTruth();
    const auto move1 = moving->getTruth();
    const auto odom1 = moving->getOdom();
    EXPECT_NEAR(still1.pose.pose.position.x, still0.pose.pose.position.x, kStillTol) << still->ns;
    EXPECT_NEAR(still1.pose.pose.position.y, still0.pose.pose.position.y, kStillTol) << still->ns;
    const double moved = std::hypot(move1.pose.pose.position.x - move0.pose.pose.position.x,
                                    move1.pose.pose.position.y - move0.pose.pose.position.y);
    EXPECT_GT(moved, 0.3) << moving->ns << " did not move";
    // Both start at the same pose (origin, heading 0) and neither was reset: odometry and
    // ground truth displacements agree.
    const double odom_moved = std::hypot(odom1.pose.pose.position.x - odom0.pose.pose.position.x,
                                         odom1.pose.pose.position.y - odom0.pose.pose.position.y);
    EXPECT_NEAR(odom_moved, moved, kOdomTol) << moving->ns;
    EXPECT_NEAR(std::remainder(moving->yaw(odom1) - moving->yaw(odom0) -
                                   (moving->yaw(move1) - moving->yaw(move0)),
                               2 * M_PI),
                0.0, 1.0 * M_PI / 180)
        << moving->ns;
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "two_robots_test");
  return RUN_ALL_TESTS();
}
