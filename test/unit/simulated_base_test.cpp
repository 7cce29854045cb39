// SimulatedBase: wheel angles are the integral of W = ᵂT_V·V, encoders quantise them, the
// supply clips E, braking and coasting behave as the motor equations say.
#include "diff_drive_can/core/simulation/simulated_base.h"

#include <gtest/gtest.h>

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
