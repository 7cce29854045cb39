// The seed's 5th-order state equation and its RK4 step: steady state under constant E, the
// state derivative against τ_V = M_V·V' + B_V·V, and the exact circular arc under constant V.
#include "diff_drive_can/core/model/state_equation.h"

#include <gtest/gtest.h>

#include "diff_drive_can/core/model/robot_dynamics.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::randomRobot;
using diff_drive_can::test::uniform;

TEST(StateEquation, DerivativeSatisfiesTheDynamicModel) {
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    const StateModel model = makeStateModel(p);
    StateVector x;
    x << uniform(-2, 2), uniform(-3, 3), uniform(-5, 5), uniform(-5, 5), uniform(-4, 4);
    const Eigen::Vector2d E(uniform(-12, 12), uniform(-12, 12));
    const StateVector x_dot = stateDerivative(model, x, E);
    const Eigen::Vector2d V = x.head<2>(), V_dot = x_dot.head<2>();
    // τ_V(E) = M_V·V' + B_V·V and q' = ᑫT_V·V.
    EXPECT_TRUE(tauVFromMotion(p, V, V_dot).isApprox(tauVFromVoltage(p, E), 1e-9));
    EXPECT_TRUE(x_dot.tail<3>().isApprox(T_qV(x(4)) * V, 1e-12));
  }
}

TEST(StateEquation, SteadyStateUnderConstantVoltageIsAnalytic) {
  for (int k = 0; k < 20; ++k) {
    const RobotParameters p = randomRobot();
    const StateModel model = makeStateModel(p);
    const Eigen::Vector2d E(uniform(-12, 12), uniform(-12, 12));
    // −A_VV = M_V⁻¹·B_V has real positive eigenvalues λ (both SPD). Integrate 20 slowest time
    // constants (e^−20 ≈ 2e−9) with a step of half the fastest one (RK4 is stable to 2.78/λ).
    const Eigen::Vector2d lambda = (-model.A_VV).eigenvalues().real();
    const double dt = 0.5 / lambda.maxCoeff(), t_end = 20.0 / lambda.minCoeff();
    StateVector x = StateVector::Zero();
    for (double t = 0; t < t_end; t += dt) x = rk4Step(model, x, E, dt);
    // V_ss = B_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W·E.
    const Eigen::Vector2d V_ss = B_V(p).inverse() * T_WV(p.geometry).transpose() *
                                 wheelMotorMatrices(p).rho * wheelMotorMatrices(p).K_W * E;
    EXPECT_TRUE(x.head<2>().isApprox(V_ss, 1e-6))
        << x.head<2>().transpose() << " vs " << V_ss.transpose();
    EXPECT_TRUE(steadyStateTwist(p, E).isApprox(V_ss, 1e-10));
  }
}

TEST(StateEquation, Rk4UnderConstantTwistEndsOnTheExactArc) {
  // With the dynamics switched off (A_VV = 0, B_VE = 0) V stays constant and q' = ᑫT_V·V
  // traces a circle of radius R = v/ω: x(t) = x0 + R(sin(θ0+ωt) − sinθ0),
  // y(t) = y0 − R(cos(θ0+ωt) − cosθ0), θ(t) = θ0 + ωt.
  const StateModel kinematic_only{Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()};
  constexpr double kArcTol = 1e-9;  // [m]
  for (int k = 0; k < 20; ++k) {
    const double v = uniform(-1.5, 1.5), w = uniform(0.2, 2.0) * (k % 2 ? 1 : -1);
    const double x0 = uniform(-3, 3), y0 = uniform(-3, 3), th0 = uniform(-M_PI, M_PI);
    StateVector x;
    x << v, w, x0, y0, th0;
    const double dt = 0.002;
    const int steps = 5000;  // 10 s
    for (int i = 0; i < steps; ++i) x = rk4Step(kinematic_only, x, Eigen::Vector2d::Zero(), dt);
    const double t = steps * dt, R = v / w;
    EXPECT_NEAR(x(2), x0 + R * (std::sin(th0 + w * t) - std::sin(th0)), kArcTol);
    EXPECT_NEAR(x(3), y0 - R * (std::cos(th0 + w * t) - std::cos(th0)), kArcTol);
    EXPECT_NEAR(x(4), th0 + w * t, kArcTol);
  }
}
