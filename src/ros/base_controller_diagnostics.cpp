// base_controller's diagnostic statuses and their updater (base_controller_diagnostics.h).
#include "diff_drive_can/ros/base_controller_diagnostics.h"

#include <limits>
#include <string>

namespace diff_drive_can {

using diagnostic_msgs::DiagnosticStatus;
using diagnostic_updater::DiagnosticStatusWrapper;
using diagnostic_updater::FrequencyStatusParam;

const char* reactionText(LossReaction reaction) {
  return reaction == LossReaction::brake ? "0 V with Brake = 1 (the wheels are braked)"
                                         : "0 V with Enable = 0 (the wheels coast)";
}

void canLinkStatus(DiagnosticStatusWrapper& s, const MotorDriverStatus& st, bool bus_conflict,
                   const CanLinkOutages& outages, uint64_t send_failures, int64_t now_mono_ns) {
  if (bus_conflict) {
    s.summaryf(DiagnosticStatus::ERROR,
               "bus conflict: another sender on command id 0x%03X; controllers offline",
               st.last_foreign_command_id);
  } else if (!st.can.sendable()) {
    s.summaryf(DiagnosticStatus::ERROR, "%s for %.0f ms: not sending", toString(st.can.state),
               outages.downForMs(now_mono_ns));
  } else if (st.can.state == CanState::error_passive || st.can.error_warning) {
    s.summaryf(DiagnosticStatus::WARN, "%s: the bus has errors",
               st.can.state == CanState::error_passive ? "error-passive" : "error warning");
  } else if (outages.recentlyRecovered(now_mono_ns)) {
    s.summaryf(DiagnosticStatus::WARN, "recovered after %.0f ms (%s), %.1f s ago",
               outages.lastOutageMs(), toString(outages.lastOutageState()),
               outages.sinceRecovery(now_mono_ns));
  } else {
    s.summary(DiagnosticStatus::OK, toString(st.can.state));
  }
  s.add("message", st.can.message);
  s.add("outages", outages.outages());
  s.add("last outage [ms]", outages.lastOutageMs());
  s.add("foreign command frames", st.foreign_command_frames);
  s.add("malformed frames", st.malformed_frames);
  s.add("tx frames", st.can.tx_frames);
  s.add("tx queue full (dropped)", st.can.tx_queue_full);
  s.add("error frames", st.can.error_frames);
  s.add("bus-off count", st.can.bus_off_count);
  s.add("unknown frames", st.unknown_frames);
  s.add("ignored frames (extended, remote, short)", st.can.rx_ignored);
  s.add("rx frames", st.can.rx_frames);
  s.add("tx not ready (refused)", st.can.tx_not_ready);
  s.add("send failures", send_failures);
}

void motorControllersStatus(DiagnosticStatusWrapper& s, const WheelChannelState& r,
                            const WheelChannelState& l, LossReaction loss, int64_t now_real_ns) {
  const char* reaction = reactionText(loss);
  if (r.implausible || l.implausible) {
    const WheelChannelState& w = r.implausible ? r : l;
    s.summaryf(DiagnosticStatus::ERROR,
               "%s controller's feedback implausible (%s): both controllers get %s",
               r.implausible ? "right" : "left", toString(w.last_rejection), reaction);
  } else if (r.online(now_real_ns) && l.online(now_real_ns)) {
    s.summary(DiagnosticStatus::OK, "both online");
  } else {
    s.summaryf(DiagnosticStatus::ERROR, "%s controller offline: both controllers get %s",
               !r.online(now_real_ns) ? "right" : "left", reaction);
  }
  for (const WheelChannelState* w : {&r, &l}) {
    const std::string p = w == &r ? "right " : "left ";
    s.add(p + "online", w->online(now_real_ns));
    s.add(p + "rejected samples", w->rejected_samples);
    s.add(p + "rejected: tick rate", w->rejected_tick_rate);
    s.add(p + "rejected: counter", w->rejected_counter);
    s.add(p + "rejected: stamp", w->rejected_stamp);
    s.add(p + "implausible events", w->implausible_events);
    s.add(p + "baselines", w->baselines);
    s.add(p + "malformed frames", w->malformed_frames);
    s.add(p + "heartbeat age [s]",
          w->has_heartbeat ? 1e-9 * (now_real_ns - w->heartbeat_stamp_real_ns) : -1.0);
    s.add(p + "lost feedback frames", w->lost_feedback_frames);
    s.add(p + "status bits", static_cast<int>(w->status));
  }
}

void controlLoopStatus(DiagnosticStatusWrapper& s, const BaseControlOutput& last,
                       const BaseControlStatus& status, uint64_t overruns,
                       uint64_t rejected_commands) {
  if (last.state == BaseControlState::runaway) {
    s.summary(DiagnosticStatus::ERROR,
              "runaway: the wheels kept turning after the stop; both braked until at rest");
  } else {
    s.summary(DiagnosticStatus::OK, last.timed_out ? "cmd_vel timed out" : "running");
  }
  s.add("state", toString(last.state));
  s.add("periods", status.steps);
  s.add("overruns", overruns);
  s.add("offline events", status.offline_events);
  s.add("runaway events", status.runaway_events);
  s.add("rejected cmd_vel", rejected_commands);
  s.add("saturated right", last.saturated[0]);
  s.add("saturated left", last.saturated[1]);
}

BaseControllerDiagnostics::BaseControllerDiagnostics(const ros::NodeHandle& nh,
                                                     const ros::NodeHandle& pnh,
                                                     const Sources& sources, double control_rate,
                                                     double feedback_timeout)
    : sources_(sources),
      updater_(nh, pnh),
      loop_min_(0.9 * control_rate),
      loop_max_(1.1 * control_rate),
      feedback_min_(1.0 / feedback_timeout),
      feedback_max_(std::numeric_limits<double>::infinity()),
      loop_rate_(FrequencyStatusParam(&loop_min_, &loop_max_, 0.0, 5), "Control loop rate"),
      right_rate_(FrequencyStatusParam(&feedback_min_, &feedback_max_, 0.0, 5),
                  "Right controller feedback rate"),
      left_rate_(FrequencyStatusParam(&feedback_min_, &feedback_max_, 0.0, 5),
                 "Left controller feedback rate") {
  updater_.setHardwareID("diff_drive_can " + sources_.driver.config().interface);
  updater_.add("CAN link", [this](DiagnosticStatusWrapper& s) {
    canLinkStatus(s, sources_.driver.status(), sources_.driver.busConflict(realtimeNs()),
                  sources_.outages, sources_.send_failures, monotonicNs());
  });
  updater_.add(loop_rate_);
  updater_.add(right_rate_);
  updater_.add(left_rate_);
  updater_.add("Motor controllers", [this](DiagnosticStatusWrapper& s) {
    motorControllersStatus(s, sources_.driver.right(), sources_.driver.left(),
                           sources_.loop.parameters().on_controller_loss, realtimeNs());
  });
  updater_.add("Control loop", [this](DiagnosticStatusWrapper& s) {
    controlLoopStatus(s, sources_.last, sources_.loop.status(), sources_.schedule.overruns(),
                      sources_.cmd.rejected);
  });
}

void BaseControllerDiagnostics::tick() {
  loop_rate_.tick();
  const uint64_t r = sources_.driver.right().sequence, l = sources_.driver.left().sequence;
  for (; right_sequence_ < r; ++right_sequence_) right_rate_.tick();
  for (; left_sequence_ < l; ++left_sequence_) left_rate_.tick();
}

void BaseControllerDiagnostics::update(int64_t now_mono_ns) {
  if (now_mono_ns < next_check_mono_ns_) return;
  updater_.update();
  next_check_mono_ns_ = now_mono_ns + kCheckNs;
}

}  // namespace diff_drive_can
