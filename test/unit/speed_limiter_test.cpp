// SpeedLimiter and TwistLimiter against closed-form limited profiles: the acceleration ramp,
// the jerk-limited S-curve, the jerk bound per period, stopping without backing up, NaN.
#include "diff_drive_can/core/control/speed_limiter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::uniform;

namespace {

/// Sampled profile vs closed form: the limiter evaluates the same continuous profile, so the
/// only difference is rounding accumulated over a few hundred periods.
constexpr double kProfileTol = 1e-9;
/// Relative slack on "≤ limit" checks (rounding of a_k − a_{k−1}).
constexpr double kLimitSlack = 1e-9;

SpeedLimiterParameters velocityAndAcceleration(double v_max, double a_max, double a_min) {
  SpeedLimiterParameters p;
  p.has_velocity_limits = true;
  p.min_velocity = -v_max;
  p.max_velocity = v_max;
  p.has_acceleration_limits = true;
  p.min_acceleration = a_min;
  p.max_acceleration = a_max;
  return p;
}

SpeedLimiterParameters jerkLimited(double a_max, double j_max, double j_min) {
  SpeedLimiterParameters p = velocityAndAcceleration(10.0, a_max, -a_max);
  p.has_jerk_limits = true;
  p.max_jerk = j_max;
  p.min_jerk = j_min;
  return p;
}

bool mentions(const std::vector<std::string>& errors, const std::string& key) {
  for (const std::string& e : errors) {
    if (e.find(key) != std::string::npos) return true;
  }
  return false;
}

/// Closed-form S-curve from rest to v_goal > 0 under symmetric jerk j and acceleration a_max:
///   t_j = a_max/j; if v_goal ≥ a_max²/j the peak is a_max with a cruise
///   T2 = (v_goal − a_max²/j)/a_max, otherwise the peak is a_p = √(v_goal·j), t_j = a_p/j.
///   0 ≤ t ≤ t_j:           v = j·t²/2,                a = j·t
///   t_j ≤ t ≤ t_j + T2:    v = a_p²/(2j) + a_p(t−t_j), a = a_p
///   T − t_j ≤ t ≤ T:       v = v_goal − j·(T−t)²/2,    a = j·(T−t),   T = 2·t_j + T2
///   t ≥ T:                 v = v_goal,                 a = 0.
struct SCurve {
  double v_goal, j, a_p, t_j, T2, T;
  SCurve(double v_goal_, double a_max, double j_) : v_goal(v_goal_), j(j_) {
    a_p = std::min(a_max, std::sqrt(v_goal * j));
    t_j = a_p / j;
    T2 = (v_goal - a_p * a_p / j) / a_p;
    T = 2.0 * t_j + T2;
  }
  double v(double t) const {
    if (t <= t_j) return 0.5 * j * t * t;
    if (t <= t_j + T2) return a_p * a_p / (2.0 * j) + a_p * (t - t_j);
    if (t <= T) return v_goal - 0.5 * j * (T - t) * (T - t);
    return v_goal;
  }
  double a(double t) const {
    if (t <= t_j) return j * t;
    if (t <= t_j + T2) return a_p;
    if (t <= T) return j * (T - t);
    return 0.0;
  }
};

}  // namespace

