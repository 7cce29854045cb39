// MotorSimTimeline, motor_sim's timing policy without a bus or a clock: the commands' arrival
// times (kernel stamp to the monotonic clock, clamped monotone, never before the model's time
// nor after now); heartbeat and ground-truth events without a burst after a stall; commands
// and samples applied in time order across a stall, bit for bit as if the simulator had woken
// every millisecond; a command at a sample's time applies before the sample; samples beyond
// the backlog dropped and counted in the next frame's counter; the silent transmitter's
// heartbeat; the next wake-up.
#include "diff_drive_can/core/simulation/motor_sim_timeline.h"

#include <gtest/gtest.h>

#include <vector>

#include "../support/controller_frames.h"

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;                         // [ns]
constexpr int64_t kT0 = 42 * 1000 * kMs;                 // [ns, monotonic] an arbitrary start
constexpr int64_t kReal0 = 1700000000LL * 1000000000LL;  // [ns, realtime] at kT0
constexpr uint8_t kRight = 1, kLeft = 2;
constexpr double kCountsPerRev = 2048;

CanFrame command(uint8_t node, double voltage, bool enable, bool brake, uint8_t counter) {
  CanFrame f;
  EXPECT_TRUE(test::commandFrame(node, voltage, enable, brake, counter, f));
  return f;
}

MotorSimTimingParameters params() {
  MotorSimTimingParameters p;  // 1 kHz model, 200 Hz feedback (5 ms), 50 ms watchdog
  p.right_node_id = kRight;
  p.left_node_id = kLeft;
  return p;
}

struct Sample {
  int owner;
  protocol::EncoderFeedback fb;
};

/// Every feedback frame due at now, each marked sent, decoded.
std::vector<Sample> takeAll(MotorSimTimeline& sim, int64_t now) {
  std::vector<Sample> out;
  CanFrame frames[2];
  int owner[2];
  std::size_t n = 0;
  while (sim.takeFeedback(now, frames, owner, n)) {
    for (std::size_t k = 0; k < n; ++k) {
      Sample s{owner[k], {}};
      EXPECT_EQ(protocol::decodeFeedback(frames[k], owner[k] == 0 ? kRight : kLeft, s.fb),
                protocol::CodecStatus::ok);
      out.push_back(s);
      sim.feedbackSent(owner[k]);
    }
  }
  return out;
}

std::vector<Sample> rightOnly(const std::vector<Sample>& all) {
  std::vector<Sample> r;
  for (const Sample& s : all) {
    if (s.owner == 0) r.push_back(s);
  }
  return r;
}

/// Both wheels driven at 3 V from 7 ms, braked from 13 ms (each command to both nodes).
std::vector<CommandArrival> driveThenBrake() {
  return {{command(kRight, 3.0, true, false, 0), kT0 + 7 * kMs},
          {command(kLeft, 3.0, true, false, 0), kT0 + 7 * kMs},
          {command(kRight, 0.0, false, true, 1), kT0 + 13 * kMs},
          {command(kLeft, 0.0, false, true, 1), kT0 + 13 * kMs}};
}

}  // namespace

TEST(ArrivalStamper, ReceiveStampsToTheMonotonicClockClampedMonotoneAndNotAfterNow) {
  // Woken at 1000 ms monotonic = kReal0 + 1000 ms realtime; the model is at 980 ms.
  ArrivalStamper s(kT0 + 980 * kMs, kT0 + 1000 * kMs, kReal0 + 1000 * kMs);
  EXPECT_EQ(s.arrival(kReal0 + 990 * kMs), kT0 + 990 * kMs);  // 10 ms ago
  EXPECT_EQ(s.arrival(kReal0 + 985 * kMs), kT0 + 990 * kMs);  // stamped earlier: not before
  EXPECT_EQ(s.arrival(kReal0 + 995 * kMs), kT0 + 995 * kMs);
  EXPECT_EQ(s.arrival(kReal0 + 1010 * kMs), kT0 + 1000 * kMs);  // a stamp after now: now
  ArrivalStamper late(kT0 + 980 * kMs, kT0 + 1000 * kMs, kReal0 + 1000 * kMs);
  EXPECT_EQ(late.arrival(kReal0 + 900 * kMs), kT0 + 980 * kMs);  // before the model: its time
}

