// motor_sim: two simulated DC-motor controllers on a (v)can bus, with the robot they drive.
// Data flow: command frames (0x200+id) → bridge mode and E per wheel → SimulatedBase (the
// seed's state equation at a fixed inner rate) → encoder ticks and currents → feedback
// frames (0x180+id) at feedback_rate and heartbeats (0x700+id) at heartbeat_rate, as a real
// controller would: the encoders are sampled on the controllers' own regular clock, and each
// frame leaves through a FeedbackTransmitter, which can add what real controllers and USB
// adapters do (~send_jitter_p99, ~burst_frames) and fall silent on request (~silence_right,
// ~silence_left: std_msgs/Float64 seconds; the controller keeps obeying, its counter pauses). What
// each controller decides (watchdog, brake/coast/drive, status bits, heartbeat) is
// SimulatedMotorController; this node is configuration and I/O. The true pose and twist go out as
// nav_msgs/Odometry on `ground_truth` (and optionally tf world→ground_truth). One thread: sleep
// until a frame or the next event, advance the model to now, drain the socket, send what is due.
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

#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/parameter_check.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/core/simulation/feedback_transmitter.h"
#include "diff_drive_can/core/simulation/simulated_base.h"
#include "diff_drive_can/core/simulation/simulated_motor_controller.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

struct SimConfig {
  double inner_rate = 1000.0;       ///< [Hz] model integration rate
  double feedback_rate = 200.0;     ///< [Hz] encoder feedback frames per controller
  double heartbeat_rate = 10.0;     ///< [Hz]
  double watchdog_timeout = 0.05;   ///< [s] no command this long → brake (the watchdog)
  double ground_truth_rate = 50.0;  ///< [Hz]
  SendIrregularity send;            ///< ~send_jitter_p99 [s], ~burst_frames, ~send_seed
  bool publish_tf = false;
  std::string world_frame = "world";
  std::string ground_truth_frame = "ground_truth";
};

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

/// Advances `due_mono_ns` by period_ns once it has passed; after a stall longer than
/// max_backlog periods it restarts the schedule from now instead of bursting. True when due.
bool due(int64_t now_mono_ns, int64_t period_ns, int max_backlog, int64_t& due_mono_ns) {
  if (now_mono_ns < due_mono_ns) return false;
  due_mono_ns += period_ns;
  if (due_mono_ns < now_mono_ns - max_backlog * period_ns) due_mono_ns = now_mono_ns + period_ns;
  return true;
}

/// The model on the monotonic clock: advanced in fixed steps of 1/inner_rate and a last
/// partial one, so that a frame sent right after samples the model at the time it leaves.
class ModelClock {
 public:
  ModelClock(SimulatedBase& sim, double inner_rate, int64_t start_mono_ns)
      : sim_(sim),
        dt_(1.0 / inner_rate),
        dt_ns_(static_cast<int64_t>(1e9 * dt_)),
        sim_mono_ns_(start_mono_ns) {}
  /// Advances to t_mono_ns with the bridge state that held until then.
  void advanceTo(int64_t t_mono_ns, const std::array<BridgeMode, 2>& mode,
                 const Eigen::Vector2d& E) {
    // After a stall the model catches up step by step (a real robot does not freeze while its
    // simulator is descheduled: a skipped interval would be a discontinuity in the physics that
    // identification sees); only beyond 5 s (a suspended process) does it skip ahead.
    constexpr int kMaxCatchUpSteps = 5000;
    int steps = 0;
    while (sim_mono_ns_ + dt_ns_ <= t_mono_ns && steps < kMaxCatchUpSteps) {
      sim_.step(mode, E, dt_);
      sim_mono_ns_ += dt_ns_;
      ++steps;
    }
    if (sim_mono_ns_ + dt_ns_ <= t_mono_ns) sim_mono_ns_ = t_mono_ns;  // stalled: skip ahead
    if (t_mono_ns > sim_mono_ns_) {
      sim_.step(mode, E, 1e-9 * static_cast<double>(t_mono_ns - sim_mono_ns_));
      sim_mono_ns_ = t_mono_ns;
    }
  }
  /// [ns, monotonic] the time the model's state is at.
  int64_t modelMonoNs() const { return sim_mono_ns_; }

 private:
  SimulatedBase& sim_;
  double dt_;
  int64_t dt_ns_;
  int64_t sim_mono_ns_;
};

/// A command frame and the time it arrived [ns, monotonic].
struct Arrival {
  CanFrame frame;
  int64_t t_mono_ns;
};
constexpr int kMaxArrivals = 64;  ///< frames drained per wake-up

