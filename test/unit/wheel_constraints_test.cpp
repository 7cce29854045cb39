// The seed's wheel rows: the differential-drive example's numbers, the geometry behind the
// signs (contact-point velocity projected on the axle and the rolling direction), the castor's
// d·α' term, the Swedish wheel's rows against the physics of its roller contact point (β = 0,
// 90° and between), and the placement helpers.
#include "diff_drive_can/core/model/wheel_constraints.h"

#include <gtest/gtest.h>

#include <cmath>

#include "diff_drive_can/core/model/planar_rotation.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::deg;
using diff_drive_can::test::kMachineTol;
using diff_drive_can::test::kRandomTrials;
using diff_drive_can::test::uniform;

namespace {

constexpr double kVelocityTol = 1e-12;  ///< [m/s], velocities of order 1 m/s from sums of products

Eigen::RowVector3d row(double a, double b, double c) { return Eigen::RowVector3d(a, b, c); }

Eigen::Vector3d randomTwist() {
  return Eigen::Vector3d(uniform(-2, 2), uniform(-2, 2), uniform(-3, 3));
}

// Velocity of the chassis point (x, y) [m] of the robot frame for ᴿq' = [ᴿx' ᴿy' θ']:
// v = [ᴿx', ᴿy'] + θ'·ẑ × [x, y] = [ᴿx' − θ'·y, ᴿy' + θ'·x].
Eigen::Vector2d pointVelocity(const Eigen::Vector3d& q_dot_R, const Eigen::Vector2d& p) {
  return Eigen::Vector2d(q_dot_R(0) - q_dot_R(2) * p.y(), q_dot_R(1) + q_dot_R(2) * p.x());
}

/// Rates of a Swedish wheel: its spin and its contact roller's spin [rad/s].
struct SwedishRates {
  double omega_r;
  double omega_rp;
};

/// World-frame velocity [m/s] of the contact point of a Swedish wheel's lowest roller, from
/// rigid-body kinematics alone (no constraint row): the chassis (heading θ, origin on the
/// ground, q' = [x' y' θ']) carries the wheel centre at height r above the contact's vertical
/// axis (l·cosφ, l·sinφ); the wheel spins at ω_r about its axle e_ax (direction φ+α in the
/// chassis); the roller's axis runs through the wheel point r − r_rp below the centre, and the
/// roller spins at ω_rp about n_rp = R_z(β)·(ẑ × e_ax), i.e. its axis e_rp = −n_rp is the
/// wheel's rolling direction e_ax × ẑ turned by β. The sense of n_rp (not of e_rp) is a
/// convention; this one matches the seed's −r_rp·ω_rp.
Eigen::Vector3d rollerContactVelocity(const Wheel& w, double theta, const Eigen::Vector3d& q_dot,
                                      const SwedishRates& rates) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R_chassis = Eigen::AngleAxisd(theta, z).toRotationMatrix();
  const Eigen::Vector3d v_O(q_dot(0), q_dot(1), 0.0), Omega_chassis = q_dot(2) * z;
  const Eigen::Vector3d p_centre =
      R_chassis * Eigen::Vector3d(w.l * std::cos(w.phi), w.l * std::sin(w.phi), w.r);
  const Eigen::Vector3d v_centre = v_O + Omega_chassis.cross(p_centre);
  const Eigen::Vector3d e_ax =
      R_chassis * Eigen::Vector3d(std::cos(w.phi + w.alpha), std::sin(w.phi + w.alpha), 0.0);
  const Eigen::Vector3d Omega_wheel = Omega_chassis + rates.omega_r * e_ax;
  const Eigen::Vector3d v_roller_axis = v_centre + Omega_wheel.cross(-(w.r - w.r_rp) * z);
  const Eigen::Vector3d n_rp = Eigen::AngleAxisd(w.beta, z) * z.cross(e_ax);
  const Eigen::Vector3d Omega_roller = Omega_wheel + rates.omega_rp * n_rp;
  return v_roller_axis + Omega_roller.cross(-w.r_rp * z);
}

