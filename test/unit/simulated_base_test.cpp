// SimulatedBase: wheel angles are the integral of W = ᵂT_V·V, encoders quantise them, the
// supply clips E, braking and coasting behave as the motor equations say, an external force
// enters as M_V⁻¹·F_ext and a wall stops the body.
#include "diff_drive_can/core/simulation/simulated_base.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"

using namespace diff_drive_can;

namespace {
constexpr double kCountsPerRev = 2048;  // motor side; 20:1 gear → 40960 per wheel revolution
const std::array<BridgeMode, 2> kDrive{{BridgeMode::drive, BridgeMode::drive}};
}  // namespace

TEST(SimulatedBase, ReachesTheAnalyticSteadyStateAndWheelAnglesFollowW) {
  RobotParameters p;
  SimulatedBase sim(p, kCountsPerRev);
  const Eigen::Vector2d E(7.0, 5.0);
  Eigen::Vector2d phi_integral = Eigen::Vector2d::Zero();
  const double dt = 1e-3;
  for (int k = 0; k < 3000; ++k) {  // 3 s ≫ the 0.12 s time constant of the default robot
    const Eigen::Vector2d W0 = sim.wheelSpeeds();
    sim.step(kDrive, E, dt);
    phi_integral += 0.5 * dt * (W0 + sim.wheelSpeeds());  // trapezoid of W
  }
  EXPECT_TRUE(sim.twist().isApprox(steadyStateTwist(p, E), 1e-9));
  EXPECT_TRUE(sim.wheelAngles().isApprox(phi_integral, 1e-6));
  // Ticks = floor(φ · 40960 / 2π).
  const auto ticks = sim.encoderTicks();
  for (int i = 0; i < 2; ++i) {
    const double expected = std::floor(sim.wheelAngles()(i) * 40960 / (2 * M_PI));
    EXPECT_EQ(ticks[i], static_cast<int32_t>(expected));
  }
}

TEST(SimulatedBase, SupplyClipsAndIsReported) {
  RobotParameters p;
  p.supply_voltage = 12.0;
  SimulatedBase sim(p, kCountsPerRev);
  sim.step(kDrive, Eigen::Vector2d(20.0, -3.0), 1e-3);
  EXPECT_DOUBLE_EQ(sim.appliedVoltage()(0), 12.0);
  EXPECT_DOUBLE_EQ(sim.appliedVoltage()(1), -3.0);
  EXPECT_TRUE(sim.saturated()[0]);
  EXPECT_FALSE(sim.saturated()[1]);
}

TEST(SimulatedBase, BrakingStopsFasterThanCoasting) {
  // Brake: E = 0 leaves the electrical damping ρK_W² in B_V; coast: i = 0 removes it, so only
  // β_V and β_W decelerate the robot and it rolls much farther.
  RobotParameters p;
  auto distance_after_stop = [&](BridgeMode mode) {
    SimulatedBase sim(p, kCountsPerRev);
    for (int k = 0; k < 2000; ++k) sim.step(kDrive, Eigen::Vector2d(6, 6), 1e-3);
    const double x0 = sim.state()(2);
    for (int k = 0; k < 2000; ++k) sim.step({{mode, mode}}, Eigen::Vector2d(6, 6), 1e-3);
    // Coasting holds E = K_W·ω of the step's start (zero-order hold), so i ≈ 0 to within the
    // speed change of one 1 ms step: well under a mA, against ≈ 1 A while driving.
    if (mode == BridgeMode::coast) {
      EXPECT_NEAR(sim.currents()(0), 0.0, 1e-3);
    }
    return sim.state()(2) - x0;
  };
  const double braking = distance_after_stop(BridgeMode::brake);
  const double coasting = distance_after_stop(BridgeMode::coast);
  // Braking from v0 decays with τ = M11/B11 = 8.2/67.7 s: distance v0·τ ≈ 0.709·0.121 = 0.086 m.
  EXPECT_NEAR(braking, 0.709 * 8.2 / 67.7, 0.005);
  EXPECT_GT(coasting, 5 * braking);
}

TEST(SimulatedBase, EncoderWrapsLikeAnInt32Counter) {
  RobotParameters p;
  // 1e9 counts per motor revolution: 3.2e9 ticks/rad at the wheel, 2^32 passes within 0.1 s.
  SimulatedBase sim(p, 1e9);
  int32_t previous = sim.encoderTicks()[0];
  bool wrapped = false;
  for (int k = 0; k < 20000 && !wrapped; ++k) {
    sim.step(kDrive, Eigen::Vector2d(12, 12), 1e-3);
    const int32_t now = sim.encoderTicks()[0];
    wrapped = now < previous && sim.wheelSpeeds()(0) > 0;
    previous = now;
  }
  EXPECT_TRUE(wrapped) << "the tick counter must wrap modulo 2^32 instead of saturating";
}

