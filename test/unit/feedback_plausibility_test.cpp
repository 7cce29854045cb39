// Plausibility of encoder feedback (feedback_plausibility.h) and the driver's frame-to-sample
// path fed frame by frame (MotorDriver::processFrame, no socket): forged jumps, replays,
// second senders and stale stamps are rejected and counted; a real gap is integrated; a
// controller whose stream stays implausible is offline until its stream is consistent again.
#include "diff_drive_can/core/protocol/feedback_plausibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../support/controller_frames.h"
#include "diff_drive_can/can/motor_driver.h"

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;                      // [ns]
constexpr int64_t kT0 = 1700000000LL * 1000000000LL;  // [ns, realtime] some epoch time

// A wheel at most 100 tick/s fast, 20 ms of receive jitter: over Δt the largest accepted
// step is 100·(Δt + 0.02) ticks, e.g. 2.5 ticks over 5 ms.
FeedbackPlausibilityLimits limits() {
  FeedbackPlausibilityLimits l;
  l.max_ticks_per_second = 100.0;
  l.jitter_s = 0.02;
  l.counter_window_ns = 100 * kMs;
  return l;
}

protocol::EncoderFeedback sample(int32_t ticks, uint8_t counter) {
  protocol::EncoderFeedback f;
  f.ticks = ticks;
  f.counter = counter;
  return f;
}

}  // namespace

