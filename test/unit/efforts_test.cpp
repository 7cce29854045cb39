// Efforts of the seed: F_V = ((ᵛT_W)ᵀ)⁻¹·τ against the printed f_L, τ_θ sums; F = ᑫT_V·F_V;
// τ = (ᵛT_W)ᵀ·(ᑫT_V)ᵀ·F; power conservation P_q = Fᵀq' = τᵀW = P_W.
#include "diff_drive_can/core/model/efforts.h"

#include <gtest/gtest.h>

#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::uniform;

TEST(Efforts, BodyEffortIsTheSeedsSumOfWheelForces) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const Eigen::Vector2d tau(uniform(-5, 5), uniform(-5, 5));
    const Eigen::Vector2d F_V = bodyEffortFromWheelTorque(g, tau);
    // Seed: f_L = τ_D/r_D + τ_E/r_E; τ_θ = τ_D·b/(2 r_D) − τ_E·b/(2 r_E).
    EXPECT_NEAR(F_V(0), tau(0) / g.r_D + tau(1) / g.r_E, 1e-10);
    EXPECT_NEAR(F_V(1), tau(0) * g.b / (2 * g.r_D) - tau(1) * g.b / (2 * g.r_E), 1e-10);
    // ((ᵛT_W)ᵀ)⁻¹ = (ᵂT_V)ᵀ.
    EXPECT_TRUE((T_WV(g).transpose() * tau).isApprox(F_V, 1e-12));
    EXPECT_TRUE(wheelTorqueFromBodyEffort(g, F_V).isApprox(tau, 1e-12));
  }
}

TEST(Efforts, ConfigurationEffortRoundTrip) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const double th = uniform(-M_PI, M_PI);
    const Eigen::Vector2d tau(uniform(-5, 5), uniform(-5, 5));
    const Eigen::Vector2d F_V = bodyEffortFromWheelTorque(g, tau);
    const Eigen::Vector3d F = configurationEffortFromBodyEffort(th, F_V);
    // Seed: f_x = f_L cosθ, f_y = f_L sinθ, τ_θ = τ_θ.
    EXPECT_NEAR(F(0), F_V(0) * std::cos(th), 1e-12);
    EXPECT_NEAR(F(1), F_V(0) * std::sin(th), 1e-12);
    EXPECT_NEAR(F(2), F_V(1), 1e-12);
    EXPECT_TRUE(wheelTorqueFromConfigurationEffort(g, th, F).isApprox(tau, 1e-10));
  }
}

TEST(Efforts, PowerIsConserved) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const double th = uniform(-M_PI, M_PI);
    const Eigen::Vector2d tau(uniform(-5, 5), uniform(-5, 5)),
        W(uniform(-30, 30), uniform(-30, 30));
    const Eigen::Vector3d F =
        configurationEffortFromBodyEffort(th, bodyEffortFromWheelTorque(g, tau));
    const Eigen::Vector3d q_dot = configurationRateFromWheel(g, th, W);
    const double P_q = F.dot(q_dot), P_W = tau.dot(W);
    EXPECT_NEAR(P_q, P_W, 1e-9 * (1 + std::abs(P_W)));
  }
}