TEST(PeriodicEvent, DueEveryPeriodAndRestartsFromNowAfterAStall) {
  PeriodicEvent e(100 * kMs, kT0);
  EXPECT_TRUE(e.take(kT0));
  EXPECT_FALSE(e.take(kT0 + 50 * kMs));
  EXPECT_TRUE(e.take(kT0 + 100 * kMs));
  EXPECT_EQ(e.next(), kT0 + 200 * kMs);
  // A stall to 550 ms: one event, not four, and the next a period from now.
  EXPECT_TRUE(e.take(kT0 + 550 * kMs));
  EXPECT_EQ(e.next(), kT0 + 650 * kMs);
  EXPECT_FALSE(e.take(kT0 + 600 * kMs));
}

TEST(MotorSimTimingParameters, ValidateNamesTheKey) {
  EXPECT_TRUE(params().validate().empty());
  MotorSimTimingParameters p = params();
  p.feedback_rate = 2000.0;  // above inner_rate 1000
  const auto errors = p.validate("/motor_sim/");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("/motor_sim/feedback_rate = 2000"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("/motor_sim/inner_rate = 1000"), std::string::npos) << errors[0];
}

TEST(MotorSimTimeline, CommandsAndSamplesInTimeOrderAcrossAStall) {
  // One wake-up 20 ms after the start (a stall): samples at 0, 5, 10, 15, 20 ms, commands at
  // 7 ms (drive) and 13 ms (brake), applied in between.
  MotorSimTimeline sim(RobotParameters(), kCountsPerRev, params(), kT0);
  const std::vector<CommandArrival> arrivals = driveThenBrake();
  sim.advance(arrivals.data(), arrivals.size(), kT0 + 20 * kMs);
  EXPECT_EQ(sim.modelMonoNs(), kT0 + 20 * kMs);
  const std::vector<Sample> right = rightOnly(takeAll(sim, kT0 + 20 * kMs));
  ASSERT_EQ(right.size(), 5u);
  // 0, 5 ms: no command yet (the watchdog brakes), at rest: no current.
  EXPECT_EQ(right[0].fb.status, protocol::kStatusWatchdog);
  EXPECT_EQ(right[1].fb.status, protocol::kStatusWatchdog);
  EXPECT_EQ(right[1].fb.current, 0.0);
  // 10 ms: driving since 7 ms: Enabled, current into the motor (i = ρ·(E − K_W·W) > 0).
  EXPECT_EQ(right[2].fb.status, protocol::kStatusEnabled);
  EXPECT_GT(right[2].fb.current, 0.0);
  // 15, 20 ms: braked since 13 ms: no bit, the back-EMF drives the current backwards.
  EXPECT_EQ(right[3].fb.status, 0);
  EXPECT_LT(right[3].fb.current, 0.0);
  EXPECT_EQ(right[4].fb.status, 0);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(right[k].fb.counter, k);  // consecutive: nothing lost
}

TEST(MotorSimTimeline, AStallWithinTheBacklogChangesNothing) {
  // The same commands, one simulator woken every millisecond, the other once after 20 ms: the
  // same frames and the same state, bit for bit (every step lies on the 1 ms grid).
  MotorSimTimeline stalled(RobotParameters(), kCountsPerRev, params(), kT0);
  MotorSimTimeline awake(RobotParameters(), kCountsPerRev, params(), kT0);
  const std::vector<CommandArrival> arrivals = driveThenBrake();
  stalled.advance(arrivals.data(), arrivals.size(), kT0 + 20 * kMs);
  const std::vector<Sample> a = takeAll(stalled, kT0 + 20 * kMs);
  std::vector<Sample> b;
  std::size_t next = 0;
  for (int64_t t = kT0; t <= kT0 + 20 * kMs; t += kMs) {
    std::size_t n = 0;
    while (next + n < arrivals.size() && arrivals[next + n].t_mono_ns <= t) ++n;
    awake.advance(arrivals.data() + next, n, t);
    next += n;
    for (const Sample& s : takeAll(awake, t)) b.push_back(s);
  }
  ASSERT_EQ(a.size(), 10u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].owner, b[k].owner) << k;
    EXPECT_EQ(a[k].fb.ticks, b[k].fb.ticks) << k;
    EXPECT_EQ(a[k].fb.current, b[k].fb.current) << k;
    EXPECT_EQ(a[k].fb.status, b[k].fb.status) << k;
    EXPECT_EQ(a[k].fb.counter, b[k].fb.counter) << k;
  }
  EXPECT_EQ(stalled.base().state(), awake.base().state());
  EXPECT_NE(stalled.base().state()(0), 0.0);  // it moved
}