TEST(SimulatedBase, ExternalPushAcceleratesAsTheInverseMassMatrixPredicts) {
  // M_V·V' + B_V·V = τ_V + F_ext with E = 0 (drive at 0 V: a shorted armature, τ_V = 0). The
  // default robot's M_V = diag(8.2, 0.172) and B_V = diag(67.7, 1.562) are diagonal, so each axis
  // is a first-order lag: V(t) = B⁻¹·F·(1 − e^(−t·B/M)), with V'(0) = M⁻¹·F.
  // F = [20 N, 0.5 N·m]: V'(0) = [20/8.2, 0.5/0.172] = [2.439 m/s², 2.907 rad/s²];
  // V(0.05 s) = [20/67.7·(1 − e^(−0.05·8.256)), 0.5/1.562·(1 − e^(−0.05·9.081))]
  //           = [0.0999 m/s, 0.1166 rad/s].
  RobotParameters p;
  SimulatedBase sim(p, kCountsPerRev);
  const Eigen::Vector2d F(20.0, 0.5);
  sim.setExternalForce(F);
  EXPECT_TRUE(sim.totalExternalForce().isApprox(F));
  const double dt = 1e-3;
  const Eigen::Matrix2d M = M_V(p), B = B_V(p);
  sim.step(kDrive, Eigen::Vector2d::Zero(), dt);
  const Eigen::Vector2d initial_acceleration = sim.twist() / dt;
  const Eigen::Vector2d predicted = M.inverse() * F;
  // Over one step the damping takes away a fraction ≈ dt·B/(2M) ≈ 0.5 % of the mean acceleration.
  constexpr double kOneStepDampingTolerance = 0.006;
  EXPECT_NEAR(initial_acceleration(0), predicted(0), kOneStepDampingTolerance * predicted(0));
  EXPECT_NEAR(initial_acceleration(1), predicted(1), kOneStepDampingTolerance * predicted(1));
  for (int k = 1; k < 50; ++k) sim.step(kDrive, Eigen::Vector2d::Zero(), dt);
  for (int i = 0; i < 2; ++i) {
    const double expected = F(i) / B(i, i) * (1.0 - std::exp(-0.05 * B(i, i) / M(i, i)));
    EXPECT_NEAR(sim.twist()(i), expected, 1e-9) << "axis " << i;  // RK4: O(dt⁴)
  }
  // Released, the robot decays back to rest like any other motion.
  sim.setExternalForce(Eigen::Vector2d::Zero());
  for (int k = 0; k < 2000; ++k) sim.step(kDrive, Eigen::Vector2d::Zero(), dt);
  EXPECT_LT(sim.twist().norm(), 1e-6);
}

TEST(SimulatedBase, WallStopsTheBodyAtItsPositionAndOnlyPushes) {
  // Drive at 6 V (steady 0.709 m/s) into a wall at x = 0.2 m. At rest against it the wall holds
  // the whole motor effort τ_V = [48 N, 0]: penetration 48/5e4 = 0.96 mm with the default
  // stiffness.
  RobotParameters p;
  SimulatedBase sim(p, kCountsPerRev);
  constexpr double kWallX = 0.2;  // [m]
  SimulatedWall wall;
  wall.x = kWallX;
  sim.setWall(wall);
  const double dt = 1e-3;
  double max_x = 0.0;
  bool pushed_before_contact = false;
  for (int k = 0; k < 2000; ++k) {
    sim.step(kDrive, Eigen::Vector2d(6, 6), dt);
    max_x = std::max(max_x, sim.state()(2));
    if (sim.state()(2) < kWallX && sim.wallForce().norm() > 0) pushed_before_contact = true;
  }
  EXPECT_FALSE(pushed_before_contact);
  constexpr double kFewMillimetres = 5e-3;  // [m]
  EXPECT_NEAR(sim.state()(2), kWallX + 48.0 / wall.stiffness, 1e-4);
  EXPECT_LT(max_x - kWallX, kFewMillimetres);  // the overshoot of the impact at 0.7 m/s
  EXPECT_NEAR(sim.twist()(0), 0.0, 1e-6);
  EXPECT_NEAR(sim.wallForce()(0), -48.0, 0.01);
  EXPECT_DOUBLE_EQ(sim.wallForce()(1), 0.0);
  std::printf("wall at %.3f m, hit at 0.709 m/s: max penetration %.2f mm, at rest %.3f mm\n",
              kWallX, 1e3 * (max_x - kWallX), 1e3 * (sim.state()(2) - kWallX));
  // Backing away: the wall never pulls, so once out of contact its force is zero.
  for (int k = 0; k < 500; ++k) sim.step(kDrive, Eigen::Vector2d(-6, -6), dt);
  EXPECT_LT(sim.state()(2), kWallX);
  EXPECT_EQ(sim.wallForce().norm(), 0.0);
}
