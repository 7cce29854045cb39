// Rostest on vcan: the faults of doc/faults.md injected on the real bus while the simulated robot
// drives at 0.3 m/s (fault_sim.launch: sim.launch with the package's CAN timeouts), each
// asserting what a user sees: the pose against motor_sim's ground truth, no jump in /odom, the
// level and message in /diagnostics and the frames the base puts on the bus. One fault per
// test case; each fault_*.test runs one of them on its own simulation.
// Injection is real: a raw CAN socket of this test writes forged, replayed, malformed,
// foreign and error frames; `tc` drops one controller's frames at vcan0's egress (clsact +
// basic/canid + gact drop: the controller falls silent on the bus while it keeps running);
// `ip link` takes vcan0 down; `pkill` kills motor_sim, which roslaunch respawns.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <diff_drive_can/ControllerState.h>
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <nav_msgs/Odometry.h>
#include <net/if.h>
#include <poll.h>
#include <ros/ros.h>
#include <std_msgs/Float64.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../support/guest_timeout.h"
#include "../support/vcan_peer.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "rostest_helpers.h"

using diff_drive_can::CanFrame;
using diff_drive_can::test::DiagnosticsWatch;
using diff_drive_can::test::Latest;
using diff_drive_can::test::Pose2;
using diff_drive_can::test::poseOf;
using diff_drive_can::test::relative;
using diff_drive_can::test::waitFor;
namespace protocol = diff_drive_can::protocol;

namespace {

constexpr char kIface[] = "vcan0";
using diff_drive_can::test::kGuestTimeout;
constexpr double kSpeed = 0.3;  // [m/s] the drive speed of every scenario
/// [m] the largest difference between a step of /odom (consecutive messages) and the robot's
/// true motion between the same two stamps: a receive stamp that is late by a guest stall of
/// 30 ms puts 0.3 m/s · 0.03 s = 9 mm on one step. Before the plausibility checks, these faults
/// made jumps of 6.5 cm to 0.62 m. A step across a gap (the pose held, then the gap integrated
/// whole) is motion and matches the truth.
constexpr double kMaxOdomStep = 0.015;
constexpr uint8_t kRight = 1, kLeft = 2;  // node ids (config/can.yaml)

/// A raw CAN socket on vcan0: reads every frame on the bus (the base's commands, the
/// controllers' feedback) into a history, and writes any frame, error frames too.
class Bus {
 public:
  Bus() : peer_(kIface) {
    if (peer_.ok()) reader_ = std::thread([this] { read(); });
  }
  ~Bus() {
    running_ = false;
    if (reader_.joinable()) reader_.join();
  }
  bool ok() const { return peer_.ok(); }

  bool write(uint32_t can_id, const uint8_t* data, uint8_t len) {
    return peer_.write(can_id, data, len);
  }
  bool write(const CanFrame& f) { return peer_.write(f); }

  struct Seen {
    can_frame frame;
    ros::WallTime t;
  };
  /// The frames seen since the last clear() with this id.
  std::vector<can_frame> frames(uint32_t id) {
    std::lock_guard<std::mutex> l(mutex_);
    std::vector<can_frame> out;
    for (const Seen& s : seen_) {
      if (s.frame.can_id == id) out.push_back(s.frame);
    }
    return out;
  }
  /// When this test read each frame with this id since the last clear().
  std::vector<ros::WallTime> times(uint32_t id) {
    std::lock_guard<std::mutex> l(mutex_);
    std::vector<ros::WallTime> out;
    for (const Seen& s : seen_) {
      if (s.frame.can_id == id) out.push_back(s.t);
    }
    return out;
  }
  void clear() {
    std::lock_guard<std::mutex> l(mutex_);
    seen_.clear();
  }
  /// The latest frame with this id since the last clear(); false when none.
  bool latest(uint32_t id, can_frame& f) {
    std::lock_guard<std::mutex> l(mutex_);
    for (auto it = seen_.rbegin(); it != seen_.rend(); ++it) {
      if (it->frame.can_id == id) {
        f = it->frame;
        return true;
      }
    }
    return false;
  }

