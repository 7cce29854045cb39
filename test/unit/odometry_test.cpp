// Odometry: exact arcs (closed-form circle, straight line, tiny Δθ), the windowed twist
// (exact for constant speed, lag window/2 on a ramp, no spikes from uneven intervals),
// baseline and reset handling, sample status, and the covariances.
#include "diff_drive_can/core/odometry/odometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "diff_drive_can/core/odometry/wheel_angle_feed.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::uniform;

namespace {

constexpr double kPoseTol = 1e-9;       ///< [m], [rad]: exact arcs after 1e4–1e5 steps
constexpr double kExactArcTol = 1e-11;  ///< [m], [rad]: circle, compensated sums (~1e-14 seen)
constexpr double kTwistTol = 1e-9;      ///< [m/s], [rad/s]: exact means over the window
constexpr int64_t kMs = 1000000;        ///< [ns]
constexpr double kPi = 3.14159265358979323846;

OdometryParameters params(double r_D = 0.05, double r_E = 0.05, double b = 0.3,
                          double window = 0.05) {
  OdometryParameters p;
  p.geometry.r_D = r_D;
  p.geometry.r_E = r_E;
  p.geometry.b = b;
  p.velocity_window = window;
  p.slip_variance_rate = 0.0;  // no slip term unless a test sets one (the node's default: 1e-5)
  return p;
}

double wrap(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

TEST(OdometryParameters, ValidateNamesTheOffendingParameter) {
  EXPECT_TRUE(params().validate().empty());
  OdometryParameters p = params();
  p.velocity_window = 0.0;
  auto e = p.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "odometry/velocity_window = 0 must be >= 1e-06");
  p = params();
  p.geometry.b = std::numeric_limits<double>::quiet_NaN();
  e = p.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "odometry/wheel_separation = nan must be finite");
  p = params();
  p.encoder_resolution = -1.0;
  EXPECT_EQ(p.validate()[0], "odometry/encoder_resolution = -1 must be >= 0");
}

TEST(Odometry, ConstantIncrementsDriveTheClosedFormCircle) {
  // Constant increments give constant Δs = (r_D Δφ_D + r_E Δφ_E)/2 and
  // Δθ = (r_D Δφ_D − r_E Δφ_E)/b, i.e. a circle of radius R = Δs/Δθ. From (x0, y0, θ0),
  // after N steps (Θ = N·Δθ):
  //   x = x0 + R·(sin(θ0 + Θ) − sin θ0),  y = y0 − R·(cos(θ0 + Θ) − cos θ0),  θ = θ0 + Θ.
  // E.g. r = 0.05 m, b = 0.3 m, Δφ = (0.02, 0.01) rad: Δs = 7.5e-4 m, Δθ = 1/600 rad,
  // R = 0.45 m, and 1e5 steps are 26.5 turns.
  struct Case {
    double r_D, r_E, b, dphi_D, dphi_E, x0, y0, th0;
  };
  const Case cases[] = {{0.05, 0.05, 0.3, 0.02, 0.01, 0.0, 0.0, 0.0},
                        {0.05, 0.05, 0.3, 0.011, 0.009, 1.0, -2.0, 2.5},    // R = 1.5 m
                        {0.1, 0.098, 0.5, 0.01, 0.00997, -3.0, 4.0, -1.0},  // R ≈ 9.7 m
                        {0.05, 0.05, 0.3, -0.01, 0.01, 0.0, 0.0, 0.3}};     // on the spot
  const int N = 100000;
  for (const Case& c : cases) {
    Odometry odom(params(c.r_D, c.r_E, c.b));
    odom.resetPose(c.x0, c.y0, c.th0);
    ASSERT_EQ(odom.update(0.0, 0.0, 0), OdometryStatus::baseline_set);
    for (int k = 1; k <= N; ++k) {
      ASSERT_EQ(odom.update(c.dphi_D, c.dphi_E, k * kMs), OdometryStatus::updated);
    }
    const double ds = (c.r_D * c.dphi_D + c.r_E * c.dphi_E) / 2.0;
    const double dth = (c.r_D * c.dphi_D - c.r_E * c.dphi_E) / c.b;
    const double Theta = N * dth, R = ds / dth;
    EXPECT_NEAR(odom.x(), c.x0 + R * (std::sin(c.th0 + Theta) - std::sin(c.th0)), kExactArcTol);
    EXPECT_NEAR(odom.y(), c.y0 - R * (std::cos(c.th0 + Theta) - std::cos(c.th0)), kExactArcTol);
    EXPECT_NEAR(wrap(odom.heading() - (c.th0 + Theta)), 0.0, kExactArcTol);
    EXPECT_LE(std::abs(odom.heading()), kPi);
  }
}

