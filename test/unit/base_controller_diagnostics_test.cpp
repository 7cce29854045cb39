// base_controller's diagnostic statuses (base_controller_diagnostics.h), built from snapshots
// without a master: the level and summary each situation gives (bus conflict over an outage
// over bus errors over a recent recovery; implausible over offline; runaway), with the times
// derived from the stamps, and the counters the statuses carry.
#include "diff_drive_can/ros/base_controller_diagnostics.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

using namespace diff_drive_can;
using diagnostic_msgs::DiagnosticStatus;
using diagnostic_updater::DiagnosticStatusWrapper;

namespace {

constexpr int64_t kMs = 1000000;                        // [ns]
constexpr int64_t kMono = 7000 * kMs;                   // [ns, monotonic]
constexpr int64_t kReal = 1700000000LL * 1000000000LL;  // [ns, realtime]

std::string value(const DiagnosticStatusWrapper& s, const std::string& key) {
  for (const auto& kv : s.values) {
    if (kv.key == key) return kv.value;
  }
  return "<missing " + key + ">";
}

MotorDriverStatus readyStatus() {
  MotorDriverStatus st;
  st.can.state = CanState::ready;
  std::snprintf(st.can.message, sizeof st.can.message, "%s", "vcan0 ready");
  st.can.tx_frames = 42;
  return st;
}

/// A channel online at kReal: heartbeat 50 ms, feedback 5 ms old (timeouts 350 ms, 100 ms).
WheelChannelState onlineWheel() {
  WheelChannelState w;
  w.has_heartbeat = true;
  w.heartbeat_stamp_real_ns = kReal - 50 * kMs;
  w.heartbeat_timeout_ns = 350 * kMs;
  w.has_sample = true;
  w.stamp_real_ns = kReal - 5 * kMs;
  w.feedback_timeout_ns = 100 * kMs;
  return w;
}

}  // namespace

TEST(BaseControllerDiagnostics, ReactionTexts) {
  EXPECT_STREQ(reactionText(LossReaction::brake), "0 V with Brake = 1 (the wheels are braked)");
  EXPECT_STREQ(reactionText(LossReaction::coast), "0 V with Enable = 0 (the wheels coast)");
}

TEST(BaseControllerDiagnostics, CanLinkOkWithItsCounters) {
  CanLinkOutages outages(CanState::ready);
  DiagnosticStatusWrapper s;
  canLinkStatus(s, readyStatus(), false, outages, 7, kMono);
  EXPECT_EQ(s.level, DiagnosticStatus::OK);
  EXPECT_EQ(s.message, "ready");
  EXPECT_EQ(value(s, "message"), "vcan0 ready");
  EXPECT_EQ(value(s, "tx frames"), "42");
  EXPECT_EQ(value(s, "send failures"), "7");
  EXPECT_EQ(value(s, "outages"), "0");
}

TEST(BaseControllerDiagnostics, CanLinkOutageThenRecentRecovery) {
  CanLinkOutages outages(CanState::ready);
  outages.update(false, CanState::bus_off, kMono);
  MotorDriverStatus st = readyStatus();
  st.can.state = CanState::bus_off;
  DiagnosticStatusWrapper down;
  // 30 ms into the outage.
  canLinkStatus(down, st, false, outages, 0, kMono + 30 * kMs);
  EXPECT_EQ(down.level, DiagnosticStatus::ERROR);
  EXPECT_EQ(down.message, "bus_off for 30 ms: not sending");
  // It ended after 250 ms; 1.5 s later it is still a WARN (within 10 s), then OK.
  outages.update(true, CanState::ready, kMono + 250 * kMs);
  DiagnosticStatusWrapper recent;
  canLinkStatus(recent, readyStatus(), false, outages, 0, kMono + 1750 * kMs);
  EXPECT_EQ(recent.level, DiagnosticStatus::WARN);
  EXPECT_EQ(recent.message, "recovered after 250 ms (bus_off), 1.5 s ago");
  EXPECT_EQ(value(recent, "outages"), "1");
  EXPECT_EQ(value(recent, "last outage [ms]"), "250");
  DiagnosticStatusWrapper later;
  canLinkStatus(later, readyStatus(), false, outages, 0, kMono + 250 * kMs + 10001 * kMs);
  EXPECT_EQ(later.level, DiagnosticStatus::OK);
}