 private:
  void read() {
    while (running_) {
      pollfd p{peer_.fd(), POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      can_frame f{};
      if (::read(peer_.fd(), &f, sizeof f) != static_cast<ssize_t>(sizeof f)) continue;
      std::lock_guard<std::mutex> l(mutex_);
      if (seen_.size() < 200000) seen_.push_back({f, ros::WallTime::now()});
    }
  }
  diff_drive_can::test::VcanPeer peer_;
  std::atomic<bool> running_{true};
  std::thread reader_;
  std::mutex mutex_;
  std::vector<Seen> seen_;
};

CanFrame toFrame(const can_frame& f) {
  CanFrame c;
  c.id = f.can_id & CAN_SFF_MASK;
  c.dlc = f.len;
  std::memcpy(c.data.data(), f.data, f.len);
  return c;
}

/// Runs a shell command (the rostests run as root in the vcan guest); true on exit 0.
bool shell(const std::string& command) {
  const int rc = std::system((command + " >/dev/null 2>&1").c_str());
  if (rc != 0) std::fprintf(stderr, "fault_node: '%s' failed (%d)\n", command.c_str(), rc);
  return rc == 0;
}

/// A fault switched on by the `on` commands (run one after the other, each to its end) and off
/// by the `tool -batch` line `off`, timed on the bus. The batch process is started first and
/// waits for a line on a FIFO before it reads `off`, so switching off costs no process start
/// (seconds in user-mode-linux). The fault counts from the last frame with `watch_id` that this
/// test read before the frames stopped; `off` goes `seconds` after it. `measured`: the longest
/// gap between frames with `watch_id`, which the caller checks against `seconds`.
bool timedFault(Bus& bus, const std::string& tool, const std::vector<std::string>& on,
                const std::string& off, uint32_t watch_id, double seconds, double& measured) {
  const std::string fifo = "/tmp/fault_node_go." + std::to_string(::getpid());
  ::unlink(fifo.c_str());
  if (::mkfifo(fifo.c_str(), 0600) != 0) return false;
  std::atomic<bool> off_ok{false};
  std::thread batch([&] {
    off_ok = shell("bash -c \"(read -r go < " + fifo + "; echo '" + off + "') | " + tool +
                   " -batch -\"");
  });
  bus.clear();
  bool on_ok = true;
  for (const std::string& command : on) on_ok = on_ok && shell(command);
  // This test's reader thread may still hold frames sent before the fault took effect (a
  // stall of this process): the silence starts at the last one it reads, so wait until none
  // has come for kSettle before taking it.
  constexpr double kSettle = 0.1;  // [s] > 2 feedback periods at the slowest (50 Hz)
  if (on_ok) {
    waitFor(
        [&] {
          const auto t = bus.times(watch_id);
          return t.empty() || (ros::WallTime::now() - t.back()).toSec() >= kSettle;
        },
        kGuestTimeout);
  }
  const auto before = bus.times(watch_id);
  if (on_ok && !before.empty()) {
    const double left = seconds - (ros::WallTime::now() - before.back()).toSec();
    if (left > 0) ros::WallDuration(left).sleep();
  }
  { std::ofstream(fifo) << "go\n"; }  // opening for writing waits for the reader
  batch.join();
  ::unlink(fifo.c_str());
  // The silence ends with the first frame after the fault is undone (on a fast guest it may
  // not have come yet when the tool returns).
  const ros::WallTime undone = ros::WallTime::now();
  waitFor(
      [&] {
        const auto t = bus.times(watch_id);
        return !t.empty() && t.back() > undone;
      },
      kGuestTimeout);
  const auto t = bus.times(watch_id);
  measured = 0.0;
  for (size_t i = 1; i < t.size(); ++i) measured = std::max(measured, (t[i] - t[i - 1]).toSec());
  return on_ok && off_ok && !before.empty();
}

/// One controller falls silent on the bus for `seconds`: its feedback and heartbeat frames are
/// dropped at vcan0's egress (clsact, basic match canid, action drop), while the controller
/// itself keeps running and hearing the commands. `measured`: the silence seen on the bus.
bool silenceController(Bus& bus, uint8_t node, double seconds, double& measured) {
  char filter[192];
  std::snprintf(filter, sizeof filter,
                "tc filter add dev %s egress protocol all basic match 'canid(sff 0x%X sff 0x%X)' "
                "action drop",
                kIface, protocol::frameId(protocol::FrameType::feedback, node),
                protocol::frameId(protocol::FrameType::heartbeat, node));
  return timedFault(bus, "tc", {std::string("tc qdisc add dev ") + kIface + " clsact", filter},
                    std::string("qdisc del dev ") + kIface + " clsact",
                    protocol::frameId(protocol::FrameType::feedback, node), seconds, measured);
}

/// vcan0 down for `seconds`, then up; `measured`: the gap in the right controller's feedback.
bool interfaceDown(Bus& bus, double seconds, double& measured) {
  return timedFault(bus, "ip", {std::string("ip link set ") + kIface + " down"},
                    std::string("link set ") + kIface + " up",
                    protocol::frameId(protocol::FrameType::feedback, kRight), seconds, measured);
}

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    odom_.record(true);
    truth_.record(true);
    odom_sub_ = nh_.subscribe<nav_msgs::Odometry>(
        "odom", 200, [this](const nav_msgs::Odometry::ConstPtr& m) { odom_.set(*m); });
    truth_sub_ = nh_.subscribe<nav_msgs::Odometry>(
        "ground_truth", 100, [this](const nav_msgs::Odometry::ConstPtr& m) { truth_.set(*m); });
    state_sub_ = nh_.subscribe<diff_drive_can::ControllerState>(
        "controller_state", 200,
        [this](const diff_drive_can::ControllerState::ConstPtr& m) { state_.set(*m); });
    diag_sub_ = diagnostics_.subscribe(nh_);
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    spinner_.start();
    running_ = true;
    publisher_ = std::thread([this] {
      ros::WallRate rate(50);
      while (running_ && ros::ok()) {
        geometry_msgs::Twist t;
        t.linear.x = v_;
        cmd_pub_.publish(t);
        rate.sleep();
      }
    });
    ASSERT_TRUE(bus_.ok()) << "no raw CAN socket on " << kIface;
    ASSERT_TRUE(
        waitFor([&] { return odom_.n() > 0 && truth_.n() > 0 && state_.n() > 0; }, kGuestTimeout))
        << "odom " << odom_.n() << ", ground_truth " << truth_.n() << ", controller_state "
        << state_.n();
    ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout))
        << "controllers never online";
    odom0_ = poseOf(odom_.get());
    truth0_ = poseOf(truth_.get());
  }
  void TearDown() override {
    running_ = false;
    if (publisher_.joinable()) publisher_.join();
  }

  /// Drives at kSpeed until the robot has rolled 0.15 m on ground truth (at speed, steady).
  void driveToSpeed() {
    v_ = kSpeed;
    ASSERT_TRUE(
        waitFor([&] { return relative(truth0_, poseOf(truth_.get())).x > 0.15; }, kGuestTimeout))
        << "the robot does not drive";
  }
  /// Keeps driving until the robot has rolled `metres` more on ground truth.
  void driveFurther(double metres) {
    const Pose2 from = poseOf(truth_.get());
    ASSERT_TRUE(waitFor(
        [&] {
          const Pose2 p = poseOf(truth_.get());
          return std::hypot(p.x - from.x, p.y - from.y) > metres;
        },
        kGuestTimeout))
        << "the robot does not drive on";
  }
  /// Commands 0 and waits for rest: ground truth below 1 mm/s for 0.5 s of its stamps.
  void stopAndWait() {
    v_ = 0.0;
    ros::Time rest_since;
    uint64_t seen = truth_.n();
    ASSERT_TRUE(waitFor(
        [&] {
          if (truth_.n() == seen) return false;
          seen = truth_.n();
          const auto m = truth_.get();
          if (std::abs(m.twist.twist.linear.x) >= 1e-3 ||
              std::abs(m.twist.twist.angular.z) >= 1e-3) {
            rest_since = ros::Time();
            return false;
          }
          if (rest_since.isZero()) rest_since = m.header.stamp;
          return (m.header.stamp - rest_since).toSec() >= 0.5;
        },
        kGuestTimeout))
        << "robot does not come to rest";
    // Odometry publishes from the feedback, which keeps coming at rest: let it catch up.
    const uint64_t n = odom_.n();
    ASSERT_TRUE(waitFor([&] { return odom_.n() > n + 5; }, kGuestTimeout));
  }
  /// Odometry against ground truth since SetUp: the error of position [m] and heading [rad].
  void poseError(double& position, double& heading) {
    const Pose2 od = relative(odom0_, poseOf(odom_.get()));
    const Pose2 tr = relative(truth0_, poseOf(truth_.get()));
    position = std::hypot(od.x - tr.x, od.y - tr.y);
    heading = std::abs(std::remainder(od.th - tr.th, 2 * M_PI));
    std::fprintf(stderr,
                 "fault_node: odometry (%.4f %.4f %.4f), ground truth (%.4f %.4f %.4f): "
                 "error %.4f m, %.3f deg\n",
                 od.x, od.y, od.th, tr.x, tr.y, tr.th, position, heading * 180 / M_PI);
  }
  /// Ground truth at stamp t, interpolated between its samples; false outside them or across
  /// a restart of motor_sim (its world starts again at the origin: a jump > 5 cm).
  static bool truthAt(const std::vector<nav_msgs::Odometry>& truth, const ros::Time& t,
                      Pose2& pose) {
    const auto after = std::lower_bound(
        truth.begin(), truth.end(), t,
        [](const nav_msgs::Odometry& m, const ros::Time& t) { return m.header.stamp < t; });
    if (after == truth.begin() || after == truth.end()) return false;
    const Pose2 a = poseOf(*(after - 1)), b = poseOf(*after);
    if (std::hypot(b.x - a.x, b.y - a.y) > 0.05) return false;
    const double span = (after->header.stamp - (after - 1)->header.stamp).toSec();
    const double f = span > 0 ? (t - (after - 1)->header.stamp).toSec() / span : 0.0;
    pose = {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
            a.th + f * std::remainder(b.th - a.th, 2 * M_PI)};
    return true;
  }
  /// The largest difference [m] between a step of /odom and the true motion between the same
  /// stamps (both as motions of the robot's body, relative(before, after)), since SetUp.
  double largestOdomStep() {
    const auto odom = odom_.recorded();
    const auto truth = truth_.recorded();
    double worst = 0.0, worst_step = 0.0;
    size_t compared = 0;
    for (size_t i = 1; i < odom.size(); ++i) {
      Pose2 ta, tb;
      if (!truthAt(truth, odom[i - 1].header.stamp, ta) ||
          !truthAt(truth, odom[i].header.stamp, tb)) {
        continue;
      }
      const Pose2 od = relative(poseOf(odom[i - 1]), poseOf(odom[i])), tr = relative(ta, tb);
      const double d = std::hypot(od.x - tr.x, od.y - tr.y);
      ++compared;
      if (d > worst) {
        worst = d;
        worst_step = std::hypot(od.x, od.y);
      }
    }
    std::fprintf(stderr,
                 "fault_node: /odom steps vs ground truth: worst difference %.4f m (a step of "
                 "%.4f m), %zu of %zu steps compared\n",
                 worst, worst_step, compared, odom.size());
    EXPECT_GT(compared, odom.size() / 2) << "ground truth does not cover the odometry";
    return worst;
  }
  /// Stops, then: odometry within `position_tol` [m] and 1° of ground truth since SetUp, and
  /// every /odom step the true motion between its stamps (kMaxOdomStep).
  void stopAndExpectNothingLost(double position_tol) {
    stopAndWait();
    double position = 0, heading = 0;
    poseError(position, heading);
    EXPECT_LT(position, position_tol);
    EXPECT_LT(heading, 1.0 * M_PI / 180);
    EXPECT_LT(largestOdomStep(), kMaxOdomStep);
  }
  /// Decoded commands the base sent to `node` since bus_.clear().
  std::vector<protocol::VoltageCommand> commandsTo(uint8_t node) {
    std::vector<protocol::VoltageCommand> out;
    for (const can_frame& f : bus_.frames(protocol::frameId(protocol::FrameType::command, node))) {
      protocol::VoltageCommand c;
      if (protocol::decodeCommand(toFrame(f), node, c) == protocol::CodecStatus::ok) {
        out.push_back(c);
      }
    }
    return out;
  }
  /// The latest feedback frame of `node` on the bus, decoded.
  bool latestFeedback(uint8_t node, protocol::EncoderFeedback& fb) {
    can_frame f;
    if (!bus_.latest(protocol::frameId(protocol::FrameType::feedback, node), f)) return false;
    return protocol::decodeFeedback(toFrame(f), node, fb) == protocol::CodecStatus::ok;
  }
  /// The largest |voltage| the base commanded in controller_state since SetUp... recorded.
  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  Latest<nav_msgs::Odometry> odom_, truth_;
  Latest<diff_drive_can::ControllerState> state_;
  DiagnosticsWatch diagnostics_;
  ros::Subscriber odom_sub_, truth_sub_, state_sub_, diag_sub_;
  ros::Publisher cmd_pub_;
  std::thread publisher_;
  std::atomic<bool> running_{false};
  std::atomic<double> v_{0.0};
  Bus bus_;
  Pose2 odom0_, truth0_;
};

}  // namespace