TEST(Odometry, StraightLineAndTinyRotationLoseNoPrecision) {
  // Δθ = 0 exactly: x = L·cosθ0, y = L·sinθ0, θ = θ0 bit for bit (L = N·Δs = 10 m).
  const int N = 20000;
  const double dphi = 0.01, th0 = 0.3;  // Δs = 5e-4 m
  Odometry straight(params());
  straight.resetPose(0.0, 0.0, th0);
  straight.update(0.0, 0.0, 0);
  for (int k = 1; k <= N; ++k) straight.update(dphi, dphi, k * kMs);
  const double L = N * 0.05 * dphi;
  EXPECT_NEAR(straight.x(), L * std::cos(th0), kPoseTol);
  EXPECT_NEAR(straight.y(), L * std::sin(th0), kPoseTol);
  EXPECT_EQ(straight.heading(), th0);

  // Δθ = 2⁻⁴⁰ ≈ 9.1e-13 rad per step: dyadic r = 1/16 m, b = 1/4 m, Δφ_E = 2⁻⁷ rad,
  // Δφ_D = 2⁻⁷ + 2⁻³⁸ rad make Δs = r·(Δφ_D + Δφ_E)/2 ≈ 2⁻¹¹ m and Δθ = r·(Δφ_D − Δφ_E)/b
  // exact in floating point, so only the pose integration can lose precision (R ≈ 2²⁹ m). The chord
  // of the arc with Θ = N·Δθ is
  //   x = L·sinc(Θ) = L·(1 − Θ²/6 + …),  y = L·(1 − cosΘ)/Θ = L·Θ/2·(1 − Θ²/12 + …);
  // with Θ ≈ 1.8e-8 the corrections are < 1e-16 relative, so x = L and y = L·Θ/2. A form
  // dividing by Δθ, R·(sin(θ+Δθ) − sinθ), would lose ~R·1e-16 ≈ 5e-8 m per step here.
  const double r = 1.0 / 16.0, b = 0.25;
  const double dphi_E = std::ldexp(1.0, -7), dphi_D = dphi_E + std::ldexp(1.0, -38);
  const double ds = r * (dphi_D + dphi_E) / 2.0, dth = std::ldexp(1.0, -40);
  Odometry tiny(params(r, r, b));
  tiny.update(0.0, 0.0, 0);
  for (int k = 1; k <= N; ++k) tiny.update(dphi_D, dphi_E, k * kMs);
  const double L_tiny = N * ds, Theta = N * dth;
  EXPECT_EQ(tiny.heading(), Theta);  // exact: sums of 2⁻⁴⁰
  EXPECT_NEAR(tiny.x(), L_tiny, 1e-12);
  EXPECT_NEAR(tiny.y(), L_tiny * Theta / 2.0, 1e-9 * L_tiny * Theta);
}

TEST(Odometry, TwistOverTheWindowIsExactForConstantSpeed) {
  // ω_D = 10 rad/s, ω_E = 8 rad/s, r = 0.05 m, b = 0.3 m:
  //   v = 0.05·(10 + 8)/2 = 0.45 m/s,  ω = 0.05·(10 − 8)/0.3 = 1/3 rad/s,
  // from the second sample on (a short window) and after the 50 ms window fills.
  const double w_D = 10.0, w_E = 8.0, dt = 0.001;
  Odometry odom(params());
  odom.update(0.0, 0.0, 0);
  for (int k = 1; k <= 200; ++k) {
    odom.update(w_D * dt, w_E * dt, k * kMs);
    ASSERT_NEAR(odom.linear(), 0.45, kTwistTol) << "k = " << k;
    ASSERT_NEAR(odom.angular(), 1.0 / 3.0, kTwistTol) << "k = " << k;
  }
  EXPECT_NEAR(odom.twistDelay(), 0.025, 1e-15);  // span 50 ms
}

