// WheelSpeedController: W_ref by hand, feed-forward against the seed's dynamics and state
// equation, closed loop on a perturbed model, saturation with anti-windup, reset, bad input.
#include "diff_drive_can/core/control/wheel_speed_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "diff_drive_can/core/control/speed_limiter.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/model/state_equation.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::kMachineTol;
using diff_drive_can::test::randomRobot;
using diff_drive_can::test::uniform;

namespace {

constexpr double kSettledTol = 0.005;  ///< closed loop within 0.5 % of V_ref
constexpr double kDt = 0.01;           ///< control period [s] (100 Hz)

/// The robot of config defaults: r = 0.05 m, b = 0.3 m, m = 5 kg, 2 Ω / 0.02 N·m/A / 20:1.
RobotParameters nominal() { return RobotParameters(); }

/// The same robot with 20 % more friction everywhere (body and gearboxes).
RobotParameters moreFriction(double factor = 1.2) {
  RobotParameters p = nominal();
  p.linear_friction *= factor;
  p.angular_friction *= factor;
  p.motor_right.viscous_friction *= factor;
  p.motor_left.viscous_friction *= factor;
  return p;
}

/// Closed-loop plant: the seed's state equation, E held over each period (RK4, 10 substeps);
/// the controller measures W = ᵂT_V·V at the start of each period.
struct Plant {
  StateModel model;
  DiffDriveGeometry geometry;
  StateVector x = StateVector::Zero();
  explicit Plant(const RobotParameters& p) : model(makeStateModel(p)), geometry(p.geometry) {}
  Eigen::Vector2d V() const { return x.head<2>(); }
  Eigen::Vector2d W() const { return wheelFromBody(geometry, V()); }
  void step(const Eigen::Vector2d& E, double dt) {
    for (int i = 0; i < 10; ++i) x = rk4Step(model, x, E, dt / 10.0);
  }
};

WheelSpeedControllerParameters gains(double kp = 0.5, double ki = 5.0) {
  WheelSpeedControllerParameters g;
  g.kp = kp;
  g.ki = ki;
  return g;
}

}  // namespace

TEST(WheelSpeedControllerParameters, ValidateNamesTheOffendingParameter) {
  EXPECT_TRUE(gains().validate().empty());
  WheelSpeedControllerParameters g = gains(-1.0, 5.0);
  auto e = g.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "wheel_speed_controller/kp = -1 must be >= 0");
  g = gains(0.5, std::numeric_limits<double>::quiet_NaN());
  e = g.validate("base/");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "base/ki = nan must be finite");
  g = gains();
  g.open_loop = true;
  g.feed_forward = false;
  e = g.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0],
            "wheel_speed_controller/feed_forward = false must be true with open_loop = true "
            "(neither feed-forward nor PI: E = 0)");
}

TEST(WheelSpeedController, WheelReferenceByHand) {
  // r = 0.05 m, b = 0.3 m, v = 0.5 m/s, ω = 1 rad/s:
  //   ω_D = (v + ω·b/2)/r = (0.5 + 0.15)/0.05 = 13 rad/s
  //   ω_E = (v − ω·b/2)/r = (0.5 − 0.15)/0.05 = 7 rad/s
  RobotParameters p = nominal();
  p.geometry = DiffDriveGeometry{0.05, 0.05, 0.3};
  WheelSpeedController ctl(p, gains());
  const Eigen::Vector2d V(0.5, 1.0);
  const auto out = ctl.update(V, Eigen::Vector2d::Zero(), Eigen::Vector2d(13.0, 7.0), kDt);
  EXPECT_NEAR(out.W_ref(0), 13.0, kMachineTol);
  EXPECT_NEAR(out.W_ref(1), 7.0, kMachineTol);
  EXPECT_NEAR(ctl.wheelReference(V)(0), 13.0, kMachineTol);
  EXPECT_NEAR(ctl.wheelReference(V)(1), 7.0, kMachineTol);
}

TEST(WheelSpeedController, FeedForwardIsTheSeedInverseDynamics) {
  // E_ff = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·(M_V·V'_ref + B_V·V_ref) = voltageFromTauV(tauVFromMotion(…)).
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    WheelSpeedController ctl(p, gains());
    const Eigen::Vector2d V(uniform(-2, 2), uniform(-3, 3)), V_dot(uniform(-2, 2), uniform(-5, 5));
    const Eigen::Vector2d expected = voltageFromTauV(p, tauVFromMotion(p, V, V_dot));
    EXPECT_TRUE(ctl.feedForward(V, V_dot).isApprox(expected, 1e-12));
  }
}

