// WheelStatesPairing, when the wheels' newest samples make a wheel-states message: a new pair,
// one wheel alone only while the other is offline, nothing without a new sample; a baseline
// reaches the first message after it even when later samples followed, and is not repeated.
// (wheel_state_conversion_test runs the same rule through the real MotorDriver.)
#include "diff_drive_can/core/odometry/wheel_states_pairing.h"

#include <gtest/gtest.h>

using namespace diff_drive_can;

namespace {

WheelSampleMark mark(uint64_t sequence, uint64_t baselines = 1, bool online = true) {
  WheelSampleMark m;
  m.has_sample = sequence > 0;
  m.sequence = sequence;
  m.baselines = baselines;
  m.online = online;
  return m;
}

}  // namespace

TEST(WheelStatesPairing, DueForANewPairOnly) {
  WheelStatesPairing p;
  EXPECT_FALSE(p.update(mark(0, 0, false), mark(0, 0, false)).due);  // nothing yet
  EXPECT_FALSE(p.update(mark(1), mark(0, 0, true)).due);  // the left one online, no sample
  const WheelPairing first = p.update(mark(1), mark(1));
  EXPECT_TRUE(first.due);
  EXPECT_TRUE(first.right_baseline);  // the first sample of each is a baseline (baselines 0 → 1)
  EXPECT_TRUE(first.left_baseline);
  EXPECT_FALSE(p.update(mark(1), mark(1)).due);  // the same samples again
  EXPECT_FALSE(p.update(mark(2), mark(1)).due);  // one new, the other online: wait for it
  const WheelPairing second = p.update(mark(2), mark(2));
  EXPECT_TRUE(second.due);
  EXPECT_FALSE(second.right_baseline);  // not repeated
  EXPECT_FALSE(second.left_baseline);
}

TEST(WheelStatesPairing, OneWheelAloneWhileTheOtherIsOffline) {
  WheelStatesPairing p;
  ASSERT_TRUE(p.update(mark(1), mark(1)).due);
  EXPECT_TRUE(p.update(mark(2), mark(1, 1, false)).due);   // left offline: right alone
  EXPECT_TRUE(p.update(mark(3), mark(1, 1, false)).due);   // and again
  EXPECT_FALSE(p.update(mark(3), mark(1, 1, false)).due);  // but not without a new sample
  EXPECT_TRUE(p.update(mark(3, 1, false), mark(2)).due);   // the other way round
}

TEST(WheelStatesPairing, ABaselineReachesTheNextMessageOnce) {
  WheelStatesPairing p;
  ASSERT_TRUE(p.update(mark(1), mark(1)).due);
  // The right controller restarts: its sample 2 is a baseline (baselines 2), sample 3 follows
  // before the next update (two samples read at once): the message still says baseline.
  const WheelPairing restart = p.update(mark(3, 2), mark(2));
  EXPECT_TRUE(restart.due);
  EXPECT_TRUE(restart.right_baseline);
  EXPECT_FALSE(restart.left_baseline);
  EXPECT_FALSE(p.update(mark(4, 2), mark(3)).right_baseline);
  // A baseline of an offline wheel whose message went out is not repeated in the next ones.
  ASSERT_TRUE(p.update(mark(5, 2), mark(4, 2, false)).left_baseline);
  EXPECT_FALSE(p.update(mark(6, 2), mark(4, 2, false)).left_baseline);
}
