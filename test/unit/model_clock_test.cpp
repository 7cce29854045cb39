// ModelClock, the simulated robot advanced to a time: whole steps of 1/inner_rate and a last
// partial one, the same as stepping SimulatedBase by hand; a stall caught up step by step up to
// kMaxCatchUpSteps, beyond that a skip (the state held over the rest of the gap); never back.
#include "diff_drive_can/core/simulation/model_clock.h"

#include <gtest/gtest.h>

using namespace diff_drive_can;

namespace {

constexpr double kCountsPerRev = 2048;
constexpr double kInnerRate = 1000.0;    // [Hz]: 1 ms steps
constexpr int64_t kMs = 1000000;         // [ns]
constexpr int64_t kT0 = 7 * 1000 * kMs;  // [ns] an arbitrary start
const std::array<BridgeMode, 2> kDrive{{BridgeMode::drive, BridgeMode::drive}};
const Eigen::Vector2d kE(6.0, 3.0);  // [V] unequal: the robot turns as it accelerates

/// The reference: `steps` steps of 1 ms by hand, then one of `partial` [s] when > 0.
StateVector byHand(int steps, double partial = 0.0) {
  SimulatedBase sim(RobotParameters(), kCountsPerRev);
  for (int k = 0; k < steps; ++k) sim.step(kDrive, kE, 1e-3);
  if (partial > 0.0) sim.step(kDrive, kE, partial);
  return sim.state();
}

}  // namespace

TEST(ModelClock, WholeStepsThenAPartialOne) {
  SimulatedBase sim(RobotParameters(), kCountsPerRev);
  ModelClock clock(sim, kInnerRate, kT0);
  clock.advanceTo(kT0 + 2 * kMs + kMs / 2, kDrive, kE);  // 2.5 ms: 2 steps + 0.5 ms
  EXPECT_EQ(clock.modelNs(), kT0 + 2 * kMs + kMs / 2);
  EXPECT_EQ(sim.state(), byHand(2, 0.5e-3));
  EXPECT_GT(sim.state()(0), 0.0);  // it moved
}

TEST(ModelClock, NeverGoesBack) {
  SimulatedBase sim(RobotParameters(), kCountsPerRev);
  ModelClock clock(sim, kInnerRate, kT0);
  clock.advanceTo(kT0 + 3 * kMs, kDrive, kE);
  const StateVector x = sim.state();
  clock.advanceTo(kT0 + 1 * kMs, kDrive, kE);  // a time before the model's: nothing
  clock.advanceTo(kT0 + 3 * kMs, kDrive, kE);  // the model's own time: nothing
  EXPECT_EQ(clock.modelNs(), kT0 + 3 * kMs);
  EXPECT_EQ(sim.state(), x);
}

TEST(ModelClock, CatchesUpAStallStepByStep) {
  // A 3 s stall (3000 steps < 5000): the same physics as 3000 steps in time.
  SimulatedBase sim(RobotParameters(), kCountsPerRev);
  ModelClock clock(sim, kInnerRate, kT0);
  clock.advanceTo(kT0 + 3000 * kMs, kDrive, kE);
  EXPECT_EQ(clock.modelNs(), kT0 + 3000 * kMs);
  EXPECT_EQ(sim.state(), byHand(3000));
}

TEST(ModelClock, SkipsBeyondTheCatchUpLimit) {
  // A 6 s stall (a suspended process): 5000 steps (5 s) of physics, then the clock jumps to
  // 6 s with the state held, no step over the remaining second.
  static_assert(ModelClock::kMaxCatchUpSteps == 5000, "5 s at 1 kHz");
  SimulatedBase sim(RobotParameters(), kCountsPerRev);
  ModelClock clock(sim, kInnerRate, kT0);
  clock.advanceTo(kT0 + 6000 * kMs, kDrive, kE);
  EXPECT_EQ(clock.modelNs(), kT0 + 6000 * kMs);
  EXPECT_EQ(sim.state(), byHand(5000));
  // After the skip it runs on normally: one more millisecond is one more step.
  clock.advanceTo(kT0 + 6001 * kMs, kDrive, kE);
  EXPECT_EQ(sim.state(), byHand(5001));
}