TEST(Odometry, UnevenSampleIntervalsCreateNoVelocitySpikes) {
  // Stamps jittered to 0.2–1.8 ms apart. With increments matching the stamps the twist is
  // the true constant twist at every sample. With 1024-tick encoders (reading error
  // ∈ (−res, 0]) the error of s_now − s_old is < r·res, so |v − v_true| < r·res/span with
  // span ≥ window − 1.8 ms; a per-sample Δs/Δt would err by up to r·res/0.2 ms, 240× more.
  const double w_D = 10.0, w_E = 8.0, v_true = 0.45, res = 2.0 * kPi / 1024.0, r = 0.05;
  Odometry exact(params()), quantised(params());
  int64_t t = 0;
  exact.update(0.0, 0.0, t);
  quantised.update(0.0, 0.0, t);
  double phi_D = 0.3, phi_E = 0.7;  // true wheel angles [rad]
  double read_D = std::floor(phi_D / res) * res, read_E = std::floor(phi_E / res) * res;
  const double bound = r * res / (0.05 - 0.0018);
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const int64_t step = static_cast<int64_t>(uniform(0.2, 1.8) * kMs);
    const double dt = step * 1e-9;
    t += step;
    phi_D += w_D * dt;
    phi_E += w_E * dt;
    exact.update(w_D * dt, w_E * dt, t);
    const double new_D = std::floor(phi_D / res) * res, new_E = std::floor(phi_E / res) * res;
    quantised.update(new_D - read_D, new_E - read_E, t);
    read_D = new_D;
    read_E = new_E;
    ASSERT_NEAR(exact.linear(), v_true, kTwistTol) << "k = " << k;
    ASSERT_NEAR(exact.angular(), 1.0 / 3.0, kTwistTol) << "k = " << k;
    if (t > 50 * kMs) {
      worst = std::max(worst, std::abs(quantised.linear() - v_true));
      ASSERT_LT(std::abs(quantised.linear() - v_true), bound) << "k = " << k;
    }
  }
  EXPECT_GT(worst, 0.0);
}

TEST(Odometry, TwistOfARampLagsByHalfTheWindow) {
  // v(t) = A·t on a straight line: each wheel turns φ(t) = A·t²/(2r), increments
  // φ(t_k) − φ(t_{k−1}). The mean over [t − W, t] is
  //   (s(t) − s(t − W))/W = A·(t² − (t − W)²)/(2W) = A·(t − W/2),
  // i.e. the true speed W/2 earlier: a lag of exactly W/2 (= twistDelay()) once the window
  // holds W. W = 50 ms, 1 kHz samples, A = 0.8 m/s².
  const double A = 0.8, r = 0.05, W = 0.05;
  Odometry odom(params(r, r, 0.3, W));
  auto phi = [&](double t) { return A * t * t / (2.0 * r); };
  odom.update(0.0, 0.0, 0);
  for (int k = 1; k <= 500; ++k) {
    const double t = k * 1e-3, t_prev = (k - 1) * 1e-3;
    const double d = phi(t) - phi(t_prev);
    odom.update(d, d, k * kMs);
    if (k >= 50) {
      ASSERT_NEAR(odom.twistDelay(), W / 2.0, 1e-15);
      ASSERT_NEAR(odom.linear(), A * (t - W / 2.0), kTwistTol) << "t = " << t;
    }
  }
  EXPECT_EQ(odom.angular(), 0.0);
}

