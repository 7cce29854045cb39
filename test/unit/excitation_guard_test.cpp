// ExcitationGuard, the rule that stops an identification run (excite): the measured twist from
// the wheel angles over the speed window, the abort beyond abort_fraction of a limit (either
// axis, either sign, not at the limit itself), the lapse of the wheel states, the end of the
// run and the fade-out's gain.
#include "diff_drive_can/core/identification/excitation_guard.h"

#include <gtest/gtest.h>

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;  // [ns]
constexpr double kTol = 1e-12;    // [m/s], [rad/s] a few flops on numbers ~1
// A base with r = 0.05 m, b = 0.3 m: v = r·(W_D + W_E)/2, ω = r·(W_D − W_E)/b.
const Eigen::Matrix2d kT_VW =
    (Eigen::Matrix2d() << 0.025, 0.025, 0.05 / 0.3, -0.05 / 0.3).finished();

ExcitationGuardParameters params() {
  ExcitationGuardParameters p;
  p.max_linear_velocity = 0.6;   // abort beyond 1.5·0.6 = 0.9 m/s
  p.max_angular_velocity = 2.0;  // abort beyond 1.5·2.0 = 3.0 rad/s
  p.abort_fraction = 1.5;
  p.state_timeout = 0.5;
  p.speed_window = 0.05;
  p.duration = 10.0;
  p.fade_time = 0.5;  // the fade-out lasts max(0.5, 1) = 1 s
  return p;
}

/// Both wheels at W [rad/s] from t = 0, a sample every 10 ms until t_end [ms]; receipt = stamp.
void drive(ExcitationGuard& g, const Eigen::Vector2d& W, int64_t t_end_ms) {
  for (int64_t t = 0; t <= t_end_ms; t += 10) {
    g.addWheelAngles(t * kMs, W * (1e-3 * static_cast<double>(t)), t * kMs);
  }
}

}  // namespace

TEST(ExcitationGuardParameters, ValidateNamesTheKey) {
  EXPECT_TRUE(params().validate().empty());
  ExcitationGuardParameters p = params();
  p.abort_fraction = 0.0;
  p.fade_time = -1.0;
  const auto errors = p.validate("/excite/");
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("/excite/abort_fraction"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("/excite/fade_time"), std::string::npos) << errors[1];
}

TEST(ExcitationGuard, MeasuresTheTwistOverTheWindowOnly) {
  ExcitationGuard g(params(), kT_VW);
  EXPECT_FALSE(g.hasStates());
  // W = [10, 10] rad/s: v = 0.05·10 = 0.5 m/s, ω = 0. The first sample anchors; the next ones
  // 10..40 ms after it are inside the 50 ms window and change nothing.
  drive(g, Eigen::Vector2d(10.0, 10.0), 40);
  EXPECT_TRUE(g.hasStates());
  EXPECT_EQ(g.measuredTwist(), Eigen::Vector2d::Zero());
  // The sample at 50 ms closes the window: Δφ = 0.5 rad each over 0.05 s.
  g.addWheelAngles(50 * kMs, Eigen::Vector2d(0.5, 0.5), 50 * kMs);
  EXPECT_NEAR(g.measuredTwist()(0), 0.5, kTol);
  EXPECT_NEAR(g.measuredTwist()(1), 0.0, kTol);
  // A burst: the angle jumps by 0.1 rad 1 ms later (100 rad/s between consecutive samples);
  // inside the new window, ignored.
  g.addWheelAngles(51 * kMs, Eigen::Vector2d(0.6, 0.4), 51 * kMs);
  EXPECT_NEAR(g.measuredTwist()(0), 0.5, kTol);
  // Turning on the spot from the 50 ms anchor: W = [+6, −6] rad/s for 60 ms: v = 0,
  // ω = 0.05·12/0.3 = 2 rad/s.
  g.addWheelAngles(110 * kMs, Eigen::Vector2d(0.5 + 0.36, 0.5 - 0.36), 110 * kMs);
  EXPECT_NEAR(g.measuredTwist()(0), 0.0, kTol);
  EXPECT_NEAR(g.measuredTwist()(1), 2.0, kTol);
}

