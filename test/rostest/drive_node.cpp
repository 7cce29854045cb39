// Rostest on vcan, the closed loop: cmd_vel → base_controller → vcan → motor_sim → vcan →
// base_controller → wheel_states → odometry, against motor_sim's ground truth. One scenario per
// test case; each drive_*.test runs one of them (--gtest_filter) on its own simulation
// (drive_sim.launch), starting from rest.
#include <diff_drive_can/BaseControllerConfig.h>
#include <diff_drive_can/ControllerState.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <std_srvs/Empty.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "../support/guest_timeout.h"
#include "rostest_helpers.h"

using diff_drive_can::test::Latest;
using diff_drive_can::test::Pose2;
using diff_drive_can::test::poseOf;
using diff_drive_can::test::relative;
using diff_drive_can::test::waitFor;

namespace {

using diff_drive_can::test::kGuestTimeout;
constexpr double kTwistTol = 0.02;      // relative, steady-state twist: the accuracy target
constexpr double kSquarePosTol = 0.01;  // [m] odometry vs ground truth after the 1 m square
constexpr double kSquareYawTol = 1.0 * M_PI / 180.0;  // [rad]

class DriveTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {}
  void SetUp() override {
    odom_sub_ = nh_.subscribe<nav_msgs::Odometry>(
        "odom", 100, [this](const nav_msgs::Odometry::ConstPtr& m) { odom_.set(*m); });
    truth_sub_ = nh_.subscribe<nav_msgs::Odometry>(
        "ground_truth", 100, [this](const nav_msgs::Odometry::ConstPtr& m) { truth_.set(*m); });
    state_sub_ = nh_.subscribe<diff_drive_can::ControllerState>(
        "controller_state", 100,
        [this](const diff_drive_can::ControllerState::ConstPtr& m) { state_.set(*m); });
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    spinner_.start();
    startPublisher();
    ASSERT_TRUE(
        waitFor([&] { return odom_.n() > 0 && truth_.n() > 0 && state_.n() > 0; }, kGuestTimeout))
        << "odom " << odom_.n() << ", ground_truth " << truth_.n() << ", controller_state "
        << state_.n();
    ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout))
        << "controllers never online";
    stopAndWait();
  }
  void TearDown() override {
    running_ = false;
    if (publisher_.joinable()) publisher_.join();
  }

  /// Sets the (v, ω) the publisher thread sends at 50 Hz; `on` = false: publish nothing.
  void command(double v, double w, bool on = true) {
    v_ = v;
    w_ = w;
    publishing_ = on;
  }
  void startPublisher() {
    running_ = true;
    publisher_ = std::thread([this] {
      ros::WallRate rate(50);
      while (running_ && ros::ok()) {
        if (publishing_) {
          geometry_msgs::Twist t;
          t.linear.x = v_;
          t.angular.z = w_;
          cmd_pub_.publish(t);
        }
        rate.sleep();
      }
    });
  }
  /// Commands (0, 0) and waits until the robot is at rest: ground truth's twist below
  /// kRestSpeed in every sample for kRestSpan of its stamps. One sample below it is not rest:
  /// the PI's overshoot on stopping crosses zero speed on its way back.
  void stopAndWait() {
    constexpr double kRestSpeed = 1e-3;  // [m/s], [rad/s]
    constexpr double kRestSpan = 0.5;    // [s] of ground-truth stamps
    command(0, 0);
    ros::Time rest_since;
    uint64_t seen = truth_.n();
    ASSERT_TRUE(waitFor(
        [&] {
          if (truth_.n() == seen) return false;
          seen = truth_.n();
          const auto m = truth_.get();
          const auto& t = m.twist.twist;
          if (std::abs(t.linear.x) >= kRestSpeed || std::abs(t.angular.z) >= kRestSpeed) {
            rest_since = ros::Time();
            return false;
          }
          if (rest_since.isZero()) rest_since = m.header.stamp;
          return (m.header.stamp - rest_since).toSec() >= kRestSpan;
        },
        kGuestTimeout))
        << "robot does not come to rest";
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  Latest<nav_msgs::Odometry> odom_, truth_;
  Latest<diff_drive_can::ControllerState> state_;
  Latest<geometry_msgs::TransformStamped> tf_;
  ros::Subscriber odom_sub_, truth_sub_, state_sub_, tf_sub_;
  ros::Publisher cmd_pub_;
  std::thread publisher_;
  std::atomic<bool> running_{false}, publishing_{false};
  std::atomic<double> v_{0.0}, w_{0.0};
};

}  // namespace