TEST(Odometry, FirstSampleOnlySetsTheBaseline) {
  // The first sample's "increments" are whatever the caller had (e.g. the absolute counter
  // after a restart): ignored, no pose jump, no twist.
  Odometry odom(params());
  odom.resetPose(1.0, 2.0, 0.5);
  EXPECT_FALSE(odom.hasBaseline());
  EXPECT_EQ(odom.update(1234.5, -987.0, 10 * kMs), OdometryStatus::baseline_set);
  EXPECT_TRUE(odom.hasBaseline());
  EXPECT_EQ(odom.x(), 1.0);
  EXPECT_EQ(odom.y(), 2.0);
  EXPECT_EQ(odom.heading(), 0.5);
  EXPECT_EQ(odom.linear(), 0.0);
  EXPECT_EQ(odom.twistDelay(), 0.0);
  // Next sample: 0.01 rad on both wheels = 5e-4 m along θ = 0.5, in 1 ms → 0.5 m/s.
  EXPECT_EQ(odom.update(0.01, 0.01, 11 * kMs), OdometryStatus::updated);
  EXPECT_NEAR(odom.x(), 1.0 + 5e-4 * std::cos(0.5), 1e-15);
  EXPECT_NEAR(odom.y(), 2.0 + 5e-4 * std::sin(0.5), 1e-15);
  EXPECT_NEAR(odom.linear(), 0.5, kTwistTol);

  // Encoder counters restart: clearBaseline(), the next sample re-baselines, pose kept.
  const double x = odom.x(), y = odom.y();
  odom.clearBaseline();
  EXPECT_EQ(odom.update(-5000.0, 3.0, 12 * kMs), OdometryStatus::baseline_set);
  EXPECT_EQ(odom.x(), x);
  EXPECT_EQ(odom.y(), y);
  EXPECT_EQ(odom.linear(), 0.0);
  // setBaseline() explicitly: the next sample integrates from that stamp.
  Odometry explicit_baseline(params());
  explicit_baseline.setBaseline(0);
  EXPECT_EQ(explicit_baseline.update(0.02, 0.02, 2 * kMs), OdometryStatus::updated);
  EXPECT_NEAR(explicit_baseline.x(), 1e-3, 1e-15);
  EXPECT_NEAR(explicit_baseline.linear(), 0.5, kTwistTol);
}

TEST(Odometry, DuplicateStampsKeepTheDistanceAndNonFiniteSamplesAreSkipped) {
  Odometry odom(params());
  odom.update(0.0, 0.0, 0);
  odom.update(0.01, 0.01, 1 * kMs);  // 5e-4 m in 1 ms
  // A duplicate stamp with motion: integrated into the pose, no division by 0 in the twist.
  EXPECT_EQ(odom.update(0.01, 0.01, 1 * kMs), OdometryStatus::non_increasing_stamp);
  EXPECT_NEAR(odom.x(), 1e-3, 1e-15);
  EXPECT_NEAR(odom.linear(), 0.5, kTwistTol);
  EXPECT_EQ(odom.stamp(), 1 * kMs);
  // Going back in time: same.
  EXPECT_EQ(odom.update(0.0, 0.0, 0), OdometryStatus::non_increasing_stamp);
  // The next regular sample counts all of it: (3 × 5e-4 m)/2 ms over the window.
  EXPECT_EQ(odom.update(0.01, 0.01, 2 * kMs), OdometryStatus::updated);
  EXPECT_NEAR(odom.linear(), 1.5e-3 / 2e-3, kTwistTol);
  // NaN or inf: skipped entirely.
  const double x = odom.x(), v = odom.linear();
  EXPECT_EQ(odom.update(std::nan(""), 0.01, 3 * kMs), OdometryStatus::non_finite_input);
  EXPECT_EQ(odom.update(0.01, std::numeric_limits<double>::infinity(), 3 * kMs),
            OdometryStatus::non_finite_input);
  EXPECT_EQ(odom.x(), x);
  EXPECT_EQ(odom.linear(), v);
  EXPECT_EQ(odom.stamp(), 2 * kMs);
}

TEST(Odometry, ResetPoseKeepsTheTwistWindow) {
  // Constant 0.45 m/s, 1/3 rad/s; reset mid-run to (1, 2, 0.5): the twist stays exact on the
  // very next sample, and the pose continues from the reset pose along the same arc.
  Odometry odom(params());
  odom.update(0.0, 0.0, 0);
  for (int k = 1; k <= 100; ++k) odom.update(0.01, 0.008, k * kMs);
  odom.resetPose(1.0, 2.0, 0.5);
  EXPECT_EQ(odom.x(), 1.0);
  EXPECT_EQ(odom.heading(), 0.5);
  EXPECT_NEAR(odom.linear(), 0.45, kTwistTol);
  odom.update(0.01, 0.008, 101 * kMs);
  EXPECT_NEAR(odom.linear(), 0.45, kTwistTol);
  EXPECT_NEAR(odom.angular(), 1.0 / 3.0, kTwistTol);
  // One step: Δs = 4.5e-4 m, Δθ = 1/3000 rad from θ = 0.5.
  const double ds = 4.5e-4, dth = 1.0 / 3000.0, R = ds / dth;
  EXPECT_NEAR(odom.x(), 1.0 + R * (std::sin(0.5 + dth) - std::sin(0.5)), 1e-15);
  EXPECT_NEAR(odom.y(), 2.0 - R * (std::cos(0.5 + dth) - std::cos(0.5)), 1e-15);
}

