// The ROS glue from the driver to WheelStates (wheel_state_conversion.h), fed with real frames
// through the real MotorDriver (processFrame, no socket, no master: it only builds messages):
// one message per new pair of samples, angles = unwrapped ticks / ticks per radian, the kernel
// stamps, the baseline flags; one wheel offline (its feedback and heartbeats lapse, or its
// stream turns implausible): the message says so, the other wheel's data stays right, and the
// missing wheel's last sample is never presented as fresh; when it returns, a baseline is never
// lost, even when the loop reads two of its samples at once (200 Hz feedback, 100 Hz loop).
// Each message also goes into WheelAngleFeed + Odometry as odometry_node feeds them, so that
// a test shows what a flag means for the pose: a gap held and then integrated whole, a
// restart's gap dropped without a turn.
#include "diff_drive_can/ros/wheel_state_conversion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "../support/controller_frames.h"
#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/odometry/odometry.h"
#include "diff_drive_can/core/odometry/wheel_angle_feed.h"

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;                      // [ns]
constexpr int64_t kT0 = 1700000000LL * 1000000000LL;  // [ns, realtime] some epoch time
constexpr int64_t kPeriod = 5 * kMs;                  // 200 Hz feedback, as motor_sim
constexpr uint8_t kRight = 1;
constexpr uint8_t kLeft = 2;
constexpr double kCountsPerRev = 2048.0;  // [count/motor rev]
constexpr double kGearRight = 10.0;       // [motor rev/wheel rev]
constexpr double kGearLeft = 20.0;        // unequal, so that a mixed-up wheel shows
// Ticks per wheel radian: 2048·10/(2π) ≈ 3259.5 (right), 2048·20/(2π) ≈ 6519.0 (left).
const double kTprRight = kCountsPerRev * kGearRight / (2.0 * M_PI);
const double kTprLeft = kCountsPerRev * kGearLeft / (2.0 * M_PI);
// Both wheels turn at one wheel speed (driving straight): 10 ticks (right) and 20 ticks (left)
// per 5 ms period, i.e. 2000 and 4000 tick/s, both 2000/3259.5 = 0.6136 rad/s.
constexpr int32_t kStepRight = 10;                                                  // [tick/period]
constexpr int32_t kStepLeft = 20;                                                   // [tick/period]
constexpr double kWheelSpeed = 2.0 * M_PI * 2000.0 / (kCountsPerRev * kGearRight);  // [rad/s]
constexpr double kAngleTol = 1e-12;  // [rad] ticks/tpr in double, ticks < 10⁶
constexpr double kSpeedTol = 1e-9;   // [rad/s] Δticks/tpr over Δt of a few ms
constexpr double kPoseTol = 1e-9;    // [m], [rad] a few exact arcs (straight lines)
constexpr double kRadius = 0.05;     // [m] r_D = r_E, DiffDriveGeometry's default

RobotParameters robot() {
  RobotParameters p;
  p.motor_right.gear_ratio = kGearRight;
  p.motor_left.gear_ratio = kGearLeft;
  return p;
}

bool allFinite(const WheelState& w) {
  return std::isfinite(w.position) && std::isfinite(w.velocity) && std::isfinite(w.current);
}

/// A realtime stamp [ns] as ros::Time.
ros::Time stampOf(int64_t t_ns) { return ros::Time().fromNSec(static_cast<uint64_t>(t_ns)); }

/// One wheel's controller on the bus: its ticks and counter advance one step per frame.
struct Controller {
  uint8_t node;
  int32_t ticks;
  int32_t step;
  uint8_t counter = 0;
  double current = 0.0;
};

