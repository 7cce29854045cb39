// motor_sim: two simulated DC-motor controllers on a (v)can bus, with the robot they drive.
// Data flow: command frames (0x200+id) → bridge mode and E per wheel → SimulatedBase (the
// seed's state equation at a fixed inner rate) → encoder ticks and currents → feedback
// frames (0x180+id) at feedback_rate and heartbeats (0x700+id) at heartbeat_rate, as a real
// controller would: the encoders are sampled on the controllers' own regular clock, and each
// frame leaves through a FeedbackTransmitter, which can add what real controllers and USB
// adapters do (~send_jitter_p99, ~burst_frames) and fall silent on request (~silence_right,
// ~silence_left: std_msgs/Float64 seconds; the controller keeps obeying, its counter pauses). What
// each controller decides (watchdog, brake/coast/drive, status bits, heartbeat) is
// SimulatedMotorController; when things happen (the commands' arrival times, commands and samples
// in time order, the model's catch-up after a stall, what is due when) is MotorSimTimeline
// (motor_sim_timeline.h); this node is configuration and I/O. The true pose and twist go out as
// nav_msgs/Odometry on `ground_truth` (and optionally tf world→ground_truth). One thread: sleep
// until a frame or the next event, drain the socket, advance the model to now, send what is due.
// Every time here is on the monotonic clock (*_mono_ns) but the ground truth's stamp: the ROS time
// of the model state it carries (not of its publication, which a stalled guest can delay by tens of
// ms).
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <poll.h>
#include <ros/ros.h>
#include <std_msgs/Float64.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <ctime>
#include <string>

#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/core/simulation/motor_sim_timeline.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

struct SimConfig {
  RobotParameters robot;            ///< the simulated robot
  MotorDriverConfig link;           ///< can/*: the interface and the node ids
  double counts_per_rev = 0;        ///< encoder/counts_per_revolution
  MotorSimTimingParameters timing;  ///< ~*_rate, ~watchdog_timeout, ~send_*
  bool publish_tf = false;
  std::string world_frame = "world";
  std::string ground_truth_frame = "ground_truth";
};

/// Reads and checks the configuration; false (after a ROS_FATAL per problem) when invalid.
bool loadConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, SimConfig& cfg) {
  // The simulated robot: ~robot_model when given (a robot other than the one the base's
  // configuration describes, e.g. for identification tests), else robot_model.
  const bool own_model = pnh.hasParam("robot_model");
  bool ok = loadRobotModel(own_model ? pnh : nh, cfg.robot);
  if (own_model) ROS_INFO("motor_sim: simulating the robot of ~robot_model, not robot_model");
  ok = loadCanLink(nh, cfg.link, cfg.counts_per_rev) && ok;
  MotorSimTimingParameters& t = cfg.timing;
  t.right_node_id = cfg.link.right_node_id;
  t.left_node_id = cfg.link.left_node_id;
  ok = readPositive(pnh, "inner_rate", t.inner_rate, t.inner_rate) && ok;
  ok = readPositive(pnh, "feedback_rate", t.feedback_rate, t.feedback_rate) && ok;
  ok = readPositive(pnh, "heartbeat_rate", t.heartbeat_rate, t.heartbeat_rate) && ok;
  ok = readPositive(pnh, "watchdog_timeout", t.watchdog_timeout, t.watchdog_timeout) && ok;
  ok = readPositive(pnh, "ground_truth_rate", t.ground_truth_rate, t.ground_truth_rate) && ok;
  cfg.publish_tf = readParam(pnh, "publish_tf", cfg.publish_tf);
  cfg.world_frame = readParam(pnh, "world_frame", cfg.world_frame);
  cfg.ground_truth_frame = readParam(pnh, "ground_truth_frame", cfg.ground_truth_frame);
  t.send.jitter_p99 = readParam(pnh, "send_jitter_p99", t.send.jitter_p99);
  t.send.burst_frames = readParam(pnh, "burst_frames", t.send.burst_frames);
  t.send.seed = static_cast<uint64_t>(readParam(pnh, "send_seed", 1));
  return ok && reportInvalid(t.validate(keyPrefix(pnh)));
}