TEST_F(DriveTest, NanCommandKeepsTheRobotStoppedAndTheNodeAlive) {
  const Pose2 before = poseOf(truth_.get());
  command(std::nan(""), 0.5);
  const uint64_t n0 = state_.n();
  ASSERT_TRUE(waitFor([&] { return state_.n() > n0 + 100; }, kGuestTimeout));  // ≥ 1 s of periods
  command(0.1, std::numeric_limits<double>::infinity());
  const uint64_t n1 = state_.n();
  ASSERT_TRUE(waitFor([&] { return state_.n() > n1 + 100; }, kGuestTimeout));
  const Pose2 after = poseOf(truth_.get());
  EXPECT_NEAR(std::hypot(after.x - before.x, after.y - before.y), 0.0, 1e-4);
  EXPECT_NEAR(after.th - before.th, 0.0, 1e-4);
  EXPECT_EQ(state_.get().linear_ref, 0.0);
  EXPECT_EQ(state_.get().angular_ref, 0.0);
  // The node still obeys a valid command afterwards.
  command(0.2, 0.0);
  EXPECT_TRUE(waitFor([&] { return truth_.get().twist.twist.linear.x > 0.1; }, kGuestTimeout));
  stopAndWait();
}

TEST_F(DriveTest, WheelSetpointsAreT_WVTimesVForTheUrdfGeometry) {
  // urdf/diff_drive_can.urdf: wheels at y = ∓0.15 m → b = 0.30 m, r_D = r_E = 0.05 m.
  // v = 0.3 m/s, ω = 0.5 rad/s: ω_D = (v + ω·b/2)/r_D = (0.3 + 0.075)/0.05 = 7.5 rad/s,
  //                              ω_E = (v − ω·b/2)/r_E = (0.3 − 0.075)/0.05 = 4.5 rad/s.
  command(0.3, 0.5);
  ASSERT_TRUE(waitFor(
      [&] {
        const auto s = state_.get();
        return s.linear_ref == 0.3 && s.angular_ref == 0.5;
      },
      kGuestTimeout));
  const auto s = state_.get();
  EXPECT_NEAR(s.right_speed_ref, 7.5, 1e-9);
  EXPECT_NEAR(s.left_speed_ref, 4.5, 1e-9);
  stopAndWait();
}