Wheel swedishWheel(double l, double phi, double alpha, double beta, double r, double r_rp) {
  Wheel w;
  w.type = WheelType::swedish;
  w.l = l;
  w.phi = phi;
  w.alpha = alpha;
  w.beta = beta;
  w.r = r;
  w.r_rp = r_rp;
  return w;
}

Wheel randomSwedishWheel(double beta) {
  return swedishWheel(uniform(0, 1), uniform(-M_PI, M_PI), uniform(-M_PI, M_PI), beta,
                      uniform(0.02, 0.2), uniform(0.005, 0.02));
}

/// The (ω_r, ω_rp) that satisfy both rows for q' (needs cos β ≠ 0): the 2×2 system of the rows'
/// own coefficients, c·[ω_r ω_rp]ᵀ = −[a_rolling·q' a_sliding·q']ᵀ.
SwedishRates solveRows(const WheelConstraintRows& rows, const Eigen::Vector3d& q_dot) {
  Eigen::Matrix2d c;
  c << rows.rolling.c_omega_r, rows.rolling.c_omega_rp, rows.sliding.c_omega_r,
      rows.sliding.c_omega_rp;
  const Eigen::Vector2d x =
      c.inverse() * -Eigen::Vector2d(rows.rolling.a.dot(q_dot), rows.sliding.a.dot(q_dot));
  return {x(0), x(1)};
}

/// Roller angles β [deg] for the Swedish property tests (Siegwart calls this angle γ, and the
/// seed's φ, α his α, β); β = ±90° is the degenerate wheel, tested on its own.
const double kRollerAnglesDeg[] = {-80, -60, -45, -30, -10, 0, 15, 30, 45, 60, 75, 89};

}  // namespace

TEST(WheelConstraints, SeedDifferentialDriveExampleRows) {
  const double b = 0.30, r_D = 0.05, r_E = 0.06;
  // Right: φ = −90°, α = 180°, l = b/2 → rolling [sin 90°, −cos 90°, −(b/2)cos 180°] =
  // [1 0 b/2], sliding [cos 90°, sin 90°, (b/2) sin 180°] = [0 1 0], term −ω_D·r_D.
  const WheelConstraintRows right = fixedStandardRows(b / 2, deg(-90), deg(180), r_D, 0.0);
  EXPECT_TRUE(right.rolling.a.isApprox(row(1, 0, b / 2), kMachineTol));
  EXPECT_NEAR((right.sliding.a - row(0, 1, 0)).norm(), 0.0, kMachineTol);
  EXPECT_DOUBLE_EQ(right.rolling.c_omega_r, -r_D);
  EXPECT_DOUBLE_EQ(right.sliding.c_omega_r, 0.0);
  // Left: φ = 90°, α = 0° → rolling [1 0 −b/2], the same sliding row [0 1 0], −ω_E·r_E.
  const WheelConstraintRows left = fixedStandardRows(b / 2, deg(90), deg(0), r_E, 0.0);
  EXPECT_TRUE(left.rolling.a.isApprox(row(1, 0, -b / 2), kMachineTol));
  EXPECT_NEAR((left.sliding.a - row(0, 1, 0)).norm(), 0.0, kMachineTol);
  EXPECT_DOUBLE_EQ(left.rolling.c_omega_r, -r_E);
}

TEST(WheelConstraints, RowsAtThetaAreTheRobotRowsTimesRobotFromInertial) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const double l = uniform(0, 1), phi = uniform(-M_PI, M_PI), alpha = uniform(-M_PI, M_PI);
    const double theta = uniform(-M_PI, M_PI);
    // Seed: [row]·(ᴵR_R(θ))ᵀ·q', so a(θ)·q' = a(0)·ᴿq' with ᴿq' = (ᴵR_R(θ))ᵀ·q'.
    const WheelConstraintRows at0 = fixedStandardRows(l, phi, alpha, 0.1, 0.0);
    const WheelConstraintRows at = fixedStandardRows(l, phi, alpha, 0.1, theta);
    const Eigen::Vector3d q_dot = randomTwist();
    const Eigen::Vector3d q_dot_R = inertialFromRobot(theta).transpose() * q_dot;
    EXPECT_NEAR(at.rolling.a.dot(q_dot), at0.rolling.a.dot(q_dot_R), kMachineTol);
    EXPECT_NEAR(at.sliding.a.dot(q_dot), at0.sliding.a.dot(q_dot_R), kMachineTol);
  }
}