/// The bridges from t_mono_ns on (watchdog, Brake, Enable: SimulatedMotorController::update).
void updateBridges(std::array<SimulatedMotorController, 2>& ctl, const SimulatedBase& sim,
                   int64_t t_mono_ns, std::array<BridgeMode, 2>& mode, Eigen::Vector2d& E) {
  for (int i = 0; i < 2; ++i) {
    const BridgeCommand bridge = ctl[i].update(t_mono_ns, sim.saturated()[i]);
    mode[i] = bridge.mode;
    E(i) = bridge.voltage;
  }
}

/// Each controller samples its encoder and current now (the model's state) into its transmitter.
void sampleFeedback(std::array<SimulatedMotorController, 2>& ctl,
                    std::array<FeedbackTransmitter, 2>& tx, const SimulatedBase& sim,
                    int64_t sample_mono_ns) {
  const auto ticks = sim.encoderTicks();
  const Eigen::Vector2d current = sim.currents();
  for (int i = 0; i < 2; ++i) tx[i].sample(ctl[i].feedback(ticks[i], current(i)), sample_mono_ns);
}

/// The frames whose send time has come, each with the counter of the frames its controller
/// sent before it: one frame of each controller per sendmmsg (the base is woken once for the
/// pair), as long as any is due.
void sendDueFeedback(SocketCan& can, std::array<SimulatedMotorController, 2>& ctl,
                     std::array<FeedbackTransmitter, 2>& tx, int64_t now_mono_ns) {
  for (;;) {
    CanFrame frames[2];
    int owner[2] = {0, 0};
    std::size_t n = 0;
    bool took = false;
    for (int i = 0; i < 2; ++i) {
      protocol::EncoderFeedback fb;
      int64_t dropped_before = 0;
      if (!tx[i].take(now_mono_ns, fb, &dropped_before)) continue;
      took = true;
      ctl[i].feedbackDropped(dropped_before);  // lost before this frame: a counted gap
      fb.counter = ctl[i].feedbackCounter();
      if (protocol::encodeFeedback(ctl[i].nodeId(), fb, frames[n]) == protocol::CodecStatus::ok) {
        owner[n++] = i;
      }
    }
    if (!took) return;
    SendResult sent[2];
    can.sendBatch(frames, n, sent);
    for (std::size_t k = 0; k < n; ++k) {
      if (sent[k] == SendResult::sent) ctl[owner[k]].feedbackSent();
    }
  }
}

