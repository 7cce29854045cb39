// UMBmark (umbmark.h, umbmark_sequence.h, doc/calibration.md): the square's goals, the signs of the
// exact model against the first-order formulas, the calibration's round trip on the model, the
// input checks, and the calibration of a base in the closed-loop simulator: the truth's r_D
// +0.8 %, r_E −0.4 %, b +3 % against the configured model, the square driven through the base
// control loop by the configured odometry, the end errors the odometry's against the true pose.
#include "diff_drive_can/core/odometry/umbmark.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "diff_drive_can/core/control/umbmark_sequence.h"
#include "diff_drive_can/core/odometry/odometry.h"
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"

using namespace diff_drive_can;

namespace {

constexpr double kMachineTol = 1e-12;    ///< identities that hold to rounding [m, rad]
constexpr double kFrameTol = 1e-9;       ///< poses through two frames over 4 squares [m]
constexpr double kRoundTripTol = 1e-9;   ///< E_d, E_b recovered from the exact model [1]
constexpr double kFirstOrderRel = 0.03;  ///< first order against the exact model, small errors
constexpr double kEdTol = 5e-4;          ///< 0.05 %: E_d recovered from the simulated runs
constexpr double kEbTol = 3e-3;          ///< 0.3 %: E_b recovered against b_true/b_model
constexpr double kEbSeenTol = 5e-4;  ///< 0.05 %: against (b/r̄)_true/(b/r̄)_model, what UMBmark sees
constexpr double kMinReduction = 10.0;  ///< E_max,syst before / after the correction
constexpr double kSideLength = 4.0;     ///< L [m]
constexpr double kMaxRunTime = 400.0;   ///< both squares take ~130 s [s]
constexpr double kStartupTime = 0.5;    ///< zero command while the loop comes online [s]

DiffDriveGeometry withErrors(DiffDriveGeometry g, double right, double left, double separation) {
  g.r_D *= 1.0 + right;
  g.r_E *= 1.0 + left;
  g.b *= 1.0 + separation;
  return g;
}

}  // namespace

TEST(UmbmarkSquare, CornersAndHeadingsOfBothDirections) {
  // ccw: (L,0) → π/2 → (L,L) → π → (0,L) → −π/2 → (0,0) → 0; cw mirrors y and the headings.
  const double L = 2.0;
  const auto ccw = umbmarkSquare(L, SquareDirection::counter_clockwise);
  const auto cw = umbmarkSquare(L, SquareDirection::clockwise);
  const Eigen::Vector3d ccw_goals[8] = {
      Eigen::Vector3d(L, 0, 0),       Eigen::Vector3d(L, 0, M_PI_2), Eigen::Vector3d(L, L, M_PI_2),
      Eigen::Vector3d(L, L, M_PI),    Eigen::Vector3d(0, L, M_PI),   Eigen::Vector3d(0, L, -M_PI_2),
      Eigen::Vector3d(0, 0, -M_PI_2), Eigen::Vector3d(0, 0, 0)};
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(ccw[k].kind, k % 2 ? SquareSegment::Kind::turn : SquareSegment::Kind::straight);
    EXPECT_EQ(ccw[k].distance, k % 2 ? 0.0 : L);
    EXPECT_EQ(ccw[k].angle, k % 2 ? M_PI_2 : 0.0);
    EXPECT_EQ(cw[k].angle, k % 2 ? -M_PI_2 : 0.0);
    EXPECT_NEAR((ccw[k].goal - ccw_goals[k]).norm(), 0.0, kMachineTol) << k;
    // cw = ccw mirrored in y (θ → −θ; ±π are the same heading).
    EXPECT_EQ(cw[k].goal.x(), ccw[k].goal.x()) << k;
    EXPECT_EQ(cw[k].goal.y(), -ccw[k].goal.y()) << k;
    EXPECT_NEAR(std::abs(std::remainder(cw[k].goal.z() + ccw[k].goal.z(), 2 * M_PI)), 0.0,
                kMachineTol)
        << k;
  }
}

