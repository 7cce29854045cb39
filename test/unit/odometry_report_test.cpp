// What odometry publishes (odometry_report.h): the held pose keeps the stamp of its last
// integrated sample; the twist is the timed wheel speeds' after an integrated sample with both
// valid, else the window twist; the covariance layout and its named constants, and a fixed
// diagonal that replaces the matrix without hiding an unknown twist.
#include "diff_drive_can/core/odometry/odometry_report.h"

#include <gtest/gtest.h>

#include "diff_drive_can/core/odometry/wheel_angle_feed.h"

using namespace diff_drive_can;

namespace {

constexpr int64_t kMs = 1000000;                      // [ns]
constexpr int64_t kT0 = 1700000000LL * 1000000000LL;  // [ns, realtime]
constexpr double kTol = 1e-12;
// DiffDriveGeometry's default: r_D = r_E = 0.05 m, b = 0.30 m.
constexpr double kR = 0.05, kB = 0.30;

/// Odometry after three samples 10 ms apart with both wheels turning 0.1 rad per sample
/// (straight: v = 0.05·0.1/0.01 = 0.5 m/s), the last at kT0 + 20 ms.
struct Driven {
  Odometry odometry;
  WheelAngleFeed feed;
  Driven() {
    for (int k = 0; k < 3; ++k) {
      feed.add(odometry, Eigen::Vector2d(0.1 * k, 0.1 * k), kT0 + 10 * k * kMs, k == 0);
    }
  }
};

}  // namespace

TEST(OdometryReport, NamedVariances) {
  EXPECT_EQ(kUnobservedVariance, 1e6);
  EXPECT_EQ(kLateralSpeedVariance, 1e-9);
}

TEST(OdometryReport, HeldPoseKeepsTheStampOfItsLastIntegratedSample) {
  Driven d;
  ASSERT_NEAR(d.odometry.linear(), 0.5, 1e-9);
  // A sample 30 ms later with a wheel offline: held; the report keeps kT0 + 20 ms.
  const int64_t t = kT0 + 50 * kMs;
  const OdometryStatus st = d.feed.add(d.odometry, Eigen::Vector2d(0.4, 0.4), t, false, false);
  ASSERT_EQ(st, OdometryStatus::held);
  const OdometryReport r = odometryReport(d.odometry, st, t, Eigen::Vector2d(9.0, 9.0), true);
  EXPECT_EQ(r.stamp_ns, kT0 + 20 * kMs);
  EXPECT_FALSE(r.twist_known);
  // Not the timed wheel speeds (not integrated): the last window twist.
  EXPECT_NEAR(r.V(0), 0.5, 1e-9);
}

TEST(OdometryReport, TwistFromTheTimedWheelSpeedsWhenIntegratedAndValid) {
  Driven d;
  const int64_t t = kT0 + 30 * kMs;
  const OdometryStatus st = d.feed.add(d.odometry, Eigen::Vector2d(0.3, 0.3), t, false);
  ASSERT_EQ(st, OdometryStatus::updated);
  // W = (2, 1) rad/s: v = r(W_D + W_E)/2 = 0.05·3/2 = 0.075 m/s, ω = r(W_D − W_E)/b
  // = 0.05/0.3 = 0.1667 rad/s.
  const Eigen::Vector2d W(2.0, 1.0);
  OdometryReport r = odometryReport(d.odometry, st, t, W, true);
  EXPECT_EQ(r.stamp_ns, t);
  EXPECT_TRUE(r.twist_known);
  EXPECT_NEAR(r.V(0), kR * 3.0 / 2.0, kTol);
  EXPECT_NEAR(r.V(1), kR * 1.0 / kB, kTol);
  // Not valid: the window twist (0.5 m/s, 0 rad/s), still known.
  r = odometryReport(d.odometry, st, t, W, false);
  EXPECT_NEAR(r.V(0), d.odometry.linear(), kTol);
  EXPECT_NEAR(r.V(1), d.odometry.angular(), kTol);
  EXPECT_TRUE(r.twist_known);
  // A baseline sample: valid speeds are not used either; the sample's stamp.
  const OdometryStatus b = d.feed.add(d.odometry, Eigen::Vector2d(5.0, 5.0), t + kMs, true);
  ASSERT_EQ(b, OdometryStatus::baseline_set);
  r = odometryReport(d.odometry, b, t + kMs, W, true);
  EXPECT_EQ(r.stamp_ns, t + kMs);
  EXPECT_NEAR(r.V(0), d.odometry.linear(), kTol);
}

TEST(OdometryReport, PoseCovarianceLayout) {
  Eigen::Matrix3d P;
  P << 1, 2, 3, 2, 4, 5, 3, 5, 6;  // [x y θ], symmetric
  const std::array<double, 36> m = reportedPoseCovariance(P, {});
  // Row-major 6×6 over [x y z roll pitch yaw]: x,y,yaw = indices 0, 1, 5.
  EXPECT_EQ(m[0], 1);          // xx
  EXPECT_EQ(m[1], 2);          // xy
  EXPECT_EQ(m[5], 3);          // x yaw
  EXPECT_EQ(m[6 * 1 + 1], 4);  // yy
  EXPECT_EQ(m[6 * 5 + 1], 5);  // yaw y
  EXPECT_EQ(m[35], 6);         // yaw yaw
  for (int i : {2, 3, 4}) EXPECT_EQ(m[7 * i], kUnobservedVariance);
  EXPECT_EQ(m[6 * 2 + 0], 0.0);  // no cross terms with z
  // A fixed diagonal replaces everything.
  const std::vector<double> fixed{0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  const std::array<double, 36> f = reportedPoseCovariance(P, fixed);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(f[7 * i], fixed[i]) << i;
  EXPECT_EQ(f[1], 0.0);
  EXPECT_EQ(f[5], 0.0);
}

TEST(OdometryReport, TwistCovarianceLayoutAndUnknownTwist) {
  Eigen::Matrix2d Q;
  Q << 0.01, 0.002, 0.002, 0.03;  // [v ω]
  std::array<double, 36> m = reportedTwistCovariance(Q, true, {});
  EXPECT_EQ(m[0], 0.01);
  EXPECT_EQ(m[5], 0.002);
  EXPECT_EQ(m[30], 0.002);
  EXPECT_EQ(m[35], 0.03);
  EXPECT_EQ(m[7], kLateralSpeedVariance);  // v_y
  for (int i : {2, 3, 4}) EXPECT_EQ(m[7 * i], kUnobservedVariance);
  // Unknown (held): v and ω unobserved too, the cross term stays.
  m = reportedTwistCovariance(Q, false, {});
  EXPECT_EQ(m[0], kUnobservedVariance);
  EXPECT_EQ(m[35], kUnobservedVariance);
  // A fixed diagonal: its values, but an unknown twist still says so.
  const std::vector<double> fixed{1e-3, 1e-6, 1e-6, 1e-6, 1e-6, 2e-3};
  m = reportedTwistCovariance(Q, true, fixed);
  EXPECT_EQ(m[0], 1e-3);
  EXPECT_EQ(m[35], 2e-3);
  EXPECT_EQ(m[5], 0.0);
  m = reportedTwistCovariance(Q, false, fixed);
  EXPECT_EQ(m[0], kUnobservedVariance);
  EXPECT_EQ(m[7], 1e-6);
  EXPECT_EQ(m[35], kUnobservedVariance);
}