TEST(WheelSpeedController, ZeroErrorGivesTheFeedForwardWhichHoldsVRefAtSteadyState) {
  // With W_meas = W_ref and empty integrators, E = E_ff; and with V'_ref = 0 the seed's
  // steady state under E_ff, V = B_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W·E_ff, is V_ref itself.
  for (int k = 0; k < diff_drive_can::test::kRandomTrials; ++k) {
    const RobotParameters p = randomRobot();
    WheelSpeedController ctl(p, gains(uniform(0, 2), uniform(0, 20)));
    const Eigen::Vector2d V_ref(uniform(-2, 2), uniform(-3, 3));
    const Eigen::Vector2d W = wheelFromBody(p.geometry, V_ref);
    const auto out = ctl.update(V_ref, Eigen::Vector2d::Zero(), W, kDt);
    EXPECT_TRUE(steadyStateTwist(p, out.E_ff).isApprox(V_ref, 1e-10));
    EXPECT_LE(out.error.norm(), 1e-12 * W.norm());
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(out.saturated[i], std::abs(out.E_ff(i)) > p.supply_voltage);
      if (!out.saturated[i]) {
        EXPECT_NEAR(out.E(i), out.E_ff(i), 1e-12 * p.supply_voltage);
      }
    }
  }
  // And the state equation integrated from rest under E_ff settles on V_ref (8 s ≫ 0.12 s).
  const RobotParameters p = nominal();
  WheelSpeedController ctl(p, gains());
  const Eigen::Vector2d V_ref(0.5, 1.0);
  Plant plant(p);
  const Eigen::Vector2d E_ff = ctl.feedForward(V_ref, Eigen::Vector2d::Zero());
  for (int k = 0; k < 800; ++k) plant.step(E_ff, kDt);
  EXPECT_TRUE(plant.V().isApprox(V_ref, 1e-9));
}

TEST(WheelSpeedController, FeedForwardAloneTracksAnSCurveOnTheNominalModel) {
  // E_ff is the exact inverse dynamics of the model, so only the zero-order hold is left:
  // E(t_k) is held for dt while the needed voltage moves on, a lag of ≈ dt/2, i.e. a
  // velocity error ≈ a·dt/2 (≤ 2.5e-3 m/s at a_max = 0.5 m/s², 1.0e-2 rad/s at 2 rad/s²).
  // Bound: a_max·dt per axis.
  const RobotParameters p = nominal();
  WheelSpeedControllerParameters g = gains();
  g.open_loop = true;
  WheelSpeedController ctl(p, g);
  TwistLimiterParameters lp;
  lp.linear.has_acceleration_limits = lp.linear.has_jerk_limits = true;
  lp.linear.min_acceleration = -0.5;
  lp.linear.max_acceleration = 0.5;
  lp.linear.min_jerk = -2.0;
  lp.linear.max_jerk = 2.0;
  lp.angular = lp.linear;
  lp.angular.min_acceleration = -2.0;
  lp.angular.max_acceleration = 2.0;
  lp.angular.min_jerk = -8.0;
  lp.angular.max_jerk = 8.0;
  TwistLimiter limiter(lp);
  Plant plant(p);
  double worst_v = 0.0, worst_w = 0.0;
  for (int k = 0; k < 600; ++k) {
    const Eigen::Vector2d target = k < 300 ? Eigen::Vector2d(0.8, 1.5) : Eigen::Vector2d(0, 0);
    const Eigen::Vector2d V_ref = limiter.limit(target, kDt);
    const auto out = ctl.update(V_ref, limiter.acceleration(), plant.W(), kDt);
    ASSERT_FALSE(out.saturated[0] || out.saturated[1]);
    plant.step(out.E, kDt);
    worst_v = std::max(worst_v, std::abs(plant.V()(0) - V_ref(0)));
    worst_w = std::max(worst_w, std::abs(plant.V()(1) - V_ref(1)));
  }
  EXPECT_LT(worst_v, 0.5 * kDt);
  EXPECT_LT(worst_w, 2.0 * kDt);
  EXPECT_EQ(ctl.integrator(), Eigen::Vector2d::Zero());
}