class Assembler : public ::testing::Test {
 protected:
  void SetUp() override {
    MotorDriverConfig c;
    // base_controller's setting: a rate bound, here 10000 tick/s (above both wheels' rates;
    // over a 0.6 s gap up to 10000·(0.6 + 0.02) = 6200 ticks are plausible).
    c.max_ticks_per_second = 10000.0;
    driver_ = std::make_unique<MotorDriver>(c);
    ASSERT_TRUE(driver_->config().validate().empty());
  }
  void heartbeat(uint8_t node, int64_t t,
                 protocol::HeartbeatState state = protocol::HeartbeatState::enabled) {
    CanFrame f;
    ASSERT_TRUE(test::heartbeatFrame(node, f, state, 0.0));
    driver_->processFrame(f, t);
  }
  /// One feedback frame of `c` at t, then advances c's ticks and counter.
  void feedback(Controller& c, int64_t t) {
    CanFrame f;
    ASSERT_TRUE(test::feedbackFrame(c.node, c.ticks, c.counter, f, c.current, 0));
    driver_->processFrame(f, t);
    c.ticks += c.step;
    ++c.counter;
  }
  /// One loop period: a message when due, which then goes into odometry as odometry_node
  /// feeds it (baseline if either wheel's, integrated only when both are online).
  bool update(int64_t now) {
    if (!assembler_.update(*driver_, tpr_, now, msg_)) return false;
    feed_.add(odometry_, Eigen::Vector2d(msg_.right.position, msg_.left.position),
              static_cast<int64_t>(msg_.header.stamp.toNSec()),
              msg_.right.baseline || msg_.left.baseline, msg_.right.online && msg_.left.online);
    return true;
  }

  std::unique_ptr<MotorDriver> driver_;
  const TicksPerRadian tpr_{robot(), kCountsPerRev};
  WheelStatesAssembler assembler_;
  WheelStates msg_;
  Odometry odometry_;  // r_D = r_E = 0.05 m, b = 0.30 m
  WheelAngleFeed feed_;
  Controller right_{kRight, 1000, kStepRight};
  Controller left_{kLeft, -500, kStepLeft};
};

}  // namespace

TEST(TicksPerRadian, CountsTimesGearOverTwoPi) {
  const TicksPerRadian tpr(robot(), kCountsPerRev);
  EXPECT_DOUBLE_EQ(tpr.right, kTprRight);  // 20480/(2π)
  EXPECT_DOUBLE_EQ(tpr.left, kTprLeft);    // 40960/(2π)
}

TEST(ToWheelStateMsg, FieldsFromTheChannel) {
  WheelChannelState w;
  w.has_sample = true;
  w.ticks = -7;
  w.position_ticks = 4294967289LL;  // unwrapped: 2^32 − 7, the raw count wrapped once
  w.stamp_real_ns = kT0 + 10 * kMs;
  w.has_previous = true;
  w.previous_position_ticks = 4294967289LL - 40;
  w.previous_stamp_real_ns = kT0;
  w.current = 1.25;
  w.status = 0x05;
  w.counter = 200;
  w.baseline = false;
  w.has_heartbeat = true;
  w.heartbeat_stamp_real_ns = kT0;
  w.heartbeat_timeout_ns = 350 * kMs;
  w.feedback_timeout_ns = 100 * kMs;
  WheelState m;
  toWheelStateMsg(w, kTprRight, kT0 + 20 * kMs, m);
  EXPECT_EQ(m.stamp, stampOf(kT0 + 10 * kMs));
  EXPECT_EQ(m.ticks, -7);
  // Position from the unwrapped count, not the raw one: (2^32 − 7)/3259.5 ≈ 1.318e6 rad.
  EXPECT_NEAR(m.position, 4294967289.0 / kTprRight, 1e-6);
  // 40 ticks in 10 ms: 40/3259.5/0.01 = 1.2272 rad/s.
  EXPECT_NEAR(m.velocity, 40.0 / kTprRight / 0.010, kSpeedTol);
  EXPECT_DOUBLE_EQ(m.current, 1.25);
  EXPECT_EQ(m.status, 0x05);
  EXPECT_EQ(m.counter, 200);
  EXPECT_FALSE(m.baseline);
  // Heartbeat 20 ms old (≤ 350 ms), feedback 10 ms old (≤ 100 ms): online.
  EXPECT_TRUE(m.online);
  // 110 ms after the sample the feedback is late (> 100 ms): offline.
  toWheelStateMsg(w, kTprRight, kT0 + 110 * kMs + 1, m);
  EXPECT_FALSE(m.online);
}