TEST_F(DriveTest, ConstantTwistReachesSteadyStateAndOdometryMatches) {
  const double v = 0.4, w = -0.8;
  command(v, w);
  // Limited ramp: 0.4/0.8 = 0.5 s (linear), 0.8/3.0 s (angular); then 12 time constants
  // of the PI loop. Condition: the ground truth within the tolerance, then odometry too.
  ASSERT_TRUE(waitFor(
      [&] {
        const auto t = truth_.get().twist.twist;
        return std::abs(t.linear.x - v) < kTwistTol * v / 4 &&
               std::abs(t.angular.z - w) < kTwistTol * std::abs(w) / 4;
      },
      kGuestTimeout))
      << truth_.get().twist.twist.linear.x << " " << truth_.get().twist.twist.angular.z;
  // Mean odometry twist over 1 s of encoder samples against the mean true twist.
  odom_.record(true);
  truth_.record(true);
  const uint64_t n = odom_.n();
  ASSERT_TRUE(waitFor([&] { return odom_.n() > n + 100; }, kGuestTimeout));  // ≈ 1 s at 100 Hz
  double v_odom = 0, w_odom = 0, v_truth = 0, w_truth = 0;
  const auto od = odom_.recorded(), tr = truth_.recorded();
  for (const auto& o : od) {
    v_odom += o.twist.twist.linear.x / od.size();
    w_odom += o.twist.twist.angular.z / od.size();
  }
  for (const auto& t : tr) {
    v_truth += t.twist.twist.linear.x / tr.size();
    w_truth += t.twist.twist.angular.z / tr.size();
  }
  // The steady state was reached (the wait above); over the same second the odometry's
  // twist matches the true twist within 2 % of the command. (Inside user-mode-linux a stall
  // of the whole guest can slow the robot itself for a moment; odometry must follow it.)
  EXPECT_NEAR(v_odom, v_truth, kTwistTol * v);
  EXPECT_NEAR(w_odom, w_truth, kTwistTol * std::abs(w));
  // And the robot itself holds the command: its true twist, averaged over that second of
  // steady state, within 2 % (the measured wheel speeds the loop closes on are unbiased under
  // irregular feedback: drive_constant_twist.test has motor_sim send with jitter).
  EXPECT_NEAR(v_truth, v, kTwistTol * v) << "the robot does not hold the commanded speed";
  EXPECT_NEAR(w_truth, w, kTwistTol * std::abs(w)) << "the robot does not hold the turn rate";
  std::fprintf(stderr,
               "drive_node: over 1 s: truth (%.4f, %.4f), odometry (%.4f, %.4f), "
               "command (%.4f, %.4f)\n",
               v_truth, w_truth, v_odom, w_odom, v, w);
  truth_.record(false);
  odom_.record(false);
  stopAndWait();
}

/// The limiter's bound on cmd_vel_out, in integrated form: the largest
/// sign·(v_j − v_i) − a·(t_j − t_i) − a·dt over every pair of periods i < j (≤ 0 when the limited
/// command never changed faster than a [m/s²] in the direction `sign`). The stamps are the
/// periods' starts; the limiter steps by the nominal period dt, and a period that starts late
/// (by less than dt, or the schedule restarts) makes the next one start early by as much, hence
/// the one a·dt. Messages the publisher's queue dropped do not matter: every pair is checked.
double worstSlopeExcess(const std::vector<geometry_msgs::TwistStamped>& ref, double a, double dt,
                        double sign) {
  double worst = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < ref.size(); ++i) {
    for (size_t j = i + 1; j < ref.size(); ++j) {
      const double changed = sign * (ref[j].twist.linear.x - ref[i].twist.linear.x);
      worst =
          std::max(worst, changed - a * ((ref[j].header.stamp - ref[i].header.stamp).toSec() + dt));
    }
  }
  return worst;
}