/// ground_truth (and the tf world→ground_truth) from the model's state x = [v ω x y θ].
class GroundTruthPublisher {
 public:
  GroundTruthPublisher(ros::NodeHandle& nh, const SimConfig& cfg)
      : cfg_(cfg), pub_(nh.advertise<nav_msgs::Odometry>("ground_truth", 10)) {}
  /// x is the model's state at state_mono_ns (monotonic clock).
  void publish(const StateVector& x, int64_t state_mono_ns) {
    const ros::Time stamp = ros::Time::now() - ros::Duration().fromNSec(std::max<int64_t>(
                                                   0, monotonicNs() - state_mono_ns));
    if (stamp <= last_stamp_) return;  // never two messages with one stamp, never backwards
    last_stamp_ = stamp;
    nav_msgs::Odometry truth;
    truth.header.stamp = stamp;
    truth.header.frame_id = cfg_.world_frame;
    truth.child_frame_id = cfg_.ground_truth_frame;
    truth.pose.pose.position.x = x(2);
    truth.pose.pose.position.y = x(3);
    truth.pose.pose.orientation.z = std::sin(x(4) / 2);
    truth.pose.pose.orientation.w = std::cos(x(4) / 2);
    truth.twist.twist.linear.x = x(0);
    truth.twist.twist.angular.z = x(1);
    pub_.publish(truth);
    if (!cfg_.publish_tf) return;
    geometry_msgs::TransformStamped t;
    t.header = truth.header;
    t.child_frame_id = truth.child_frame_id;
    t.transform.translation.x = x(2);
    t.transform.translation.y = x(3);
    t.transform.rotation = truth.pose.pose.orientation;
    tf_broadcaster_.sendTransform(t);
  }

 private:
  SimConfig cfg_;
  ros::Publisher pub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  ros::Time last_stamp_;
};

constexpr int kMaxArrivals = 64;  ///< frames drained per wake-up

/// Sleeps until a frame arrives or until_mono_ns. (Waking only for events keeps the simulator
/// cheap inside user-mode-linux, where every syscall is expensive.)
void waitFor(const SocketCan& can, int64_t until_mono_ns) {
  const int64_t wait_ns = std::max<int64_t>(0, until_mono_ns - monotonicNs());
  const timespec timeout{wait_ns / 1000000000, wait_ns % 1000000000};
  pollfd pfd{can.fd(), POLLIN, 0};
  if (pfd.fd >= 0) {
    ppoll(&pfd, 1, &timeout, nullptr);
  } else {
    nanosleep(&timeout, nullptr);
  }
}

/// The command frames that arrived, each at its kernel receive stamp (the time it was on the
/// bus, whenever this thread woke up), as a controller's hardware takes it (ArrivalStamper).
std::size_t receiveCommands(SocketCan& can, ArrivalStamper stamper,
                            std::array<CommandArrival, kMaxArrivals>& arrivals) {
  if (!can.status().sendable() && can.checkLink() == LinkState::up) can.recover();
  std::size_t n_arrivals = 0;
  for (int n = 0; n < kMaxArrivals; ++n) {
    CanFrame frame;
    int64_t stamp_real_ns = 0;
    const ReceiveResult r = can.receive(frame, stamp_real_ns);
    if (r == ReceiveResult::would_block || r == ReceiveResult::failed) break;
    if (r != ReceiveResult::frame) continue;
    arrivals[n_arrivals++] = CommandArrival{frame, stamper.arrival(stamp_real_ns)};
  }
  return n_arrivals;
}

