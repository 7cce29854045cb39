// SimulatedMotorController: the watchdog (none yet, fresh, expiry exactly at watchdog_timeout),
// brake/coast/drive from the command flags, status bits latched until the heartbeat, the
// heartbeat state, feedback counters and lost commands, frames of other nodes ignored.
#include "diff_drive_can/core/simulation/simulated_motor_controller.h"

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "../support/controller_frames.h"
#include "diff_drive_can/core/simulation/feedback_transmitter.h"

using namespace diff_drive_can;

namespace {

constexpr uint8_t kNode = 1;
constexpr double kWatchdog = 0.05;           ///< [s]
constexpr int64_t kWatchdogNs = 50'000'000;  ///< the same [ns]
constexpr int64_t kT0 = 1'000'000'000;       ///< an arbitrary start time [ns]

CanFrame commandFrame(double voltage, bool enable, bool brake, uint8_t counter,
                      uint8_t node = kNode) {
  CanFrame f;
  EXPECT_TRUE(test::commandFrame(node, voltage, enable, brake, counter, f));
  return f;
}

}  // namespace

TEST(SimulatedMotorController, BrakesWithWatchdogBitBeforeTheFirstCommand) {
  SimulatedMotorController c(kNode, kWatchdog);
  const BridgeCommand b = c.update(kT0, false);
  EXPECT_EQ(b.mode, BridgeMode::brake);
  EXPECT_EQ(b.voltage, 0.0);
  EXPECT_EQ(c.status(), protocol::kStatusWatchdog);
  int64_t expiry = 0;
  EXPECT_FALSE(c.watchdogExpiry(expiry));  // nothing to wake up for
}

TEST(SimulatedMotorController, EnableDrivesBrakeOverridesEnableNeitherCoasts) {
  SimulatedMotorController c(kNode, kWatchdog);
  ASSERT_TRUE(c.receive(commandFrame(3.5, true, false, 0), kT0));
  BridgeCommand b = c.update(kT0, false);
  EXPECT_EQ(b.mode, BridgeMode::drive);
  EXPECT_DOUBLE_EQ(b.voltage, 3.5);
  EXPECT_EQ(c.status(), protocol::kStatusEnabled);
  // Brake = 1 with Enable = 1: brake (doc/can_protocol.md: "overrides Enable"), E = 0.
  ASSERT_TRUE(c.receive(commandFrame(3.5, true, true, 1), kT0 + 1000));
  b = c.update(kT0 + 1000, false);
  EXPECT_EQ(b.mode, BridgeMode::brake);
  EXPECT_EQ(b.voltage, 0.0);
  EXPECT_EQ(c.status(), 0);  // braking on command is not the watchdog
  // Enable = 0, Brake = 0: the bridge is off, the wheel coasts; the voltage is not applied.
  ASSERT_TRUE(c.receive(commandFrame(3.5, false, false, 2), kT0 + 2000));
  b = c.update(kT0 + 2000, false);
  EXPECT_EQ(b.mode, BridgeMode::coast);
  EXPECT_EQ(b.voltage, 0.0);
  EXPECT_EQ(c.status(), 0);
}

TEST(SimulatedMotorController, WatchdogFiresExactlyAfterItsTimeAndCommandsRearmIt) {
  SimulatedMotorController c(kNode, kWatchdog);
  ASSERT_TRUE(c.receive(commandFrame(2.0, true, false, 0), kT0));
  EXPECT_EQ(c.update(kT0, false).mode, BridgeMode::drive);
  int64_t expiry = 0;
  ASSERT_TRUE(c.watchdogExpiry(expiry));
  EXPECT_EQ(expiry, kT0 + kWatchdogNs);
  // Fresh while now − t_cmd < watchdog: 1 ns before the expiry still drives, at it brakes.
  EXPECT_EQ(c.update(kT0 + kWatchdogNs - 1, false).mode, BridgeMode::drive);
  const BridgeCommand b = c.update(kT0 + kWatchdogNs, false);
  EXPECT_EQ(b.mode, BridgeMode::brake);
  EXPECT_EQ(c.status(), protocol::kStatusWatchdog);
  EXPECT_FALSE(c.watchdogExpiry(expiry));  // fired: nothing left to wake up for
  // A command coasting (Enable = 0) also keeps the watchdog from firing: commands arrive.
  ASSERT_TRUE(c.receive(commandFrame(0.0, false, false, 1), kT0 + 2 * kWatchdogNs));
  EXPECT_EQ(c.update(kT0 + 3 * kWatchdogNs - 1, false).mode, BridgeMode::coast);
  EXPECT_EQ(c.status() & protocol::kStatusWatchdog, 0);
}