TEST(WheelConstraints, SeedSignsAreTheContactVelocityOnAxleAndRollingDirection) {
  // With ψ = φ+α: sliding row·ᴿq' = e_ax·v_P, rolling row·ᴿq' = e_roll·v_P, where
  // P = l·[cosφ sinφ], e_ax = [cosψ sinψ], e_roll = [sinψ −cosψ], v_P the chassis velocity at P.
  for (int k = 0; k < kRandomTrials; ++k) {
    const double l = uniform(0, 1), phi = uniform(-M_PI, M_PI), alpha = uniform(-M_PI, M_PI);
    const double psi = phi + alpha;
    const Eigen::Vector3d q_dot_R = randomTwist();
    const Eigen::Vector2d v_P =
        pointVelocity(q_dot_R, l * Eigen::Vector2d(std::cos(phi), std::sin(phi)));
    const WheelConstraintRows rows = fixedStandardRows(l, phi, alpha, 0.1, 0.0);
    EXPECT_NEAR(rows.sliding.a.dot(q_dot_R), Eigen::Vector2d(std::cos(psi), std::sin(psi)).dot(v_P),
                kMachineTol);
    EXPECT_NEAR(rows.rolling.a.dot(q_dot_R),
                Eigen::Vector2d(std::sin(psi), -std::cos(psi)).dot(v_P), kMachineTol);
  }
}

TEST(WheelConstraints, PositiveSpinAboutTheAxleDirectionRollsAlongERoll) {
  // A wheel at the robot origin (l = 0) spinning at ω_r about +e_ax (right hand): its centre
  // moves at Ω × (r·ẑ) = ω_r·r·(e_ax × ẑ) = ω_r·r·[sinψ −cosψ 0] = ω_r·r·e_roll relative to the
  // fixed contact point. That chassis motion (θ' = 0) satisfies both rows with the same ω_r.
  for (int k = 0; k < kRandomTrials; ++k) {
    const double psi = uniform(-M_PI, M_PI), r = uniform(0.02, 0.2), omega_r = uniform(-20, 20);
    const Eigen::Vector3d e_ax(std::cos(psi), std::sin(psi), 0.0);
    const Eigen::Vector3d v_centre = (omega_r * e_ax).cross(r * Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d q_dot_R(v_centre.x(), v_centre.y(), 0.0);
    const WheelConstraintRows rows = fixedStandardRows(0.0, 0.0, psi, r, 0.0);
    const WheelRates rates{omega_r, 0.0, 0.0};
    EXPECT_NEAR(constraintResidual(rows.rolling, q_dot_R, rates), 0.0, 1e-12);
    EXPECT_NEAR(constraintResidual(rows.sliding, q_dot_R, rates), 0.0, 1e-12);
  }
}

TEST(WheelConstraints, SteeredAndSphericalAreTheFixedRowsAtAlphaOfT) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const double l = uniform(0, 1), phi = uniform(-M_PI, M_PI), alpha_t = uniform(-M_PI, M_PI);
    const double theta = uniform(-M_PI, M_PI), r = uniform(0.02, 0.2);
    const WheelConstraintRows fixed = fixedStandardRows(l, phi, alpha_t, r, theta);
    for (const WheelConstraintRows& other : {steeredStandardRows(l, phi, alpha_t, r, theta),
                                             sphericalRows(l, phi, alpha_t, r, theta)}) {
      EXPECT_TRUE(other.rolling.a.isApprox(fixed.rolling.a, kMachineTol));
      EXPECT_TRUE(other.sliding.a.isApprox(fixed.sliding.a, kMachineTol));
      EXPECT_DOUBLE_EQ(other.rolling.c_omega_r, -r);
    }
  }
}

