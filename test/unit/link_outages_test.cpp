// LinkOutages (link_outages.h): an outage begins at the first unsendable update and ends at
// the first sendable one, once each; its length and the state it began with are kept for
// diagnostics; "recently recovered" lasts kRecoveredWarnTime.
#include "diff_drive_can/core/control/link_outages.h"

#include <gtest/gtest.h>

using namespace diff_drive_can;

namespace {

enum class TestState { ready, bus_off, interface_down };

constexpr int64_t kMs = 1000000;     // [ns]
constexpr int64_t kT0 = 5000 * kMs;  // [ns, monotonic] some time after boot
constexpr double kMsTol = 1e-9;      // [ms] ns differences in double

}  // namespace

TEST(LinkOutages, NoEventWhileTheLinkStaysUp) {
  LinkOutages<TestState> o(TestState::ready);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(o.update(true, TestState::ready, kT0 + i * 10 * kMs), LinkOutageEvent::none);
  }
  EXPECT_FALSE(o.down());
  EXPECT_EQ(o.outages(), 0u);
  EXPECT_FALSE(o.recentlyRecovered(kT0));
  EXPECT_EQ(o.lastOutageState(), TestState::ready);  // the initial state before any outage
}

TEST(LinkOutages, BeginsOnceEndsOnceWithItsLengthAndState) {
  LinkOutages<TestState> o(TestState::ready);
  EXPECT_EQ(o.update(false, TestState::bus_off, kT0), LinkOutageEvent::began);
  EXPECT_TRUE(o.down());
  // Still down, even in another state: the same outage, no second event.
  EXPECT_EQ(o.update(false, TestState::interface_down, kT0 + 10 * kMs), LinkOutageEvent::none);
  EXPECT_EQ(o.outages(), 1u);
  // 30 ms into the outage: downForMs = 30.
  EXPECT_NEAR(o.downForMs(kT0 + 30 * kMs), 30.0, kMsTol);
  // Sendable 250 ms after it began: ended, 250 ms, in the state it began with (bus_off).
  EXPECT_EQ(o.update(true, TestState::ready, kT0 + 250 * kMs), LinkOutageEvent::ended);
  EXPECT_FALSE(o.down());
  EXPECT_NEAR(o.lastOutageMs(), 250.0, kMsTol);
  EXPECT_EQ(o.lastOutageState(), TestState::bus_off);
  EXPECT_EQ(o.downForMs(kT0 + 300 * kMs), 0.0);
  EXPECT_EQ(o.update(true, TestState::ready, kT0 + 260 * kMs), LinkOutageEvent::none);
}

TEST(LinkOutages, RecentlyRecoveredForTenSeconds) {
  LinkOutages<TestState> o(TestState::ready);
  o.update(false, TestState::interface_down, kT0);
  const int64_t end = kT0 + 100 * kMs;
  o.update(true, TestState::ready, end);
  // kRecoveredWarnTime = 10 s: recent at 10 s after the end (inclusive), not 1 ns later.
  EXPECT_TRUE(o.recentlyRecovered(end));
  EXPECT_TRUE(o.recentlyRecovered(end + 10000 * kMs));
  EXPECT_FALSE(o.recentlyRecovered(end + 10000 * kMs + 1));
  EXPECT_NEAR(o.sinceRecovery(end + 1500 * kMs), 1.5, 1e-12);
}

TEST(LinkOutages, EachOutageCountedAndTheLatestDescribed) {
  LinkOutages<TestState> o(TestState::ready);
  o.update(false, TestState::bus_off, kT0);
  o.update(true, TestState::ready, kT0 + 20 * kMs);
  EXPECT_EQ(o.update(false, TestState::interface_down, kT0 + 50 * kMs), LinkOutageEvent::began);
  EXPECT_EQ(o.update(true, TestState::ready, kT0 + 90 * kMs), LinkOutageEvent::ended);
  EXPECT_EQ(o.outages(), 2u);
  EXPECT_NEAR(o.lastOutageMs(), 40.0, kMsTol);  // 90 − 50 ms
  EXPECT_EQ(o.lastOutageState(), TestState::interface_down);
}