TEST(SpeedLimiterParameters, ValidateNamesTheOffendingParameter) {
  SpeedLimiterParameters p = jerkLimited(1.0, 2.0, -2.0);
  EXPECT_TRUE(p.validate("linear/x/").empty());

  SpeedLimiterParameters bad = p;
  bad.max_acceleration = 0.0;
  EXPECT_TRUE(mentions(bad.validate("linear/x/"), "linear/x/max_acceleration"));
  bad = p;
  bad.min_velocity = 0.5;  // above max_velocity too, but min ≤ 0 ≤ max says it all: one message
  bad.max_velocity = 0.2;
  const auto e = bad.validate("angular/z/");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "angular/z/min_velocity = 0.5 must be <= 0 (the axis must be able to stop)");
  bad = p;
  bad.max_jerk = -1.0;
  EXPECT_TRUE(mentions(bad.validate(), "max_jerk"));
  bad = p;
  bad.min_jerk = 1.0;
  EXPECT_TRUE(mentions(bad.validate(), "min_jerk"));

  // NaN is refused in every field, even with that limit disabled.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double SpeedLimiterParameters::*fields[] = {
      &SpeedLimiterParameters::min_velocity,     &SpeedLimiterParameters::max_velocity,
      &SpeedLimiterParameters::min_acceleration, &SpeedLimiterParameters::max_acceleration,
      &SpeedLimiterParameters::min_jerk,         &SpeedLimiterParameters::max_jerk};
  const char* names[] = {"min_velocity",     "max_velocity", "min_acceleration",
                         "max_acceleration", "min_jerk",     "max_jerk"};
  for (int i = 0; i < 6; ++i) {
    for (bool enabled : {true, false}) {
      bad = p;
      bad.has_velocity_limits = bad.has_acceleration_limits = bad.has_jerk_limits = enabled;
      bad.*fields[i] = nan;
      const auto errors = bad.validate("linear/x/");
      ASSERT_EQ(errors.size(), 1u) << names[i];
      EXPECT_TRUE(mentions(errors, std::string("linear/x/") + names[i] + " = nan")) << errors[0];
    }
  }
  // Infinity only matters for an enabled limit.
  bad = p;
  bad.max_velocity = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(mentions(bad.validate(), "max_velocity"));
  bad.has_velocity_limits = false;
  EXPECT_TRUE(bad.validate().empty());

  TwistLimiterParameters tp;
  tp.angular.has_acceleration_limits = true;
  tp.angular.max_acceleration = nan;
  EXPECT_TRUE(mentions(tp.validate(), "angular/z/max_acceleration"));
}

TEST(SpeedLimiter, StepUnderAccelerationLimitIsAnExactRampAcrossEveryPeriod) {
  // v_max = 1 m/s, a_max = 0.5 m/s², dt = 10 ms: v_k = min(a_max·k·dt, v_max), reaching
  // v_max at k = 200; the limit holds every period, not only the first one.
  const double v_max = 1.0, a_max = 0.5, a_min = -2.0, dt = 0.01;
  SpeedLimiter limiter(velocityAndAcceleration(v_max, a_max, a_min));
  for (int k = 1; k <= 400; ++k) {
    const double v = limiter.limit(5.0, dt);
    ASSERT_NEAR(v, std::min(a_max * k * dt, v_max), kProfileTol) << "k = " << k;
    ASSERT_NEAR(limiter.acceleration(), k <= 200 ? a_max : 0.0, 1e-9) << "k = " << k;
  }
  EXPECT_EQ(limiter.velocity(), v_max);
  // Down to 0 at |a_min| = 2 m/s²: 0.02 m/s per period, 50 periods, landing exactly on 0.
  for (int k = 1; k <= 100; ++k) {
    ASSERT_NEAR(limiter.limit(0.0, dt), std::max(v_max + a_min * k * dt, 0.0), kProfileTol);
  }
  EXPECT_EQ(limiter.velocity(), 0.0);
}

TEST(SpeedLimiter, VelocityLimitsOnlyClamp) {
  SpeedLimiterParameters p;
  p.has_velocity_limits = true;
  p.min_velocity = -0.3;
  p.max_velocity = 0.8;
  SpeedLimiter limiter(p);
  EXPECT_EQ(limiter.limit(2.0, 0.01), 0.8);
  EXPECT_EQ(limiter.limit(-2.0, 0.01), -0.3);
  EXPECT_EQ(limiter.limit(0.1, 0.01), 0.1);
  SpeedLimiter unlimited;
  EXPECT_EQ(unlimited.limit(42.0, 0.01), 42.0);
}

TEST(SpeedLimiter, JerkLimitedStepIsTheClosedFormSCurve) {
  // a_max = 0.5 m/s², j = 2 m/s³ ⇒ t_j = 0.25 s, a_max²/j = 0.125 m/s.
  //   v_goal = 1.0: cruise T2 = (1 − 0.125)/0.5 = 1.75 s, T = 2.25 s.
  //   v_goal = 0.05 < 0.125: no cruise, a_p = √(0.05·2) = 0.316 m/s², T = 2·a_p/j = 0.316 s.
  // Also with a period that does not divide the phase durations (7.3 ms).
  const double a_max = 0.5, j = 2.0;
  for (double v_goal : {1.0, 0.05}) {
    for (double dt : {0.01, 0.0073}) {
      SpeedLimiter limiter(jerkLimited(a_max, j, -j));
      const SCurve curve(v_goal, a_max, j);
      const int n = static_cast<int>(std::ceil((curve.T + 1.0) / dt));
      for (int k = 1; k <= n; ++k) {
        const double t = k * dt;
        limiter.limit(v_goal, dt);
        ASSERT_NEAR(limiter.velocity(), curve.v(t), kProfileTol) << "t = " << t;
        ASSERT_NEAR(limiter.acceleration(), curve.a(t), kProfileTol) << "t = " << t;
      }
      EXPECT_EQ(limiter.velocity(), v_goal);
      EXPECT_EQ(limiter.acceleration(), 0.0);
    }
  }
}

