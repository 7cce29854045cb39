// motor_sim: two simulated DC-motor controllers on a (v)can bus, with the robot they drive.
// Data flow: command frames (0x200+id) → bridge mode and E per wheel → SimulatedBase (the
// seed's state equation at a fixed inner rate) → encoder ticks and currents → feedback
// frames (0x180+id) at feedback_rate and heartbeats (0x700+id) at heartbeat_rate, as a real
// controller would; a command watchdog brakes a wheel whose commands stop. The true pose and
// twist go out as nav_msgs/Odometry on `ground_truth` (and optionally tf world→ground_truth).
// One thread: sleep until a frame or the next event, advance the model to now, drain the
// socket, send what is due.
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>

#include <cmath>
#include <poll.h>

#include <algorithm>
#include <array>
#include <ctime>

#include "diff_drive_can/can_protocol.h"
#include "diff_drive_can/node_config.h"
#include "diff_drive_can/parameter_check.h"
#include "diff_drive_can/simulated_base.h"
#include "diff_drive_can/socketcan.h"

using namespace diff_drive_can;

namespace {

/// One simulated controller's command-side state.
struct SimController {
  uint8_t node_id = 0;
  bool has_command = false;
  protocol::VoltageCommand command;
  int64_t command_ns = 0;  ///< monotonic receive time of the latest command
  uint8_t feedback_counter = 0;
  uint8_t latched_errors = 0;
  uint64_t commands = 0, lost_commands = 0;
};

struct SimConfig {
  double inner_rate = 1000.0;       ///< [Hz] model integration rate
  double feedback_rate = 200.0;     ///< [Hz] encoder feedback frames per controller
  double heartbeat_rate = 10.0;     ///< [Hz]
  double watchdog_timeout = 0.05;   ///< [s] no command this long → brake
  double ground_truth_rate = 50.0;  ///< [Hz]
  bool publish_tf = false;
  std::string world_frame = "world";
  std::string ground_truth_frame = "ground_truth";
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "motor_sim");
  ros::NodeHandle nh, pnh("~");

  RobotParameters robot;
  MotorDriverConfig link;
  double counts_per_rev = 0;
  SimConfig cfg;
  bool ok = loadRobotModel(nh, robot);
  ok = loadCanLink(nh, link, counts_per_rev) && ok;
  ok = readPositive(pnh, "inner_rate", cfg.inner_rate, cfg.inner_rate) && ok;
  ok = readPositive(pnh, "feedback_rate", cfg.feedback_rate, cfg.feedback_rate) && ok;
  ok = readPositive(pnh, "heartbeat_rate", cfg.heartbeat_rate, cfg.heartbeat_rate) && ok;
  ok = readPositive(pnh, "watchdog_timeout", cfg.watchdog_timeout, cfg.watchdog_timeout) && ok;
  ok = readPositive(pnh, "ground_truth_rate", cfg.ground_truth_rate, cfg.ground_truth_rate) && ok;
  cfg.publish_tf = readParam(pnh, "publish_tf", cfg.publish_tf);
  cfg.world_frame = readParam(pnh, "world_frame", cfg.world_frame);
  cfg.ground_truth_frame = readParam(pnh, "ground_truth_frame", cfg.ground_truth_frame);
  if (ok) {
    ParameterCheck rates(keyPrefix(pnh));
    rates.atMost("feedback_rate", cfg.feedback_rate, cfg.inner_rate,
                 rates.key("inner_rate") + " = " + ParameterCheck::text(cfg.inner_rate));
    ok = reportInvalid(rates.errors());
  }
  if (!ok) return 1;

  SimController ctl[2];
  ctl[0].node_id = link.right_node_id;
  ctl[1].node_id = link.left_node_id;

  SocketCan can;
  SocketCanConfig can_cfg;
  can_cfg.interface = link.interface;
  can_cfg.rx_ids = {protocol::frameId(protocol::FrameType::command, ctl[0].node_id),
                    protocol::frameId(protocol::FrameType::command, ctl[1].node_id)};
  if (!can.open(can_cfg)) {
    ROS_FATAL("motor_sim: cannot open CAN interface '%s': %s", link.interface.c_str(),
              can.status().message);
    return 1;
  }
  ROS_INFO("motor_sim: simulating controllers %d (right) and %d (left) on %s", ctl[0].node_id,
           ctl[1].node_id, link.interface.c_str());

