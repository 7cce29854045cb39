// Rostest on vcan: can_driver and motor_sim on one bus. A constant voltage command on
// `wheel_voltages` drives the wheel speeds reported on `wheel_states` to the analytic steady
// state W = ᵂT_V·B_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W·E within 2 %; the bus carries the documented frames at the
// documented rates; when the commands stop the simulated controllers brake after their
// watchdog time.
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "../support/guest_timeout.h"
#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/ros/node_config.h"
#include "rostest_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::waitFor;

namespace {

constexpr double kSteadyStateTol =
    0.02;  // relative: the package's steady-state accuracy target (README)
using diff_drive_can::test::kGuestTimeout;
constexpr double kCommandRate = 100.0;  // [Hz] WheelVoltages published by the test

struct Recorder {
  std::mutex mutex;
  std::vector<WheelStates> states;
  void add(const WheelStates& s) {
    std::lock_guard<std::mutex> lock(mutex);
    states.push_back(s);
  }
  std::vector<WheelStates> copy() {
    std::lock_guard<std::mutex> lock(mutex);
    return states;
  }
};

class CanBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(loadRobotModel(nh_, robot_));
    ASSERT_TRUE(loadCanLink(nh_, link_, counts_per_rev_));
    ros::NodeHandle("motor_sim").param("watchdog_timeout", watchdog_timeout_, 0.05);
    states_sub_ = nh_.subscribe<WheelStates>(
        "wheel_states", 100, [this](const WheelStates::ConstPtr& m) { recorder_.add(*m); });
    voltages_pub_ = nh_.advertise<WheelVoltages>("wheel_voltages", 10);
    spinner_.start();
    ASSERT_TRUE(waitFor([&] { return !recorder_.copy().empty(); }, kGuestTimeout))
        << "no wheel_states from can_driver (is motor_sim sending feedback on "
        << link_.interface << "?)";
  }
  void TearDown() override { stopCommands(); }

  void startCommands(double e_right, double e_left) {
    publishing_ = true;
    publisher_ = std::thread([=] {
      ros::WallRate rate(kCommandRate);
      while (publishing_ && ros::ok()) {
        WheelVoltages v;
        v.header.stamp = ros::Time::now();
        v.right = e_right;
        v.left = e_left;
        v.enable = true;
        voltages_pub_.publish(v);
        last_command_wall_ = ros::WallTime::now().toSec();
        rate.sleep();
      }
    });
  }
  void stopCommands() {
    publishing_ = false;
    if (publisher_.joinable()) publisher_.join();
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  RobotParameters robot_;
  MotorDriverConfig link_;
  double counts_per_rev_ = 0, watchdog_timeout_ = 0.05;
  Recorder recorder_;
  ros::Subscriber states_sub_;
  ros::Publisher voltages_pub_;
  std::thread publisher_;
  std::atomic<bool> publishing_{false};
  std::atomic<double> last_command_wall_{0.0};
};

}  // namespace

