// Differential-drive kinematics against the seed: the example's constraint matrix and its
// inverse, forward kinematics, properties i–iv of ᑫT_V, ᵂT_V·ᵛT_W = I, the wheel-speed ratio.
#include <gtest/gtest.h>

#include <cmath>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/planar_rotation.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::kMachineTol;
using diff_drive_can::test::uniform;

namespace {

// The seed's example: rolling rows of the right (φ=−90°, α=180°, l=b/2) and left (φ=90°,
// α=0°, l=b/2) wheels and the merged sliding row, [[1,0,b/2],[1,0,−b/2],[0,1,0]].
Eigen::Matrix3d seedConstraintMatrix(double b) {
  Eigen::Matrix3d A;
  A << 1, 0, b / 2, 1, 0, -b / 2, 0, 1, 0;
  return A;
}

}  // namespace

TEST(Frames, RotationIsOrthonormalAndMatchesSeedEntries) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const double th = uniform(-10, 10);
    const Eigen::Matrix3d R = inertialFromRobot(th);
    // Seed: ᴵR_R = [[cosθ,−sinθ,0],[sinθ,cosθ,0],[0,0,1]].
    EXPECT_NEAR(R(0, 1), -std::sin(th), kMachineTol);
    EXPECT_NEAR(R(1, 0), std::sin(th), kMachineTol);
    EXPECT_TRUE((robotFromInertial(th) * R).isApprox(Eigen::Matrix3d::Identity(), kMachineTol));
    EXPECT_TRUE(robotFromInertial(th).isApprox(R.inverse(), kMachineTol));
  }
}

TEST(DiffDriveKinematics, SeedExampleInverseIsAsPrinted) {
  const double b = 0.37;
  Eigen::Matrix3d expected_inverse;  // seed: [[1/2,1/2,0],[0,0,1],[1/b,−1/b,0]]
  expected_inverse << 0.5, 0.5, 0, 0, 0, 1, 1 / b, -1 / b, 0;
  EXPECT_TRUE(seedConstraintMatrix(b).inverse().isApprox(expected_inverse, kMachineTol));
}

TEST(DiffDriveKinematics, ForwardKinematicsMatchesSeedExampleSolution) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const double th = uniform(-M_PI, M_PI);
    const Eigen::Vector2d W(uniform(-30, 30), uniform(-30, 30));
    // Seed: q' = R(θ)·A⁻¹·[r_D ω_D, r_E ω_E, 0]ᵀ.
    const Eigen::Vector3d rhs(g.r_D * W(0), g.r_E * W(1), 0.0);
    const Eigen::Vector3d q_dot_seed =
        inertialFromRobot(th) * seedConstraintMatrix(g.b).inverse() * rhs;
    const Eigen::Vector3d q_dot = configurationRateFromWheel(g, th, W);
    EXPECT_TRUE(q_dot.isApprox(q_dot_seed, 1e-12))
        << q_dot.transpose() << " vs " << q_dot_seed.transpose();
    // And the closed form printed in the seed.
    const double s = g.r_D * W(0) + g.r_E * W(1), d = g.r_D * W(0) - g.r_E * W(1);
    EXPECT_NEAR(q_dot(0), std::cos(th) * s / 2, 1e-12);
    EXPECT_NEAR(q_dot(1), std::sin(th) * s / 2, 1e-12);
    EXPECT_NEAR(q_dot(2), d / g.b, 1e-12);
  }
}

TEST(DiffDriveKinematics, WheelFromBodyInvertsBodyFromWheel) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    EXPECT_TRUE((T_WV(g) * T_VW(g)).isApprox(Eigen::Matrix2d::Identity(), kMachineTol));
    EXPECT_TRUE(T_WV(g).isApprox(T_VW(g).inverse(), kMachineTol));
    const Eigen::Vector2d V(uniform(-2, 2), uniform(-3, 3));
    EXPECT_TRUE(bodyFromWheel(g, wheelFromBody(g, V)).isApprox(V, kMachineTol));
  }
}

TEST(DiffDriveKinematics, HandComputedWheelSpeeds) {
  // r = 0.05 m, b = 0.30 m, v = 0.5 m/s, ω = 1 rad/s:
  // ω_D = (v + ω b/2)/r = (0.5 + 0.15)/0.05 = 13 rad/s, ω_E = (0.5 − 0.15)/0.05 = 7 rad/s.
  const Eigen::Vector2d W = wheelFromBody({0.05, 0.05, 0.30}, Eigen::Vector2d(0.5, 1.0));
  EXPECT_NEAR(W(0), 13.0, 1e-12);
  EXPECT_NEAR(W(1), 7.0, 1e-12);
}

TEST(T_qV, PropertiesOneToFour) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const double th = uniform(-10, 10), th_dot = uniform(-5, 5);
    const auto T = T_qV(th);
    // i) (ᑫT_V)ᵀ·ᑫT_V = I.
    EXPECT_TRUE((T.transpose() * T).isApprox(Eigen::Matrix2d::Identity(), kMachineTol));
    // ii) ᑫT_V·(ᑫT_V)ᵀ is singular, yet q' = ᑫT_V·(ᑫT_V)ᵀ·q' for every admissible q' = ᑫT_V·V.
    const Eigen::Matrix3d P = T * T.transpose();
    EXPECT_NEAR(P.determinant(), 0.0, kMachineTol);
    const Eigen::Vector3d q_dot = T * Eigen::Vector2d(uniform(-2, 2), th_dot);
    EXPECT_TRUE((P * q_dot).isApprox(q_dot, kMachineTol));
    // iii) (ᑫT_V)ᵀ·(ᑫT_V)' = 0, with (ᑫT_V)' = ∂ᑫT_V/∂θ·θ'; checked against a central
    // finite difference of ᑫT_V so a wrong derivative would fail too.
    const double h = 1e-6;
    const Eigen::Matrix<double, 3, 2> dT_fd = (T_qV(th + h) - T_qV(th - h)) / (2 * h);
    EXPECT_TRUE(dT_qV_dtheta(th).isApprox(dT_fd, 1e-8));
    EXPECT_NEAR((T.transpose() * dT_qV_dtheta(th) * th_dot).norm(), 0.0, kMachineTol);
    // iv) ᑫT_V·((ᑫT_V)ᵀ)' is singular and ((ᑫT_V)ᵀ)'·q' = 0.
    const Eigen::Matrix<double, 2, 3> dTt = dT_qV_dtheta(th).transpose() * th_dot;
    EXPECT_NEAR((T * dTt).determinant(), 0.0, kMachineTol);
    EXPECT_NEAR((dTt * q_dot).norm(), 0.0, 1e-12);
  }
}

TEST(DiffDriveKinematics, WheelSpeedRatioDrivesTheRequestedRadius) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const double r = uniform(g.b, 5.0) * (k % 2 ? 1 : -1);
    const double omega_D = uniform(1, 20);
    const double omega_E = omega_D * wheelSpeedRatioLeftOverRight(g, r);
    // The resulting twist has v/ω = r.
    const Eigen::Vector2d V = bodyFromWheel(g, Eigen::Vector2d(omega_D, omega_E));
    EXPECT_NEAR(V(0) / V(1), r, 1e-9 * std::abs(r));
  }
}