// doc/faults.md, row 1: one controller silent for 0.6 s while driving straight (the other keeps
// reporting) left odometry 0.53 m / 32° off. Now: the base brakes both (on_controller_loss:
// brake), odometry holds the pose while the left wheel is missing and integrates the gap from
// its absolute ticks when it is back. Target: within 2 cm / 1° of ground truth.
TEST_F(FaultTest, OneControllerSilentForAWhileKeepsThePose) {
  driveToSpeed();
  bus_.clear();
  diagnostics_.clear();
  double silence = 0;
  ASSERT_TRUE(silenceController(bus_, kLeft, 0.6, silence))
      << "cannot drop the left controller's frames";
  std::fprintf(stderr, "fault_node: the left controller was silent for %.3f s\n", silence);
  // The fault is the one the test claims: at least the scenario's 0.6 s (less 50 ms of the
  // injection's batch timing), and not a different, much longer one. The upper bound allows for
  // guest stalls around the drop's removal (measured 0.801 s and 0.998 s in the guest); a longer
  // silence is a harder fault for the 2 cm / 1° target below, not an easier one.
  EXPECT_GT(silence, 0.55);
  EXPECT_LT(silence, 1.5);
  // While the left one was silent the base sent Brake = 1 to both.
  const auto right = commandsTo(kRight), left = commandsTo(kLeft);
  const auto braked = [](const std::vector<protocol::VoltageCommand>& cs) {
    return std::count_if(cs.begin(), cs.end(), [](const protocol::VoltageCommand& c) {
      return c.brake && !c.enable && c.voltage == 0.0;
    });
  };
  std::fprintf(stderr, "fault_node: %ld of %zu right and %ld of %zu left commands braked\n",
               braked(right), right.size(), braked(left), left.size());
  EXPECT_GT(braked(right), 0) << "the right controller (online) was not braked";
  EXPECT_GT(braked(left), 0) << "the silent left controller was not braked";
  EXPECT_TRUE(waitFor([&] { return diagnostics_.sawLevel("Motor controllers", 2, "offline"); },
                      kGuestTimeout))
      << "no ERROR 'offline' in /diagnostics";
  // Back online: driving again.
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout));
  driveFurther(0.1);
  stopAndExpectNothingLost(0.02);
}