TEST(UmbmarkModel, WithoutErrorsTheSquareCloses) {
  const DiffDriveGeometry g;
  for (const SquareDirection d : {SquareDirection::clockwise, SquareDirection::counter_clockwise}) {
    EXPECT_LT(squareEndError(g, g, kSideLength, d).norm(), kMachineTol);
  }
}

TEST(UmbmarkModel, SignsMatchTheFirstOrderDerivation) {
  // doc/calibration.md: with a type-A error α (each 90° turn is 90° − α) and a type-B error β
  // (each leg turns by β to the left), x_ccw = −y_ccw = 2L(β − α), x_cw = y_cw = −2L(β + α).
  // Right wheel larger (E_d > 1) bends a leg to the left: β = L·(r_D − r_E)/(b·r̄) > 0.
  // A wider real base (E_b > 1) under-turns: α = 90°·(1 − 1/E_b) > 0. At E_d − 1 = 5e-4,
  // E_b − 1 = 1e-3, b = 0.3 m: β = 6.7e-3 rad, α = 1.6e-3 rad; the second order is of relative
  // size 3(β + α) = 2.5 %.
  const DiffDriveGeometry odometry;
  const double r = odometry.r_D, e_d = 5e-4, e_b = 1e-3;
  DiffDriveGeometry truth = odometry;
  truth.r_D = r * 2.0 * (1.0 + e_d) / (2.0 + e_d);  // mean radius kept
  truth.r_E = r * 2.0 / (2.0 + e_d);
  truth.b = odometry.b * (1.0 + e_b);
  const double L = kSideLength;
  const double beta = L * (truth.r_D - truth.r_E) / (truth.b * r);
  const double alpha = M_PI_2 * (1.0 - 1.0 / (1.0 + e_b));
  ASSERT_GT(beta, 0.0);
  ASSERT_GT(alpha, 0.0);
  const Eigen::Vector3d ccw =
      squareEndError(odometry, truth, L, SquareDirection::counter_clockwise);
  const Eigen::Vector3d cw = squareEndError(odometry, truth, L, SquareDirection::clockwise);
  const double a = 2 * L * (beta - alpha), c = -2 * L * (beta + alpha);
  EXPECT_NEAR(ccw.x(), a, kFirstOrderRel * std::abs(a));
  EXPECT_NEAR(ccw.y(), -a, kFirstOrderRel * std::abs(a));
  EXPECT_NEAR(cw.x(), c, kFirstOrderRel * std::abs(c));
  EXPECT_NEAR(cw.y(), c, kFirstOrderRel * std::abs(c));
  // The end heading: four legs of β and four turns of ∓α.
  EXPECT_NEAR(ccw.z(), 4 * (beta - alpha), kMachineTol);
  EXPECT_NEAR(cw.z(), 4 * (beta + alpha), kMachineTol);
}