TEST(ToWheelStateMsg, NoPreviousSampleMeansZeroSpeedNotNaN) {
  WheelChannelState w;  // never sampled: stamp 0, no previous
  WheelState m;
  toWheelStateMsg(w, kTprLeft, kT0, m);
  EXPECT_TRUE(allFinite(m));
  EXPECT_EQ(m.velocity, 0.0);
  EXPECT_FALSE(m.online);
  // Equal stamps (Δt = 0) never divide by zero.
  w.has_sample = w.has_previous = true;
  w.position_ticks = 10;
  w.previous_position_ticks = 0;
  w.stamp_real_ns = w.previous_stamp_real_ns = kT0;
  toWheelStateMsg(w, kTprLeft, kT0, m);
  EXPECT_TRUE(allFinite(m));
  EXPECT_EQ(m.velocity, 0.0);
}

TEST_F(Assembler, BothOnlineOneMessagePerNewPair) {
  int64_t t = kT0;
  heartbeat(kRight, t);
  heartbeat(kLeft, t);
  // First pair: right at t, left 1 ms later.
  right_.current = 0.5;
  left_.current = -0.25;
  feedback(right_, t);
  feedback(left_, t + 1 * kMs);
  ASSERT_TRUE(update(t + 2 * kMs));
  EXPECT_TRUE(msg_.right.online);
  EXPECT_TRUE(msg_.left.online);
  // The first sample of each wheel is its baseline.
  EXPECT_TRUE(msg_.right.baseline);
  EXPECT_TRUE(msg_.left.baseline);
  EXPECT_EQ(msg_.right.ticks, 1000);
  EXPECT_EQ(msg_.left.ticks, -500);
  // Angles from the first counts: 1000/3259.5 = 0.3068 rad, −500/6519.0 = −0.0767 rad.
  EXPECT_NEAR(msg_.right.position, 1000.0 / kTprRight, kAngleTol);
  EXPECT_NEAR(msg_.left.position, -500.0 / kTprLeft, kAngleTol);
  // No previous sample: speed 0.
  EXPECT_EQ(msg_.right.velocity, 0.0);
  EXPECT_EQ(msg_.left.velocity, 0.0);
  EXPECT_DOUBLE_EQ(msg_.right.current, 0.5);
  EXPECT_DOUBLE_EQ(msg_.left.current, -0.25);
  EXPECT_EQ(msg_.right.counter, 0);
  EXPECT_EQ(msg_.left.counter, 0);
  // The kernel stamps; the header holds the later one (left's, t + 1 ms).
  EXPECT_EQ(msg_.right.stamp, stampOf(t));
  EXPECT_EQ(msg_.left.stamp, stampOf(t + 1 * kMs));
  EXPECT_EQ(msg_.header.stamp, msg_.left.stamp);
  // Nothing new: no message.
  EXPECT_FALSE(update(t + 3 * kMs));

  // Second pair, one period later. Right alone is not a pair: no message until left's comes.
  t += kPeriod;
  feedback(right_, t);
  EXPECT_FALSE(update(t + 500000));
  feedback(left_, t + 2 * kMs);
  ASSERT_TRUE(update(t + 3 * kMs));
  EXPECT_FALSE(msg_.right.baseline);
  EXPECT_FALSE(msg_.left.baseline);
  // 1010 and −480 ticks: one step each since the first sample.
  EXPECT_EQ(msg_.right.ticks, 1010);
  EXPECT_EQ(msg_.left.ticks, -480);
  EXPECT_NEAR(msg_.right.position, 1010.0 / kTprRight, kAngleTol);
  EXPECT_NEAR(msg_.left.position, -480.0 / kTprLeft, kAngleTol);
  // Right: 10 ticks over its 5 ms = 0.6136 rad/s; left: 20 ticks over its 6 ms (t + 1 ms →
  // t + 5 ms + 2 ms), 20/6519.0/0.006 = 0.5113 rad/s: each from its own stamps.
  EXPECT_NEAR(msg_.right.velocity, kWheelSpeed, kSpeedTol);
  EXPECT_NEAR(msg_.left.velocity, 20.0 / kTprLeft / 0.006, kSpeedTol);
  EXPECT_EQ(msg_.right.counter, 1);
  EXPECT_EQ(msg_.left.counter, 1);
  EXPECT_EQ(msg_.header.stamp, stampOf(t + 2 * kMs));
  EXPECT_TRUE(allFinite(msg_.right));
  EXPECT_TRUE(allFinite(msg_.left));

  // Two periods read at once (a 100 Hz loop on 200 Hz feedback): one message, the latest
  // samples (counters 3), the speed from the last two samples.
  for (int i = 0; i < 2; ++i) {
    t += kPeriod;
    feedback(right_, t);
    feedback(left_, t);
  }
  ASSERT_TRUE(update(t + 1 * kMs));
  EXPECT_FALSE(update(t + 2 * kMs));
  EXPECT_EQ(msg_.right.counter, 3);
  EXPECT_EQ(msg_.left.counter, 3);
  EXPECT_NEAR(msg_.right.position, (1000.0 + 3 * kStepRight) / kTprRight, kAngleTol);
  EXPECT_NEAR(msg_.left.position, (-500.0 + 3 * kStepLeft) / kTprLeft, kAngleTol);
  EXPECT_NEAR(msg_.right.velocity, kWheelSpeed, kSpeedTol);
  EXPECT_NEAR(msg_.left.velocity, kWheelSpeed, kSpeedTol);
  EXPECT_FALSE(msg_.right.baseline);
  EXPECT_FALSE(msg_.left.baseline);
}