// A controller whose transmitter is blocked for 0.6 s while it keeps running and obeying (it
// brakes on the base's loss reaction), and whose counter pauses meanwhile: its first frame
// afterwards carries counter + 1 over 0.6 s of motion (motor_sim ~silence_left). An
// independent controller implementation found this spinning the robot out: left_speed_ref
// +26 then +152 rad/s, −8.6 rad/s of turn 2 s after cmd_vel ended. Now: in every period
// |W_ref| within what the limits allow, (v_max + ω_max·b/2)/r, and the robot at rest 0.5 s +
// the braking time v/|a_min| after the command ends.
TEST_F(FaultTest, SilentTransmitterWithAPausedCounterNeverSpinsOut) {
  double r = 0, b = 0, v_max = 0, w_max = 0, a_min = 0;
  ASSERT_TRUE(nh_.getParam("robot_model/geometry/wheel_radius_left", r));
  ASSERT_TRUE(nh_.getParam("robot_model/geometry/wheel_separation", b));
  ASSERT_TRUE(nh_.getParam("base_controller/linear/x/max_velocity", v_max));
  ASSERT_TRUE(nh_.getParam("base_controller/angular/z/max_velocity", w_max));
  ASSERT_TRUE(nh_.getParam("base_controller/linear/x/min_acceleration", a_min));
  const double bound = (v_max + w_max * b / 2) / r;
  const double stop_within = 0.5 + kSpeed / std::abs(a_min);
  std::fprintf(stderr, "fault_node: |W_ref| bound %.2f rad/s, at rest within %.3f s\n", bound,
               stop_within);
  driveToSpeed();
  state_.record(true);
  ros::Publisher silence = nh_.advertise<std_msgs::Float64>("motor_sim/silence_left", 1, true);
  std_msgs::Float64 seconds;
  seconds.data = 0.6;
  silence.publish(seconds);
  // The base sees the left controller go offline, and back.
  ASSERT_TRUE(waitFor([&] { return !state_.get().enable; }, kGuestTimeout)) << "never offline";
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout)) << "never back";
  ros::WallDuration(1.0).sleep();  // 1 s more of the command
  v_ = 0.0;
  const ros::Time stopped = ros::Time::now();
  ASSERT_TRUE(
      waitFor([&] { return truth_.n() > 0 && (truth_.get().header.stamp - stopped).toSec() > 2.0; },
              kGuestTimeout));
  double worst = 0.0;
  size_t periods = 0;
  for (const diff_drive_can::ControllerState& c : state_.recorded()) {
    worst = std::max({worst, std::abs(c.right_speed_ref), std::abs(c.left_speed_ref)});
    ++periods;
  }
  std::fprintf(stderr, "fault_node: largest |W_ref| %.3f rad/s over %zu periods\n", worst, periods);
  EXPECT_GT(periods, 100u);
  EXPECT_LE(worst, bound + 1e-6);
  double v_after = 0.0, w_after = 0.0;
  size_t after = 0;
  for (const nav_msgs::Odometry& m : truth_.recorded()) {
    if ((m.header.stamp - stopped).toSec() < stop_within) continue;
    v_after = std::max(v_after, std::abs(m.twist.twist.linear.x));
    w_after = std::max(w_after, std::abs(m.twist.twist.angular.z));
    ++after;
  }
  std::fprintf(stderr,
               "fault_node: from %.3f s after the stop: |v| <= %.4f m/s, |w| <= %.4f rad/s "
               "(%zu ground-truth samples)\n",
               stop_within, v_after, w_after, after);
  EXPECT_GT(after, 10u);
  EXPECT_LT(v_after, 0.01);
  EXPECT_LT(w_after, 0.05);
  if (v_after >= 0.01 || w_after >= 0.05) {  // what the loop did, for the failure's reader
    for (const diff_drive_can::ControllerState& c : state_.recorded()) {
      std::fprintf(stderr,
                   "fault_node: %.3f enable %d brake %d/%d ref %.2f/%.2f meas %.2f/%.2f "
                   "E %.2f/%.2f\n",
                   (c.header.stamp - stopped).toSec(), c.enable, c.right_brake, c.left_brake,
                   c.right_speed_ref, c.left_speed_ref, c.right_speed, c.left_speed,
                   c.right_voltage, c.left_voltage);
    }
    for (const nav_msgs::Odometry& m : truth_.recorded()) {
      std::fprintf(stderr, "fault_node: truth %.3f v %.3f w %.3f\n",
                   (m.header.stamp - stopped).toSec(), m.twist.twist.linear.x,
                   m.twist.twist.angular.z);
    }
  }
}