TEST(SpeedLimiter, JerkPerPeriodNeverExceedsTheLimitAndReachesIt) {
  // Asymmetric jerk 2 / −3 m/s³: a_k − a_{k−1} ∈ [j_min·dt, j_max·dt]. The largest change
  // equals j·dt (a doubled limit would show 2·j·dt, a halved one j·dt/2). The mean
  // acceleration (v_k − v_{k−1})/dt stays within [a_min, a_max].
  const double a_max = 0.8, j_max = 2.0, j_min = -3.0, dt = 0.01;
  SpeedLimiter limiter(jerkLimited(a_max, j_max, j_min));
  double max_rise = 0.0, max_fall = 0.0;
  double v_prev = 0.0, a_prev = 0.0;
  const double targets[] = {1.5, -1.0, 0.3, 0.0, 2.0, 1.9, -0.2};
  for (double target : targets) {
    for (int k = 0; k < 400; ++k) {
      const double v = limiter.limit(target, dt);
      const double da = limiter.acceleration() - a_prev;
      ASSERT_LE(da, j_max * dt * (1 + kLimitSlack));
      ASSERT_GE(da, j_min * dt * (1 + kLimitSlack));
      ASSERT_LE(std::abs((v - v_prev) / dt), a_max * (1 + kLimitSlack));
      ASSERT_LE(std::abs(limiter.acceleration()), a_max * (1 + kLimitSlack));
      max_rise = std::max(max_rise, da / dt);
      max_fall = std::min(max_fall, da / dt);
      v_prev = v;
      a_prev = limiter.acceleration();
    }
    EXPECT_EQ(limiter.velocity(), target);
  }
  EXPECT_NEAR(max_rise, j_max, 1e-9);
  EXPECT_NEAR(max_fall, j_min, 1e-9);
}

TEST(SpeedLimiter, StoppingUnderJerkLimitsNeverBacksUpNorOscillates) {
  // From 1 m/s cruising, target 0: the mirrored S-curve of the test above, so v falls
  // monotonically, is exactly 0 at T = 2.25 s and stays 0 for the remaining 1000 periods.
  const double a_max = 0.5, j = 2.0, dt = 0.01;
  for (double v0 : {1.0, -1.0}) {
    SpeedLimiter limiter(jerkLimited(a_max, j, -j));
    limiter.reset(v0);
    const SCurve curve(std::abs(v0), a_max, j);
    double v_prev = v0;
    for (int k = 1; k <= 1225; ++k) {
      const double v = limiter.limit(0.0, dt);
      ASSERT_LE(std::abs(v), std::abs(v_prev)) << "k = " << k;  // monotone
      ASSERT_GE(v * v0, 0.0) << "k = " << k;                    // no sign change
      ASSERT_NEAR(std::abs(v), std::abs(v0) - curve.v(k * dt), kProfileTol);
      if (k * dt > curve.T) {
        ASSERT_EQ(v, 0.0) << "k = " << k;
        ASSERT_EQ(limiter.acceleration(), 0.0);
      }
      v_prev = v;
    }
  }
}