TEST(SimulatedMotorController, FirstHeartbeatAfterPowerUpSaysBoot) {
  SimulatedMotorController c(kNode, kWatchdog);
  ASSERT_TRUE(c.receive(commandFrame(1.0, true, false, 0), kT0));
  c.update(kT0, false);  // enabled already: the first heartbeat still says boot
  EXPECT_EQ(c.takeHeartbeat(12.0).state, protocol::HeartbeatState::boot);
  EXPECT_EQ(c.takeHeartbeat(12.0).state, protocol::HeartbeatState::enabled);
  EXPECT_EQ(c.takeHeartbeat(12.0).state, protocol::HeartbeatState::enabled);  // once only
}

TEST(SimulatedMotorController, StatusBitsLatchUntilTheHeartbeatButEnabledDoesNot) {
  SimulatedMotorController c(kNode, kWatchdog);
  c.takeHeartbeat(12.0);  // the power-up heartbeat (boot)
  c.update(kT0, false);   // watchdog (no command yet)
  ASSERT_TRUE(c.receive(commandFrame(20.0, true, false, 0), kT0 + 1000));
  c.update(kT0 + 1000, true);  // driving, the supply clipped E
  EXPECT_EQ(c.status(), protocol::kStatusEnabled | protocol::kStatusSaturated);
  c.update(kT0 + 2000, false);
  EXPECT_EQ(c.status(), protocol::kStatusEnabled);  // the live bits follow the state
  // The heartbeat carries everything since the previous one: Watchdog | Saturated, not Enabled.
  protocol::Heartbeat hb = c.takeHeartbeat(12.0);
  EXPECT_EQ(hb.errors, protocol::kStatusWatchdog | protocol::kStatusSaturated);
  EXPECT_EQ(hb.state, protocol::HeartbeatState::enabled);
  EXPECT_DOUBLE_EQ(hb.supply_voltage, 12.0);
  // ... and clears them: the next one has only what happened since.
  hb = c.takeHeartbeat(12.0);
  EXPECT_EQ(hb.errors, 0);
  c.update(kT0 + kWatchdogNs + 1000, false);  // the watchdog fires
  hb = c.takeHeartbeat(12.0);
  EXPECT_EQ(hb.errors, protocol::kStatusWatchdog);
  EXPECT_EQ(hb.state, protocol::HeartbeatState::disabled);
}

TEST(SimulatedMotorController, FeedbackCarriesStatusAndCountsOnlySentFrames) {
  SimulatedMotorController c(kNode, kWatchdog);
  c.update(kT0, false);
  protocol::EncoderFeedback fb = c.feedback(-123456, 0.75);
  EXPECT_EQ(fb.ticks, -123456);
  EXPECT_DOUBLE_EQ(fb.current, 0.75);
  EXPECT_EQ(fb.status, protocol::kStatusWatchdog);
  EXPECT_EQ(fb.counter, 0);
  EXPECT_EQ(c.feedback(0, 0.0).counter, 0);  // not sent: the counter stays
  for (int k = 0; k < 256; ++k) c.feedbackSent();
  EXPECT_EQ(c.feedback(0, 0.0).counter, 0);  // 256 frames: wrapped modulo 256
  c.feedbackSent();
  EXPECT_EQ(c.feedback(0, 0.0).counter, 1);
}