TEST_F(DriveTest, StepCommandNeverExceedsTheAccelerationLimit) {
  double a_max = 0, control_rate = 0;
  ASSERT_TRUE(ros::NodeHandle("base_controller").getParam("linear/x/max_acceleration", a_max));
  ASSERT_TRUE(ros::NodeHandle("base_controller").getParam("control_rate", control_rate));
  // The limit is the limiter's: the limited command on cmd_vel_out, stamped with the start of
  // its period. The true speed follows it through the PI, and inside a guest that stalls the
  // simulator and the controller for tens of ms its slope can briefly exceed a_max by any
  // amount; that is tracking, not limiting (drive_constant_twist and drive_square check it).
  std::mutex m;
  std::vector<geometry_msgs::TwistStamped> ref;
  const ros::Subscriber out_sub = nh_.subscribe<geometry_msgs::TwistStamped>(
      "cmd_vel_out", 1000,
      [&](const geometry_msgs::TwistStamped::ConstPtr& o) {
        std::lock_guard<std::mutex> l(m);
        ref.push_back(*o);
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ASSERT_TRUE(waitFor([&] { return out_sub.getNumPublishers() > 0; }, kGuestTimeout));
  truth_.record(true);
  command(0.5, 0.0);
  // Until the robot is at the command and the limited command has arrived at it (the ROS
  // messages can reach this test after the robot gets there).
  ASSERT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> l(m);
        return truth_.get().twist.twist.linear.x > 0.49 && !ref.empty() &&
               std::abs(ref.back().twist.linear.x - 0.5) < 1e-9;
      },
      kGuestTimeout))
      << "the limited command never reached the step's 0.5 m/s";
  const auto h = truth_.recorded();
  truth_.record(false);
  std::lock_guard<std::mutex> l(m);
  ASSERT_GT(ref.size(), 10u);
  constexpr double kRoundingTol = 1e-9;  // [m/s] the limiter's steps are exact up to rounding
  const double worst = worstSlopeExcess(ref, a_max, 1.0 / control_rate, +1.0);
  EXPECT_LE(worst, kRoundingTol) << "the limited command rose faster than a_max allows";
  // And the robot followed a limited step: its true speed took at least 0.35/a_max (minus
  // jitter) to go from 0.1 to 0.45 m/s.
  auto first_above = [&](double v) {
    for (const auto& o : h) {
      if (o.twist.twist.linear.x > v) return o.header.stamp;
    }
    return h.back().header.stamp;
  };
  EXPECT_GE((first_above(0.45) - first_above(0.1)).toSec(), 0.35 / a_max - 0.05);
  stopAndWait();
}

TEST_F(DriveTest, NoCmdVelForTheTimeoutStopsTheRobot) {
  double timeout = 0;
  ASSERT_TRUE(ros::NodeHandle("base_controller").getParam("cmd_vel_timeout", timeout));
  command(0.3, 0.0);
  ASSERT_TRUE(waitFor([&] { return truth_.get().twist.twist.linear.x > 0.29; }, kGuestTimeout));
  command(0, 0, false);  // silence, not a zero command
  const ros::WallTime silent = ros::WallTime::now();
  ASSERT_TRUE(waitFor([&] { return state_.get().cmd_vel_timed_out; }, kGuestTimeout));
  EXPECT_GE((ros::WallTime::now() - silent).toSec(), timeout - 0.05);
  ASSERT_TRUE(
      waitFor([&] { return std::abs(truth_.get().twist.twist.linear.x) < 1e-3; }, kGuestTimeout));
  // At standstill after the timeout the voltage is zero.
  ASSERT_TRUE(waitFor(
      [&] {
        const auto s = state_.get();
        return s.right_voltage == 0.0 && s.left_voltage == 0.0;
      },
      kGuestTimeout));
}

TEST_F(DriveTest, OdometryTfCarriesTheOdometryStamp) {
  tf_sub_ = nh_.subscribe<tf2_msgs::TFMessage>(
      "/tf", 100, [this](const tf2_msgs::TFMessage::ConstPtr& m) {
        for (const auto& t : m->transforms) {
          if (t.header.frame_id == "odom" && t.child_frame_id == "base_footprint") tf_.set(t);
        }
      });
  command(0.2, 0.3);
  ASSERT_TRUE(waitFor([&] { return tf_.n() > 50; }, kGuestTimeout));
  // Every odom message has a tf with the same stamp and pose, never two tf with one stamp.
  tf_.record(true);
  odom_.record(true);
  const uint64_t n = tf_.n();
  ASSERT_TRUE(waitFor([&] { return tf_.n() > n + 50; }, kGuestTimeout));
  const auto tfs = tf_.recorded();
  const auto odoms = odom_.recorded();
  tf_.record(false);
  odom_.record(false);
  for (size_t i = 1; i < tfs.size(); ++i) EXPECT_LT(tfs[i - 1].header.stamp, tfs[i].header.stamp);
  ASSERT_GE(odoms.size(), 10u);
  int inside = 0, matched = 0;
  for (const auto& t : tfs) {
    if (t.header.stamp < odoms.front().header.stamp || t.header.stamp > odoms.back().header.stamp)
      continue;
    ++inside;  // recorded while odom was recorded too: its odom message must be there
    for (const auto& o : odoms) {
      if (o.header.stamp == t.header.stamp) {
        EXPECT_DOUBLE_EQ(o.pose.pose.position.x, t.transform.translation.x);
        ++matched;
      }
    }
  }
  EXPECT_GT(inside, 10);
  EXPECT_EQ(matched, inside);
  EXPECT_EQ(odoms.back().header.frame_id, "odom");
  EXPECT_EQ(odoms.back().child_frame_id, "base_footprint");
  stopAndWait();
}