TEST(WheelConstraints, CastorSlidingRowHoldsTheSwivelTerm) {
  // Steering axis A, contact P = A + d·e_roll. A swivel at α' moves P by α'·ẑ × (P − A) =
  // α'·d·(ẑ × e_roll) = α'·d·e_ax on top of the chassis velocity at P, so "no sliding along
  // e_ax" is e_ax·v_P(chassis) + d·α' = 0: the seed's row with (l, φ, α) of P. Measured from
  // A, the θ' entry reads l_A·sin(α_A) + d (Siegwart's form).
  for (int k = 0; k < kRandomTrials; ++k) {
    const Eigen::Vector2d A(uniform(-0.5, 0.5), uniform(-0.5, 0.5));
    const double psi = uniform(-M_PI, M_PI), d = uniform(-0.1, 0.1), r = uniform(0.02, 0.1);
    Wheel castor;
    castor.type = WheelType::castor;
    castor.r = r;
    castor = placeCastor(castor, A, psi, d);
    const Eigen::Vector2d e_ax(std::cos(psi), std::sin(psi)), e_roll(std::sin(psi), -std::cos(psi));
    const Eigen::Vector2d P = A + d * e_roll;
    EXPECT_NEAR(castor.l, P.norm(), kMachineTol);
    EXPECT_NEAR(std::cos(castor.phi + castor.alpha), std::cos(psi), kMachineTol);
    EXPECT_NEAR(std::sin(castor.phi + castor.alpha), std::sin(psi), kMachineTol);

    const WheelConstraintRows rows = wheelConstraintRows(castor, 0.0);
    EXPECT_DOUBLE_EQ(rows.sliding.c_alpha_dot, d);
    EXPECT_DOUBLE_EQ(rows.rolling.c_alpha_dot, 0.0);
    const Eigen::Vector3d q_dot_R = randomTwist();
    const double alpha_dot = uniform(-5, 5);
    const Eigen::Vector2d v_P = pointVelocity(q_dot_R, P) + alpha_dot * d * e_ax;
    EXPECT_NEAR(constraintResidual(rows.sliding, q_dot_R, {0.0, alpha_dot, 0.0}), e_ax.dot(v_P),
                1e-12);
    const double l_A = A.norm(), alpha_A = psi - std::atan2(A.y(), A.x());
    EXPECT_NEAR(rows.sliding.a(2), l_A * std::sin(alpha_A) + d, 1e-12);
  }
}

TEST(WheelConstraints, SwedishRowsAreTheFixedRowsAtAlphaPlusBeta) {
  // Seed: the Swedish rows are the fixed wheel's with α → α+β; the rates enter as −r·cosβ·ω_r
  // (rolling) and +r·sinβ·ω_r − r_rp·ω_rp (sliding). The seed prints −r·sinβ·ω_r; the sign
  // follows from the contact point at rest (the tests below and doc/wheel_model.md).
  for (int k = 0; k < kRandomTrials; ++k) {
    const double l = uniform(0, 1), phi = uniform(-M_PI, M_PI), alpha = uniform(-M_PI, M_PI);
    const double beta = uniform(-M_PI / 2, M_PI / 2), theta = uniform(-M_PI, M_PI);
    const double r = uniform(0.02, 0.2), r_rp = uniform(0.005, 0.02);
    const WheelConstraintRows sw = swedishRows(l, phi, alpha, beta, r, r_rp, theta);
    const WheelConstraintRows fx = fixedStandardRows(l, phi, alpha + beta, r, theta);
    EXPECT_TRUE(sw.rolling.a.isApprox(fx.rolling.a, kMachineTol));
    EXPECT_TRUE(sw.sliding.a.isApprox(fx.sliding.a, kMachineTol));
    EXPECT_NEAR(sw.rolling.c_omega_r, -r * std::cos(beta), kMachineTol);
    EXPECT_NEAR(sw.sliding.c_omega_r, r * std::sin(beta), kMachineTol);
    EXPECT_DOUBLE_EQ(sw.sliding.c_omega_rp, -r_rp);
    EXPECT_DOUBLE_EQ(sw.rolling.c_omega_rp, 0.0);
  }
}