TEST(SimulatedMotorController, CountsLostCommandsAndIgnoresOtherFrames) {
  SimulatedMotorController c(kNode, kWatchdog);
  EXPECT_FALSE(c.receive(commandFrame(1.0, true, false, 0, kNode + 1), kT0));  // other node
  CanFrame feedback;
  protocol::EncoderFeedback fb;
  ASSERT_EQ(protocol::encodeFeedback(kNode, fb, feedback), protocol::CodecStatus::ok);
  EXPECT_FALSE(c.receive(feedback, kT0));                   // not a command
  EXPECT_EQ(c.update(kT0, false).mode, BridgeMode::brake);  // still none: watchdog
  // Counters 0, 1, 4, then 3: gaps 0, 2 (2 and 3 missing), then a step back.
  for (uint8_t n : {0, 1, 4}) ASSERT_TRUE(c.receive(commandFrame(1.0, true, false, n), kT0));
  EXPECT_EQ(c.commands(), 3u);
  EXPECT_EQ(c.lostCommands(), 2u);
  ASSERT_TRUE(c.receive(commandFrame(-1.0, true, false, 3), kT0));
  EXPECT_EQ(c.lostCommands(), 2u + 254u);  // counterGap(3, 4) = (3 − 4 − 1) mod 256 = 254
  EXPECT_DOUBLE_EQ(c.update(kT0, false).voltage, -1.0);  // the newest command wins
}

TEST(SimulatedMotorController, AStallDropsTheSamplesOlderThanTheBacklogAndKeepsThePhase) {
  // 5 ms period, 50 ms backlog. No stall: nothing dropped. A stall from 1.000 s (next sample
  // due then) to 1.2003 s: samples due at 1.000 .. 1.150 s (31) are older than the backlog and
  // dropped; 1.155 s is the first one kept, still on the 5 ms grid.
  int64_t next = 1000000000LL;
  EXPECT_EQ(dropStaleSamples(1040000000LL, 5000000LL, 50000000LL, next), 0);
  EXPECT_EQ(next, 1000000000LL);
  EXPECT_EQ(dropStaleSamples(1200300000LL, 5000000LL, 50000000LL, next), 31);
  EXPECT_EQ(next, 1155000000LL);
  EXPECT_LE(1200300000LL - next, 50000000LL);
  EXPECT_GT(1200300000LL - (next - 5000000LL), 50000000LL);
}

TEST(FeedbackTransmitter, DroppedSamplesAreReportedWithTheFrameAfterThemInOrder) {
  // Two frames queued (a 10 ms send delay), then 3 samples dropped, then one more: the counter
  // must count the 3 after the queued two, not before them.
  SendIrregularity send;
  FeedbackTransmitter tx(send);
  protocol::EncoderFeedback f;
  f.ticks = 1;
  tx.sample(f, 0);
  f.ticks = 2;
  tx.sample(f, 5000000LL);
  tx.drop(3);
  f.ticks = 6;
  tx.sample(f, 25000000LL);
  SimulatedMotorController c(kNode, kWatchdog);
  std::vector<std::pair<int32_t, int>> sent;  // (ticks, counter)
  protocol::EncoderFeedback out;
  int64_t dropped = -1;
  while (tx.take(30000000LL, out, &dropped)) {
    c.feedbackDropped(dropped);
    sent.emplace_back(out.ticks, c.feedbackCounter());
    c.feedbackSent();
  }
  ASSERT_EQ(sent.size(), 3u);
  EXPECT_EQ(sent[0], std::make_pair(1, 0));
  EXPECT_EQ(sent[1], std::make_pair(2, 1));
  EXPECT_EQ(sent[2], std::make_pair(6, 5));  // counters 2, 3, 4 were the dropped samples
}