TEST_F(Assembler, AWheelNeverSeenIsOfflineAndTheOtherPublishes) {
  heartbeat(kRight, kT0);
  feedback(right_, kT0);
  // Left has sent nothing: offline, so right's sample alone is due.
  ASSERT_TRUE(update(kT0 + 1 * kMs));
  EXPECT_TRUE(msg_.right.online);
  EXPECT_FALSE(msg_.left.online);
  EXPECT_FALSE(msg_.left.baseline);  // no sample, so no baseline either
  EXPECT_EQ(msg_.left.position, 0.0);
  EXPECT_EQ(msg_.left.stamp, ros::Time(0));
  EXPECT_NEAR(msg_.right.position, 1000.0 / kTprRight, kAngleTol);
  EXPECT_EQ(msg_.header.stamp, msg_.right.stamp);
  EXPECT_TRUE(allFinite(msg_.left));
}

// Left's controller falls silent (feedback and heartbeats) for 0.6 s mid-drive while right
// keeps reporting, then resumes without a restart.
TEST_F(Assembler, OneWheelOfflineThenBackWithoutRestart) {
  int64_t t = kT0;
  int messages = 0;
  // 100 ms of both wheels, heartbeats at 10 Hz, one update per pair.
  for (int i = 0; i < 20; ++i, t += kPeriod) {
    if (i % 20 == 0) {
      heartbeat(kRight, t);
      heartbeat(kLeft, t);
    }
    feedback(right_, t);
    feedback(left_, t);
    messages += update(t + 1 * kMs);
  }
  EXPECT_EQ(messages, 20);
  const int64_t left_last = t - kPeriod;  // left's last sample, counter 19
  const int32_t left_last_ticks = left_.ticks - kStepLeft;
  const double left_last_speed = msg_.left.velocity;
  EXPECT_NEAR(left_last_speed, kWheelSpeed, kSpeedTol);
  const WheelChannelState left_before = driver_->left();

  // Left silent from t for 600 ms; right goes on (heartbeats every 100 ms).
  const int64_t silent_until = t + 600 * kMs;
  int while_online = 0, while_offline = 0;
  for (; t < silent_until; t += kPeriod) {
    if ((t - kT0) % (100 * kMs) == 0) heartbeat(kRight, t);
    feedback(right_, t);
    const int64_t now = t + 1 * kMs;
    // Left is online for feedback_timeout (100 ms) after its last sample and the heartbeat
    // before it (350 ms): right's samples then wait for left's, none is due.
    const bool left_online = now - left_last <= 100 * kMs;
    if (!update(now)) {
      EXPECT_TRUE(left_online) << "no message while left is offline, " << (now - left_last) / kMs
                               << " ms after its last sample";
      continue;
    }
    if (left_online) {
      ++while_online;
      continue;
    }
    ++while_offline;
    // Offline: every right sample is a message, and it says that left is offline.
    EXPECT_TRUE(msg_.right.online);
    EXPECT_FALSE(msg_.left.online);
    // Right's data are its own latest sample: ticks = 1000 + 10·counter.
    EXPECT_EQ(msg_.right.ticks, 1000 + kStepRight * msg_.right.counter);
    EXPECT_NEAR(msg_.right.position, (1000.0 + kStepRight * msg_.right.counter) / kTprRight,
                kAngleTol);
    EXPECT_NEAR(msg_.right.velocity, kWheelSpeed, kSpeedTol);
    EXPECT_EQ(msg_.right.stamp, stampOf(t));
    EXPECT_FALSE(msg_.right.baseline);
    // Left's last sample is shown as what it is: offline, with its old stamp (not the
    // message's), the position and speed of that sample, no baseline.
    EXPECT_EQ(msg_.left.stamp, stampOf(left_last));
    EXPECT_LT(msg_.left.stamp, msg_.header.stamp);
    EXPECT_EQ(msg_.header.stamp, msg_.right.stamp);
    EXPECT_EQ(msg_.left.ticks, left_last_ticks);
    EXPECT_NEAR(msg_.left.position, left_last_ticks / kTprLeft, kAngleTol);
    EXPECT_NEAR(msg_.left.velocity, left_last_speed, kSpeedTol);
    EXPECT_FALSE(msg_.left.baseline);
    EXPECT_EQ(msg_.left.counter, 19);
    EXPECT_TRUE(allFinite(msg_.left));
    EXPECT_TRUE(allFinite(msg_.right));
  }
  EXPECT_EQ(while_online, 0);
  // Right's samples at t = 100, 105, …, 695 ms (120); left's last at 95 ms. Left is online
  // while now − 95 ms ≤ 100 ms with now = t + 1 ms, i.e. for t = 100…190 ms (19 samples that
  // wait); the other 120 − 19 = 101 are messages.
  EXPECT_EQ(while_offline, 101);
  // Nothing of left changed while it was silent.
  EXPECT_EQ(driver_->left().sequence, left_before.sequence);
  EXPECT_EQ(driver_->left().position_ticks, left_before.position_ticks);

  // Left resumes: a heartbeat, then its count moved on as if it had kept turning (no boot:
  // not a restart). 605 ms since its last sample at 4000 tick/s: 121 steps of 20 ticks.
  const int64_t gap_ns = t - left_last;
  ASSERT_EQ(gap_ns, 605 * kMs);
  left_.ticks = left_last_ticks + 121 * kStepLeft;
  left_.counter = static_cast<uint8_t>(19 + 121);
  heartbeat(kLeft, t);
  feedback(right_, t);
  feedback(left_, t);
  ASSERT_TRUE(update(t + 1 * kMs));
  EXPECT_TRUE(msg_.right.online);
  EXPECT_TRUE(msg_.left.online);
  // The step over the gap is motion (plausible: 2420 ≤ 10000·(0.605 + 0.02) = 6250 ticks), not
  // a baseline: odometry integrates the whole gap from the absolute angles.
  EXPECT_FALSE(msg_.left.baseline);
  EXPECT_FALSE(msg_.right.baseline);
  EXPECT_NEAR(msg_.left.position, (left_last_ticks + 121.0 * kStepLeft) / kTprLeft, kAngleTol);
  // Speed over the gap: 2420 ticks / 6519.0 / 0.605 s = 0.6136 rad/s, the true one.
  EXPECT_NEAR(msg_.left.velocity, kWheelSpeed, kSpeedTol);
  EXPECT_EQ(msg_.left.stamp, stampOf(t));
  // From here, pairs again.
  t += kPeriod;
  feedback(right_, t);
  EXPECT_FALSE(update(t + 1 * kMs));
  feedback(left_, t);
  EXPECT_TRUE(update(t + 1 * kMs));
  EXPECT_TRUE(msg_.left.online);
  // Left's counter goes on from the returned one: 19 + 121 + 1 = 141.
  EXPECT_EQ(msg_.left.counter, static_cast<uint8_t>(19 + 122));
  // Odometry held the pose through the gap and then took it whole: both wheels turned 141
  // steps from their first samples (right 141·10/3259.5 rad, left 141·20/6519.0 rad, equal),
  // a straight line of r·φ = 0.05·0.4326 = 21.6 mm, no heading.
  EXPECT_EQ(msg_.right.counter, 141);
  EXPECT_NEAR(odometry_.x(), kRadius * 141 * kStepRight / kTprRight, kPoseTol);
  EXPECT_NEAR(odometry_.y(), 0.0, kPoseTol);
  EXPECT_NEAR(odometry_.heading(), 0.0, kPoseTol);
}