TEST_F(CanBusTest, ConstantVoltageReachesTheAnalyticSteadyStateAndStopsOnWatchdog) {
  const Eigen::Vector2d E(6.0, 4.0);
  const Eigen::Vector2d W_ss = wheelFromBody(robot_.geometry, steadyStateTwist(robot_, E));
  startCommands(E(0), E(1));

  // Settle: the slowest time constant of the default robot is M11/B11 ≈ 0.12 s; wait 2 s of
  // sample time (kernel stamps), then average over 1 s of samples: total displacement over
  // total elapsed stamp time, so the stamp jitter of single samples does not matter.
  auto stamp_span = [&] {
    const auto s = recorder_.copy();
    return s.empty() ? 0.0 : (s.back().header.stamp - s.front().header.stamp).toSec();
  };
  const size_t first = recorder_.copy().size();
  ASSERT_TRUE(waitFor([&] { return stamp_span() > 3.5; }, kGuestTimeout + 3.5));
  const auto s = recorder_.copy();
  size_t i0 = first;
  while (i0 < s.size() && (s[i0].header.stamp - s[first].header.stamp).toSec() < 2.0) ++i0;
  size_t i1 = i0;
  while (i1 + 1 < s.size() && (s[i1].header.stamp - s[i0].header.stamp).toSec() < 1.0) ++i1;
  ASSERT_LT(i0, i1);
  int watchdog_samples = 0;
  for (size_t i = i0; i <= i1; ++i) {
    watchdog_samples += (s[i].right.status | s[i].left.status) & protocol::kStatusWatchdog ? 1 : 0;
  }
  EXPECT_EQ(watchdog_samples, 0) << "the command stream starved the controllers' watchdog";
  const WheelStates &a = s[i0], &b = s[i1];
  const double W_right =
      (b.right.position - a.right.position) / (b.right.stamp - a.right.stamp).toSec();
  const double W_left = (b.left.position - a.left.position) / (b.left.stamp - a.left.stamp).toSec();
  EXPECT_NEAR(W_right, W_ss(0), kSteadyStateTol * std::abs(W_ss(0)));
  EXPECT_NEAR(W_left, W_ss(1), kSteadyStateTol * std::abs(W_ss(1)));
  EXPECT_TRUE(b.right.online && b.left.online);
  EXPECT_TRUE(b.right.status & protocol::kStatusEnabled);
  EXPECT_FALSE(b.right.status & protocol::kStatusWatchdog);

  // Stop the command stream: the controllers must report their watchdog and brake. The brake
  // may not come earlier than the watchdog time after the last command.
  stopCommands();
  const double stop_wall = last_command_wall_;
  ASSERT_TRUE(waitFor(
      [&] {
        const auto v = recorder_.copy();
        return (v.back().right.status & protocol::kStatusWatchdog) &&
               (v.back().left.status & protocol::kStatusWatchdog);
      },
      kGuestTimeout));
  const double braked_after = ros::WallTime::now().toSec() - stop_wall;
  EXPECT_GE(braked_after, watchdog_timeout_);
  // Braking (E = 0) stops the wheels: speeds decay to ~0 within 12 time constants.
  ASSERT_TRUE(waitFor(
      [&] {
        const auto v = recorder_.copy();
        return std::abs(v.back().right.velocity) < 0.05 && std::abs(v.back().left.velocity) < 0.05;
      },
      kGuestTimeout));
}

TEST_F(CanBusTest, FramesOnTheBusHaveTheDocumentedIdsAndRates) {
  startCommands(3.0, 3.0);
  // A sniffer socket of our own on the same bus, no filter: every data frame.
  SocketCan sniffer;
  SocketCanConfig cfg;
  cfg.interface = link_.interface;
  cfg.error_mask = 0;
  ASSERT_TRUE(sniffer.open(cfg)) << sniffer.status().message;
  std::map<uint32_t, std::vector<int64_t>> stamps;
  std::map<uint32_t, uint8_t> dlc;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(3.0);
  while (ros::WallTime::now() < end) {
    CanFrame f;
    int64_t t = 0;
    const ReceiveResult r = sniffer.receive(f, t);
    if (r == ReceiveResult::frame) {
      stamps[f.id].push_back(t);
      dlc[f.id] = f.dlc;
    } else {
      ros::WallDuration(0.0005).sleep();
    }
  }
  auto rate = [&](uint32_t id) {
    const auto& v = stamps[id];
    return v.size() < 2 ? 0.0 : (v.size() - 1) / (1e-9 * (v.back() - v.front()));
  };
  const int nodes[2] = {link_.right_node_id, link_.left_node_id};
  double feedback_rate = 200.0, heartbeat_rate = 10.0;
  ros::NodeHandle("motor_sim").param("feedback_rate", feedback_rate, feedback_rate);
  ros::NodeHandle("motor_sim").param("heartbeat_rate", heartbeat_rate, heartbeat_rate);
  for (int n : nodes) {
    const uint32_t cmd = protocol::kCommandBaseId + n, fb = protocol::kFeedbackBaseId + n,
                   hb = protocol::kHeartbeatBaseId + n;
    EXPECT_EQ(dlc[cmd], protocol::kCommandDlc);
    EXPECT_EQ(dlc[fb], protocol::kFeedbackDlc);
    EXPECT_EQ(dlc[hb], protocol::kHeartbeatDlc);
    // Rates are averages over 3 s; 10 % covers UML's scheduling, not the design.
    EXPECT_NEAR(rate(fb), feedback_rate, 0.1 * feedback_rate) << std::hex << fb;
    EXPECT_NEAR(rate(hb), heartbeat_rate, 0.1 * heartbeat_rate) << std::hex << hb;
    EXPECT_NEAR(rate(cmd), kCommandRate, 0.1 * kCommandRate)
        << std::hex << cmd;  // one per WheelVoltages
  }
  for (const auto& kv : stamps) {
    protocol::FrameType type;
    uint8_t node = 0;
    EXPECT_EQ(protocol::parseFrameId(kv.first, type, node), protocol::CodecStatus::ok)
        << "undocumented identifier 0x" << std::hex << kv.first;
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "can_bus_test");
  return RUN_ALL_TESTS();
}
