// WheelFeedbackInput (wheel_feedback_input.h), both sources, no socket, no master: real frames
// through the real MotorDriver (processFrame) for base_controller's side, WheelStates messages
// for odometry's. Each wheel's speed is its own samples' (a wheel at twice the other's rate
// reads twice the speed); a sample is added once, however often its source repeats it; a
// baseline restarts only its own wheel's estimate.
#include "diff_drive_can/ros/wheel_feedback_input.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "../support/controller_frames.h"

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;                      // [ns]
constexpr int64_t kT0 = 1700000000LL * 1000000000LL;  // [ns, realtime]
constexpr int64_t kPeriod = 5 * kMs;                  // 200 Hz feedback
constexpr double kSpeedTol = 1e-9;                    // [rad/s] exact slopes of exact samples
constexpr int kSamples = 40;  // > WheelSpeedEstimator::kClockSamples (16): the clock is known

/// One wheel_states message: both wheels' samples at their stamps.
WheelStates message(double phi_right, int64_t t_right, uint8_t counter_right, double phi_left,
                    int64_t t_left, uint8_t counter_left) {
  WheelStates m;
  m.right.position = phi_right;
  m.right.stamp.fromNSec(static_cast<uint64_t>(t_right));
  m.right.counter = counter_right;
  m.left.position = phi_left;
  m.left.stamp.fromNSec(static_cast<uint64_t>(t_left));
  m.left.counter = counter_left;
  m.right.online = m.left.online = true;
  return m;
}

}  // namespace

TEST(WheelFeedbackInput, MessagesEachWheelItsOwnSpeed) {
  WheelFeedbackInput in{WheelSpeedEstimatorParameters()};
  // Right: 0.01 rad per 5 ms = 2 rad/s; left: 0.02 rad per 5 ms = 4 rad/s.
  for (int k = 0; k < kSamples; ++k) {
    WheelStates m = message(0.01 * k, kT0 + k * kPeriod, static_cast<uint8_t>(k), 0.02 * k,
                            kT0 + k * kPeriod + kMs, static_cast<uint8_t>(k));
    m.right.baseline = m.left.baseline = k == 0;
    in.add(m);
  }
  ASSERT_TRUE(in.measured().valid()[0] && in.measured().valid()[1]);
  EXPECT_NEAR(in.measured().speeds()(0), 2.0, kSpeedTol);
  EXPECT_NEAR(in.measured().speeds()(1), 4.0, kSpeedTol);
}

TEST(WheelFeedbackInput, MessagesARepeatedSampleIsAddedOnce) {
  WheelFeedbackInput in{WheelSpeedEstimatorParameters()};
  int k = 0;
  for (; k < kSamples; ++k) {
    in.add(message(0.01 * k, kT0 + k * kPeriod, static_cast<uint8_t>(k), 0.01 * k,
                   kT0 + k * kPeriod, static_cast<uint8_t>(k)));
  }
  ASSERT_TRUE(in.measured().valid()[1]);
  // The left wheel's last sample again (its stamp unchanged), flagged baseline: not a new
  // sample, so it does not restart the left estimate; the right one's sample is new.
  WheelStates repeat = message(0.01 * k, kT0 + k * kPeriod, static_cast<uint8_t>(k), 0.01 * (k - 1),
                               kT0 + (k - 1) * kPeriod, static_cast<uint8_t>(k - 1));
  repeat.left.baseline = true;
  in.add(repeat);
  EXPECT_TRUE(in.measured().valid()[1]);
  // A new left sample flagged baseline restarts the left wheel only.
  ++k;
  WheelStates restart = message(0.01 * k, kT0 + k * kPeriod, static_cast<uint8_t>(k), 5.0,
                                kT0 + k * kPeriod, static_cast<uint8_t>(k));
  restart.left.baseline = true;
  in.add(restart);
  EXPECT_FALSE(in.measured().valid()[1]);
  EXPECT_TRUE(in.measured().valid()[0]);
}

class DriverSource : public ::testing::Test {
 protected:
  void SetUp() override {
    MotorDriverConfig c;
    c.max_ticks_per_second = 100000.0;  // a rate bound, as base_controller sets one
    driver_ = std::make_unique<MotorDriver>(c);
    ASSERT_TRUE(driver_->config().validate().empty());
    robot_.motor_right.gear_ratio = 10.0;
    robot_.motor_left.gear_ratio = 10.0;
    tpr_ = std::make_unique<TicksPerRadian>(robot_, 2048.0);
  }
  void heartbeat(uint8_t node, int64_t t,
                 protocol::HeartbeatState state = protocol::HeartbeatState::enabled) {
    CanFrame f;
    ASSERT_TRUE(test::heartbeatFrame(node, f, state));
    driver_->processFrame(f, t);
  }
  void feedback(uint8_t node, int32_t ticks, uint8_t counter, int64_t t) {
    CanFrame f;
    ASSERT_TRUE(test::feedbackFrame(node, ticks, counter, f));
    driver_->processFrame(f, t);
  }
  std::unique_ptr<MotorDriver> driver_;
  RobotParameters robot_;
  std::unique_ptr<TicksPerRadian> tpr_;
};

TEST_F(DriverSource, EachWheelsSamplesOnceAtTheirRate) {
  WheelFeedbackInput in{WheelSpeedEstimatorParameters()};
  heartbeat(1, kT0);
  heartbeat(2, kT0);
  // Right: 10 ticks per 5 ms; left: 20. tpr = 2048·10/(2π) = 3259.5 tick/rad:
  // W_D = 10/3259.5/0.005 = 0.6136 rad/s, W_E twice that.
  const double tpr = 2048.0 * 10.0 / (2.0 * M_PI);
  for (int k = 0; k < kSamples; ++k) {
    const int64_t t = kT0 + k * kPeriod;
    feedback(1, 10 * k, static_cast<uint8_t>(k), t);
    feedback(2, 20 * k, static_cast<uint8_t>(k), t + kMs);
    in.add(*driver_, *tpr_);
    in.add(*driver_, *tpr_);  // a wake without a new frame: nothing added twice
  }
  ASSERT_TRUE(in.measured().valid()[0] && in.measured().valid()[1]);
  EXPECT_NEAR(in.measured().speeds()(0), 10.0 / tpr / 0.005, kSpeedTol);
  EXPECT_NEAR(in.measured().speeds()(1), 20.0 / tpr / 0.005, kSpeedTol);
}

TEST_F(DriverSource, ARestartedControllerRestartsItsOwnWheelOnly) {
  WheelFeedbackInput in{WheelSpeedEstimatorParameters()};
  heartbeat(1, kT0);
  heartbeat(2, kT0);
  int k = 0;
  for (; k < kSamples; ++k) {
    feedback(1, 10 * k, static_cast<uint8_t>(k), kT0 + k * kPeriod);
    feedback(2, 10 * k, static_cast<uint8_t>(k), kT0 + k * kPeriod);
    in.add(*driver_, *tpr_);
  }
  ASSERT_TRUE(in.measured().valid()[0] && in.measured().valid()[1]);
  // The right controller reports a boot: its next sample is a baseline (its count restarted).
  const int64_t t = kT0 + k * kPeriod;
  heartbeat(1, t, protocol::HeartbeatState::boot);
  feedback(1, 0, 0, t);
  feedback(2, 10 * k, static_cast<uint8_t>(k), t);
  in.add(*driver_, *tpr_);
  ASSERT_EQ(driver_->right().baselines, 2u);  // the first sample's and the restart's
  EXPECT_FALSE(in.measured().valid()[0]);
  EXPECT_TRUE(in.measured().valid()[1]);
}
