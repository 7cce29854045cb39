// motor_sim's timing policy (motor_sim_timeline.h).
#include "diff_drive_can/core/simulation/motor_sim_timeline.h"

#include <algorithm>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {

SendIrregularity leftSend(SendIrregularity s) {
  ++s.seed;  // the two controllers' delays are independent
  return s;
}

int64_t periodNs(double rate) { return static_cast<int64_t>(1e9 / rate); }

}  // namespace

int64_t ArrivalStamper::arrival(int64_t stamp_real_ns) {
  const int64_t t = now_mono_ns_ - std::max<int64_t>(0, now_real_ns_ - stamp_real_ns);
  earliest_mono_ns_ = std::min(std::max(t, earliest_mono_ns_), now_mono_ns_);
  return earliest_mono_ns_;
}

bool PeriodicEvent::take(int64_t now_ns) {
  if (now_ns < next_ns_) return false;
  next_ns_ += period_ns_;
  if (next_ns_ < now_ns - max_backlog_ * period_ns_) next_ns_ = now_ns + period_ns_;
  return true;
}

std::vector<std::string> MotorSimTimingParameters::validate(const std::string& prefix) const {
  ParameterCheck check(prefix);
  check.positive("inner_rate", inner_rate);
  check.positive("feedback_rate", feedback_rate);
  check.positive("heartbeat_rate", heartbeat_rate);
  check.positive("ground_truth_rate", ground_truth_rate);
  check.positive("watchdog_timeout", watchdog_timeout);
  check.positive("max_feedback_backlog", max_feedback_backlog);
  check.append(send.validate(prefix));
  if (check.ok()) {
    check.atMost("feedback_rate", feedback_rate, inner_rate,
                 check.key("inner_rate") + " = " + ParameterCheck::text(inner_rate));
  }
  return check.errors();
}

MotorSimTimeline::MotorSimTimeline(const RobotParameters& robot, double encoder_counts_per_rev,
                                   const MotorSimTimingParameters& p, int64_t start_mono_ns)
    : base_(robot, encoder_counts_per_rev),
      clock_(base_, p.inner_rate, start_mono_ns),
      ctl_{{SimulatedMotorController(p.right_node_id, p.watchdog_timeout),
            SimulatedMotorController(p.left_node_id, p.watchdog_timeout)}},
      tx_{{FeedbackTransmitter(p.send), FeedbackTransmitter(leftSend(p.send))}},
      sample_period_ns_(periodNs(p.feedback_rate)),
      max_backlog_ns_(static_cast<int64_t>(1e9 * p.max_feedback_backlog)),
      next_sample_mono_ns_(start_mono_ns),
      heartbeat_(periodNs(p.heartbeat_rate), start_mono_ns),
      truth_(periodNs(p.ground_truth_rate), start_mono_ns) {}

void MotorSimTimeline::updateBridges(int64_t t_mono_ns) {
  for (int i = 0; i < 2; ++i) {
    const BridgeCommand bridge = ctl_[i].update(t_mono_ns, base_.saturated()[i]);
    mode_[i] = bridge.mode;
    E_(i) = bridge.voltage;
  }
}

void MotorSimTimeline::sample(int64_t t_mono_ns) {
  const auto ticks = base_.encoderTicks();
  const Eigen::Vector2d current = base_.currents();
  for (int i = 0; i < 2; ++i) tx_[i].sample(ctl_[i].feedback(ticks[i], current(i)), t_mono_ns);
}

void MotorSimTimeline::advance(const CommandArrival* arrivals, std::size_t n, int64_t now_mono_ns) {
  const int64_t dropped =
      dropStaleSamples(now_mono_ns, sample_period_ns_, max_backlog_ns_, next_sample_mono_ns_);
  for (FeedbackTransmitter& t : tx_) t.drop(dropped);
  std::size_t a = 0;
  for (;;) {
    const bool command = a < n;
    const bool sample_due = next_sample_mono_ns_ <= now_mono_ns;
    if (!command && !sample_due) break;
    if (command && (!sample_due || arrivals[a].t_mono_ns <= next_sample_mono_ns_)) {
      const int64_t t = arrivals[a].t_mono_ns;
      clock_.advanceTo(t, mode_, E_);
      for (SimulatedMotorController& c : ctl_) c.receive(arrivals[a].frame, t);
      updateBridges(t);
      ++a;
    } else {
      clock_.advanceTo(next_sample_mono_ns_, mode_, E_);
      sample(next_sample_mono_ns_);
      next_sample_mono_ns_ += sample_period_ns_;
    }
  }
  clock_.advanceTo(now_mono_ns, mode_, E_);
  updateBridges(now_mono_ns);  // the watchdog, from now on
}

int64_t MotorSimTimeline::nextEvent() const {
  int64_t next = std::min({next_sample_mono_ns_, heartbeat_.next(), truth_.next()});
  for (const FeedbackTransmitter& t : tx_) {
    int64_t send_mono_ns = 0;
    if (t.nextSendTime(send_mono_ns)) next = std::min(next, send_mono_ns);
  }
  for (const SimulatedMotorController& c : ctl_) {
    int64_t expiry_mono_ns = 0;
    if (c.watchdogExpiry(expiry_mono_ns)) next = std::min(next, expiry_mono_ns);
  }
  return next;
}

std::size_t MotorSimTimeline::heartbeatFrames(int64_t now_mono_ns, double supply_voltage_V,
                                              CanFrame frames[2]) {
  std::size_t n = 0;
  for (int i = 0; i < 2; ++i) {
    SimulatedMotorController& c = ctl_[i];
    if (tx_[i].silent(now_mono_ns)) continue;  // a silent transmitter sends nothing
    if (protocol::encodeHeartbeat(c.nodeId(), c.takeHeartbeat(supply_voltage_V), frames[n]) ==
        protocol::CodecStatus::ok) {
      ++n;
    }
  }
  return n;
}

bool MotorSimTimeline::takeFeedback(int64_t now_mono_ns, CanFrame frames[2], int owner[2],
                                    std::size_t& n) {
  n = 0;
  bool took = false;
  for (int i = 0; i < 2; ++i) {
    protocol::EncoderFeedback fb;
    int64_t dropped_before = 0;
    if (!tx_[i].take(now_mono_ns, fb, &dropped_before)) continue;
    took = true;
    ctl_[i].feedbackDropped(dropped_before);  // lost before this frame: a counted gap
    fb.counter = ctl_[i].feedbackCounter();
    if (protocol::encodeFeedback(ctl_[i].nodeId(), fb, frames[n]) == protocol::CodecStatus::ok) {
      owner[n++] = i;
    }
  }
  return took;
}

}  // namespace diff_drive_can