TEST(SpeedLimiter, StopWhileStillAcceleratingOvershootsOnlyByTheUnavoidableAmount) {
  // Accelerating from rest for 0.2 s (a = j·t = 0.4 m/s², v = j·t²/2 = 0.04 m/s), then stop.
  // With a > 0 the velocity must still rise by a²/(2j) = 0.04 m/s while a is brought back to
  // 0 at the jerk limit; after that v falls monotonically to exactly 0, never below.
  const double a_max = 0.5, j = 2.0, dt = 0.01;
  SpeedLimiter limiter(jerkLimited(a_max, j, -j));
  for (int k = 0; k < 20; ++k) limiter.limit(1.0, dt);
  ASSERT_NEAR(limiter.velocity(), 0.04, kProfileTol);
  ASSERT_NEAR(limiter.acceleration(), 0.4, kProfileTol);
  double v_peak = 0.0, v_prev = limiter.velocity();
  bool falling = false;
  for (int k = 0; k < 1000; ++k) {
    const double v = limiter.limit(0.0, dt);
    ASSERT_GE(v, 0.0);
    if (v < v_prev) falling = true;
    if (falling) {
      ASSERT_LE(v, v_prev) << "oscillation at k = " << k;
    }
    v_peak = std::max(v_peak, v);
    v_prev = v;
  }
  EXPECT_NEAR(v_peak, 0.08, kProfileTol);
  EXPECT_EQ(limiter.velocity(), 0.0);
  EXPECT_EQ(limiter.acceleration(), 0.0);
}

TEST(SpeedLimiter, RandomCommandsKeepEveryLimit) {
  // Property: targets that change at random instants (often before the previous one is
  // reached, e.g. below the velocity the ramp-down of a would carry v to), random periods
  // 1–20 ms, asymmetric limits. Every sample honours the velocity, acceleration and jerk
  // limits, the velocity moves by at most a·dt per period, and a final target held long
  // enough is reached exactly.
  SpeedLimiterParameters p = jerkLimited(0.7, 3.0, -1.5);
  p.min_velocity = -0.5;
  p.max_velocity = 1.2;
  p.min_acceleration = -1.1;
  for (int trial = 0; trial < diff_drive_can::test::kRandomTrials; ++trial) {
    SpeedLimiter limiter(p);
    double v_prev = 0.0, a_prev = 0.0, target = 0.0;
    for (int k = 0; k < 1000; ++k) {
      if (k < 500 && uniform(0.0, 1.0) < 0.05) target = uniform(-2.0, 2.0);
      const double dt = uniform(0.001, 0.02);
      const double v = limiter.limit(target, dt);
      const double a = limiter.acceleration();
      ASSERT_LE(v, p.max_velocity * (1 + kLimitSlack));
      ASSERT_GE(v, p.min_velocity * (1 + kLimitSlack));
      ASSERT_LE(a, p.max_acceleration * (1 + kLimitSlack));
      ASSERT_GE(a, p.min_acceleration * (1 + kLimitSlack));
      ASSERT_LE(a - a_prev, p.max_jerk * dt * (1 + kLimitSlack));
      ASSERT_GE(a - a_prev, p.min_jerk * dt * (1 + kLimitSlack));
      ASSERT_LE(v - v_prev, p.max_acceleration * dt * (1 + kLimitSlack));
      ASSERT_GE(v - v_prev, p.min_acceleration * dt * (1 + kLimitSlack));
      v_prev = v;
      a_prev = a;
    }
    EXPECT_EQ(limiter.velocity(), limiter.clampVelocity(target));
    EXPECT_EQ(limiter.acceleration(), 0.0);
  }
}

TEST(SpeedLimiter, LowerTargetDuringTheRampIsApproachedFromAbove) {
  // Accelerating from rest towards 1 m/s with j = 2 m/s³: at t = 0.2 s, v = 0.04 m/s and
  // a = 0.4 m/s². The new target 0.05 m/s lies below the braking velocity
  // v + a²/(2j) = 0.08 m/s, so v must rise to 0.08 (a → 0 at −j), then fall back to 0.05 —
  // continuously, without a jump when the goal is reached.
  const double a_max = 0.5, j = 2.0, dt = 0.01;
  SpeedLimiter limiter(jerkLimited(a_max, j, -j));
  for (int k = 0; k < 20; ++k) limiter.limit(1.0, dt);
  double v_prev = limiter.velocity(), a_prev = limiter.acceleration(), v_peak = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double v = limiter.limit(0.05, dt);
    ASSERT_LE(std::abs(v - v_prev), a_max * dt * (1 + kLimitSlack)) << "k = " << k;
    ASSERT_LE(std::abs(limiter.acceleration() - a_prev), j * dt * (1 + kLimitSlack));
    v_peak = std::max(v_peak, v);
    v_prev = v;
    a_prev = limiter.acceleration();
  }
  EXPECT_NEAR(v_peak, 0.08, kProfileTol);
  EXPECT_EQ(limiter.velocity(), 0.05);
}