TEST(WheelSpeedController, ClosedLoopOnAPerturbedModelConvergesToVRef) {
  // Controller built from the nominal model, plant with 20 % more friction. Feed-forward
  // alone misses V_ref by ~1 % (B_V grows by ~1.1 % for v, mostly back-EMF damping); the PI
  // integrators remove that: within 0.5 % after 5 s.
  const RobotParameters p_nominal = nominal(), p_plant = moreFriction(1.2);
  const Eigen::Vector2d V_ref(0.5, 1.0);
  TwistLimiterParameters lp;
  lp.linear.has_acceleration_limits = lp.angular.has_acceleration_limits = true;
  lp.linear.min_acceleration = -1.0;
  lp.linear.max_acceleration = 1.0;
  lp.angular.min_acceleration = -3.0;
  lp.angular.max_acceleration = 3.0;
  for (bool open_loop : {true, false}) {
    WheelSpeedControllerParameters g = gains();
    g.open_loop = open_loop;
    WheelSpeedController ctl(p_nominal, g);
    TwistLimiter limiter(lp);
    Plant plant(p_plant);
    for (int k = 0; k < 500; ++k) {
      const Eigen::Vector2d V = limiter.limit(V_ref, kDt);
      const auto out = ctl.update(V, limiter.acceleration(), plant.W(), kDt);
      plant.step(out.E, kDt);
    }
    const Eigen::Vector2d rel = (plant.V() - V_ref).cwiseQuotient(V_ref).cwiseAbs();
    if (open_loop) {
      EXPECT_GT(rel.maxCoeff(), kSettledTol);  // the test needs the PI
    } else {
      EXPECT_LT(rel(0), kSettledTol);
      EXPECT_LT(rel(1), kSettledTol);
    }
  }
}

TEST(WheelSpeedController, SaturatedRunKeepsTheIntegratorBoundedAndRecovers) {
  // Plant pushing a heavy load (β_L = 10 N·s/m instead of 0.5): at 12 V it reaches only
  // v = 12·8/(10 + 67.2) ≈ 1.24 m/s (τ_v = 4·(e_D + e_E), B_11 = β_L + 2(ρK_W² + β_W)/r²).
  // V_ref = ±1.3 m/s (ramped at 1 m/s²) needs E_ff ≈ 11.0 V on the nominal model, so the PI
  // drives the wheels into saturation and for 100 s the error stays ≈ 1.2 rad/s per wheel.
  // A plain integrator would reach k_i·e·t ≈ 600 V; with conditional integration it stops
  // moving once E_ff + k_p·e + I exceeds 12 V (at ≈ 1.2 V, reached during the ramp, < 2 V):
  // whenever a wheel is saturated in its error's direction its integrator is unchanged.
  // When the reference ramps back down to 0.5 m/s the wheels follow as soon as it passes
  // below the plant's speed (a wound-up integrator would hold them at 12 V for minutes):
  // tracking error < 0.02 m/s from then on, no undershoot below 0.5 m/s by more than 0.5 %,
  // settled within 0.5 % at the end.
  const RobotParameters p_nominal = nominal();
  RobotParameters p_plant = nominal();
  p_plant.linear_friction = 10.0;
  TwistLimiterParameters lp;
  lp.linear.has_acceleration_limits = true;
  lp.linear.min_acceleration = -1.0;
  lp.linear.max_acceleration = 1.0;
  for (double sign : {1.0, -1.0}) {
    WheelSpeedController ctl(p_nominal, gains());
    TwistLimiter limiter(lp);
    Plant plant(p_plant);
    const Eigen::Vector2d V_high(1.3 * sign, 0.0), V_low(0.5 * sign, 0.0);
    Eigen::Vector2d I_at_10s = Eigen::Vector2d::Zero(), I_prev = Eigen::Vector2d::Zero();
    double I_max = 0.0;
    for (int k = 0; k < 10000; ++k) {
      const Eigen::Vector2d V = limiter.limit(V_high, kDt);
      const auto out = ctl.update(V, limiter.acceleration(), plant.W(), kDt);
      ASSERT_LE(out.E.cwiseAbs().maxCoeff(), p_nominal.supply_voltage);
      for (int i = 0; i < 2; ++i) {
        // Saturated in the error's direction ⇒ the integrator did not move this period.
        if (out.saturated[i] && out.E(i) * out.error(i) > 0.0) {
          ASSERT_EQ(out.integrator(i), I_prev(i)) << "k = " << k;
        }
      }
      I_max = std::max(I_max, out.integrator.cwiseAbs().maxCoeff());
      I_prev = out.integrator;
      if (k == 1000) I_at_10s = out.integrator;
      plant.step(out.E, kDt);
    }
    EXPECT_LT(I_max, 2.0);
    EXPECT_TRUE(ctl.integrator().isApprox(I_at_10s, 1e-6));
    EXPECT_NEAR(std::abs(plant.V()(0)), 12.0 * 8.0 / 77.2, 0.01);
    bool following = false;
    for (int k = 0; k < 300; ++k) {
      const Eigen::Vector2d V = limiter.limit(V_low, kDt);
      const auto out = ctl.update(V, limiter.acceleration(), plant.W(), kDt);
      plant.step(out.E, kDt);
      const double v = std::abs(plant.V()(0)), v_ref = std::abs(limiter.velocity()(0));
      if (v_ref < 1.2) following = true;
      if (following) {
        ASSERT_LT(std::abs(v - v_ref), 0.02) << "t = " << k * kDt;
      }
      ASSERT_GT(v, 0.5 * (1.0 - kSettledTol));
    }
    EXPECT_NEAR(std::abs(plant.V()(0)), 0.5, kSettledTol * 0.5);
  }
}