// Row 2: vcan0 down for 2 s, then up, dropped the 52 mm rolled during the outage (5 cm).
// Target: within 1 cm; "CAN link" ERROR during the outage, WARN "recovered after" after it.
TEST_F(FaultTest, InterfaceDownForTwoSecondsLosesNoMotion) {
  driveToSpeed();
  diagnostics_.clear();
  double outage = 0;
  ASSERT_TRUE(interfaceDown(bus_, 2.0, outage));
  std::fprintf(stderr, "fault_node: no feedback on the bus for %.3f s\n", outage);
  EXPECT_GT(outage, 1.95);
  EXPECT_LT(outage, 2.3);
  EXPECT_TRUE(waitFor([&] { return diagnostics_.sawLevel("CAN link", 2); }, kGuestTimeout))
      << "no ERROR of the CAN link in /diagnostics";
  EXPECT_TRUE(waitFor([&] { return diagnostics_.sawLevel("CAN link", 1, "recovered after"); },
                      kGuestTimeout))
      << "no WARN 'recovered after' of the CAN link";
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout));
  driveFurther(0.1);
  stopAndExpectNothingLost(0.01);
}

// Row 3: one feedback frame with a tick jump of +10⁶ (counter + 1) made /odom jump 6.5 cm / 25°
// with diagnostics at level 0. Now it is rejected and counted.
TEST_F(FaultTest, ForgedTickJumpIsRejectedAndCounted) {
  driveToSpeed();
  protocol::EncoderFeedback fb;
  ASSERT_TRUE(waitFor([&] { return latestFeedback(kRight, fb); }, kGuestTimeout));
  fb.ticks += 1000000;
  fb.counter = static_cast<uint8_t>(fb.counter + 1);
  CanFrame forged;
  ASSERT_EQ(protocol::encodeFeedback(kRight, fb, forged), protocol::CodecStatus::ok);
  diagnostics_.clear();
  ASSERT_TRUE(bus_.write(forged));
  EXPECT_TRUE(waitFor(
      [&] {
        // tick rate, or counter when the real frame with that counter got there first
        const std::string n = diagnostics_.value("Motor controllers", "right rejected samples");
        return !n.empty() && std::stoul(n) >= 1;
      },
      kGuestTimeout))
      << "the forged frame is not counted as rejected";
  driveFurther(0.1);
  stopAndExpectNothingLost(0.01);
}