TEST(FeedbackPlausibility, StepWithinTheRateBoundIsPlausible) {
  const FeedbackReference last{1000, 7, kT0};
  // 5 ms later: bound 100·0.025 = 2.5 ticks.
  EXPECT_EQ(checkFeedback(last, sample(1002, 8), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::plausible);
  EXPECT_EQ(checkFeedback(last, sample(998, 8), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::plausible);
  EXPECT_EQ(checkFeedback(last, sample(1003, 8), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::tick_rate);
  EXPECT_DOUBLE_EQ(maxPlausibleTickStep(limits(), 0.005), 2.5);
}

TEST(FeedbackPlausibility, AForgedJumpWithTheNextCounterIsRejected) {
  const FeedbackReference last{1000, 7, kT0};
  EXPECT_EQ(checkFeedback(last, sample(1000 + 1000000, 8), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::tick_rate);
}

TEST(FeedbackPlausibility, ALongGapAllowsTheMotionItCouldHoldAndIgnoresTheCounter) {
  const FeedbackReference last{1000, 7, kT0};
  // 2 s: up to 100·2.02 = 202 ticks; the counter wrapped (here: "backwards" by 7).
  EXPECT_EQ(checkFeedback(last, sample(1200, 0), kT0 + 2000 * kMs, limits()),
            FeedbackVerdict::plausible);
  EXPECT_EQ(checkFeedback(last, sample(1203, 0), kT0 + 2000 * kMs, limits()),
            FeedbackVerdict::tick_rate);
}

TEST(FeedbackPlausibility, CounterRepeatsAndStepsBackAreRejectedWithinTheWindow) {
  const FeedbackReference last{1000, 7, kT0};
  EXPECT_EQ(checkFeedback(last, sample(1000, 7), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::duplicate);
  EXPECT_EQ(checkFeedback(last, sample(1001, 7), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::counter_repeated);
  // A frame replayed from 100 frames ago: counter 7 − 100 (mod 256) = 163, a step of 156.
  EXPECT_EQ(checkFeedback(last, sample(1000, 163), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::counter_backwards);
  // Counter wrap 255 → 0 is a step forward of 1.
  const FeedbackReference at_wrap{1000, 255, kT0};
  EXPECT_EQ(checkFeedback(at_wrap, sample(1001, 0), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::plausible);
  // 127 frames lost is still forward; 128 is ambiguous, judged backwards.
  EXPECT_EQ(checkFeedback(last, sample(1000, 7 + 127), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::plausible);
  EXPECT_EQ(checkFeedback(last, sample(1000, 7 + 128), kT0 + 5 * kMs, limits()),
            FeedbackVerdict::counter_backwards);
}

TEST(FeedbackPlausibility, StampMustAdvance) {
  const FeedbackReference last{1000, 7, kT0};
  EXPECT_EQ(checkFeedback(last, sample(1000, 8), kT0, limits()),
            FeedbackVerdict::stamp_not_advancing);
  EXPECT_EQ(checkFeedback(last, sample(1000, 8), kT0 - 300 * kMs, limits()),
            FeedbackVerdict::stamp_not_advancing);
}

TEST(FeedbackPlausibility, WithoutARateBoundAnyStepPasses) {
  FeedbackPlausibilityLimits l = limits();
  l.max_ticks_per_second = 0.0;
  const FeedbackReference last{1000, 7, kT0};
  EXPECT_EQ(checkFeedback(last, sample(1000 + 1000000, 8), kT0 + 5 * kMs, l),
            FeedbackVerdict::plausible);
}

TEST(FeedbackPlausibility, TheRateBoundIsTheNoLoadSpeedOfTheMotor) {
  // A motor at 12 V with K = 0.02 N·m/A, R = 2 Ω, β = 1e-5 N·m·s/rad, gear 20: wheel side
  // ρ = 0.5 S, K_W = 0.4, β_W = 4e-3; W₀ = 0.5·0.4·12 / (0.5·0.16 + 0.004) = 2.4/0.084.
  RobotParameters p;
  p.supply_voltage = 12.0;
  for (MotorParameters* m : {&p.motor_right, &p.motor_left}) {
    m->torque_constant = 0.02;
    m->resistance = 2.0;
    m->viscous_friction = 1e-5;
    m->gear_ratio = 20.0;
  }
  const double W0 = 2.4 / 0.084;
  EXPECT_NEAR(noLoadWheelSpeed(p.motor_right, 12.0), W0, 1e-12);
  // Check the definition: at W₀ the motor's torque K_W·i = K_W·ρ·(E − K_W·W₀) equals β_W·W₀.
  EXPECT_NEAR(0.4 * 0.5 * (12.0 - 0.4 * W0), 4e-3 * W0, 1e-12);
  // 2048 counts per motor revolution, gear 20: 2048·20/2π ticks per wheel radian.
  EXPECT_NEAR(maxEncoderTickRate(p, 2048, 1.5), 1.5 * W0 * 2048 * 20 / (2 * M_PI), 1e-6);
  // The faster wheel sets it.
  p.motor_left.gear_ratio = 10.0;  // K_W halves, speed about doubles, ticks per rad halve
  const WheelMotor left = wheelSideMotor(p.motor_left);
  const double W0_left = left.rho * left.K * 12.0 / (left.rho * left.K * left.K + left.beta);
  EXPECT_NEAR(maxEncoderTickRate(p, 2048, 1.0),
              std::max(W0 * 2048 * 20, W0_left * 2048 * 10) / (2 * M_PI), 1e-6);
}

// ---- The driver's frame-to-sample path, frame by frame --------------------------------------

namespace {

constexpr uint8_t kRight = 1;
constexpr uint8_t kLeft = 2;
constexpr int64_t kPeriod = 5 * kMs;  // 200 Hz feedback

class DriverFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    MotorDriverConfig c;
    c.max_ticks_per_second = 100.0;  // same bound as above: 2.5 ticks per 5 ms period
    c.receive_jitter = 0.02;
    c.implausible_run = 3;
    driver_ = std::make_unique<MotorDriver>(c);
    ASSERT_TRUE(driver_->config().validate().empty());
  }
  void heartbeat(uint8_t node, int64_t t,
                 protocol::HeartbeatState state = protocol::HeartbeatState::enabled) {
    CanFrame f;
    ASSERT_TRUE(test::heartbeatFrame(node, f, state));
    driver_->processFrame(f, t);
  }
  void feedback(uint8_t node, int32_t ticks, uint8_t counter, int64_t t) {
    CanFrame f;
    ASSERT_EQ(protocol::encodeFeedback(node, sample(ticks, counter), f), protocol::CodecStatus::ok);
    driver_->processFrame(f, t);
  }
  /// A right controller moving 2 ticks per period from tick 0, counter from 0, n samples
  /// from t; returns the time of the next one.
  int64_t drive(int n, int64_t t, int32_t& ticks, uint8_t& counter) {
    for (int i = 0; i < n; ++i, t += kPeriod) {
      if (i % 20 == 0) heartbeat(kRight, t);  // 10 Hz
      feedback(kRight, ticks, counter, t);
      ticks += 2;
      ++counter;
    }
    return t;
  }
  std::unique_ptr<MotorDriver> driver_;
};

}  // namespace

TEST_F(DriverFrames, AForgedJumpIsRejectedCountedAndNotLostFrames) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(10, kT0, ticks, counter);
  const WheelChannelState before = driver_->right();
  feedback(kRight, ticks + 1000000, counter, t);  // the next counter, a jump of 10⁶ ticks
  const WheelChannelState after = driver_->right();
  EXPECT_EQ(after.rejected_samples, 1u);
  EXPECT_EQ(after.rejected_tick_rate, 1u);
  EXPECT_EQ(after.last_rejection, FeedbackVerdict::tick_rate);
  EXPECT_EQ(after.position_ticks, before.position_ticks);
  EXPECT_EQ(after.sequence, before.sequence);
  EXPECT_FALSE(after.implausible);
  // The real next sample (same counter as the forged one) continues: no frame lost.
  feedback(kRight, ticks, counter, t + kPeriod);
  EXPECT_EQ(driver_->right().position_ticks, before.position_ticks + 2);
  EXPECT_EQ(driver_->right().lost_feedback_frames, 0u);
  EXPECT_TRUE(driver_->right().online(t + kPeriod));
}

TEST_F(DriverFrames, ReplayedOldFramesAreRejected) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(150, kT0, ticks, counter);  // 0.75 s
  const int64_t position = driver_->right().position_ticks;
  // The frame of 0.5 s (100 periods) ago, five times: counter 100 back, ticks 200 back.
  for (int i = 0; i < 5; ++i) {
    feedback(kRight, ticks - 2 - 200, static_cast<uint8_t>(counter - 1 - 100), t + i * kMs);
  }
  EXPECT_EQ(driver_->right().rejected_samples, 5u);
  EXPECT_EQ(driver_->right().position_ticks, position);
  // Five in a row: a fault; the wheel is offline though its frames keep coming.
  EXPECT_TRUE(driver_->right().implausible);
  EXPECT_EQ(driver_->right().implausible_events, 1u);
  EXPECT_FALSE(driver_->right().online(t + 5 * kMs));
  // The real stream goes on from where it was: accepted again, no baseline.
  feedback(kRight, ticks, counter, t + 6 * kMs);
  EXPECT_FALSE(driver_->right().implausible);
  EXPECT_FALSE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().position_ticks, position + 2);
}

TEST_F(DriverFrames, ASecondSenderOnTheFeedbackIdIsRejected) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(10, kT0, ticks, counter);
  // Another controller with the same node id: its own count, its own counter.
  feedback(kRight, 50000, static_cast<uint8_t>(counter - 1), t);
  feedback(kRight, ticks, counter, t + kPeriod);
  EXPECT_EQ(driver_->right().rejected_samples, 1u);
  EXPECT_EQ(driver_->right().rejected_counter, 1u);
  EXPECT_EQ(driver_->right().position_ticks, ticks);
}

TEST_F(DriverFrames, AStreamThatStaysImplausibleIsFollowedAfterAConsistentRun) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(10, kT0, ticks, counter);
  const int64_t position = driver_->right().position_ticks;
  const uint64_t baselines = driver_->right().baselines;
  // The controller's count jumped by 5000 (a restart without a boot heartbeat) and goes
  // on from there: three consistent samples, each rejected against the old count...
  int32_t jumped = ticks + 5000;
  for (int i = 0; i < 2; ++i, t += kPeriod, jumped += 2, ++counter) {
    feedback(kRight, jumped, counter, t);
  }
  EXPECT_FALSE(driver_->right().implausible);
  feedback(kRight, jumped, counter, t);
  // ...the third raises the fault and, being the third consistent one, is the new baseline.
  EXPECT_FALSE(driver_->right().implausible);
  EXPECT_EQ(driver_->right().implausible_events, 1u);
  EXPECT_TRUE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().baselines, baselines + 1);
  EXPECT_EQ(driver_->right().position_ticks, position);  // the jump is not integrated
  EXPECT_EQ(driver_->right().ticks, jumped);
  feedback(kRight, jumped + 2, static_cast<uint8_t>(counter + 1), t + kPeriod);
  EXPECT_EQ(driver_->right().position_ticks, position + 2);
}

TEST_F(DriverFrames, AnOutageWithLapsedHeartbeatsIsIntegratedFromTheAbsoluteTicks) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(40, kT0, ticks, counter);
  const int64_t position = driver_->right().position_ticks;
  // 2 s without frames (heartbeats lapse too); the wheel rolled 150 ticks meanwhile
  // (75 tick/s, below the 100 tick/s bound); the first frame back comes before a heartbeat.
  t += 2000 * kMs;
  feedback(kRight, ticks + 150, static_cast<uint8_t>(counter + 99), t);
  EXPECT_FALSE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().position_ticks, position + 2 + 150);
  EXPECT_EQ(driver_->right().lost_feedback_frames, 0u);  // counter not judged over 2 s
}

