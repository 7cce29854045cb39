// The loop input (loop_input.h): a command's age on the monotonic clock, a non-finite one kept
// and counted, and the bus-conflict rule: another sender on our command ids takes both
// controllers offline, whatever their own state.
#include "diff_drive_can/core/control/loop_input.h"

#include <gtest/gtest.h>

#include <limits>

using namespace diff_drive_can;

namespace {
constexpr int64_t kMs = 1000000;     // [ns]
constexpr int64_t kT0 = 2000 * kMs;  // [ns, monotonic]
constexpr double kTimeTol = 1e-12;   // [s] ns differences in double
}  // namespace

TEST(ControllersOnline, ABusConflictTakesBothOffline) {
  using A = std::array<bool, 2>;
  EXPECT_EQ(controllersOnline(A{{true, true}}, false), (A{{true, true}}));
  EXPECT_EQ(controllersOnline(A{{true, false}}, false), (A{{true, false}}));
  EXPECT_EQ(controllersOnline(A{{false, true}}, false), (A{{false, true}}));
  for (const A& online : {A{{true, true}}, A{{true, false}}, A{{false, true}}}) {
    EXPECT_EQ(controllersOnline(online, true), (A{{false, false}}));
  }
}

TEST(CommandInput, KeepsEveryCommandCountsTheNonFinite) {
  CommandInput cmd;
  EXPECT_TRUE(cmd.receive(Eigen::Vector2d(0.2, -0.5), kT0));
  EXPECT_EQ(cmd.V_target, Eigen::Vector2d(0.2, -0.5));
  EXPECT_EQ(cmd.received_mono_ns, kT0);
  EXPECT_EQ(cmd.rejected, 0u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cmd.receive(Eigen::Vector2d(nan, 0.0), kT0 + kMs));
  // Kept (the loop turns it into a stop) and timed, counted as rejected.
  EXPECT_TRUE(std::isnan(cmd.V_target(0)));
  EXPECT_EQ(cmd.received_mono_ns, kT0 + kMs);
  EXPECT_EQ(cmd.rejected, 1u);
}

TEST(BaseControlInput, AgeOnlineAndMeasurement) {
  CommandInput cmd;
  MeasuredWheelSpeeds measured;
  // No command yet: has_command false.
  BaseControlInput in = baseControlInput(cmd, {{true, true}}, false, measured, kT0, 0.01);
  EXPECT_FALSE(in.has_command);
  EXPECT_EQ(in.dt, 0.01);
  cmd.receive(Eigen::Vector2d(0.3, 0.1), kT0);
  // 250 ms later: age 0.25 s; the right controller online, the left not.
  in = baseControlInput(cmd, {{true, false}}, false, measured, kT0 + 250 * kMs, 0.01);
  EXPECT_TRUE(in.has_command);
  EXPECT_NEAR(in.command_age, 0.25, kTimeTol);
  EXPECT_EQ(in.V_target, Eigen::Vector2d(0.3, 0.1));
  EXPECT_TRUE(in.controllers_online[0]);
  EXPECT_FALSE(in.controllers_online[1]);
  // A fresh estimator holds no speed: W_meas 0 and not valid, as MeasuredWheelSpeeds says.
  EXPECT_FALSE(in.W_meas_valid[0]);
  EXPECT_FALSE(in.W_meas_valid[1]);
  EXPECT_EQ(in.W_meas, Eigen::Vector2d::Zero());
  // 40 samples 5 ms apart, the right wheel turning 0.01 rad per sample, the left 0.02 rad:
  // W = 0.01/0.005 = 2 rad/s and 4 rad/s, valid once the counter clock is known.
  for (int k = 0; k < 40; ++k) {
    measured.addSample(0, 0.01 * k, static_cast<uint8_t>(k), kT0 + k * 5 * kMs, k == 0);
    measured.addSample(1, 0.02 * k, static_cast<uint8_t>(k), kT0 + k * 5 * kMs, k == 0);
  }
  in = baseControlInput(cmd, {{true, true}}, false, measured, kT0 + 200 * kMs, 0.01);
  ASSERT_TRUE(in.W_meas_valid[0] && in.W_meas_valid[1]);
  EXPECT_NEAR(in.W_meas(0), 2.0, 1e-9);
  EXPECT_NEAR(in.W_meas(1), 4.0, 1e-9);
  EXPECT_EQ(in.W_meas_lag, measured.lags());
  // A bus conflict: both offline.
  in = baseControlInput(cmd, {{true, true}}, true, measured, kT0, 0.01);
  EXPECT_FALSE(in.controllers_online[0]);
  EXPECT_FALSE(in.controllers_online[1]);
}