TEST(BaseControllerDiagnostics, CanLinkBusConflictOverEverythingElse) {
  CanLinkOutages outages(CanState::ready);
  MotorDriverStatus st = readyStatus();
  st.can.state = CanState::error_passive;
  DiagnosticStatusWrapper passive;
  canLinkStatus(passive, st, false, outages, 0, kMono);
  EXPECT_EQ(passive.level, DiagnosticStatus::WARN);
  EXPECT_EQ(passive.message, "error-passive: the bus has errors");
  st.last_foreign_command_id = 0x201;
  DiagnosticStatusWrapper conflict;
  canLinkStatus(conflict, st, true, outages, 0, kMono);
  EXPECT_EQ(conflict.level, DiagnosticStatus::ERROR);
  EXPECT_EQ(conflict.message,
            "bus conflict: another sender on command id 0x201; controllers offline");
}

TEST(BaseControllerDiagnostics, MotorControllers) {
  WheelChannelState r = onlineWheel(), l = onlineWheel();
  DiagnosticStatusWrapper ok;
  motorControllersStatus(ok, r, l, LossReaction::brake, kReal);
  EXPECT_EQ(ok.level, DiagnosticStatus::OK);
  EXPECT_EQ(ok.message, "both online");
  EXPECT_EQ(value(ok, "right online"), "True");
  EXPECT_EQ(value(ok, "left heartbeat age [s]"), "0.05");
  // The right one's feedback 150 ms old (> 100 ms): offline.
  r.stamp_real_ns = kReal - 150 * kMs;
  DiagnosticStatusWrapper offline;
  motorControllersStatus(offline, r, l, LossReaction::coast, kReal);
  EXPECT_EQ(offline.level, DiagnosticStatus::ERROR);
  EXPECT_EQ(offline.message,
            "right controller offline: both controllers get 0 V with Enable = 0 (the wheels "
            "coast)");
  EXPECT_EQ(value(offline, "right online"), "False");
  // The left one implausible: said first, with its last rejection.
  l.implausible = true;
  l.last_rejection = FeedbackVerdict::counter_repeated;
  DiagnosticStatusWrapper implausible;
  motorControllersStatus(implausible, r, l, LossReaction::brake, kReal);
  EXPECT_EQ(implausible.level, DiagnosticStatus::ERROR);
  EXPECT_EQ(implausible.message,
            "left controller's feedback implausible (counter repeated with other ticks): both "
            "controllers get 0 V with Brake = 1 (the wheels are braked)");
  // No heartbeat yet: the age reads −1.
  WheelChannelState silent;
  DiagnosticStatusWrapper none;
  motorControllersStatus(none, silent, l, LossReaction::brake, kReal);
  EXPECT_EQ(value(none, "right heartbeat age [s]"), "-1");
}

TEST(BaseControllerDiagnostics, ControlLoop) {
  BaseControlOutput out;
  BaseControlStatus status;
  status.steps = 12;
  out.state = BaseControlState::driving;
  out.timed_out = false;
  DiagnosticStatusWrapper running;
  controlLoopStatus(running, out, status, 3, 2);
  EXPECT_EQ(running.level, DiagnosticStatus::OK);
  EXPECT_EQ(running.message, "running");
  EXPECT_EQ(value(running, "periods"), "12");
  EXPECT_EQ(value(running, "overruns"), "3");
  EXPECT_EQ(value(running, "rejected cmd_vel"), "2");
  EXPECT_EQ(value(running, "state"), "driving");
  out.timed_out = true;
  DiagnosticStatusWrapper timed_out;
  controlLoopStatus(timed_out, out, status, 0, 0);
  EXPECT_EQ(timed_out.message, "cmd_vel timed out");
  out.state = BaseControlState::runaway;
  DiagnosticStatusWrapper runaway;
  controlLoopStatus(runaway, out, status, 0, 0);
  EXPECT_EQ(runaway.level, DiagnosticStatus::ERROR);
  EXPECT_EQ(runaway.message,
            "runaway: the wheels kept turning after the stop; both braked until at rest");
}
