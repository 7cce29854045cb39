// PeriodScheduler (period_scheduler.h): periods due at start + k·period; a late period keeps
// the grid when less than one period late; a whole period late counts one overrun and the
// schedule restarts from then, without a burst of catch-up periods.
#include "diff_drive_can/core/control/period_scheduler.h"

#include <gtest/gtest.h>

using namespace diff_drive_can;

namespace {
constexpr int64_t kMs = 1000000;       // [ns]
constexpr int64_t kPeriod = 10 * kMs;  // 100 Hz
constexpr int64_t kT0 = 1000 * kMs;    // [ns, monotonic]
}  // namespace

TEST(PeriodScheduler, PeriodOfARate) {
  EXPECT_EQ(PeriodScheduler::periodNs(100.0), 10000000);  // 1e9/100
  EXPECT_EQ(PeriodScheduler::periodNs(1000.0), 1000000);
  // 1e9/3 = 333333333.3: truncated to whole ns.
  EXPECT_EQ(PeriodScheduler::periodNs(3.0), 333333333);
}

TEST(PeriodScheduler, DueOnThePeriodGrid) {
  PeriodScheduler s(kPeriod, kT0);
  EXPECT_EQ(s.deadline(), kT0 + kPeriod);
  EXPECT_FALSE(s.start(kT0 + kPeriod - 1));  // a frame woke the loop before the deadline
  EXPECT_EQ(s.deadline(), kT0 + kPeriod);
  EXPECT_TRUE(s.start(kT0 + kPeriod));
  EXPECT_EQ(s.deadline(), kT0 + 2 * kPeriod);
  // 3 ms late: the next deadline stays on the grid (k·period), not 3 ms later.
  EXPECT_TRUE(s.start(kT0 + 2 * kPeriod + 3 * kMs));
  EXPECT_EQ(s.deadline(), kT0 + 3 * kPeriod);
  EXPECT_EQ(s.overruns(), 0u);
}

TEST(PeriodScheduler, AWholePeriodLateIsOneOverrunAndNoBurst) {
  PeriodScheduler s(kPeriod, kT0);
  // Due at kT0 + 10 ms, started at kT0 + 45 ms (3.5 periods late): the grid's next deadline
  // (kT0 + 20 ms) has passed, so one overrun, and the next period is 10 ms after now.
  const int64_t now = kT0 + 45 * kMs;
  EXPECT_TRUE(s.start(now));
  EXPECT_EQ(s.overruns(), 1u);
  EXPECT_EQ(s.deadline(), now + kPeriod);
  // No catch-up: nothing more is due at the same instant.
  EXPECT_FALSE(s.start(now));
  // Exactly one period late (deadline + period == now) counts too (the next would not be after
  // now).
  PeriodScheduler t(kPeriod, kT0);
  EXPECT_TRUE(t.start(kT0 + 2 * kPeriod));
  EXPECT_EQ(t.overruns(), 1u);
  EXPECT_EQ(t.deadline(), kT0 + 3 * kPeriod);
}

TEST(PeriodScheduler, RestartKeepsTheOverrunCount) {
  PeriodScheduler s(kPeriod, 0);
  s.restart(kT0);
  EXPECT_EQ(s.deadline(), kT0 + kPeriod);
  EXPECT_TRUE(s.start(kT0 + 5 * kPeriod));
  EXPECT_EQ(s.overruns(), 1u);
  s.restart(kT0 + 100 * kMs);
  EXPECT_EQ(s.deadline(), kT0 + 110 * kMs);
  EXPECT_EQ(s.overruns(), 1u);
}