TEST(WheelConstraints, SwedishRowsHoldExactlyWhenTheRollerContactPointIsAtRest) {
  // For a random chassis motion q' at a random heading, the (ω_r, ω_rp) that satisfy both rows
  // must leave the roller's contact point at rest: rollerContactVelocity() = 0, computed from
  // rigid-body kinematics without any row. With the seed's printed −r·sinβ·ω_r the same solve
  // leaves it sliding along the roller's rolling direction at 2·r·|ω_r·sinβ|: there the
  // sliding row reads u·v_P − r·sinβ·ω_r − r_rp·ω_rp = 0, while the contact velocity along u is
  // u·v_P + r·sinβ·ω_r − r_rp·ω_rp (u·e_roll = −sinβ), so the two differ by 2·r·sinβ·ω_r.
  for (double beta_deg : kRollerAnglesDeg) {
    for (int k = 0; k < kRandomTrials; ++k) {
      const Wheel w = randomSwedishWheel(deg(beta_deg));
      const double theta = uniform(-M_PI, M_PI);
      const Eigen::Vector3d q_dot = randomTwist();
      const WheelConstraintRows rows = wheelConstraintRows(w, theta);
      const SwedishRates rates = solveRows(rows, q_dot);
      const Eigen::Vector3d v_c = rollerContactVelocity(w, theta, q_dot, rates);
      // |ω_r| ≤ ~|q'|·(1 + l)/(r·cosβ) ≈ 2000 rad/s at β = 89°: scale the tolerance with it.
      const double tol = kVelocityTol * (1.0 + std::abs(rates.omega_r) + std::abs(rates.omega_rp));
      EXPECT_NEAR(v_c.norm(), 0.0, tol) << "beta = " << beta_deg << " deg";

      WheelConstraintRows misprint = rows;
      misprint.sliding.c_omega_r = -rows.sliding.c_omega_r;
      const SwedishRates seed_rates = solveRows(misprint, q_dot);
      const Eigen::Vector3d v_seed = rollerContactVelocity(w, theta, q_dot, seed_rates);
      EXPECT_NEAR(v_seed.norm(), 2.0 * w.r * std::abs(seed_rates.omega_r * std::sin(w.beta)), tol)
          << "beta = " << beta_deg << " deg";
    }
  }
}

TEST(WheelConstraints, SwedishResidualsAreTheContactVelocityAlongRollerAxisAndRollerTrack) {
  // For any rates (also at β = ±90°, where the rows cannot be solved for ω_r): the rolling
  // residual is v_c·e_rp and the sliding residual v_c·u, with the roller axis
  // e_rp = R_z(β)·e_roll and its rolling direction u = e_rp turned by +90°, both in the world
  // frame (e_roll = e_ax × ẑ turned by θ). So both rows hold iff the contact point is at rest.
  for (double beta_deg : {-90.0, -45.0, 0.0, 30.0, 90.0}) {
    for (int k = 0; k < kRandomTrials; ++k) {
      const Wheel w = randomSwedishWheel(deg(beta_deg));
      const double theta = uniform(-M_PI, M_PI);
      const Eigen::Vector3d q_dot = randomTwist();
      const SwedishRates rates{uniform(-20, 20), uniform(-50, 50)};
      const Eigen::Vector3d v_c = rollerContactVelocity(w, theta, q_dot, rates);
      const double psi_world = theta + w.phi + w.alpha;
      const Eigen::Vector3d e_roll(std::sin(psi_world), -std::cos(psi_world), 0.0);
      const Eigen::Vector3d e_rp = Eigen::AngleAxisd(w.beta, Eigen::Vector3d::UnitZ()) * e_roll;
      const Eigen::Vector3d u = Eigen::Vector3d::UnitZ().cross(e_rp);
      const WheelConstraintRows rows = wheelConstraintRows(w, theta);
      const WheelRates wheel_rates{rates.omega_r, 0.0, rates.omega_rp};
      EXPECT_NEAR(v_c.z(), 0.0, kVelocityTol);
      EXPECT_NEAR(constraintResidual(rows.rolling, q_dot, wheel_rates), v_c.dot(e_rp),
                  10 * kVelocityTol)
          << "beta = " << beta_deg << " deg";
      EXPECT_NEAR(constraintResidual(rows.sliding, q_dot, wheel_rates), v_c.dot(u),
                  10 * kVelocityTol)
          << "beta = " << beta_deg << " deg";
    }
  }
}

