// The seed's dynamic model: M_V, B_V from the motor and Newton/Euler equations, τ_V ↔ E,
// M_q and B_q, the linear-in-parameters regressors Φ_V and Φ_q.
#include <gtest/gtest.h>

#include "diff_drive_can/core/model/dc_motor.h"
#include "diff_drive_can/core/model/efforts.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::randomRobot;
using diff_drive_can::test::uniform;

namespace {
constexpr double kRelTol = 1e-10;
Eigen::Vector2d randomV() { return {uniform(-2, 2), uniform(-4, 4)}; }
}  // namespace

TEST(DcMotor, GearRatioRefersMotorConstantsToTheWheel) {
  // N = 20, K = 0.02 N·m/A, J = 1e-5 kg·m², β = 1e-5, R = 2 Ω:
  // K_W = 0.4, J_W = 400·1e-5 = 4e-3, β_W = 4e-3, ρ = 0.5 S.
  MotorParameters m;
  m.gear_ratio = 20;
  m.torque_constant = 0.02;
  m.rotor_inertia = 1e-5;
  m.viscous_friction = 1e-5;
  m.resistance = 2;
  const WheelMotor w = wheelSideMotor(m);
  EXPECT_DOUBLE_EQ(w.K, 0.4);
  EXPECT_DOUBLE_EQ(w.J, 4e-3);
  EXPECT_DOUBLE_EQ(w.beta, 4e-3);
  EXPECT_DOUBLE_EQ(w.rho, 0.5);
}

TEST(DcMotor, ElectricalAndMechanicalEquationsCombineAsInTheSeed) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const WheelMotorMatrices m = wheelMotorMatrices(randomRobot());
    const Eigen::Vector2d E(uniform(-12, 12), uniform(-12, 12)),
        W(uniform(-30, 30), uniform(-30, 30)), W_dot(uniform(-50, 50), uniform(-50, 50));
    const Eigen::Vector2d i = motorCurrent(m, E, W);
    EXPECT_TRUE(motorVoltage(m, i, W).isApprox(E, kRelTol));
    // Seed: τ = −J_W·W' − (ρ·K_W² + β_W)·W + ρ·K_W·E.
    const Eigen::Vector2d tau_seed =
        -m.J_W * W_dot - (m.rho * m.K_W * m.K_W + m.beta_W) * W + m.rho * m.K_W * E;
    EXPECT_TRUE(motorLoadTorque(m, i, W, W_dot).isApprox(tau_seed, kRelTol));
  }
}

TEST(RobotDynamics, MotorsPlusNewtonEulerGiveTauV) {
  // Independent of M_V and B_V: pick V, V', take the E the model asks for, run the motor
  // equations wheel by wheel, map their load torques to F_V = (ᵂT_V)ᵀ·τ and check Newton/Euler
  // F_V = J_V·V' + β_V·V.
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const Eigen::Vector2d V = randomV(), V_dot = randomV();
    const Eigen::Vector2d E = voltageFromTauV(p, tauVFromMotion(p, V, V_dot));
    const WheelMotorMatrices m = wheelMotorMatrices(p);
    const Eigen::Vector2d W = wheelFromBody(p.geometry, V),
                          W_dot = wheelFromBody(p.geometry, V_dot);
    const Eigen::Vector2d tau = motorLoadTorque(m, motorCurrent(m, E, W), W, W_dot);
    const Eigen::Vector2d F_V = bodyEffortFromWheelTorque(p.geometry, tau);
    const Eigen::Vector2d newton_euler = J_V(p) * V_dot + beta_V(p) * V;
    EXPECT_TRUE(F_V.isApprox(newton_euler, 1e-8))
        << F_V.transpose() << " vs " << newton_euler.transpose();
  }
}

TEST(RobotDynamics, KineticEnergyOfM_VIsBodyPlusRotors) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const Eigen::Vector2d V = randomV();
    const Eigen::Vector2d W = wheelFromBody(p.geometry, V);
    const WheelMotorMatrices m = wheelMotorMatrices(p);
    // ½VᵀM_V V = ½ m v² + ½ J_θ ω² + ½ Σ J_W,i ω_i².
    const double T_expected =
        0.5 * p.mass * V(0) * V(0) + 0.5 * p.inertia * V(1) * V(1) + 0.5 * W.dot(m.J_W * W);
    EXPECT_NEAR(0.5 * V.dot(M_V(p) * V), T_expected, 1e-9 * T_expected);
  }
}

TEST(RobotDynamics, M_VAndB_VAreSymmetricPositiveDefinite) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    for (const Eigen::Matrix2d& A : {M_V(p), B_V(p)}) {
      EXPECT_NEAR((A - A.transpose()).norm(), 0.0, 1e-12 * A.norm());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(A);
      EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    }
  }
}

TEST(RobotDynamics, M_qAndB_qArePositiveSemidefiniteOfRankTwo) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const double th = uniform(-M_PI, M_PI);
    for (const Eigen::Matrix3d& A : {M_q(p, th), B_q(p, th)}) {
      EXPECT_NEAR((A - A.transpose()).norm(), 0.0, 1e-12 * A.norm());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
      const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
      EXPECT_NEAR(ev(0), 0.0, 1e-10 * ev(2));        // the lateral direction [−sinθ cosθ 0]
      EXPECT_GT(ev(1), 1e-9 * ev(2));
      Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
      lu.setThreshold(1e-10);
      EXPECT_EQ(lu.rank(), 2);
      const Eigen::Vector3d lateral(-std::sin(th), std::cos(th), 0);
      EXPECT_NEAR((A * lateral).norm(), 0.0, 1e-10 * A.norm());
    }
  }
}

TEST(RobotDynamics, VoltageRoundTripsThroughTauV) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const Eigen::Vector2d E(uniform(-24, 24), uniform(-24, 24));
    EXPECT_TRUE(voltageFromTauV(p, tauVFromVoltage(p, E)).isApprox(E, kRelTol));
  }
}

TEST(RobotDynamics, Phi_VTimesPIsTheModel) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const Eigen::Vector2d V = randomV(), V_dot = randomV();
    const Vector6d P = parameterVector(M_V(p), B_V(p));
    EXPECT_TRUE((Phi_V(V, V_dot) * P).isApprox(tauVFromMotion(p, V, V_dot), kRelTol));
    // Φ_q·P = ᑫT_V·τ_V = τ_q, and τ_q = M_q·q'' + B_q·q' with q' = ᑫT_V·V and, since
    // (ᑫT_V)ᵀ·(ᑫT_V)' = 0 projects away, q'' = ᑫT_V·V' + (ᑫT_V)'·V.
    const double th = uniform(-M_PI, M_PI);
    const Eigen::Vector3d tau_q = T_qV(th) * tauVFromMotion(p, V, V_dot);
    EXPECT_TRUE((Phi_q(th, V, V_dot) * P).isApprox(tau_q, kRelTol));
    const Eigen::Vector3d q_dot = T_qV(th) * V;
    const Eigen::Vector3d q_ddot = T_qV(th) * V_dot + dT_qV_dtheta(th) * V(1) * V;
    EXPECT_TRUE((M_q(p, th) * q_ddot + B_q(p, th) * q_dot).isApprox(tau_q, 1e-9));
  }
}

TEST(RobotDynamics, ParameterVectorOrderIsTheSeeds) {
  Eigen::Matrix2d M, B;
  M << 1, 2, 2, 3;
  B << 4, 5, 5, 6;
  const Vector6d P = parameterVector(M, B);  // [M11 M12 M22 B11 B12 B22]
  for (int i = 0; i < 6; ++i) EXPECT_EQ(P(i), i + 1);
}