// Left's controller restarts during its outage (boot heartbeat, its count starts again at 0):
// its next sample is a baseline. The loop reads two of left's samples at once (200 Hz
// feedback, 100 Hz loop): the baseline must still reach the message, or odometry would
// integrate right's motion during the gap against left's none and turn the pose.
TEST_F(Assembler, OneWheelRestartsOfflineAndItsBaselineIsNotLost) {
  int64_t t = kT0;
  for (int i = 0; i < 4; ++i, t += kPeriod) {
    if (i == 0) {
      heartbeat(kRight, t);
      heartbeat(kLeft, t);
    }
    feedback(right_, t);
    feedback(left_, t);
    update(t + 1 * kMs);
  }
  const int32_t left_last_ticks = left_.ticks - kStepLeft;  // −500 + 3·20 = −440
  const uint64_t left_baselines = driver_->left().baselines;
  EXPECT_EQ(left_baselines, 1u);  // the first sample
  // 400 ms: left silent (offline after 100 ms), right goes on.
  for (int i = 0; i < 80; ++i, t += kPeriod) {
    if (i % 20 == 0) heartbeat(kRight, t);
    feedback(right_, t);
    update(t + 1 * kMs);
  }
  ASSERT_FALSE(msg_.left.online);
  EXPECT_FALSE(msg_.left.baseline);

  // Left boots: boot heartbeat, then its count from 0 again (counter from 0 too).
  heartbeat(kLeft, t, protocol::HeartbeatState::boot);
  left_.ticks = 0;
  left_.counter = 0;
  // Two periods before the loop reads: right 2 samples, left 2 (the first a baseline).
  feedback(right_, t);
  feedback(left_, t);
  heartbeat(kLeft, t + 1 * kMs);
  feedback(right_, t + kPeriod);
  feedback(left_, t + kPeriod);
  // The driver took the first as a baseline and the second as motion from it.
  EXPECT_EQ(driver_->left().baselines, left_baselines + 1);
  EXPECT_FALSE(driver_->left().baseline);
  ASSERT_TRUE(update(t + kPeriod + 1 * kMs));
  EXPECT_TRUE(msg_.left.online);
  EXPECT_TRUE(msg_.right.online);
  // A baseline came since the last message: the message says so.
  EXPECT_TRUE(msg_.left.baseline);
  EXPECT_FALSE(msg_.right.baseline);
  // The unwrapped angle does not jump at the baseline: it stays at the last count before the
  // restart (−440) and then moves with the new count: −440 + (20 − 0) = −420 ticks.
  EXPECT_NEAR(msg_.left.position, (left_last_ticks + kStepLeft) / kTprLeft, kAngleTol);
  EXPECT_EQ(msg_.left.ticks, kStepLeft);
  EXPECT_NEAR(msg_.left.velocity, kWheelSpeed, kSpeedTol);
  EXPECT_TRUE(allFinite(msg_.left));

  // The baseline is reported once: the next pair is plain motion.
  t += 2 * kPeriod;
  feedback(right_, t);
  feedback(left_, t);
  ASSERT_TRUE(update(t + 1 * kMs));
  EXPECT_FALSE(msg_.left.baseline);
  EXPECT_FALSE(msg_.right.baseline);
  EXPECT_NEAR(msg_.left.position, (left_last_ticks + 2.0 * kStepLeft) / kTprLeft, kAngleTol);
  // Odometry: 3 steps of both wheels before the gap, the gap dropped at the baseline (the
  // restart lost left's count), 1 step of both after it: a straight 4 steps, r·4·10/3259.5
  // = 0.61 mm. Had the baseline been lost, right's 82 steps since its last integrated sample
  // would have been integrated against left's 1: a turn of 0.05·81·10/3259.5/0.30 = 0.041 rad.
  EXPECT_NEAR(odometry_.x(), kRadius * 4 * kStepRight / kTprRight, kPoseTol);
  EXPECT_NEAR(odometry_.heading(), 0.0, kPoseTol);
}