TEST(UmbmarkCalibration, RecoversTheExactModelsErrorsAndItsCorrectionClosesTheSquare) {
  // The exact model's end errors in, E_d, E_b out (to the fit's convergence); the first-order
  // formulas on the same numbers are off by several % of E_d − 1 at these error sizes.
  UmbmarkParameters p;
  p.side_length = kSideLength;
  p.right_wheel_radius_multiplier = 1.01;  // some calibration was in use already
  p.wheel_separation_multiplier = 0.98;
  const double r_mean = 0.5 * (p.geometry.r_D + p.geometry.r_E);
  for (const double E_d : {0.99, 1.0, 1.004, 1.012}) {
    for (const double E_b : {0.97, 1.0, 1.03}) {
      DiffDriveGeometry truth;
      truth.r_D = 2.0 * r_mean * E_d / (E_d + 1.0);
      truth.r_E = 2.0 * r_mean / (E_d + 1.0);
      truth.b = E_b * p.geometry.b;
      UmbmarkRuns runs;
      runs.clockwise = {
          squareEndError(p.geometry, truth, p.side_length, SquareDirection::clockwise).head<2>()};
      runs.counter_clockwise = {
          squareEndError(p.geometry, truth, p.side_length, SquareDirection::counter_clockwise)
              .head<2>()};
      ASSERT_TRUE(runs.validate(p.side_length).empty());
      const UmbmarkCalibration cal = calibrateUmbmark(p, runs);
      ASSERT_TRUE(cal.converged) << E_d << " " << E_b;
      EXPECT_NEAR(cal.E_d, E_d, kRoundTripTol);
      EXPECT_NEAR(cal.E_b, E_b, kRoundTripTol);
      EXPECT_LT(cal.error_after, kRoundTripTol);
      EXPECT_NEAR(cal.right_wheel_radius_multiplier, 1.01 * truth.r_D / p.geometry.r_D,
                  kRoundTripTol);
      EXPECT_NEAR(cal.left_wheel_radius_multiplier, truth.r_E / p.geometry.r_E, kRoundTripTol);
      EXPECT_NEAR(cal.wheel_separation_multiplier, 0.98 * E_b, kRoundTripTol);
      // The corrected geometry keeps the mean radius and closes the square in the model.
      EXPECT_NEAR(cal.geometry.r_D + cal.geometry.r_E, 2.0 * r_mean, kMachineTol);
      for (const SquareDirection d :
           {SquareDirection::clockwise, SquareDirection::counter_clockwise}) {
        EXPECT_LT(squareEndError(cal.geometry, truth, p.side_length, d).norm(), kRoundTripTol);
      }
    }
  }
}

TEST(UmbmarkCalibration, InputChecksNameEachInvalidInput) {
  UmbmarkParameters p;
  EXPECT_TRUE(p.validate().empty());
  p.side_length = 0.0;
  p.wheel_separation_multiplier = -1.0;
  auto e = p.validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0], "umbmark/side_length = 0 must be > 0");
  EXPECT_EQ(e[1], "umbmark/wheel_separation_multiplier = -1 must be > 0");

  UmbmarkRuns runs;
  runs.counter_clockwise = {Eigen::Vector2d(0.1, -0.1), Eigen::Vector2d(NAN, 20.0)};
  e = runs.validate(4.0);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0], "clockwise = (none) must be at least one run");
  EXPECT_EQ(e[1], "counter_clockwise[1]/x = nan must be finite");
  EXPECT_EQ(e[2], "counter_clockwise[1]/y = 20 must be within the perimeter 4L = 16 m");
}

TEST(SquareDriver, ParametersNameEachInvalidOne) {
  SquareDriverParameters p;
  EXPECT_TRUE(p.validate().empty());
  p.linear_speed = 0.0;
  p.cross_track_gain = -1.0;
  p.heading_tolerance = NAN;
  const auto e = p.validate("calibrate_odometry/");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0], "calibrate_odometry/linear_speed = 0 must be > 0");
  EXPECT_EQ(e[1], "calibrate_odometry/cross_track_gain = -1 must be >= 0");
  EXPECT_EQ(e[2], "calibrate_odometry/heading_tolerance = nan must be finite");
}