TEST_F(DriveTest, OneMetreSquareOdometryMatchesGroundTruth) {
  const Pose2 odom0 = poseOf(odom_.get()), truth0 = poseOf(truth_.get());
  for (int side = 0; side < 4; ++side) {
    // Straight 1 m by odometry, slowing down near the end.
    const Pose2 start = poseOf(odom_.get());
    ASSERT_TRUE(waitFor(
        [&] {
          const Pose2 p = relative(start, poseOf(odom_.get()));
          const double left = 1.0 - p.x;
          if (left <= 0.0005) return true;
          command(std::clamp(1.5 * left, 0.02, 0.4), -2.0 * p.y - 1.0 * p.th);
          return false;
        },
        kGuestTimeout));
    stopAndWait();
    const Pose2 corner = poseOf(odom_.get());
    const Pose2 truth_corner = relative(truth0, poseOf(truth_.get()));
    std::printf("square side %d: odometry (%.4f %.4f %.4f), ground truth (%.4f %.4f %.4f)\n", side,
                relative(odom0, corner).x, relative(odom0, corner).y, relative(odom0, corner).th,
                truth_corner.x, truth_corner.y, truth_corner.th);
    ASSERT_TRUE(waitFor(
        [&] {
          const double left = M_PI / 2 - relative(corner, poseOf(odom_.get())).th;
          if (left <= 0.001) return true;
          command(0, std::clamp(2.0 * left, 0.05, 1.5));
          return false;
        },
        kGuestTimeout));
    stopAndWait();
  }
  // Both poses relative to where the square started: odometry must match the ground truth.
  const Pose2 od = relative(odom0, poseOf(odom_.get())),
              tr = relative(truth0, poseOf(truth_.get()));
  EXPECT_NEAR(od.x, tr.x, kSquarePosTol);
  EXPECT_NEAR(od.y, tr.y, kSquarePosTol);
  EXPECT_NEAR(std::remainder(od.th - tr.th, 2 * M_PI), 0.0, kSquareYawTol);
  // Whether the square closes (back near the start) is this test's own driving: it steers by
  // polling odometry, and a guest stall of this process at 0.4 m/s overshoots a corner by
  // decimetres (measured: 0.18 m with two guests sharing two CPUs). Recorded, not asserted:
  // what the package must do is the odometry above matching the ground truth.
  RecordProperty("square_closure_m", std::to_string(std::hypot(tr.x, tr.y)));
}

TEST_F(DriveTest, ResetOdometryZeroesThePose) {
  command(0.2, 0.0);
  ASSERT_TRUE(waitFor([&] { return std::abs(poseOf(odom_.get()).x) > 0.05; }, kGuestTimeout));
  stopAndWait();
  std_srvs::Empty srv;
  ASSERT_TRUE(ros::service::waitForService("reset_odometry", ros::Duration(kGuestTimeout)));
  ASSERT_TRUE(ros::service::call("reset_odometry", srv));
  const uint64_t n = odom_.n();
  ASSERT_TRUE(waitFor([&] { return odom_.n() > n + 5; }, kGuestTimeout));
  // The robot rests, but its encoders may still flip by a tick: one tick is
  // r/(2048·20/2π) = 0.05/6519 = 7.7e-6 m at a wheel, 2·7.7e-6/0.3 = 5.1e-5 rad of heading.
  constexpr double kTwoTicks = 2 * 7.7e-6, kTwoTicksHeading = 2 * 5.1e-5;
  const Pose2 p = poseOf(odom_.get());
  EXPECT_NEAR(p.x, 0.0, kTwoTicks);
  EXPECT_NEAR(p.y, 0.0, kTwoTicks);
  EXPECT_NEAR(p.th, 0.0, kTwoTicksHeading);
}