TEST(Odometry, WindowLongerThanTheBufferShrinksToItsCapacity) {
  // 10 kHz samples and a 0.1 s window would need 1000 samples; the ring holds 512, so the
  // span is 511 intervals (twistDelay = 25.55 ms) — still exact for a constant speed.
  Odometry odom(params(0.05, 0.05, 0.3, 0.1));
  odom.update(0.0, 0.0, 0);
  for (int k = 1; k <= 3000; ++k) odom.update(1e-3, 1e-3, k * 100000);
  EXPECT_NEAR(odom.linear(), 0.5, kTwistTol);
  EXPECT_NEAR(odom.twistDelay(), (Odometry::kWindowCapacity - 1) * 1e-4 / 2.0, 1e-12);
}

TEST(Odometry, QuantisationCovarianceMatchesMonteCarlo) {
  // Straight along x for 1 s at ω ≈ 10 rad/s per wheel (L ≈ 0.5 m), 1024-tick encoders; each
  // trial draws the start phase and the travel's fractional tick, so the first and last
  // reading errors are independent. The readings telescope, so with σ_q² = res²/12:
  //   Var x = r²·σ_q²                 (both ends of both wheels, (r/2)² each)
  //   Var θ = 2·σ_q²·2r²/b²           (both ends, r/b per wheel)
  //   Var y ≈ L²·σ_q²·2r²/b²          (the baseline heading error swings the whole path)
  // poseCovariance() must match the sample covariance of 4000 trials within 10 % (the
  // sampling σ of a variance from 4000 samples is √(2/4000) ≈ 2 %).
  const double r = 0.05, b = 0.3, res = 2.0 * kPi / 1024.0, dt = 0.001;
  const int N = 1000, trials = 4000;
  OdometryParameters p = params(r, r, b);
  p.encoder_resolution = res;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    const double w = 10.0 + uniform(0.0, res) / (N * dt);
    Odometry odom(p);
    double phi_D = uniform(0.0, res), phi_E = uniform(0.0, res);
    double read_D = std::floor(phi_D / res) * res, read_E = std::floor(phi_E / res) * res;
    odom.update(0.0, 0.0, 0);
    for (int k = 1; k <= N; ++k) {
      phi_D += w * dt;
      phi_E += w * dt;
      const double new_D = std::floor(phi_D / res) * res;
      const double new_E = std::floor(phi_E / res) * res;
      odom.update(new_D - read_D, new_E - read_E, k * kMs);
      read_D = new_D;
      read_E = new_E;
    }
    const Eigen::Vector3d err(odom.x() - N * w * dt * r, odom.y(), odom.heading());
    sum += err * err.transpose();
    predicted = odom.poseCovariance();
  }
  const Eigen::Matrix3d sample = sum / trials;
  const double s2 = res * res / 12.0, L = N * 10.0 * dt * r;
  EXPECT_NEAR(predicted(0, 0), r * r * s2, 1e-3 * r * r * s2);
  EXPECT_NEAR(predicted(2, 2), 4.0 * s2 * r * r / (b * b), 1e-3 * predicted(2, 2));
  EXPECT_NEAR(predicted(1, 1), L * L * 2.0 * s2 * r * r / (b * b), 0.01 * predicted(1, 1));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sample(i, i), predicted(i, i), 0.1 * predicted(i, i)) << "i = " << i;
  }
  EXPECT_NEAR(sample(1, 2), predicted(1, 2), 0.1 * std::abs(predicted(1, 2)));
}

TEST(Odometry, SlipCovarianceGrowsWithDistanceNotWithSampleRate) {
  // Var(Δφ) = k·|Δφ| per step; driving straight along x, F leaves x uncoupled, so
  //   P_xx = Σ (r/2)²·k·(|Δφ_D| + |Δφ_E|) = k·r²/2·Φ  (Φ = total angle of one wheel)
  // for any number of samples: 1 m at 1 kHz and at 10 kHz give the same P_xx.
  const double r = 0.05, k = 1e-4, Phi = 20.0;
  for (int n : {2000, 20000}) {
    OdometryParameters p = params(r, r, 0.3);
    p.slip_variance_rate = k;
    Odometry odom(p);
    odom.update(0.0, 0.0, 0);
    for (int i = 1; i <= n; ++i) odom.update(Phi / n, Phi / n, i * 100000);
    EXPECT_NEAR(odom.poseCovariance()(0, 0), k * r * r / 2.0 * Phi, 1e-12) << "n = " << n;
    EXPECT_GT(odom.poseCovariance()(1, 1), 0.0);
  }
}