  ros::Publisher truth_pub = nh.advertise<nav_msgs::Odometry>("ground_truth", 10);
  tf2_ros::TransformBroadcaster tf_broadcaster;

  SimulatedBase sim(robot, counts_per_rev);
  const double dt = 1.0 / cfg.inner_rate;
  const int64_t dt_ns = static_cast<int64_t>(1e9 * dt);
  const int64_t feedback_ns = static_cast<int64_t>(1e9 / cfg.feedback_rate);
  const int64_t heartbeat_ns = static_cast<int64_t>(1e9 / cfg.heartbeat_rate);
  const int64_t truth_ns = static_cast<int64_t>(1e9 / cfg.ground_truth_rate);
  const int64_t watchdog_ns = static_cast<int64_t>(1e9 * cfg.watchdog_timeout);
  constexpr int kMaxCatchUpSteps = 100;   // after a stall, skip ahead rather than burst
  constexpr int kMaxFeedbackBacklog = 10; // [periods] feedback frames owed before rescheduling

  const int64_t start_ns = monotonicNs();
  int64_t sim_ns = start_ns, next_feedback = start_ns, next_heartbeat = start_ns,
          next_truth = start_ns;
  ros::Time last_truth_stamp;
  std::array<BridgeMode, 2> mode{{BridgeMode::brake, BridgeMode::brake}};
  Eigen::Vector2d E = Eigen::Vector2d::Zero();
  uint8_t status[2] = {protocol::kStatusWatchdog, protocol::kStatusWatchdog};

  // Advances the model to t_ns [monotonic] in fixed steps of 1/inner_rate and a last partial
  // one, so that a frame sent right after samples the model at the time it leaves.
  auto advance = [&](int64_t t_ns) {
    int steps = 0;
    while (sim_ns + dt_ns <= t_ns && steps < kMaxCatchUpSteps) {
      sim.step(mode, E, dt);
      sim_ns += dt_ns;
      ++steps;
    }
    if (sim_ns + dt_ns <= t_ns) sim_ns = t_ns;  // stalled longer than kMaxCatchUpSteps: skip
    if (t_ns > sim_ns) {
      sim.step(mode, E, 1e-9 * static_cast<double>(t_ns - sim_ns));
      sim_ns = t_ns;
    }
  };