namespace {

/// base_controller's set_parameters (dynamic_reconfigure) with these doubles; false when the
/// call fails. `echoed`: the values the node answers with, those in effect from its next period.
bool reconfigure(const std::vector<std::pair<std::string, double>>& doubles,
                 diff_drive_can::BaseControllerConfig& echoed) {
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& d : doubles) {
    dynamic_reconfigure::DoubleParameter p;
    p.name = d.first;
    p.value = d.second;
    srv.request.config.doubles.push_back(p);
  }
  if (!ros::service::call("base_controller/set_parameters", srv)) return false;
  echoed = diff_drive_can::BaseControllerConfig::__getDefault__();
  return echoed.__fromMessage__(srv.response.config);
}

/// How many other nodes publish /rosout, from the master (getSystemState).
std::size_t rosoutPublishers() {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  if (!ros::master::execute("getSystemState", args, result, payload, true)) return 1;
  for (int i = 0; i < payload[0].size(); ++i) {
    if (static_cast<std::string>(payload[0][i][0]) != "/rosout") continue;
    std::size_t n = 0;
    for (int j = 0; j < payload[0][i][1].size(); ++j) {
      if (static_cast<std::string>(payload[0][i][1][j]) != ros::this_node::getName()) ++n;
    }
    return n;
  }
  return 1;
}

}  // namespace