TEST(WheelConstraints, SwedishAtBetaZeroDecouplesWheelAndRoller) {
  // β = 0 ("90° Swedish"): rolling is the fixed wheel's rolling row with −r·ω_r; sliding holds
  // only the roller, [cos(φ+α) sin(φ+α) l·sinα]·ᴿq' = r_rp·ω_rp.
  const double l = 0.2, phi = deg(30), alpha = deg(10), r = 0.05, r_rp = 0.01;
  const WheelConstraintRows sw = swedishRows(l, phi, alpha, 0.0, r, r_rp, 0.0);
  const WheelConstraintRows fx = fixedStandardRows(l, phi, alpha, r, 0.0);
  EXPECT_TRUE(sw.rolling.a.isApprox(fx.rolling.a, kMachineTol));
  EXPECT_DOUBLE_EQ(sw.rolling.c_omega_r, -r);
  EXPECT_DOUBLE_EQ(sw.sliding.c_omega_r, 0.0);
  EXPECT_DOUBLE_EQ(sw.sliding.c_omega_rp, -r_rp);
}

TEST(WheelConstraints, SwedishAtBeta90IsAFixedStandardWheel) {
  // β = 90°: rolling [sin(ψ+90°), −cos(ψ+90°), −l·cos(α+90°)] = [cosψ, sinψ, l·sinα] — the fixed
  // wheel's SLIDING row — and r·cos 90° = 0, so it is the pure constraint "no sliding along
  // e_ax". Sliding [cos(ψ+90°), sin(ψ+90°), l·sin(α+90°)] = [−sinψ, cosψ, l·cosα] = −(fixed
  // rolling row), with +r·ω_r − r_rp·ω_rp: the fixed wheel's rolling constraint for the
  // equivalent spin ω_eq = ω_r − (r_rp/r)·ω_rp. With the rollers at rest, ω_eq = +ω_r: a wheel
  // whose rollers are aligned with its axle rolls exactly like a fixed wheel spinning at ω_r
  // (the seed's printed sign would give ω_eq = −ω_r, the wheel driving backwards).
  // Tested: for every motion and rates, the Swedish residuals are (fixed sliding residual,
  // −fixed rolling residual at ω_eq), so both wheels admit exactly the same chassis motions.
  for (int k = 0; k < kRandomTrials; ++k) {
    const double l = uniform(0, 1), phi = uniform(-M_PI, M_PI), alpha = uniform(-M_PI, M_PI);
    const double theta = uniform(-M_PI, M_PI), r = uniform(0.02, 0.2), r_rp = uniform(0.005, 0.02);
    const WheelConstraintRows sw = swedishRows(l, phi, alpha, deg(90), r, r_rp, theta);
    const WheelConstraintRows fx = fixedStandardRows(l, phi, alpha, r, theta);
    EXPECT_TRUE(sw.rolling.a.isApprox(fx.sliding.a, 1e-12));
    EXPECT_TRUE(sw.sliding.a.isApprox(-fx.rolling.a, 1e-12));
    EXPECT_NEAR(sw.rolling.c_omega_r, 0.0, 1e-12);

    const Eigen::Vector3d q_dot = randomTwist();
    const WheelRates rates{uniform(-20, 20), 0.0, uniform(-50, 50)};
    const WheelRates equivalent{rates.omega_r - r_rp / r * rates.omega_rp, 0.0, 0.0};
    EXPECT_NEAR(constraintResidual(sw.rolling, q_dot, rates),
                constraintResidual(fx.sliding, q_dot, equivalent), 1e-12);
    EXPECT_NEAR(constraintResidual(sw.sliding, q_dot, rates),
                -constraintResidual(fx.rolling, q_dot, equivalent), 1e-12);
    const WheelRates locked{rates.omega_r, 0.0, 0.0};
    EXPECT_NEAR(constraintResidual(sw.sliding, q_dot, locked),
                -constraintResidual(fx.rolling, q_dot, locked), 1e-12);
  }
}