// A wheel that falls silent right after a baseline sample: the baseline went out in one
// message; the messages during the outage must not repeat it (odometry would re-baseline
// on each, dropping right's motion, and then integrate left's whole gap alone).
TEST_F(Assembler, AnOfflineWheelsOldBaselineIsNotRepeated) {
  int64_t t = kT0;
  heartbeat(kRight, t);
  heartbeat(kLeft, t);
  feedback(right_, t);
  feedback(left_, t);  // left's first (baseline) and last sample
  ASSERT_TRUE(update(t + 1 * kMs));
  EXPECT_TRUE(msg_.left.baseline);
  EXPECT_TRUE(msg_.right.baseline);
  int offline_messages = 0;
  for (t += kPeriod; t < kT0 + 300 * kMs; t += kPeriod) {
    if ((t - kT0) % (100 * kMs) == 0) heartbeat(kRight, t);
    feedback(right_, t);
    if (!update(t + 1 * kMs)) continue;
    ++offline_messages;
    EXPECT_FALSE(msg_.left.online);
    EXPECT_FALSE(msg_.left.baseline)
        << "left's old baseline repeated at " << (t - kT0) / kMs << " ms";
    EXPECT_FALSE(msg_.right.baseline);
  }
  // Right's samples at t = 5…295 ms, read at t + 1 ms; left's last at 0 is late from
  // t + 1 > 100 ms, i.e. t = 100…295 ms: (295 − 100)/5 + 1 = 40 messages.
  EXPECT_EQ(offline_messages, 40);
}