  while (ros::ok()) {
    // Sleep until a command frame arrives or the next event is due: a feedback, heartbeat or
    // ground-truth time, or a watchdog expiry. (Waking only for events keeps the simulator
    // cheap inside user-mode-linux, where every syscall is expensive.)
    int64_t next_event = std::min({next_feedback, next_heartbeat, next_truth});
    for (const SimController& c : ctl) {
      const int64_t expiry = c.command_ns + watchdog_ns;
      if (c.has_command && !(status[&c - ctl] & protocol::kStatusWatchdog)) {
        next_event = std::min(next_event, expiry);
      }
    }
    const int64_t wait_ns = std::max<int64_t>(0, next_event - monotonicNs());
    const timespec timeout{wait_ns / 1000000000, wait_ns % 1000000000};
    pollfd pfd{can.fd(), POLLIN, 0};
    if (pfd.fd >= 0) {
      ppoll(&pfd, 1, &timeout, nullptr);
    } else {
      nanosleep(&timeout, nullptr);
    }
    const int64_t now = monotonicNs();

    // Model: advance to `now` with the bridge state that held until now.
    advance(now);

    // Commands.
    if (!can.status().sendable() && can.checkLink() == LinkState::up) can.recover();
    CanFrame frame;
    int64_t stamp_ns = 0;
    for (int n = 0; n < 64; ++n) {
      const ReceiveResult r = can.receive(frame, stamp_ns);
      if (r == ReceiveResult::would_block || r == ReceiveResult::failed) break;
      if (r != ReceiveResult::frame) continue;
      for (SimController& c : ctl) {
        protocol::VoltageCommand cmd;
        if (protocol::decodeCommand(frame, c.node_id, cmd) != protocol::CodecStatus::ok) continue;
        if (c.has_command) c.lost_commands += protocol::counterGap(cmd.counter, c.command.counter);
        c.command = cmd;
        c.command_ns = now;
        c.has_command = true;
        ++c.commands;
      }
    }

    // Bridge modes from now on: watchdog → brake; brake flag → brake; not enabled → coast.
    E.setZero();
    for (int i = 0; i < 2; ++i) {
      const SimController& c = ctl[i];
      status[i] = 0;
      const bool fresh = c.has_command && now - c.command_ns < watchdog_ns;
      if (!fresh) {
        mode[i] = BridgeMode::brake;
        status[i] |= protocol::kStatusWatchdog;
      } else if (c.command.brake) {
        mode[i] = BridgeMode::brake;
      } else if (c.command.enable) {
        mode[i] = BridgeMode::drive;
        E(i) = c.command.voltage;
        status[i] |= protocol::kStatusEnabled;
      } else {
        mode[i] = BridgeMode::coast;
      }
      if (sim.saturated()[i]) status[i] |= protocol::kStatusSaturated;
      ctl[i].latched_errors |= status[i] & ~protocol::kStatusEnabled;
    }

    // Feedback and heartbeat frames.
    if (now >= next_feedback) {
      // Keep the average rate through short stalls; after a long one, restart the schedule.
      next_feedback += feedback_ns;
      if (next_feedback < now - kMaxFeedbackBacklog * feedback_ns) next_feedback = now + feedback_ns;
      advance(monotonicNs());  // sample as late as possible: the kernel stamps the send
      const auto ticks = sim.encoderTicks();
      const Eigen::Vector2d current = sim.currents();
      for (int i = 0; i < 2; ++i) {
        protocol::EncoderFeedback fb;
        fb.ticks = ticks[i];
        fb.current = current(i);
        fb.status = status[i];
        fb.counter = ctl[i].feedback_counter;
        CanFrame out;
        if (protocol::encodeFeedback(ctl[i].node_id, fb, out) == protocol::CodecStatus::ok &&
            can.send(out) == SendResult::sent) {
          ++ctl[i].feedback_counter;
        }
      }
    }
    if (now >= next_heartbeat) {
      next_heartbeat += heartbeat_ns;
      if (next_heartbeat < now) next_heartbeat = now + heartbeat_ns;
      for (int i = 0; i < 2; ++i) {
        protocol::Heartbeat hb;
        hb.state = (status[i] & protocol::kStatusEnabled) ? protocol::ControllerState::enabled
                                                          : protocol::ControllerState::disabled;
        hb.errors = ctl[i].latched_errors;
        hb.supply_voltage = robot.supply_voltage;
        ctl[i].latched_errors = 0;
        CanFrame out;
        if (protocol::encodeHeartbeat(ctl[i].node_id, hb, out) == protocol::CodecStatus::ok) {
          can.send(out);
        }
      }
    }

    // Ground truth.
    if (now >= next_truth) {
      next_truth += truth_ns;
      if (next_truth < now) next_truth = now + truth_ns;
      const ros::Time stamp = ros::Time::now();
      if (stamp == last_truth_stamp) continue;  // never two messages with one stamp
      last_truth_stamp = stamp;
      const StateVector& x = sim.state();
      nav_msgs::Odometry truth;
      truth.header.stamp = stamp;
      truth.header.frame_id = cfg.world_frame;
      truth.child_frame_id = cfg.ground_truth_frame;
      truth.pose.pose.position.x = x(2);
      truth.pose.pose.position.y = x(3);
      truth.pose.pose.orientation.z = std::sin(x(4) / 2);
      truth.pose.pose.orientation.w = std::cos(x(4) / 2);
      truth.twist.twist.linear.x = x(0);
      truth.twist.twist.angular.z = x(1);
      truth_pub.publish(truth);
      if (cfg.publish_tf) {
        geometry_msgs::TransformStamped t;
        t.header = truth.header;
        t.child_frame_id = truth.child_frame_id;
        t.transform.translation.x = x(2);
        t.transform.translation.y = x(3);
        t.transform.rotation = truth.pose.pose.orientation;
        tf_broadcaster.sendTransform(t);
      }
    }
  }
  ROS_INFO("motor_sim: %lu/%lu commands received, %lu/%lu lost (counter gaps)",
           static_cast<unsigned long>(ctl[0].commands), static_cast<unsigned long>(ctl[1].commands),
           static_cast<unsigned long>(ctl[0].lost_commands),
           static_cast<unsigned long>(ctl[1].lost_commands));
  return 0;
}