TEST(Odometry, PoseCovarianceMatchesThePlainPropagationOverRandomSteps) {
  // The hand-written propagation against P ← F·P·Fᵀ + G·Q·Gᵀ written out with Eigen, step by
  // step, for the exact arc q⁺ = q + [Δs·cos α·sinc h, Δs·sin α·sinc h, Δθ]ᵀ (α = θ + h,
  // h = Δθ/2, θ the heading before the step):
  //   F = ∂q⁺/∂q = [1 0 −Δs·sin α·sinc h; 0 1 Δs·cos α·sinc h; 0 0 1],
  //   G = ∂q⁺/∂[Δφ_D Δφ_E] = J·ᵛT_W,  J = ∂q⁺/∂[Δs Δθ] =
  //       [cos α·sinc h, Δs/2·(−sin α·sinc h + cos α·sinc'h);
  //        sin α·sinc h, Δs/2·( cos α·sinc h + sin α·sinc'h);
  //        0,            1],
  //   Q = diag(k·|Δφ_D|, k·|Δφ_E|),
  // from the baseline reading's G₀·Σ_q·G₀ᵀ (G₀ = ᑫT_V(θ)·ᵛT_W, Σ_q = σ_q²·I), and with the
  // latest reading's G₀·Σ_q·G₀ᵀ added when queried. Steps: ordinary, straight (Δθ = 0 exactly),
  // on the spot (Δs = 0), tiny and large turns (|h| on both sides of kSmallAngleThreshold),
  // backwards, standing still, duplicate stamps. Every element agrees to 1e-12 relative, scaled
  // as a correlation: |P_ij − P_ref,ij| ≤ 1e-12·√(P_ref,ii·P_ref,jj).
  auto sinc = [](double h) { return h == 0.0 ? 1.0 : std::sin(h) / h; };
  auto dsinc = [](double h) {  // sinc'(h) = (h·cos h − sin h)/h², in long double (cancellation)
    const long double hl = h;
    if (std::abs(h) < 1e-4) return static_cast<double>(-hl / 3 + hl * hl * hl / 30);
    return static_cast<double>((hl * std::cos(hl) - std::sin(hl)) / (hl * hl));
  };
  struct Robot {
    double r_D, r_E, b;
  };
  for (const Robot& robot : {Robot{0.05, 0.05, 0.3}, Robot{0.11, 0.097, 0.52}}) {
    OdometryParameters p = params(robot.r_D, robot.r_E, robot.b);
    p.encoder_resolution = 2.0 * kPi / 4096.0;
    p.slip_variance_rate = 3e-4;
    const double k = p.slip_variance_rate, s2 = p.encoder_resolution * p.encoder_resolution / 12.0;
    Eigen::Matrix2d T_VW;  // ᵛT_W: [Δφ_D Δφ_E] → [Δs Δθ]
    T_VW << robot.r_D / 2.0, robot.r_E / 2.0, robot.r_D / robot.b, -robot.r_E / robot.b;
    auto readingCovariance = [&](double theta) {  // G₀·Σ_q·G₀ᵀ
      Eigen::Matrix<double, 3, 2> T_qV;           // ᑫT_V(θ): [Δs Δθ] → [Δx Δy Δθ]
      T_qV << std::cos(theta), 0.0, std::sin(theta), 0.0, 0.0, 1.0;
      const Eigen::Matrix<double, 3, 2> G0 = T_qV * T_VW;
      return Eigen::Matrix3d(s2 * G0 * G0.transpose());
    };
    Odometry odom(p);
    odom.resetPose(0.4, -1.2, 2.9);
    ASSERT_EQ(odom.update(0.0, 0.0, 0), OdometryStatus::baseline_set);
    Eigen::Matrix3d P_ref = readingCovariance(odom.heading());
    int64_t t = 0;
    int large_turns = 0, straight = 0;
    for (int step = 0; step < 20000; ++step) {
      // Ordinary steps (|h| up to ~0.04 rad: both series tiers), and every tenth step in turn
      // straight (exactly for r_D = r_E), on the spot, a tiny turn, a large turn (|h| up to
      // ~0.8 rad: libm), backwards, and now and then standing still.
      double dphi_D = uniform(-0.05, 0.3), dphi_E = uniform(-0.05, 0.3);
      const int kind = step % 10;
      if (kind == 1) dphi_E = dphi_D * robot.r_D / robot.r_E;
      if (kind == 2) dphi_E = -dphi_D * robot.r_D / robot.r_E;
      if (kind == 3) dphi_E = dphi_D + uniform(-1e-9, 1e-9);
      if (kind == 4) {
        dphi_D = uniform(-4.0, 4.0);
        dphi_E = uniform(-4.0, 4.0);
      }
      if (kind == 5) {
        dphi_D = -dphi_D;
        dphi_E = -dphi_E;
      }
      if (kind == 6 && step % 100 == 6) dphi_D = dphi_E = 0.0;
      if (step % 37 != 0) t += kMs;  // and now and then a duplicate stamp
      // Reference: the arc's Jacobians at the heading before the step.
      const Eigen::Vector2d d = T_VW * Eigen::Vector2d(dphi_D, dphi_E);  // [Δs Δθ]
      const double ds = d(0), h = d(1) / 2.0, alpha = odom.heading() + h;
      const double ca = std::cos(alpha), sa = std::sin(alpha), sc = sinc(h), dsc = dsinc(h);
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      F(0, 2) = -ds * sa * sc;
      F(1, 2) = ds * ca * sc;
      Eigen::Matrix<double, 3, 2> J;
      // clang-format off
      J << ca * sc, ds / 2.0 * (-sa * sc + ca * dsc),
           sa * sc, ds / 2.0 * ( ca * sc + sa * dsc),
           0.0,     1.0;
      // clang-format on
      const Eigen::Matrix<double, 3, 2> G = J * T_VW;
      const Eigen::Matrix2d Q =
          Eigen::Vector2d(k * std::abs(dphi_D), k * std::abs(dphi_E)).asDiagonal();
      P_ref = F * P_ref * F.transpose() + G * Q * G.transpose();
      large_turns += std::abs(h) >= Odometry::kSmallAngleThreshold;
      straight += d(1) == 0.0 && ds != 0.0;

      const OdometryStatus status = odom.update(dphi_D, dphi_E, t);
      ASSERT_TRUE(status == OdometryStatus::updated ||
                  status == OdometryStatus::non_increasing_stamp);
      const Eigen::Matrix3d P = odom.poseCovariance();
      const Eigen::Matrix3d R = P_ref + readingCovariance(odom.heading());
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          ASSERT_LE(std::abs(P(i, j) - R(i, j)), 1e-12 * std::sqrt(R(i, i) * R(j, j)))
              << "step " << step << ", P(" << i << ", " << j << ") = " << P(i, j) << ", reference "
              << R(i, j);
        }
      }
    }
    EXPECT_GT(large_turns, 1000);  // both branches of the half-angle functions ran
    if (robot.r_D == robot.r_E) {
      EXPECT_GT(straight, 1000);
    }
  }
}