TEST_F(DriverFrames, ABootHeartbeatStillMakesABaseline) {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t t = drive(10, kT0, ticks, counter);
  const int64_t position = driver_->right().position_ticks;
  heartbeat(kRight, t, protocol::HeartbeatState::boot);
  feedback(kRight, 0, 0, t + kPeriod);  // the restarted count, far from the old one
  EXPECT_TRUE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().position_ticks, position);
  EXPECT_EQ(driver_->right().rejected_samples, 0u);
}

TEST_F(DriverFrames, ForeignCommandsAreABusConflictUntilTheBusIsCleanLongEnough) {
  EXPECT_FALSE(driver_->busConflict(kT0));
  protocol::VoltageCommand cmd;
  cmd.voltage = -3.0;
  cmd.enable = true;
  CanFrame f;
  ASSERT_EQ(protocol::encodeCommand(kLeft, cmd, f), protocol::CodecStatus::ok);
  driver_->processFrame(f, kT0);
  EXPECT_TRUE(driver_->busConflict(kT0));
  EXPECT_EQ(driver_->status().foreign_command_frames, 1u);
  EXPECT_EQ(driver_->status().last_foreign_command_id, 0x202u);
  // bus_conflict_clear_time (default 1 s) after the last foreign frame: clean again.
  EXPECT_TRUE(driver_->busConflict(kT0 + 999 * kMs));
  EXPECT_FALSE(driver_->busConflict(kT0 + 1001 * kMs));
}

TEST(MotorDriverConfigPlausibility, NonsenseIsNamed) {
  MotorDriverConfig c;
  c.max_ticks_per_second = -1.0;
  c.implausible_run = 0;
  c.bus_conflict_clear_time = 0.0;
  const std::vector<std::string> errors = c.validate();
  auto has = [&](const char* key) {
    for (const auto& e : errors) {
      if (e.find(key) == 0) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("max_ticks_per_second"));
  EXPECT_TRUE(has("implausible_run"));
  EXPECT_TRUE(has("bus_conflict_clear_time"));
}