/// Heartbeats when due, then the feedback frames due: one frame of each controller per
/// sendmmsg (the base is woken once for the pair), as long as any is due. The heartbeat first:
/// at start-up the base hears `boot` before the first sample.
void sendDue(SocketCan& can, MotorSimTimeline& sim, double supply_voltage, int64_t now_mono_ns) {
  CanFrame frames[2];
  SendResult sent[2];
  if (sim.heartbeatDue(now_mono_ns)) {
    can.sendBatch(frames, sim.heartbeatFrames(now_mono_ns, supply_voltage, frames), sent);
  }
  int owner[2] = {0, 0};
  std::size_t n = 0;
  while (sim.takeFeedback(now_mono_ns, frames, owner, n)) {
    can.sendBatch(frames, n, sent);
    for (std::size_t k = 0; k < n; ++k) {
      if (sent[k] == SendResult::sent) sim.feedbackSent(owner[k]);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "motor_sim");
  ros::NodeHandle nh, pnh("~");
  SimConfig cfg;
  if (!loadConfig(nh, pnh, cfg)) return 1;
  const MotorDriverConfig& link = cfg.link;
  SocketCan can;
  SocketCanConfig can_cfg;
  can_cfg.interface = link.interface;
  can_cfg.rx_ids = {protocol::frameId(protocol::FrameType::command, link.right_node_id),
                    protocol::frameId(protocol::FrameType::command, link.left_node_id)};
  if (!can.open(can_cfg)) {
    ROS_FATAL("motor_sim: cannot open CAN interface '%s': %s", link.interface.c_str(),
              can.status().message);
    return 1;
  }
  ROS_INFO("motor_sim: simulating controllers %d (right) and %d (left) on %s", link.right_node_id,
           link.left_node_id, link.interface.c_str());
  GroundTruthPublisher truth(nh, cfg);
  const SendIrregularity& send = cfg.timing.send;
  if (send.jitter_p99 > 0.0 || send.burst_frames > 1) {
    ROS_INFO("motor_sim: feedback sent after a delay of p99 %.1f ms, in bursts of %d",
             1e3 * send.jitter_p99, send.burst_frames);
  }
  MotorSimTimeline sim(cfg.robot, cfg.counts_per_rev, cfg.timing, monotonicNs());
  // Fault injection: the transmitter of one controller silent for the given seconds from now.
  // The callbacks run in this thread (ros::spinOnce below), so sim needs no lock.
  auto silencer = [&sim](int i) {
    return [&sim, i](const std_msgs::Float64::ConstPtr& m) {
      if (!(m->data > 0.0) || !std::isfinite(m->data)) {
        ROS_ERROR("motor_sim: silence of %g s refused: must be a positive number", m->data);
        return;
      }
      const int64_t now = monotonicNs();
      sim.silence(i, now, now + static_cast<int64_t>(1e9 * m->data));
      ROS_WARN("motor_sim: %s controller's transmitter silent for %.3f s (counter paused)",
               i == 0 ? "right" : "left", m->data);
    };
  };
  ros::Subscriber silence_right = pnh.subscribe<std_msgs::Float64>("silence_right", 1, silencer(0));
  ros::Subscriber silence_left = pnh.subscribe<std_msgs::Float64>("silence_left", 1, silencer(1));

  // One thread: sleep until a command frame or the next event (a feedback, heartbeat or
  // ground-truth time, a frame's send time, a watchdog expiry); one read of both clocks; the
  // commands and samples in time order (MotorSimTimeline); then what is due.
  LoopClock loop_clock;
  std::array<CommandArrival, kMaxArrivals> arrivals;
  while (ros::ok()) {
    ros::spinOnce();  // the silence requests
    waitFor(can, sim.nextEvent());
    const LoopClock::Now now = loop_clock.now();
    const std::size_t n = receiveCommands(can, sim.stamper(now.mono_ns, now.real_ns), arrivals);
    sim.advance(arrivals.data(), n, now.mono_ns);
    sendDue(can, sim, cfg.robot.supply_voltage, now.mono_ns);
    if (sim.groundTruthDue(now.mono_ns)) truth.publish(sim.base().state(), sim.modelMonoNs());
  }
  ROS_INFO("motor_sim: %lu/%lu commands received, %lu/%lu lost (counter gaps)",
           static_cast<unsigned long>(sim.controller(0).commands()),
           static_cast<unsigned long>(sim.controller(1).commands()),
           static_cast<unsigned long>(sim.controller(0).lostCommands()),
           static_cast<unsigned long>(sim.controller(1).lostCommands()));
  return 0;
}