TEST(Odometry, TwistCovarianceFromTheWindowEnds) {
  // v = (s_now − s_old)/T with both ends quantised: Var v = (r²/4 + r²/4)·2σ_q²/T²
  // = r²·σ_q²/T², Var ω = 2σ_q²·2r²/(b²T²), Cov(v, ω) = 0 for equal radii. T = 50 ms.
  const double r = 0.05, b = 0.3, res = 2.0 * kPi / 4096.0, T = 0.05;
  OdometryParameters p = params(r, r, b, T);
  p.encoder_resolution = res;
  Odometry odom(p);
  EXPECT_EQ(odom.twistCovariance(), Eigen::Matrix2d::Zero());
  odom.update(0.0, 0.0, 0);
  for (int i = 1; i <= 100; ++i) odom.update(0.01, 0.01, i * kMs);
  const double s2 = res * res / 12.0;
  const Eigen::Matrix2d C = odom.twistCovariance();
  EXPECT_NEAR(C(0, 0), r * r * s2 / (T * T), 1e-9 * C(0, 0));
  EXPECT_NEAR(C(1, 1), 4.0 * s2 * r * r / (b * b * T * T), 1e-9 * C(1, 1));
  EXPECT_NEAR(C(0, 1), 0.0, 1e-12 * C(0, 0));
}