// Row 4: a 0.5 s-old feedback frame replayed five times made /odom jump 7.4 cm / 29° and drove
// the right wheel to 12 V. Now: rejected (counter steps back), the run makes the wheel
// implausible (ERROR, the loss reaction), the real stream ends it.
TEST_F(FaultTest, ReplayedFeedbackIsRejected) {
  driveToSpeed();
  can_frame old;
  ASSERT_TRUE(waitFor(
      [&] { return bus_.latest(protocol::frameId(protocol::FrameType::feedback, kRight), old); },
      kGuestTimeout));
  driveFurther(0.15);  // 0.5 s at 0.3 m/s
  diagnostics_.clear();
  state_.record(true);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(bus_.write(toFrame(old)));
  EXPECT_TRUE(waitFor(
      [&] {
        const std::string n = diagnostics_.value("Motor controllers", "right rejected samples");
        return !n.empty() && std::stoul(n) >= 5;
      },
      kGuestTimeout))
      << "the replayed frames are not all rejected";
  driveFurther(0.1);
  const auto states = state_.recorded();
  state_.record(false);
  double worst_voltage = 0.0;
  for (const auto& s : states) worst_voltage = std::max(worst_voltage, std::abs(s.right_voltage));
  std::fprintf(stderr, "fault_node: largest right voltage after the replay %.2f V\n",
               worst_voltage);
  EXPECT_LT(worst_voltage, 11.0) << "the replay drove the right wheel towards the supply";
  stopAndExpectNothingLost(0.01);
}