void sendHeartbeats(SocketCan& can, std::array<SimulatedMotorController, 2>& ctl,
                    const std::array<FeedbackTransmitter, 2>& tx, double supply_voltage,
                    int64_t now_mono_ns) {
  CanFrame frames[2];
  std::size_t n = 0;
  for (int i = 0; i < 2; ++i) {
    SimulatedMotorController& c = ctl[i];
    if (tx[i].silent(now_mono_ns)) continue;  // a silent transmitter sends nothing
    if (protocol::encodeHeartbeat(c.nodeId(), c.takeHeartbeat(supply_voltage), frames[n]) ==
        protocol::CodecStatus::ok) {
      ++n;
    }
  }
  SendResult sent[2];
  can.sendBatch(frames, n, sent);
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "motor_sim");
  ros::NodeHandle nh, pnh("~");

  RobotParameters robot;
  MotorDriverConfig link;
  double counts_per_rev = 0;
  SimConfig cfg;
  // The simulated robot: ~robot_model when given (a robot other than the one the base's
  // configuration describes, e.g. for identification tests), else robot_model.
  const bool own_model = pnh.hasParam("robot_model");
  bool ok = loadRobotModel(own_model ? pnh : nh, robot);
  if (own_model) ROS_INFO("motor_sim: simulating the robot of ~robot_model, not robot_model");
  ok = loadCanLink(nh, link, counts_per_rev) && ok;
  ok = readPositive(pnh, "inner_rate", cfg.inner_rate, cfg.inner_rate) && ok;
  ok = readPositive(pnh, "feedback_rate", cfg.feedback_rate, cfg.feedback_rate) && ok;
  ok = readPositive(pnh, "heartbeat_rate", cfg.heartbeat_rate, cfg.heartbeat_rate) && ok;
  ok = readPositive(pnh, "watchdog_timeout", cfg.watchdog_timeout, cfg.watchdog_timeout) && ok;
  ok = readPositive(pnh, "ground_truth_rate", cfg.ground_truth_rate, cfg.ground_truth_rate) && ok;
  cfg.publish_tf = readParam(pnh, "publish_tf", cfg.publish_tf);
  cfg.world_frame = readParam(pnh, "world_frame", cfg.world_frame);
  cfg.ground_truth_frame = readParam(pnh, "ground_truth_frame", cfg.ground_truth_frame);
  cfg.send.jitter_p99 = readParam(pnh, "send_jitter_p99", cfg.send.jitter_p99);
  cfg.send.burst_frames = readParam(pnh, "burst_frames", cfg.send.burst_frames);
  cfg.send.seed = static_cast<uint64_t>(readParam(pnh, "send_seed", 1));
  ok = reportInvalid(cfg.send.validate(keyPrefix(pnh))) && ok;
  if (ok) {
    ParameterCheck rates(keyPrefix(pnh));
    rates.atMost("feedback_rate", cfg.feedback_rate, cfg.inner_rate,
                 rates.key("inner_rate") + " = " + ParameterCheck::text(cfg.inner_rate));
    ok = reportInvalid(rates.errors());
  }
  if (!ok) return 1;

  std::array<SimulatedMotorController, 2> ctl{
      {SimulatedMotorController(link.right_node_id, cfg.watchdog_timeout),
       SimulatedMotorController(link.left_node_id, cfg.watchdog_timeout)}};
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
  SendIrregularity left_send = cfg.send;
  ++left_send.seed;  // the two controllers' delays are independent
  std::array<FeedbackTransmitter, 2> tx{
      {FeedbackTransmitter(cfg.send), FeedbackTransmitter(left_send)}};
  if (cfg.send.jitter_p99 > 0.0 || cfg.send.burst_frames > 1) {
    ROS_INFO("motor_sim: feedback sent after a delay of p99 %.1f ms, in bursts of %d",
             1e3 * cfg.send.jitter_p99, cfg.send.burst_frames);
  }
  // Fault injection: the transmitter of one controller silent for the given seconds from now.
  // The callbacks run in this thread (ros::spinOnce below), so tx needs no lock.
  auto silencer = [&tx](int i) {
    return [&tx, i](const std_msgs::Float64::ConstPtr& m) {
      if (!(m->data > 0.0) || !std::isfinite(m->data)) {
        ROS_ERROR("motor_sim: silence of %g s refused: must be a positive number", m->data);
        return;
      }
      const int64_t now = monotonicNs();
      tx[i].silence(now, now + static_cast<int64_t>(1e9 * m->data));
      ROS_WARN("motor_sim: %s controller's transmitter silent for %.3f s (counter paused)",
               i == 0 ? "right" : "left", m->data);
    };
  };
  ros::Subscriber silence_right = pnh.subscribe<std_msgs::Float64>("silence_right", 1, silencer(0));
  ros::Subscriber silence_left = pnh.subscribe<std_msgs::Float64>("silence_left", 1, silencer(1));

  SimulatedBase sim(robot, counts_per_rev);
  const int64_t feedback_ns = static_cast<int64_t>(1e9 / cfg.feedback_rate);
  const int64_t heartbeat_ns = static_cast<int64_t>(1e9 / cfg.heartbeat_rate);
  const int64_t truth_ns = static_cast<int64_t>(1e9 / cfg.ground_truth_rate);
  // [s] how far the controllers' sampling catches up after a stall of this process (the samples
  // owed are taken at their times and leave in a burst). Older samples are dropped, as a
  // controller whose transmit queue overflowed drops them, and its counter advances by them
  // (a counted gap: the sample clock keeps its phase, dropStaleSamples). Kept short: the base
  // stamps feedback on receipt, and a burst of stale samples would put that much lateness on
  // /odom's stamps.
  constexpr double kMaxFeedbackBacklog = 0.05;

  const int64_t start_mono_ns = monotonicNs();
  LoopClock loop_clock;
  ModelClock clock(sim, cfg.inner_rate, start_mono_ns);
  int64_t next_feedback_mono_ns = start_mono_ns, next_heartbeat_mono_ns = start_mono_ns,
          next_truth_mono_ns = start_mono_ns;
  std::array<BridgeMode, 2> mode{{BridgeMode::brake, BridgeMode::brake}};
  Eigen::Vector2d E = Eigen::Vector2d::Zero();

  while (ros::ok()) {
    // Sleep until a command frame arrives or the next event is due: a feedback, heartbeat or
    // ground-truth time, or a watchdog expiry. (Waking only for events keeps the simulator
    // cheap inside user-mode-linux, where every syscall is expensive.)
    ros::spinOnce();  // the silence requests
    int64_t next_event_mono_ns =
        std::min({next_feedback_mono_ns, next_heartbeat_mono_ns, next_truth_mono_ns});
    for (const FeedbackTransmitter& t : tx) {
      int64_t send_mono_ns = 0;
      if (t.nextSendTime(send_mono_ns))
        next_event_mono_ns = std::min(next_event_mono_ns, send_mono_ns);
    }
    for (const SimulatedMotorController& c : ctl) {
      int64_t expiry_mono_ns = 0;
      if (c.watchdogExpiry(expiry_mono_ns)) {
        next_event_mono_ns = std::min(next_event_mono_ns, expiry_mono_ns);
      }
    }
    const int64_t wait_ns = std::max<int64_t>(0, next_event_mono_ns - monotonicNs());
    const timespec timeout{wait_ns / 1000000000, wait_ns % 1000000000};
    pollfd pfd{can.fd(), POLLIN, 0};
    if (pfd.fd >= 0) {
      ppoll(&pfd, 1, &timeout, nullptr);
    } else {
      nanosleep(&timeout, nullptr);
    }
    const LoopClock::Now now = loop_clock.now();  // one clock read for both clocks
    const int64_t now_mono_ns = now.mono_ns;
    const int64_t now_real_ns = now.real_ns;
    // The command frames that arrived, each at its kernel receive stamp (the time it was on
    // the bus, whenever this thread woke up), as a controller's hardware takes it.
    if (!can.status().sendable() && can.checkLink() == LinkState::up) can.recover();
    std::array<Arrival, kMaxArrivals> arrivals;
    int n_arrivals = 0;
    int64_t earliest_mono_ns = clock.modelMonoNs();
    for (int n = 0; n < kMaxArrivals; ++n) {
      CanFrame frame;
      int64_t stamp_real_ns = 0;
      const ReceiveResult r = can.receive(frame, stamp_real_ns);
      if (r == ReceiveResult::would_block || r == ReceiveResult::failed) break;
      if (r != ReceiveResult::frame) continue;
      const int64_t t = now_mono_ns - std::max<int64_t>(0, now_real_ns - stamp_real_ns);
      earliest_mono_ns = std::min(std::max(t, earliest_mono_ns), now_mono_ns);
      arrivals[n_arrivals++] = Arrival{frame, earliest_mono_ns};
    }
    // The controllers sample on their own clock, every feedback period; after a stall longer
    // than kMaxFeedbackBacklog the older samples are dropped (counted). Commands and samples in
    // time order, the model advanced to each with the bridge state that held until then.
    const int64_t dropped =
        dropStaleSamples(now_mono_ns, feedback_ns, static_cast<int64_t>(1e9 * kMaxFeedbackBacklog),
                         next_feedback_mono_ns);
    for (FeedbackTransmitter& t : tx) t.drop(dropped);
    int a = 0;
    for (;;) {
      const bool command = a < n_arrivals;
      const bool sample = next_feedback_mono_ns <= now_mono_ns;
      if (!command && !sample) break;
      if (command && (!sample || arrivals[a].t_mono_ns <= next_feedback_mono_ns)) {
        const int64_t t = arrivals[a].t_mono_ns;
        clock.advanceTo(t, mode, E);
        for (SimulatedMotorController& c : ctl) c.receive(arrivals[a].frame, t);
        updateBridges(ctl, sim, t, mode, E);
        ++a;
      } else {
        clock.advanceTo(next_feedback_mono_ns, mode, E);
        sampleFeedback(ctl, tx, sim, next_feedback_mono_ns);
        next_feedback_mono_ns += feedback_ns;
      }
    }
    clock.advanceTo(now_mono_ns, mode, E);
    updateBridges(ctl, sim, now_mono_ns, mode, E);  // the watchdog, from now on

    // Heartbeat and the feedback frames due (sampled above, on schedule).
    // The heartbeat first: at start-up the base hears `boot` before the first sample.
    if (due(now_mono_ns, heartbeat_ns, 0, next_heartbeat_mono_ns)) {
      sendHeartbeats(can, ctl, tx, robot.supply_voltage, now_mono_ns);
    }
    sendDueFeedback(can, ctl, tx, now_mono_ns);
    if (due(now_mono_ns, truth_ns, 0, next_truth_mono_ns))
      truth.publish(sim.state(), clock.modelMonoNs());
  }
  ROS_INFO("motor_sim: %lu/%lu commands received, %lu/%lu lost (counter gaps)",
           static_cast<unsigned long>(ctl[0].commands()),
           static_cast<unsigned long>(ctl[1].commands()),
           static_cast<unsigned long>(ctl[0].lostCommands()),
           static_cast<unsigned long>(ctl[1].lostCommands()));
  return 0;
}