// Left's stream turns implausible (one old frame replayed): it counts as offline and its
// rejected samples change nothing in the messages; its real stream ends the state. Then its
// count jumps (a restart whose boot heartbeat was missed): three mutually plausible samples
// of the new count make a baseline, which the message carries even when the loop reads the
// sample after it in the same go.
TEST_F(Assembler, AnImplausibleWheelIsOfflineAndItsBaselineIsNotLost) {
  int64_t t = kT0;
  heartbeat(kRight, t);
  heartbeat(kLeft, t);
  for (int i = 0; i < 4; ++i, t += kPeriod) {
    feedback(right_, t);
    feedback(left_, t);
    ASSERT_TRUE(update(t + 1 * kMs));
  }
  const int32_t left_good_ticks = left_.ticks - kStepLeft;  // −500 + 3·20 = −440, counter 3
  // Left's first frame (−500 ticks, counter 0) replayed five times, one per period: its
  // counter steps back (0 after 3). Rejected; the same frame again is no consistent stream,
  // so the third rejection makes left implausible, and it stays so.
  for (int i = 0; i < 5; ++i, t += kPeriod) {
    feedback(right_, t);
    Controller replay{kLeft, -500, 0, 0};
    feedback(replay, t);
    const bool due = update(t + 1 * kMs);
    if (i < 2) {
      // Not yet implausible and left's feedback fresh (< 100 ms): right waits for left.
      EXPECT_FALSE(due);
      continue;
    }
    ASSERT_TRUE(due) << "replay " << i;
    EXPECT_FALSE(msg_.left.online);
    EXPECT_TRUE(msg_.right.online);
    EXPECT_EQ(msg_.left.ticks, left_good_ticks);  // the last accepted sample
    EXPECT_NEAR(msg_.left.position, left_good_ticks / kTprLeft, kAngleTol);
    EXPECT_EQ(msg_.left.counter, 3);
    EXPECT_FALSE(msg_.left.baseline);
    EXPECT_TRUE(allFinite(msg_.left));
  }
  EXPECT_TRUE(driver_->left().implausible);
  EXPECT_EQ(driver_->left().rejected_samples, 5u);

  // The real stream: 30 ms after its last accepted sample, 6 steps on (−320 ticks, counter 9),
  // plausible over the gap (120 ≤ 10000·(0.03 + 0.02) = 500): accepted as motion, no baseline.
  left_.ticks = left_good_ticks + 6 * kStepLeft;
  left_.counter = 9;
  feedback(right_, t);
  feedback(left_, t);
  ASSERT_TRUE(update(t + 1 * kMs));
  EXPECT_TRUE(msg_.left.online);
  EXPECT_FALSE(msg_.left.baseline);
  EXPECT_NEAR(msg_.left.position, (left_good_ticks + 6.0 * kStepLeft) / kTprLeft, kAngleTol);
  EXPECT_NEAR(msg_.left.velocity, kWheelSpeed, kSpeedTol);
  t += kPeriod;
  const int32_t left_before_jump = left_.ticks - kStepLeft;  // −320

  // The count jumps to 10⁶ (counters go on): 10⁶ ticks in 5 ms is rejected; the first two
  // rejected samples keep left online (fresh) and so no message is due.
  left_.ticks = 1000000;
  for (int i = 0; i < 2; ++i, t += kPeriod) {
    feedback(right_, t);
    feedback(left_, t);
    EXPECT_FALSE(update(t + 1 * kMs));
  }
  // The third (consistent with the two before: +20 ticks per 5 ms) is the new baseline, and
  // the fourth follows it; the loop reads both at once.
  feedback(right_, t);
  feedback(left_, t);
  feedback(right_, t + kPeriod);
  feedback(left_, t + kPeriod);
  ASSERT_TRUE(update(t + kPeriod + 1 * kMs));
  EXPECT_TRUE(msg_.left.online);
  EXPECT_TRUE(msg_.left.baseline);
  EXPECT_FALSE(msg_.right.baseline);
  // The unwrapped angle stays at −320 across the baseline and then moves one step: −300.
  EXPECT_NEAR(msg_.left.position, (left_before_jump + kStepLeft) / kTprLeft, kAngleTol);
  EXPECT_EQ(msg_.left.ticks, 1000000 + 3 * kStepLeft);
  // Right's latest: its 4 + 5 + 1 + 2 + 2 = 14th frame, counter 13, 1000 + 13·10 ticks.
  EXPECT_EQ(msg_.right.counter, 13);
  EXPECT_NEAR(msg_.right.position, (1000.0 + 13 * kStepRight) / kTprRight, kAngleTol);
}