TEST(UmbmarkSequence, ErrorsAreInEachRunsStartFramesAndTheRunsAlternateDirections) {
  // A kinematic robot without errors (the odometry integrates cmd_vel exactly) whose true frame
  // is the odometry's rotated by 90° and shifted: each run's error, both displacements in their
  // own start frames, is 0. Two runs clockwise, then two counter-clockwise.
  UmbmarkSequence seq(2.0, 2);
  const Eigen::Vector3d offset(5.0, -3.0, M_PI_2);  // the odometry's origin in the true frame
  auto toTrue = [&](const Eigen::Vector3d& p) {
    const double c = std::cos(offset.z()), s = std::sin(offset.z());
    return Eigen::Vector3d(offset.x() + c * p.x() - s * p.y(), offset.y() + s * p.x() + c * p.y(),
                           offset.z() + p.z());
  };
  const double dt = 0.02;
  Eigen::Vector3d odom(1.0, 2.0, 0.3);  // where the first run starts
  std::vector<SquareDirection> directions;
  int run = -1;
  for (int k = 0; k < 100000 && !seq.done(); ++k) {
    if (seq.run() != run) {
      run = seq.run();
      directions.push_back(seq.direction());
    }
    const Eigen::Vector2d V = seq.step(odom, toTrue(odom), dt);
    const double h = 0.5 * V(1) * dt;  // exact arc over the period
    const double chord = std::abs(h) > 1e-9 ? V(0) * dt * std::sin(h) / h : V(0) * dt;
    odom +=
        Eigen::Vector3d(chord * std::cos(odom.z() + h), chord * std::sin(odom.z() + h), 2.0 * h);
  }
  ASSERT_TRUE(seq.done());
  const std::vector<SquareDirection> expected = {
      SquareDirection::clockwise, SquareDirection::clockwise, SquareDirection::counter_clockwise,
      SquareDirection::counter_clockwise};
  EXPECT_EQ(directions, expected);
  ASSERT_EQ(seq.runs().clockwise.size(), 2u);
  ASSERT_EQ(seq.runs().counter_clockwise.size(), 2u);
  for (const auto* v : {&seq.runs().clockwise, &seq.runs().counter_clockwise}) {
    for (const Eigen::Vector2d& e : *v) EXPECT_LT(e.norm(), kFrameTol);
  }
}

namespace {

struct Benchmark {
  UmbmarkRuns runs;
  double error = 0.0;  ///< E_max,syst = max(|ε_cw|, |ε_ccw|) [m] (one run each)
};

/// UmbmarkSequence's square cw, then ccw, through the base control loop (cmd_vel every period),
/// driven by an odometry with `odometry_geometry` fed from the simulated encoders; the true pose
/// is the simulator's.
Benchmark bidirectionalSquare(const RobotParameters& truth, const RobotParameters& control,
                              const DiffDriveGeometry& odometry_geometry, const char* label) {
  ClosedLoopSimulation sim(truth, control, BaseControlLoopParameters());
  OdometryParameters op;
  op.geometry = odometry_geometry;
  Odometry odometry(op);
  std::array<int32_t, 2> last = sim.base().encoderTicks();
  odometry.update(0.0, 0.0, 0);  // baseline
  UmbmarkSequence sequence(kSideLength, 1);
  const double dt = sim.controlPeriod();
  while (!sequence.done() && sim.time() < kMaxRunTime) {
    const StateVector& q = sim.base().state();  // [v ω x y θ]
    const Eigen::Vector3d pose(odometry.x(), odometry.y(), odometry.heading());
    const Eigen::Vector2d cmd_vel =
        sim.time() < kStartupTime ? Eigen::Vector2d::Zero() : sequence.step(pose, q.tail<3>(), dt);
    sim.step(cmd_vel);
    const std::array<int32_t, 2> ticks = sim.base().encoderTicks();
    double dphi[2];
    for (int i = 0; i < 2; ++i) {
      dphi[i] =
          static_cast<int32_t>(static_cast<uint32_t>(ticks[i]) - static_cast<uint32_t>(last[i])) /
          sim.base().ticksPerRadian(i);
    }
    last = ticks;
    odometry.update(dphi[0], dphi[1], std::llround(sim.time() * 1e9));
  }
  EXPECT_TRUE(sequence.done()) << label;
  Benchmark b;
  b.runs = sequence.runs();
  const StateVector& q = sim.base().state();
  std::printf(
      "%s: %.1f s for both squares; at the end odometry (%+.4f, %+.4f, %+.4f), truth "
      "(%+.4f, %+.4f, %+.4f) [m, m, rad]\n",
      label, sim.time(), odometry.x(), odometry.y(), odometry.heading(), q(2), q(3), q(4));
  for (const Eigen::Vector2d& e : b.runs.clockwise) {
    std::printf("%s cw : error true - odometry (%+.4f, %+.4f) m\n", label, e.x(), e.y());
    b.error = std::max(b.error, e.norm());
  }
  for (const Eigen::Vector2d& e : b.runs.counter_clockwise) {
    std::printf("%s ccw: error true - odometry (%+.4f, %+.4f) m\n", label, e.x(), e.y());
    b.error = std::max(b.error, e.norm());
  }
  return b;
}

}  // namespace