TEST(WheelConstraints, DispatchMatchesTheTypedFunctions) {
  Wheel w;
  w.l = 0.3;
  w.phi = deg(40);
  w.alpha = deg(-20);
  w.beta = deg(45);
  w.r = 0.04;
  w.d = 0.02;
  w.r_rp = 0.01;
  const double theta = 0.7;
  w.type = WheelType::swedish;
  const auto sw = swedishRows(w.l, w.phi, w.alpha, w.beta, w.r, w.r_rp, theta);
  EXPECT_TRUE(wheelConstraintRows(w, theta).sliding.a.isApprox(sw.sliding.a, kMachineTol));
  EXPECT_DOUBLE_EQ(wheelConstraintRows(w, theta).sliding.c_omega_rp, sw.sliding.c_omega_rp);
  w.type = WheelType::castor;
  EXPECT_DOUBLE_EQ(wheelConstraintRows(w, theta).sliding.c_alpha_dot, w.d);
  w.type = WheelType::fixed_standard;
  EXPECT_DOUBLE_EQ(wheelConstraintRows(w, theta).sliding.c_alpha_dot, 0.0);
  EXPECT_STREQ(toString(WheelType::swedish), "swedish");
}

TEST(WheelPlacement, SeedExampleFromContactPointsAndAxle) {
  // Contacts at y = ∓b/2, both spin axes along +y (ψ = 90°): right φ = −90°, α = 90° − (−90°) =
  // 180°; left φ = 90°, α = 0°; l = b/2.
  const double b = 0.30;
  const Wheel right = placeWheel(Wheel{}, Eigen::Vector2d(0, -b / 2), deg(90));
  const Wheel left = placeWheel(Wheel{}, Eigen::Vector2d(0, b / 2), deg(90));
  EXPECT_NEAR(right.l, b / 2, kMachineTol);
  EXPECT_NEAR(right.phi, deg(-90), kMachineTol);
  EXPECT_NEAR(std::abs(right.alpha), deg(180), kMachineTol);
  EXPECT_NEAR(left.phi, deg(90), kMachineTol);
  EXPECT_NEAR(left.alpha, 0.0, kMachineTol);
  // At the origin φ is undefined: 0, and α = ψ.
  const Wheel centre = placeWheel(Wheel{}, Eigen::Vector2d::Zero(), deg(30));
  EXPECT_DOUBLE_EQ(centre.phi, 0.0);
  EXPECT_NEAR(centre.alpha, deg(30), kMachineTol);
}

TEST(WheelPlacement, WrapAngleIntoMinusPiPi) {
  EXPECT_NEAR(wrapAngle(3 * M_PI), M_PI, kMachineTol);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, kMachineTol);
  EXPECT_NEAR(wrapAngle(deg(270)), deg(-90), kMachineTol);
  EXPECT_NEAR(wrapAngle(0.25), 0.25, kMachineTol);
}

TEST(WheelValidate, NamesTheWheelAndTheParameter) {
  Wheel w;
  w.name = "front";
  EXPECT_TRUE(w.validate().empty());
  w.r = 0.0;
  w.l = -1.0;
  auto errors = w.validate();
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("'front'"), std::string::npos);
  EXPECT_NE(errors[0].find("l = -1"), std::string::npos);
  EXPECT_NE(errors[1].find("r = 0 must be > 0"), std::string::npos);
  w = Wheel{};
  w.name = "omni";
  w.type = WheelType::swedish;
  errors = w.validate();  // r_rp defaults to 0
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("r_rp"), std::string::npos);
  w.r_rp = 0.01;
  w.phi = NAN;
  errors = w.validate();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("wheel 'omni': phi = nan must be finite"), std::string::npos);
}