TEST(SpeedLimiter, NonFiniteTargetBrakesAndBadPeriodHolds) {
  SpeedLimiter limiter(velocityAndAcceleration(1.0, 0.5, -0.5));
  limiter.reset(0.3);
  const double v = limiter.limit(std::numeric_limits<double>::quiet_NaN(), 0.01);
  EXPECT_EQ(limiter.lastStatus(), LimiterStatus::non_finite_target);
  EXPECT_NEAR(v, 0.3 - 0.5 * 0.01, kProfileTol);  // braking towards 0, within a_min
  EXPECT_EQ(limiter.limit(1.0, 0.0), v);
  EXPECT_EQ(limiter.lastStatus(), LimiterStatus::invalid_period);
  EXPECT_EQ(limiter.limit(1.0, std::numeric_limits<double>::quiet_NaN()), v);
  limiter.limit(-std::numeric_limits<double>::infinity(), 0.01);
  EXPECT_EQ(limiter.lastStatus(), LimiterStatus::non_finite_target);
  EXPECT_GT(limiter.velocity(), 0.0);  // infinity is not "full speed backwards"
  limiter.limit(0.2, 0.01);
  EXPECT_EQ(limiter.lastStatus(), LimiterStatus::ok);
}

TEST(TwistLimiter, PreserveTurningRadiusScalesBothAxes) {
  // v_max = 1 m/s, v_min = −0.5 m/s, ω_max = 1 rad/s:
  //   (2, 1)    → factor 1/2 → (1, 0.5),       v/ω = 2 m kept
  //   (−2, 0.5) → factor 1/4 → (−0.5, 0.125),  v/ω = −4 m kept
  //   (0.5, 3)  → factor 1/3 → (1/6, 1),       v/ω = 1/6 m kept
  TwistLimiterParameters p;
  p.linear.has_velocity_limits = true;
  p.linear.min_velocity = -0.5;
  p.linear.max_velocity = 1.0;
  p.angular.has_velocity_limits = true;
  p.angular.min_velocity = -1.0;
  p.angular.max_velocity = 1.0;
  p.preserve_turning_radius = true;
  TwistLimiter limiter(p);
  const Eigen::Vector2d in[] = {{2.0, 1.0}, {-2.0, 0.5}, {0.5, 3.0}, {0.3, 0.2}};
  const Eigen::Vector2d out[] = {{1.0, 0.5}, {-0.5, 0.125}, {0.5 / 3.0, 1.0}, {0.3, 0.2}};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d V = limiter.limit(in[i], 0.01);
    EXPECT_NEAR(V(0), out[i](0), 1e-15);
    EXPECT_NEAR(V(1), out[i](1), 1e-15);
    EXPECT_NEAR(V(0) / V(1), in[i](0) / in[i](1), 1e-15);
  }
  p.preserve_turning_radius = false;
  TwistLimiter independent(p);
  EXPECT_TRUE(
      independent.limit(Eigen::Vector2d(2.0, 1.0), 0.01).isApprox(Eigen::Vector2d(1.0, 1.0)));
}

TEST(TwistLimiter, AccelerationIsTheDerivativeReferenceAndNaNBrakes) {
  TwistLimiterParameters p;
  p.linear = velocityAndAcceleration(1.0, 0.5, -0.5);
  p.angular = velocityAndAcceleration(2.0, 1.0, -1.0);
  TwistLimiter limiter(p);
  Eigen::Vector2d V = limiter.limit(Eigen::Vector2d(1.0, 1.0), 0.1);
  EXPECT_TRUE(V.isApprox(Eigen::Vector2d(0.05, 0.1)));
  EXPECT_TRUE(limiter.acceleration().isApprox(Eigen::Vector2d(0.5, 1.0)));
  V = limiter.limit(Eigen::Vector2d(std::nan(""), 1.0), 0.1);
  EXPECT_EQ(limiter.lastStatus(), LimiterStatus::non_finite_target);
  EXPECT_NEAR(V(0), 0.0, 1e-15);  // both axes brake towards 0
  EXPECT_NEAR(V(1), 0.0, 1e-15);
  limiter.reset(Eigen::Vector2d(0.2, -0.1));
  EXPECT_EQ(limiter.velocity(), Eigen::Vector2d(0.2, -0.1));
  EXPECT_EQ(limiter.acceleration(), Eigen::Vector2d::Zero());
}