TEST(UmbmarkCalibration, CalibratesTheSimulatedBaseAndTheSquareClosesTenTimesBetter) {
  // Truth: r_D +0.8 %, r_E −0.4 %, b +3 % against the configured model (config defaults:
  // r = 0.05 m, b = 0.30 m). E_d = 1.008/0.996 = 1.012048; b_true/b_model = 1.03. UMBmark sees
  // b relative to the mean radius, which is 0.2 % larger in truth than in the model and which
  // no closed path shows: it recovers (b/r̄)_true/(b/r̄)_model = 1.03/1.002 = 1.027944, 0.2 %
  // below b_true/b_model, within its 0.3 %. One run per direction: the simulator is
  // deterministic, so further runs would repeat it.
  const RobotParameters model;
  RobotParameters truth = model;
  truth.geometry = withErrors(model.geometry, 0.008, -0.004, 0.03);
  const double E_d_true = truth.geometry.r_D / truth.geometry.r_E;
  const double E_b_true = truth.geometry.b / model.geometry.b;
  const double E_b_seen = E_b_true * (model.geometry.r_D + model.geometry.r_E) /
                          (truth.geometry.r_D + truth.geometry.r_E);

  const Benchmark before = bidirectionalSquare(truth, model, model.geometry, "before");
  UmbmarkParameters p;
  p.side_length = kSideLength;
  p.geometry = model.geometry;
  ASSERT_TRUE(p.validate().empty());
  ASSERT_TRUE(before.runs.validate(p.side_length).empty());
  const UmbmarkCalibration cal = calibrateUmbmark(p, before.runs);
  ASSERT_TRUE(cal.converged);
  std::printf("first order: alpha = %.4f deg, beta = %.4f deg, E_d = %.6f, E_b = %.6f\n",
              cal.first_order.alpha * 180 / M_PI, cal.first_order.beta * 180 / M_PI,
              cal.first_order.E_d, cal.first_order.E_b);
  std::printf(
      "fit (%d iterations): alpha = %.4f deg, beta = %.4f deg, E_d = %.6f (true %.6f, "
      "%+.4f %%), E_b = %.6f (b_true/b_model %.6f, %+.4f %%; seen %.6f, %+.4f %%)\n",
      cal.iterations, cal.alpha * 180 / M_PI, cal.beta * 180 / M_PI, cal.E_d, E_d_true,
      100 * (cal.E_d / E_d_true - 1), cal.E_b, E_b_true, 100 * (cal.E_b / E_b_true - 1), E_b_seen,
      100 * (cal.E_b / E_b_seen - 1));
  std::printf(
      "multipliers: right_wheel_radius %.6f, left_wheel_radius %.6f, wheel_separation "
      "%.6f; E_max,syst %.4f m, predicted after correction %.5f m\n",
      cal.right_wheel_radius_multiplier, cal.left_wheel_radius_multiplier,
      cal.wheel_separation_multiplier, cal.error_before, cal.error_after);
  EXPECT_NEAR(cal.E_d / E_d_true, 1.0, kEdTol);
  EXPECT_NEAR(cal.E_b / E_b_true, 1.0, kEbTol);
  EXPECT_NEAR(cal.E_b / E_b_seen, 1.0, kEbSeenTol);

  // drive/ applies the multipliers to the geometry both base_controller and odometry use.
  RobotParameters corrected = model;
  corrected.geometry.r_D *= cal.right_wheel_radius_multiplier;
  corrected.geometry.r_E *= cal.left_wheel_radius_multiplier;
  corrected.geometry.b *= cal.wheel_separation_multiplier;
  const Benchmark after = bidirectionalSquare(truth, corrected, corrected.geometry, "after");
  std::printf("E_max,syst before %.4f m, after %.5f m: %.0fx smaller\n", before.error, after.error,
              before.error / after.error);
  EXPECT_GE(before.error / after.error, kMinReduction);
}