TEST_F(DriveTest, ReconfiguredLimitAndGainFollowWithinTwoPeriodsAndInvalidSetsAreRefused) {
  // config/base_controller.yaml: |v| ≤ 0.6 m/s, |a| ≤ 0.8 m/s², kp 0.5, 100 Hz.
  const ros::NodeHandle pnh("base_controller");
  double rate = 0, a_max = 0;
  ASSERT_TRUE(pnh.getParam("control_rate", rate));
  ASSERT_TRUE(pnh.getParam("linear/x/max_acceleration", a_max));
  const double dt = 1.0 / rate;
  constexpr double v_cmd = 0.5, v_new = 0.3, kp_new = 1.0;  // [m/s], [m/s], [V·s/rad]
  // base_controller's log lines about reconfiguration, from /rosout (the subscription is
  // connected to every node that publishes there before the first reconfiguration, below).
  std::mutex log_mutex;
  std::vector<rosgraph_msgs::Log> log;
  const ros::Subscriber log_sub = nh_.subscribe<rosgraph_msgs::Log>(
      "/rosout", 1000, [&](const rosgraph_msgs::Log::ConstPtr& m) {
        if (m->name != "/base_controller" || m->msg.find("reconfigur") == std::string::npos) return;
        std::lock_guard<std::mutex> l(log_mutex);
        log.push_back(*m);
      });
  const auto logged = [&](const std::string& kind, const std::string& text) {
    std::lock_guard<std::mutex> l(log_mutex);
    std::vector<rosgraph_msgs::Log> found;
    for (const auto& m : log) {
      if (m.msg.find(kind) != std::string::npos && m.msg.find(text) != std::string::npos) {
        found.push_back(m);
      }
    }
    return found;
  };
  Latest<geometry_msgs::TwistStamped> out;
  const ros::Subscriber out_sub = nh_.subscribe<geometry_msgs::TwistStamped>(
      "cmd_vel_out", 1000, [&](const geometry_msgs::TwistStamped::ConstPtr& m) { out.set(*m); },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ASSERT_TRUE(
      ros::service::waitForService("base_controller/set_parameters", ros::Duration(kGuestTimeout)));
  ASSERT_TRUE(
      waitFor([&] { return log_sub.getNumPublishers() >= rosoutPublishers(); }, kGuestTimeout))
      << log_sub.getNumPublishers() << " of " << rosoutPublishers() << " /rosout publishers";
  diff_drive_can::BaseControllerConfig c;
  ASSERT_TRUE(reconfigure({}, c));  // an empty set: the values in effect, the start-up's
  EXPECT_EQ(c.linear_x_max_velocity, 0.6);
  EXPECT_EQ(c.linear_x_min_velocity, -0.6);
  EXPECT_TRUE(c.linear_x_has_velocity_limits);
  EXPECT_EQ(c.kp, 0.5);
  EXPECT_EQ(c.cmd_vel_timeout, 0.5);
  // cmd_vel_timeout off, live too: a guest stall that keeps this test's cmd_vel publisher from
  // the CPU for 0.5 s would otherwise stop the robot (drive_cmd_vel_timeout tests the timeout),
  // and the speed could not settle while the machine is loaded.
  ASSERT_TRUE(reconfigure({{"cmd_vel_timeout", 0.0}}, c));
  EXPECT_EQ(c.cmd_vel_timeout, 0.0);
  ASSERT_TRUE(
      waitFor([&] { return logged("reconfigured from", "cmd_vel_timeout = 0").size() == 1; },
              kGuestTimeout));

  // Driving at 0.5 m/s under the 0.6 m/s limit: the limited command is the command.
  command(v_cmd, 0.0);
  ASSERT_TRUE(waitFor([&] { return out.get().twist.linear.x == v_cmd; }, kGuestTimeout));
  ASSERT_TRUE(waitFor(
      [&] { return std::abs(truth_.get().twist.twist.linear.x - v_cmd) < kTwistTol * v_cmd; },
      kGuestTimeout));

  // The limit to 0.3 m/s and kp to 1: echoed as accepted, and logged once. The log's stamp
  // is when the node published the set to its loop (the answer reaches this test much later
  // in user-mode-linux, whose TCP hand-offs take tens to hundreds of ms).
  out.record(true);
  ASSERT_TRUE(reconfigure(
      {{"linear_x_max_velocity", v_new}, {"linear_x_min_velocity", -v_new}, {"kp", kp_new}}, c));
  EXPECT_EQ(c.linear_x_max_velocity, v_new);
  EXPECT_EQ(c.linear_x_min_velocity, -v_new);
  EXPECT_EQ(c.kp, kp_new);
  const std::string kAcceptedLine = "linear_x_max_velocity = 0.3, ";
  ASSERT_TRUE(waitFor([&] { return logged("reconfigured from", kAcceptedLine).size() == 1; },
                      kGuestTimeout));
  const ros::Time accepted = logged("reconfigured from", kAcceptedLine).front().header.stamp;
  // cmd_vel_out: the periods stamped after that. The stamp is a period's start and the loop
  // takes a new set just after it, so the first of them may show the old limit, the second
  // must show the new one: the reference leaves 0.5 m/s, falling at a_max·dt per period
  // (0.008 m/s at 100 Hz), never jumping to 0.3.
  ASSERT_TRUE(
      waitFor([&] { return std::abs(out.get().twist.linear.x - v_new) < 1e-9; }, kGuestTimeout));
  const auto recorded = out.recorded();
  out.record(false);
  std::vector<geometry_msgs::TwistStamped> after;
  for (const auto& m : recorded) {
    if (m.header.stamp > accepted) after.push_back(m);
  }
  ASSERT_GE(after.size(), 3u) << recorded.size() << " recorded, from "
                              << (recorded.empty() ? 0.0 : recorded.front().header.stamp.toSec())
                              << " to "
                              << (recorded.empty() ? 0.0 : recorded.back().header.stamp.toSec())
                              << ", answer at " << accepted.toSec();
  size_t first_changed = after.size();
  for (size_t i = 0; i < after.size() && first_changed == after.size(); ++i) {
    if (after[i].twist.linear.x < v_cmd - 0.5 * a_max * dt) first_changed = i;
  }
  // Measured, in the JUnit XML: the period (1 = the first stamped after the log) that follows.
  RecordProperty("cmd_vel_out_follows_in_period", static_cast<int>(first_changed + 1));
  EXPECT_LE(first_changed, 1u) << "the new limit took more than two periods";
  constexpr double kRoundingTol = 1e-9;  // [m/s] the limiter's steps are exact up to rounding
  EXPECT_LE(worstSlopeExcess(after, a_max, dt, -1.0), kRoundingTol)
      << "the reference fell faster than a_max allows (jumped to the new limit)";

  // The true speed settles at the new limit: every ground-truth sample within 2 % of 0.3 m/s
  // for 0.5 s of its stamps (a guest stall that starves the cmd_vel publisher past
  // cmd_vel_timeout slows the robot for a moment; it must settle again, within the deadline).
  const auto settlesAt = [&](double v, const char* name) {
    constexpr double kSettleSpan = 0.5;  // [s] of ground-truth stamps
    ros::Time since;
    uint64_t seen = truth_.n();
    double worst = 0;  // [m/s] largest |v_true − v| in the settled span
    const bool ok = waitFor(
        [&] {
          if (truth_.n() == seen) return false;
          seen = truth_.n();
          const auto m = truth_.get();
          const double e = std::abs(m.twist.twist.linear.x - v);
          if (e >= kTwistTol * v) {
            since = ros::Time();
            worst = 0;
            return false;
          }
          if (since.isZero()) since = m.header.stamp;
          worst = std::max(worst, e);
          return (m.header.stamp - since).toSec() >= kSettleSpan;
        },
        kGuestTimeout);
    RecordProperty(name, std::to_string(100.0 * worst / v));  // [%] the settled span's worst
    return ok;
  };
  EXPECT_TRUE(settlesAt(v_new, "settle_error_percent")) << truth_.get().twist.twist.linear.x;

  // Invalid sets change nothing, not even their valid part: min > max on linear/x (min_velocity
  // must be <= 0 while enabled) with a valid max of 0.1 m/s, then a NaN kp with 2.0 for ki.
  ASSERT_TRUE(reconfigure({{"linear_x_min_velocity", 0.5}, {"linear_x_max_velocity", 0.1}}, c));
  EXPECT_EQ(c.linear_x_max_velocity, v_new);
  EXPECT_EQ(c.linear_x_min_velocity, -v_new);
  ASSERT_TRUE(reconfigure({{"kp", std::nan("")}, {"ki", 2.0}}, c));
  EXPECT_EQ(c.kp, kp_new);
  EXPECT_EQ(c.ki, 5.0);
  // One WARN per refused set, naming the live keys; nothing logged as accepted.
  EXPECT_TRUE(waitFor(
      [&] {
        return logged("refused", "linear_x_min_velocity = 0.5 must be <= 0").size() == 1 &&
               logged("refused", "kp = nan must be finite").size() == 1;
      },
      kGuestTimeout));
  EXPECT_EQ(logged("reconfigured from", "").size(), 2u);  // the timeout and the limit only
  ASSERT_TRUE(reconfigure({}, c));  // and what the node serves afterwards is the same
  EXPECT_EQ(c.linear_x_max_velocity, v_new);
  EXPECT_EQ(c.kp, kp_new);
  // The loop still runs at the old values: the limited command stays 0.3 (not 0.1) for 50
  // periods and the robot keeps its speed.
  const uint64_t n = out.n();
  ASSERT_TRUE(waitFor([&] { return out.n() > n + 50; }, kGuestTimeout));
  EXPECT_NEAR(out.get().twist.linear.x, v_new, kRoundingTol);
  EXPECT_TRUE(settlesAt(v_new, "settle_error_percent_after_refusals"))
      << truth_.get().twist.twist.linear.x;
  stopAndWait();
}

int main(int argc, char** argv) {
  return diff_drive_can::test::runSelectedTests(argc, argv, "drive_test");
}