// Row 5: random frames, some of them on the feedback ids, made /odom jump 0.62 m / 142° and
// saturated the left wheel, with diagnostics at level 0. Now: all rejected, nothing jumps.
TEST_F(FaultTest, RandomFramesOnTheFeedbackIdsAreRejected) {
  driveToSpeed();
  std::mt19937 random(12);  // fixed seed: the same frames every run
  const uint32_t ids[] = {protocol::frameId(protocol::FrameType::feedback, kRight),
                          protocol::frameId(protocol::FrameType::feedback, kLeft), 0x123, 0x7FF};
  int sent = 0;
  for (int burst = 0; burst < 50; ++burst) {  // 2000 frames over about 1 s
    for (int i = 0; i < 40; ++i) {
      uint8_t data[8];
      for (uint8_t& b : data) b = static_cast<uint8_t>(random());
      sent += bus_.write(ids[random() % 4], data, 8) ? 1 : 0;
    }
    ros::WallDuration(0.02).sleep();
  }
  std::fprintf(stderr, "fault_node: %d random frames sent\n", sent);
  EXPECT_GT(sent, 1000);
  EXPECT_TRUE(waitFor(
      [&] {
        const std::string r = diagnostics_.value("Motor controllers", "right rejected samples");
        const std::string l = diagnostics_.value("Motor controllers", "left rejected samples");
        return !r.empty() && !l.empty() && std::stoul(r) + std::stoul(l) >= 100;
      },
      kGuestTimeout))
      << "random frames are not counted as rejected";
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout));
  driveFurther(0.1);
  stopAndExpectNothingLost(0.01);
}

// Row 6: another sender put −3 V commands on 0x201 at 100 Hz for 3 s and the robot turned
// 208° with nothing reported. Now: a bus conflict, "CAN link" ERROR naming 0x201, Brake = 1 to
// both while it lasts, driving again once the bus has been clean for bus_conflict_clear_time.
TEST_F(FaultTest, ForeignCommandsAreABusConflict) {
  driveToSpeed();
  const Pose2 before = poseOf(truth_.get());
  diagnostics_.clear();
  protocol::VoltageCommand foreign;
  foreign.voltage = -3.0;
  foreign.enable = true;
  CanFrame frame;
  bus_.clear();
  for (int i = 0; i < 300; ++i) {  // 3 s at 100 Hz
    foreign.counter = static_cast<uint8_t>(i);
    ASSERT_EQ(protocol::encodeCommand(kRight, foreign, frame), protocol::CodecStatus::ok);
    bus_.write(frame);
    ros::WallDuration(0.01).sleep();
  }
  const Pose2 after = poseOf(truth_.get());
  std::fprintf(stderr, "fault_node: heading changed %.1f deg during 3 s of foreign commands\n",
               std::remainder(after.th - before.th, 2 * M_PI) * 180 / M_PI);
  EXPECT_TRUE(diagnostics_.sawLevel("CAN link", 2, "bus conflict")) << "no bus conflict ERROR";
  EXPECT_TRUE(diagnostics_.sawLevel("CAN link", 2, "0x201")) << "the ERROR does not name 0x201";
  // The base's own frames on 0x202 during the conflict (its 0x201 frames are not told apart
  // from the foreign ones by id; the left ones are all the base's): braked.
  const auto left = commandsTo(kLeft);
  const long braked = std::count_if(left.begin(), left.end(),
                                    [](const protocol::VoltageCommand& c) { return c.brake; });
  std::fprintf(stderr, "fault_node: %ld of %zu left commands braked during the conflict\n", braked,
               left.size());
  EXPECT_GT(braked, static_cast<long>(left.size() / 2));
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout))
      << "the base does not resume once the bus is clean";
  driveFurther(0.05);
}

// Row 7: a CAN_ERR_BUSOFF error frame: the socket was reopened within 2 ms and "CAN link"
// stayed level 0 "ready". Now the outage is a state: nothing sent until the reopen, then a WARN
// "recovered after N ms (bus_off)" in /diagnostics.
TEST_F(FaultTest, BusOffIsAnOutageAndItsRecoveryIsReported) {
  driveToSpeed();
  diagnostics_.clear();
  uint8_t data[CAN_ERR_DLC] = {};
  ASSERT_TRUE(bus_.write(CAN_ERR_FLAG | CAN_ERR_BUSOFF, data, CAN_ERR_DLC));
  EXPECT_TRUE(waitFor([&] { return diagnostics_.sawLevel("CAN link", 1, "recovered after"); },
                      kGuestTimeout))
      << "no WARN 'recovered after' of the CAN link";
  EXPECT_TRUE(waitFor([&] { return diagnostics_.value("CAN link", "bus-off count") == "1"; },
                      kGuestTimeout));
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout));
  driveFurther(0.05);
  stopAndWait();
  double position = 0, heading = 0;
  poseError(position, heading);
  EXPECT_LT(position, 0.01);
}

// Row 8: DLC-4 frames on 0x181 were ignored but counted nowhere visible. Now: counted.
TEST_F(FaultTest, MalformedFeedbackIsCountedInDiagnostics) {
  driveToSpeed();
  const uint8_t data[4] = {1, 2, 3, 4};
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(bus_.write(protocol::frameId(protocol::FrameType::feedback, kRight), data, 4));
  }
  EXPECT_TRUE(waitFor(
      [&] {
        const std::string n = diagnostics_.value("Motor controllers", "right malformed frames");
        return !n.empty() && std::stoul(n) >= 10;
      },
      kGuestTimeout))
      << "the malformed frames are not counted";
  EXPECT_TRUE(state_.get().enable);  // nothing else happened
}