TEST(Odometry, RepeatedBaselineDoesNotInflateTheCovariance) {
  // A baseline reading adds its quantisation once: setBaseline() repeated before any update
  // (a node re-baselining on several consecutive restart flags) changes nothing; a new
  // baseline after motion adds the new reading's error.
  OdometryParameters p = params();
  p.encoder_resolution = 2.0 * kPi / 1024.0;
  Odometry once(p), thrice(p);
  once.setBaseline(0);
  for (int i = 0; i < 3; ++i) thrice.setBaseline(i * kMs);
  EXPECT_TRUE(once.poseCovariance().isApprox(thrice.poseCovariance(), 1e-15));
  thrice.update(0.01, 0.01, 5 * kMs);
  const double var_theta = thrice.poseCovariance()(2, 2);
  thrice.setBaseline(6 * kMs);
  EXPECT_NEAR(thrice.poseCovariance()(2, 2), 1.5 * var_theta, 1e-12 * var_theta);
}

TEST(WheelAngleFeed, IncrementsOfAbsoluteAnglesBaselinesAndSkippedNaN) {
  // r = 0.05 m: both wheels turning 2 rad per sample move the robot 0.05·2 = 0.1 m per sample.
  Odometry odometry(params());
  WheelAngleFeed feed;
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(100.0, 100.0), 0, false),
            OdometryStatus::baseline_set);  // the first sample is a baseline even unflagged
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(102.0, 102.0), 10 * kMs, false),
            OdometryStatus::updated);
  EXPECT_NEAR(odometry.x(), 0.1, kPoseTol);
  // A NaN sample is skipped: the next one integrates from 102 rad, so 104 adds 0.1 m.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(nan, 103.0), 20 * kMs, false),
            OdometryStatus::non_finite_input);
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(104.0, 104.0), 30 * kMs, false),
            OdometryStatus::updated);
  EXPECT_NEAR(odometry.x(), 0.2, kPoseTol);
  // A restart to 0 rad flagged baseline: no jump of −104 rad·r, the pose stays.
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(0.0, 0.0), 40 * kMs, true),
            OdometryStatus::baseline_set);
  EXPECT_NEAR(odometry.x(), 0.2, kPoseTol);
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(2.0, 2.0), 50 * kMs, false),
            OdometryStatus::updated);
  EXPECT_NEAR(odometry.x(), 0.3, kPoseTol);
}

TEST(WheelAngleFeed, AMissingWheelHoldsThePoseAndTheGapIsIntegratedWhole) {
  // Driving straight, 2 rad per sample on both wheels (0.1 m per sample, r = 0.05 m). The
  // left controller goes silent for three samples: the right wheel alone would turn the
  // robot by 3·2·r/b; held, the pose stays, and when the left is back its absolute angle
  // carries the whole gap: 4 samples of straight motion at once, no turn.
  Odometry odometry(params());
  WheelAngleFeed feed;
  feed.add(odometry, Eigen::Vector2d(0.0, 0.0), 0, false);
  feed.add(odometry, Eigen::Vector2d(2.0, 2.0), 10 * kMs, false);
  ASSERT_NEAR(odometry.x(), 0.1, kPoseTol);
  for (int k = 2; k <= 4; ++k) {
    EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(2.0 * k, 2.0), k * 10 * kMs, false, false),
              OdometryStatus::held);
    EXPECT_TRUE(feed.holding());
    EXPECT_NEAR(odometry.x(), 0.1, kPoseTol);
    EXPECT_NEAR(odometry.heading(), 0.0, kPoseTol);
  }
  EXPECT_EQ(feed.add(odometry, Eigen::Vector2d(10.0, 10.0), 50 * kMs, false, true),
            OdometryStatus::updated);
  EXPECT_FALSE(feed.holding());
  EXPECT_NEAR(odometry.x(), 0.5, kPoseTol);
  EXPECT_NEAR(odometry.y(), 0.0, kPoseTol);
  EXPECT_NEAR(odometry.heading(), 0.0, kPoseTol);
}