TEST(MotorSimTimeline, ACommandAtASampleTimeAppliesBeforeTheSample) {
  MotorSimTimeline sim(RobotParameters(), kCountsPerRev, params(), kT0);
  const std::vector<CommandArrival> arrivals{{command(kRight, 3.0, true, false, 0), kT0 + 5 * kMs}};
  sim.advance(arrivals.data(), arrivals.size(), kT0 + 5 * kMs);
  const std::vector<Sample> right = rightOnly(takeAll(sim, kT0 + 5 * kMs));
  ASSERT_EQ(right.size(), 2u);  // 0 and 5 ms
  EXPECT_EQ(right[0].fb.status, protocol::kStatusWatchdog);
  EXPECT_EQ(right[1].fb.status, protocol::kStatusEnabled);
}

TEST(MotorSimTimeline, SamplesBeyondTheBacklogAreDroppedAndCounted) {
  // A 100 ms stall: samples were due at 0, 5, ..., 100 ms; those more than 50 ms old (0..45 ms,
  // (100 − 50 − 0 + 5 − 1)/5 = 10 of them) are dropped; 50..100 ms (11) leave in a burst, the
  // first with counter 10 (the base sees 10 lost frames), then consecutive.
  MotorSimTimeline sim(RobotParameters(), kCountsPerRev, params(), kT0);
  sim.advance(nullptr, 0, kT0 + 100 * kMs);
  const std::vector<Sample> right = rightOnly(takeAll(sim, kT0 + 100 * kMs));
  ASSERT_EQ(right.size(), 11u);
  for (int k = 0; k < 11; ++k) EXPECT_EQ(right[k].fb.counter, 10 + k);
  EXPECT_EQ(sim.nextSampleMonoNs(), kT0 + 105 * kMs);
}

TEST(MotorSimTimeline, NextEventAndHeartbeats) {
  MotorSimTimeline sim(RobotParameters(), kCountsPerRev, params(), kT0);
  EXPECT_EQ(sim.nextEvent(), kT0);  // everything is due at the start
  sim.advance(nullptr, 0, kT0);
  ASSERT_TRUE(sim.heartbeatDue(kT0));
  CanFrame frames[2];
  ASSERT_EQ(sim.heartbeatFrames(kT0, 12.0, frames), 2u);
  protocol::Heartbeat hb;
  ASSERT_EQ(protocol::decodeHeartbeat(frames[0], kRight, hb), protocol::CodecStatus::ok);
  EXPECT_EQ(hb.state, protocol::HeartbeatState::boot);
  EXPECT_TRUE(sim.groundTruthDue(kT0));
  EXPECT_EQ(takeAll(sim, kT0).size(), 2u);
  // Next: the sample at 5 ms (heartbeat at 100 ms, ground truth at 20 ms).
  EXPECT_EQ(sim.nextEvent(), kT0 + 5 * kMs);
  // A command at 1 ms: its watchdog expires at 51 ms, later than the sample; a silent right
  // transmitter sends no heartbeat.
  const std::vector<CommandArrival> arrivals{{command(kRight, 1.0, true, false, 0), kT0 + kMs}};
  sim.advance(arrivals.data(), arrivals.size(), kT0 + 2 * kMs);
  EXPECT_EQ(sim.nextEvent(), kT0 + 5 * kMs);
  sim.silence(0, kT0, kT0 + 1000 * kMs);
  ASSERT_EQ(sim.heartbeatFrames(kT0 + 2 * kMs, 12.0, frames), 1u);
  ASSERT_EQ(protocol::decodeHeartbeat(frames[0], kLeft, hb), protocol::CodecStatus::ok);
}
