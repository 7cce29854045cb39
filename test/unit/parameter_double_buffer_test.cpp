// ParameterDoubleBuffer: the loop takes each published set once, the newest when several came
// between two periods, never half of one while the writer copies the next (a writer thread
// against a reader that polls like the loop), and BaseControlLoopParameters go through whole.
#include "diff_drive_can/core/control/parameter_double_buffer.h"

#include <gtest/gtest.h>

#include <array>
#include <thread>

#include "diff_drive_can/core/control/base_control_loop.h"

using namespace diff_drive_can;

namespace {

/// A set whose fields must agree: a torn copy shows as fields of two different sets.
struct Stamped {
  std::array<uint64_t, 32> field{};  // 256 bytes: a copy that is not one store
};

Stamped stamped(uint64_t k) {
  Stamped s;
  s.field.fill(k);
  return s;
}

}  // namespace

TEST(ParameterDoubleBuffer, NothingToTakeBeforeThePublish) {
  ParameterDoubleBuffer<Stamped> buffer;
  Stamped mine = stamped(7);
  EXPECT_FALSE(buffer.take(mine));
  EXPECT_EQ(mine.field[0], 7u);  // untouched
  EXPECT_EQ(buffer.published(), 0u);
}

TEST(ParameterDoubleBuffer, EachSetIsTakenOnceAndTheNewestWins) {
  ParameterDoubleBuffer<Stamped> buffer;
  Stamped mine;
  buffer.publish(stamped(1));
  ASSERT_TRUE(buffer.take(mine));
  EXPECT_EQ(mine.field[31], 1u);
  EXPECT_FALSE(buffer.take(mine));  // the same set is not taken twice
  buffer.publish(stamped(2));
  buffer.publish(stamped(3));  // two sets between two periods: the loop sees the second
  ASSERT_TRUE(buffer.take(mine));
  EXPECT_EQ(mine.field[0], 3u);
  EXPECT_FALSE(buffer.take(mine));
  EXPECT_EQ(buffer.published(), 3u);
}

TEST(ParameterDoubleBuffer, LoopParametersGoThroughWhole) {
  BaseControlLoopParameters p;
  p.limits.linear.has_velocity_limits = true;
  p.limits.linear.max_velocity = 0.3;
  p.limits.angular.min_jerk = -7.0;
  p.controller.kp = 1.25;
  p.controller.open_loop = true;
  p.cmd_vel_timeout = 0.25;
  ParameterDoubleBuffer<BaseControlLoopParameters> buffer;
  BaseControlLoopParameters mine;
  buffer.publish(p);
  ASSERT_TRUE(buffer.take(mine));
  EXPECT_TRUE(mine.limits.linear.has_velocity_limits);
  EXPECT_EQ(mine.limits.linear.max_velocity, 0.3);
  EXPECT_EQ(mine.limits.angular.min_jerk, -7.0);
  EXPECT_EQ(mine.controller.kp, 1.25);
  EXPECT_TRUE(mine.controller.open_loop);
  EXPECT_EQ(mine.cmd_vel_timeout, 0.25);
}

TEST(ParameterDoubleBuffer, AWriterThreadNeverTearsASetAndTheLastOneArrives) {
  // Property: whatever the interleaving, every taken set is one published set (all fields
  // equal), sets arrive in publish order (k never decreases), and once the writer is done the
  // loop takes its last set. A take() that meets the writer mid-copy returns false and the
  // loop keeps its set; it never waits.
  constexpr uint64_t kSets = 20000;
  ParameterDoubleBuffer<Stamped> buffer;
  std::thread writer([&] {
    for (uint64_t k = 1; k <= kSets; ++k) buffer.publish(stamped(k));
  });
  Stamped mine;
  uint64_t last = 0, takes = 0;
  bool torn = false, backwards = false;
  while (last != kSets) {  // the writer's last set must arrive (else the test's timeout)
    if (!buffer.take(mine)) continue;
    ++takes;
    for (uint64_t f : mine.field) torn = torn || f != mine.field[0];
    backwards = backwards || mine.field[0] < last;
    last = mine.field[0];
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(last, kSets);
  EXPECT_GE(takes, 1u);
}