TEST(WheelSpeedController, ResetZeroesEveryIntegrator) {
  // A persistent 0.5 rad/s error on both wheels (W_ref = (13, 7) rad/s, unsaturated).
  WheelSpeedController ctl(nominal(), gains());
  for (int k = 0; k < 50; ++k) {
    ctl.update(Eigen::Vector2d(0.5, 1.0), Eigen::Vector2d::Zero(), Eigen::Vector2d(12.5, 6.5), kDt);
  }
  ASSERT_GT(ctl.integrator().cwiseAbs().minCoeff(), 0.0);
  ctl.reset();
  EXPECT_EQ(ctl.integrator(), Eigen::Vector2d::Zero());
  const Eigen::Vector2d V(0.3, -0.5);
  const auto out = ctl.update(V, Eigen::Vector2d::Zero(), ctl.wheelReference(V), kDt);
  EXPECT_TRUE(out.E.isApprox(out.E_ff, 1e-12));
}

TEST(WheelSpeedController, OpenLoopIsFeedForwardOnly) {
  WheelSpeedControllerParameters g = gains();
  g.open_loop = true;
  WheelSpeedController ctl(nominal(), g);
  const Eigen::Vector2d V(0.4, 0.2), V_dot(0.5, 0.0);
  const auto out = ctl.update(V, V_dot, Eigen::Vector2d(0.0, 0.0), kDt);
  EXPECT_TRUE(out.E.isApprox(ctl.feedForward(V, V_dot), 1e-12));
  EXPECT_EQ(out.integrator, Eigen::Vector2d::Zero());
  EXPECT_TRUE(out.error.isApprox(ctl.wheelReference(V)));  // still reported
}

TEST(WheelSpeedController, WithoutFeedForwardIsThePIAlone) {
  // V = (0.4, 0.2), V' = (0.5, 0), W_meas = 0: e = W_ref = ᵂT_V·V; after one period of 0.01 s
  // E = k_p·e + k_i·e·dt = (0.5 + 5·0.01)·e = 0.55·e, E_ff reported as 0.
  WheelSpeedControllerParameters g = gains();
  g.feed_forward = false;
  WheelSpeedController ctl(nominal(), g);
  const Eigen::Vector2d V(0.4, 0.2), V_dot(0.5, 0.0);
  const auto out = ctl.update(V, V_dot, Eigen::Vector2d::Zero(), kDt);
  const Eigen::Vector2d e = ctl.wheelReference(V);
  EXPECT_EQ(out.E_ff, Eigen::Vector2d::Zero());
  EXPECT_TRUE(out.E.isApprox(0.55 * e, 1e-12));
  EXPECT_TRUE(out.integrator.isApprox(0.05 * e, 1e-12));
}

TEST(WheelSpeedController, InvalidInputsAreContained) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  WheelSpeedController ctl(nominal(), gains());
  const Eigen::Vector2d V(0.4, 0.2), zero = Eigen::Vector2d::Zero();
  // One NaN wheel: that wheel runs feed-forward with a held integrator, the other its PI.
  auto out = ctl.update(V, zero, Eigen::Vector2d(nan, 0.0), kDt);
  EXPECT_EQ(out.status, WheelSpeedControllerStatus::invalid_feedback);
  EXPECT_FALSE(out.feedback_valid[0]);
  EXPECT_TRUE(out.feedback_valid[1]);
  EXPECT_NEAR(out.E(0), out.E_ff(0), 1e-12);
  EXPECT_EQ(out.integrator(0), 0.0);
  EXPECT_GT(out.integrator(1), 0.0);
  EXPECT_TRUE(std::isfinite(out.E(1)));
  // NaN reference: E = 0, integrators held.
  const Eigen::Vector2d I = ctl.integrator();
  out = ctl.update(Eigen::Vector2d(nan, 0.0), zero, zero, kDt);
  EXPECT_EQ(out.status, WheelSpeedControllerStatus::invalid_reference);
  EXPECT_EQ(out.E, zero);
  EXPECT_EQ(ctl.integrator(), I);
  // Bad period: the command is computed, the integrators do not move.
  out = ctl.update(V, zero, zero, 0.0);
  EXPECT_EQ(out.status, WheelSpeedControllerStatus::invalid_period);
  EXPECT_EQ(ctl.integrator(), I);
  EXPECT_TRUE(out.E.allFinite());
}