TEST(ExcitationGuard, RunsWithinTheLimitsAndStopsBeyondAbortFractionOfThem) {
  // v = 0.05·W: W = 17.8 rad/s gives 0.89 m/s (< 0.9: run), 18.2 rad/s 0.91 m/s (> 0.9: stop).
  ExcitationGuard below(params(), kT_VW);
  drive(below, Eigen::Vector2d(17.8, 17.8), 100);
  EXPECT_EQ(below.check(0.1, 100 * kMs), ExcitationVerdict::run);
  EXPECT_NEAR(below.peakLinear(), 0.89, kTol);
  ExcitationGuard above(params(), kT_VW);
  drive(above, Eigen::Vector2d(-18.2, -18.2), 100);  // either sign
  EXPECT_EQ(above.check(0.1, 100 * kMs), ExcitationVerdict::overspeed);
  EXPECT_NEAR(above.peakLinear(), 0.91, kTol);  // the peak includes the sample that stopped it
  // ω = 0.05·2·W/0.3 = W/3: W = ±9.3 rad/s gives 3.1 rad/s (> 3.0), v = 0.
  ExcitationGuard turning(params(), kT_VW);
  drive(turning, Eigen::Vector2d(9.3, -9.3), 100);
  EXPECT_EQ(turning.check(0.1, 100 * kMs), ExcitationVerdict::overspeed);
  EXPECT_NEAR(turning.peakAngular(), 3.1, kTol);
}

TEST(ExcitationGuard, StopsWhenTheWheelStatesLapse) {
  ExcitationGuard g(params(), kT_VW);
  EXPECT_EQ(g.check(0.0, 0), ExcitationVerdict::states_lapsed);  // none yet
  drive(g, Eigen::Vector2d(1.0, 1.0), 100);                      // the last receipt at 100 ms
  EXPECT_EQ(g.check(0.6, 600 * kMs), ExcitationVerdict::run);    // 0.5 s since: not more
  EXPECT_DOUBLE_EQ(g.sinceLastState(601 * kMs), 0.501);
  EXPECT_EQ(g.check(0.601, 601 * kMs), ExcitationVerdict::states_lapsed);
}

TEST(ExcitationGuard, OverspeedIsCheckedBeforeTheLapseAndTheEndBeforeBoth) {
  ExcitationGuard g(params(), kT_VW);
  drive(g, Eigen::Vector2d(20.0, 20.0), 100);                          // 1 m/s > 0.9
  EXPECT_EQ(g.check(0.1, 10000 * kMs), ExcitationVerdict::overspeed);  // and lapsed
  // The end: duration 10 s + fade-out 1 s.
  EXPECT_EQ(g.check(11.0, 10000 * kMs), ExcitationVerdict::finished);
}

TEST(ExcitationGuard, GainIsOneThenFadesLinearlyToZero) {
  const ExcitationGuard g(params(), kT_VW);
  EXPECT_DOUBLE_EQ(g.fadeOut(), 1.0);  // max(fade_time 0.5, 1)
  EXPECT_DOUBLE_EQ(g.gain(0.0), 1.0);
  EXPECT_DOUBLE_EQ(g.gain(10.0), 1.0);
  EXPECT_DOUBLE_EQ(g.gain(10.25), 0.75);
  EXPECT_DOUBLE_EQ(g.gain(11.0), 0.0);
  ExcitationGuardParameters slow = params();
  slow.fade_time = 4.0;  // a fade longer than 1 s is its own
  const ExcitationGuard s(slow, kT_VW);
  EXPECT_DOUBLE_EQ(s.gain(12.0), 0.5);
}