// Row 9: a flood of 20k frames/s on an unrelated id left the commands at 99-100/s and odometry
// within 2.8 mm (good): kept so. The kernel's id filters keep the flood out of the base's
// socket; the commands keep their rate, odometry its accuracy.
TEST_F(FaultTest, FloodOnAnUnrelatedIdChangesNothing) {
  driveToSpeed();
  bus_.clear();
  const ros::WallTime start = ros::WallTime::now();
  uint64_t flooded = 0;
  const uint8_t data[8] = {0xDE, 0xAD, 0xBE, 0xEF, 0, 0, 0, 0};
  while ((ros::WallTime::now() - start).toSec() < 2.0) {
    for (int i = 0; i < 100; ++i) flooded += bus_.write(0x123, data, 8) ? 1 : 0;
  }
  const double seconds = (ros::WallTime::now() - start).toSec();
  const double rate = static_cast<double>(commandsTo(kRight).size()) / seconds;
  std::fprintf(stderr, "fault_node: %.0f flood frames/s for %.2f s; right commands %.1f/s\n",
               static_cast<double>(flooded) / seconds, seconds, rate);
  EXPECT_GT(static_cast<double>(flooded) / seconds, 1000.0) << "no flood to speak of";
  // 100 Hz control rate; a guest stall of 0.2 s in these 2 s would take 10 %.
  EXPECT_GT(rate, 80.0) << "the flood starved the command stream";
  EXPECT_TRUE(state_.get().enable);
  driveFurther(0.05);
  stopAndExpectNothingLost(0.01);
}

// Row 10: motor_sim killed (kill -9) and restarted by roslaunch (respawn): offline at once, 0 V
// sent, back to driving when its feedback returns; its restart (a `boot` heartbeat) is a new
// baseline, so /odom does not jump although the new controller counts from 0.
TEST_F(FaultTest, ControllerRestartIsABaselineWithoutAJump) {
  driveToSpeed();
  diagnostics_.clear();
  ASSERT_TRUE(shell("pkill -9 -x motor_sim"));
  // After pkill returns, not before: in user-mode-linux it takes seconds to scan /proc, and
  // the controllers keep sending until the signal lands.
  const ros::Time killed = ros::Time::now();
  EXPECT_TRUE(waitFor([&] { return !state_.get().enable; }, kGuestTimeout))
      << "the base does not notice the dead controllers";
  const ros::Time restarted = ros::Time::now();  // not before: the base saw it dead
  EXPECT_TRUE(waitFor([&] { return diagnostics_.sawLevel("Motor controllers", 2, "offline"); },
                      kGuestTimeout));
  ASSERT_TRUE(waitFor([&] { return state_.get().enable; }, kGuestTimeout))
      << "the base does not resume after motor_sim's restart";
  const Pose2 restart = poseOf(odom_.get());
  ASSERT_TRUE(waitFor(
      [&] {
        const Pose2 p = poseOf(odom_.get());
        return std::hypot(p.x - restart.x, p.y - restart.y) > 0.05;
      },
      kGuestTimeout))
      << "odometry does not follow the restarted controllers";
  const std::string baselines = diagnostics_.value("Motor controllers", "right baselines");
  std::fprintf(stderr, "fault_node: right baselines %s\n", baselines.c_str());
  // Across the restart: the new motor_sim's robot starts at rest at its origin, so the pose
  // must not move between the last message before the kill and the first after the restart.
  const auto odom = odom_.recorded();
  const nav_msgs::Odometry* before = nullptr;
  const nav_msgs::Odometry* first_after = nullptr;
  for (const auto& m : odom) {
    if (m.header.stamp < killed) before = &m;
    if (m.header.stamp > restarted && first_after == nullptr) first_after = &m;
  }
  ASSERT_TRUE(before != nullptr && first_after != nullptr);
  const Pose2 across = relative(poseOf(*before), poseOf(*first_after));
  for (const auto& m : odom) {  // the trail around the restart, for a failure's reader
    if (m.header.stamp > killed - ros::Duration(0.2) &&
        m.header.stamp < restarted + ros::Duration(2.0)) {
      const Pose2 p = poseOf(m);
      std::fprintf(stderr, "fault_node: odom %.3f: (%.4f %.4f %.4f)\n", m.header.stamp.toSec(), p.x,
                   p.y, p.th);
    }
  }
  std::fprintf(stderr, "fault_node: killed %.3f, offline seen %.3f\n", killed.toSec(),
               restarted.toSec());
  std::fprintf(stderr, "fault_node: /odom moved %.4f m across the restart\n",
               std::hypot(across.x, across.y));
  EXPECT_LT(std::hypot(across.x, across.y), kMaxOdomStep);
}

int main(int argc, char** argv) {
  return diff_drive_can::test::runSelectedTests(argc, argv, "fault_test");
}
