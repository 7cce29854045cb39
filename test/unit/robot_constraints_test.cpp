// The seed's robot constraints [J_q; C_q]·(ᴵR_R(θ))ᵀ·q' = [J_ω·ω_r; 0]: the differential-drive
// example, omnidirectional castor and Swedish robots (inverse then forward kinematics), the
// degenerate Swedish β = 90° wheel, bicycle and Ackermann steering, and the seed's table of
// 1–4-wheel configurations with their degree of mobility δ_m and steerability δ_s.
#include "diff_drive_can/core/model/robot_constraints.h"

#include <gtest/gtest.h>

#include <cmath>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/planar_rotation.h"
#include "test_helpers.h"

using namespace diff_drive_can;
using diff_drive_can::test::deg;
using diff_drive_can::test::kMachineTol;
using diff_drive_can::test::kRandomTrials;
using diff_drive_can::test::uniform;

namespace {

constexpr double kSolveTol = 1e-9;  ///< least-squares solutions of well-conditioned systems

Wheel makeWheel(WheelType type, const std::string& name, double l, double phi, double alpha,
                double r) {
  Wheel w;
  w.type = type;
  w.name = name;
  w.l = l;
  w.phi = phi;
  w.alpha = alpha;
  w.r = r;
  return w;
}

/// A wheel at contact point (x, y) [m] whose spin axis points at ψ [rad].
Wheel wheelAt(WheelType type, const std::string& name, double x, double y, double psi,
              double r = 0.05) {
  return placeWheel(makeWheel(type, name, 0, 0, 0, r), Eigen::Vector2d(x, y), psi);
}

Wheel castorAt(const std::string& name, double x, double y, double psi, double d, double r = 0.03) {
  return placeCastor(makeWheel(WheelType::castor, name, 0, 0, 0, r), Eigen::Vector2d(x, y), psi, d);
}

Wheel swedishAt(const std::string& name, double x, double y, double psi, double beta,
                double r = 0.05, double r_rp = 0.01) {
  Wheel w = wheelAt(WheelType::swedish, name, x, y, psi, r);
  w.beta = beta;
  w.r_rp = r_rp;
  return w;
}

Wheel spherical(const std::string& name, double x, double y, double r = 0.025) {
  Wheel w = wheelAt(WheelType::spherical, name, x, y, 0.0, r);
  w.omega_r_measured = false;
  return w;
}

/// The seed's example: right φ = −90°, α = 180°; left φ = 90°, α = 0°; l = b/2.
std::vector<Wheel> seedDiffDrive(const DiffDriveGeometry& g) {
  return {makeWheel(WheelType::fixed_standard, "right", g.b / 2, deg(-90), deg(180), g.r_D),
          makeWheel(WheelType::fixed_standard, "left", g.b / 2, deg(90), deg(0), g.r_E)};
}

/// Measured wheel speeds for `wheels` from an inverse-kinematics solution.
Eigen::VectorXd measuredSpeeds(const std::vector<Wheel>& wheels, const InverseKinematics& ik) {
  const ForwardKinematicsMap map = forwardKinematicsMap(wheels);
  Eigen::VectorXd omega(map.measured_wheels.size());
  for (size_t k = 0; k < map.measured_wheels.size(); ++k) {
    omega(k) = ik.rates[map.measured_wheels[k]].omega_r;
  }
  return omega;
}

Eigen::Vector3d randomTwist() {
  return Eigen::Vector3d(uniform(-2, 2), uniform(-2, 2), uniform(-3, 3));
}

/// Inverse then forward kinematics reproduce every commanded q' at every heading.
void expectRoundTrip(const std::vector<Wheel>& wheels) {
  ASSERT_EQ(forwardKinematicsMap(wheels).status, KinematicsStatus::ok)
      << forwardKinematicsMap(wheels).message;
  for (int k = 0; k < kRandomTrials; ++k) {
    const double theta = uniform(-M_PI, M_PI);
    const Eigen::Vector3d q_dot = randomTwist();
    const InverseKinematics ik = inverseKinematics(wheels, theta, q_dot);
    ASSERT_EQ(ik.status, KinematicsStatus::ok) << "residual " << ik.residual_norm;
    const ForwardKinematics fk = forwardKinematics(wheels, theta, measuredSpeeds(wheels, ik));
    EXPECT_EQ(fk.status, KinematicsStatus::ok) << "residual " << fk.residual_norm;
    EXPECT_TRUE(fk.q_dot.isApprox(q_dot, kSolveTol))
        << fk.q_dot.transpose() << " vs " << q_dot.transpose();
  }
}

}  // namespace

TEST(RobotConstraints, SeedDifferentialDriveMatrices) {
  const DiffDriveGeometry g{0.05, 0.06, 0.30};
  const RobotConstraints rc = robotConstraints(seedDiffDrive(g));
  ASSERT_EQ(rc.J_q.rows(), 2);
  EXPECT_EQ(rc.N_f, 2);
  EXPECT_EQ(rc.N_d, 0);
  Eigen::MatrixXd J_q(2, 3), C_q(2, 3), J_omega(2, 2);
  J_q << 1, 0, g.b / 2, 1, 0, -g.b / 2;  // rolling rows of the example
  C_q << 0, 1, 0, 0, 1, 0;               // identical sliding rows
  J_omega << g.r_D, 0, 0, g.r_E;         // diag(r_D, r_E)
  EXPECT_TRUE(rc.J_q.isApprox(J_q, kMachineTol));
  EXPECT_NEAR((rc.C_q - C_q).norm(), 0.0, kMachineTol);
  EXPECT_TRUE(rc.J_omega.isApprox(J_omega, kMachineTol));
  EXPECT_EQ(rc.C_zeta.cols(), 0);
  // Merging the identical sliding rows gives the seed's [[1,0,b/2],[1,0,−b/2],[0,1,0]].
  const Eigen::MatrixXd merged_C = independentRows(rc.C_q);
  ASSERT_EQ(merged_C.rows(), 1);
  Eigen::MatrixXd A(3, 3);
  A << rc.J_q, merged_C;
  Eigen::Matrix3d seed_A;
  seed_A << 1, 0, g.b / 2, 1, 0, -g.b / 2, 0, 1, 0;
  EXPECT_NEAR((A - seed_A).norm(), 0.0, kMachineTol);
}

TEST(RobotConstraints, SeedDifferentialDriveForwardKinematics) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const DiffDriveGeometry g{uniform(0.02, 0.2), uniform(0.02, 0.2), uniform(0.1, 1.0)};
    const std::vector<Wheel> wheels = seedDiffDrive(g);
    const double theta = uniform(-M_PI, M_PI);
    const Eigen::Vector2d W(uniform(-30, 30), uniform(-30, 30));  // [ω_D ω_E]
    const ForwardKinematics fk = forwardKinematics(wheels, theta, W);
    ASSERT_EQ(fk.status, KinematicsStatus::ok);
    // Seed: q' = [cosθ(r_Dω_D + r_Eω_E)/2, sinθ(r_Dω_D + r_Eω_E)/2, (r_Dω_D − r_Eω_E)/b].
    const double sum = g.r_D * W(0) + g.r_E * W(1), diff = g.r_D * W(0) - g.r_E * W(1);
    EXPECT_NEAR(fk.q_dot(0), std::cos(theta) * sum / 2, 1e-12);
    EXPECT_NEAR(fk.q_dot(1), std::sin(theta) * sum / 2, 1e-12);
    EXPECT_NEAR(fk.q_dot(2), diff / g.b, 1e-12);
    // And diff_drive_kinematics.h: q' = ᑫT_V(θ)·ᵛT_W·W.
    EXPECT_TRUE(fk.q_dot.isApprox(T_qV(theta) * T_VW(g) * W, 1e-12));
    // Two wheels, three unknowns, four rows: always consistent.
    EXPECT_LT(fk.residual_norm, 1e-12);
  }
}

TEST(RobotConstraints, SeedDifferentialDriveMapAndMobility) {
  const DiffDriveGeometry g{0.05, 0.05, 0.30};
  const std::vector<Wheel> wheels = seedDiffDrive(g);
  const ForwardKinematicsMap map = forwardKinematicsMap(wheels);
  ASSERT_EQ(map.status, KinematicsStatus::ok);
  // F = [[r_D/2, r_E/2], [0, 0], [r_D/b, −r_E/b]]: rows ᴿx' and θ' are ᵛT_W, ᴿy' = 0.
  Eigen::MatrixXd F(3, 2);
  F << T_VW(g).row(0), 0, 0, T_VW(g).row(1);
  EXPECT_NEAR((map.F - F).norm(), 0.0, 1e-12);

  const Mobility m = mobility(wheels);
  EXPECT_EQ(m.rank_C_1, 1);
  EXPECT_EQ(m.delta_m, 2);
  EXPECT_EQ(m.delta_s, 0);
  // null([0 1 0]) = span{[1 0 0]ᵀ, [0 0 1]ᵀ}: drive forward and turn.
  Eigen::MatrixXd allowed(3, 2);
  allowed << 1, 0, 0, 0, 0, 1;
  EXPECT_NEAR((m.allowed_motions - allowed).norm(), 0.0, kMachineTol);
}

TEST(RobotConstraints, DifferentialDriveSidewaysMotionViolatesBothSlidingRows) {
  const std::vector<Wheel> wheels = seedDiffDrive({0.05, 0.05, 0.30});
  // ᴿq' = [0.2, 0.3, 0.5]: each wheel's sliding row [0 1 0] leaves 0.3 m/s, |residual| =
  // √(0.3² + 0.3²) = 0.3·√2; the rolling rows give ω_D = (0.2 + 0.15·0.5)/0.05 = 5.5 rad/s,
  // ω_E = (0.2 − 0.075)/0.05 = 2.5 rad/s.
  const InverseKinematics ik = inverseKinematics(wheels, 0.0, Eigen::Vector3d(0.2, 0.3, 0.5));
  EXPECT_EQ(ik.status, KinematicsStatus::inconsistent);
  EXPECT_NEAR(ik.residual_norm, 0.3 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(ik.rates[0].omega_r, 5.5, 1e-12);
  EXPECT_NEAR(ik.rates[1].omega_r, 2.5, 1e-12);
  // Rotated by θ the same robot-frame motion gives the same residual.
  const double theta = 1.1;
  const InverseKinematics ik_theta =
      inverseKinematics(wheels, theta, inertialFromRobot(theta) * Eigen::Vector3d(0.2, 0.3, 0.5));
  EXPECT_NEAR(ik_theta.residual_norm, 0.3 * std::sqrt(2.0), 1e-12);
}

TEST(RobotConstraints, CastorOnlyRobotIsOmnidirectional) {
  // Four driven castors at the corners of a 0.4 m × 0.3 m chassis, swivels at mixed angles and
  // offsets of both signs: no sliding row binds the chassis (C_1 empty, δ_m = 3), and for every
  // motion there are ω_r and α' (the seed), which give the motion back through the rolling rows.
  const std::vector<Wheel> wheels = {
      castorAt("fl", 0.2, 0.15, deg(10), 0.03), castorAt("fr", 0.2, -0.15, deg(80), -0.02),
      castorAt("rl", -0.2, 0.15, deg(-45), 0.04), castorAt("rr", -0.2, -0.15, deg(135), 0.03)};
  const Mobility m = mobility(wheels);
  EXPECT_EQ(m.C_1.rows(), 0);
  EXPECT_EQ(m.delta_m, 3);
  EXPECT_EQ(m.delta_s, 0);
  EXPECT_TRUE(m.allowed_motions.isApprox(Eigen::Matrix3d::Identity(), kMachineTol));
  const RobotConstraints rc = robotConstraints(wheels);
  EXPECT_EQ(rc.C_zeta.cols(), 4);  // one α' per castor, −d on its row
  EXPECT_NEAR(rc.C_zeta(1, 1), 0.02, kMachineTol);
  expectRoundTrip(wheels);
}

TEST(RobotConstraints, CastorInverseKinematicsMatchesItsRows) {
  // One castor, ᴿq' = [0.3, −0.1, 0.4]: ω_r = J·ᴿq'/r and α' = −C·ᴿq'/d, by the seed's rows.
  const Wheel c = castorAt("c", 0.2, 0.1, deg(30), 0.05);
  const Eigen::Vector3d q_dot_R(0.3, -0.1, 0.4);
  const WheelConstraintRows rows = wheelConstraintRows(c, 0.0);
  const InverseKinematics ik = inverseKinematics({c}, 0.0, q_dot_R);
  EXPECT_EQ(ik.status, KinematicsStatus::ok);
  EXPECT_NEAR(ik.rates[0].omega_r, rows.rolling.a.dot(q_dot_R) / c.r, 1e-12);
  EXPECT_NEAR(ik.rates[0].alpha_dot, -rows.sliding.a.dot(q_dot_R) / c.d, 1e-12);
}

TEST(RobotConstraints, ThreeSwedishWheelsAt120DegreesAreOmnidirectional) {
  // Wheels at l = 0.2 m, φ = 0°, 120°, 240°, axles radial (α = 0), β = 0: rolling rows
  // [sinφ, −cosφ, −l] are independent, the rollers take the radial motion (ω_rp free).
  std::vector<Wheel> wheels;
  for (double phi_deg : {0.0, 120.0, 240.0}) {
    Wheel w = makeWheel(WheelType::swedish, "sw" + std::to_string(int(phi_deg)), 0.2, deg(phi_deg),
                        0.0, 0.04);
    w.r_rp = 0.008;
    wheels.push_back(w);
  }
  const Mobility m = mobility(wheels);
  EXPECT_EQ(m.C_1.rows(), 0);
  EXPECT_EQ(m.delta_m, 3);
  expectRoundTrip(wheels);
  // ᴿq' = [0, 0, 1 rad/s] spins every wheel at −l·θ'/r = −0.2/0.04 = −5 rad/s, rollers at rest.
  const InverseKinematics ik = inverseKinematics(wheels, 0.0, Eigen::Vector3d(0, 0, 1));
  for (const WheelRates& rates : ik.rates) {
    EXPECT_NEAR(rates.omega_r, -5.0, 1e-12);
    EXPECT_NEAR(rates.omega_rp, 0.0, 1e-12);
  }
}

TEST(RobotConstraints, MecanumRollerSpeedsFromTheContactPointAtRest) {
  // Four mecanum wheels at (±0.2, ±0.15) m, axles along +y (ψ = 90°, e_roll = [1 0]),
  // rollers at β = −45° (front left, rear right) and +45° (the others), r = 0.05 m,
  // r_rp = 0.01 m. Roller axis e_rp = [cosβ sinβ], roller track u = [−sinβ cosβ]; at θ' = 0
  // every contact's chassis velocity is v_P = [ᴿx' ᴿy'].
  // Rolling row: e_rp·v_P = r·cosβ·ω_r  →  ω_r = (ᴿx' + tanβ·ᴿy')/r.
  // Sliding row: u·v_P + r·sinβ·ω_r − r_rp·ω_rp = 0.
  //  Forward, v_P = [0.1 0]: ω_r = 0.1/0.05 = 2 rad/s on every wheel, and
  //   −0.1·sinβ + 0.05·sinβ·2 − 0.01·ω_rp = 0 → ω_rp = 0: a wheel rolling along its own plane
  //   turns no roller (the seed's printed −r·sinβ·ω_r would need ω_rp = −2·0.1·sinβ/0.01 =
  //   ∓14.14 rad/s).
  //  Sideways, v_P = [0 0.1]: ω_r = 2·tanβ = ±2 rad/s; the rim's contact point then moves at
  //   v_P − ω_r·r·e_roll = [∓0.1 0.1], |·| = 0.1·√2 m/s, which the roller must roll off:
  //   0.1·cosβ + 0.05·sinβ·2·tanβ = 0.1·(cos45° + sin45°) = 0.1·√2 = 0.01·ω_rp → ω_rp =
  //   14.142 rad/s on every wheel (the seed's sign would give 0: the rim would slide).
  const double r = 0.05, r_rp = 0.01, b45 = deg(45);
  const std::vector<Wheel> wheels = {swedishAt("front_left", 0.2, 0.15, deg(90), -b45, r, r_rp),
                                     swedishAt("front_right", 0.2, -0.15, deg(90), b45, r, r_rp),
                                     swedishAt("rear_left", -0.2, 0.15, deg(90), b45, r, r_rp),
                                     swedishAt("rear_right", -0.2, -0.15, deg(90), -b45, r, r_rp)};
  const double sign[] = {-1, +1, +1, -1};  // tanβ per wheel
  const InverseKinematics forward = inverseKinematics(wheels, 0.0, Eigen::Vector3d(0.1, 0, 0));
  const InverseKinematics sideways = inverseKinematics(wheels, 0.0, Eigen::Vector3d(0, 0.1, 0));
  ASSERT_EQ(forward.status, KinematicsStatus::ok);
  ASSERT_EQ(sideways.status, KinematicsStatus::ok);
  for (size_t i = 0; i < wheels.size(); ++i) {
    EXPECT_NEAR(forward.rates[i].omega_r, 2.0, 1e-12) << wheels[i].name;
    EXPECT_NEAR(forward.rates[i].omega_rp, 0.0, 1e-12) << wheels[i].name;
    EXPECT_NEAR(sideways.rates[i].omega_r, 2.0 * sign[i], 1e-12) << wheels[i].name;
    EXPECT_NEAR(sideways.rates[i].omega_rp, 0.1 * std::sqrt(2.0) / r_rp, 1e-12) << wheels[i].name;
  }
  // Forward kinematics from the sideways wheel speeds: ᴿq' = [0 0.1 0] and the same rollers.
  const ForwardKinematicsMap map = forwardKinematicsMap(wheels);
  ASSERT_EQ(map.status, KinematicsStatus::ok) << map.message;
  ASSERT_EQ(map.Z.rows(), 4);
  const Eigen::Vector4d omega(-2.0, 2.0, 2.0, -2.0);
  EXPECT_TRUE((map.F * omega).isApprox(Eigen::Vector3d(0, 0.1, 0), kSolveTol));
  EXPECT_TRUE(
      (map.Z * omega).isApprox(Eigen::Vector4d::Constant(0.1 * std::sqrt(2.0) / r_rp), kSolveTol));
  const ForwardKinematics fk = forwardKinematics(wheels, 0.0, omega);
  EXPECT_EQ(fk.status, KinematicsStatus::ok);
  EXPECT_TRUE(fk.zeta.isApprox(map.Z * omega, kSolveTol));
  expectRoundTrip(wheels);
}

TEST(RobotConstraints, SwedishBeta90WheelsConstrainLikeFixedWheels) {
  // The differential drive with its two wheels replaced by Swedish wheels at β = 90° (same
  // l, φ, α): C_1 holds their rolling rows [cos(φ+α) sin(φ+α) l·sinα] = [0 1 0], the fixed
  // wheels' sliding rows, so δ_m = 2 and the allowed motions are the differential drive's.
  const DiffDriveGeometry g{0.05, 0.05, 0.30};
  std::vector<Wheel> wheels = seedDiffDrive(g);
  const Mobility fixed = mobility(wheels);
  for (Wheel& w : wheels) {
    w.type = WheelType::swedish;
    w.beta = deg(90);
    w.r_rp = 0.01;
  }
  const Mobility swedish = mobility(wheels);
  EXPECT_NEAR((swedish.C_1 - fixed.C_1).norm(), 0.0, 1e-12);
  EXPECT_EQ(swedish.delta_m, 2);
  EXPECT_EQ(swedish.delta_s, 0);
  EXPECT_NEAR((swedish.allowed_motions - fixed.allowed_motions).norm(), 0.0, 1e-12);
  // A sideways motion is refused by the Swedish wheels too: residual √2·|ᴿy'|.
  const InverseKinematics ik = inverseKinematics(wheels, 0.0, Eigen::Vector3d(0, 0.1, 0));
  EXPECT_EQ(ik.status, KinematicsStatus::inconsistent);
  EXPECT_NEAR(ik.residual_norm, 0.1 * std::sqrt(2.0), 1e-12);
}

TEST(RobotConstraints, BicycleHasOneDegreeOfMobilityForEverySteeringAngle) {
  // Rear fixed wheel at the origin (axle along y, ψ = 90°), front steered wheel at (L, 0) with
  // steering angle δ (ψ = 90° + δ). Sliding rows [0 1 0] and [−sinδ, cosδ, L·cosδ]: rank 2
  // for every |δ| < 90°, δ_m = 1, δ_s = 1 — a single steering angle cannot be inconsistent.
  // Allowed motion: ᴿy' = 0 and −sinδ·ᴿx' + L·cosδ·θ' = 0 → [1, 0, tanδ/L].
  const double L = 1.1;
  for (double delta_deg = -60; delta_deg <= 60; delta_deg += 7.5) {
    const double delta = deg(delta_deg);
    const std::vector<Wheel> bike = {
        wheelAt(WheelType::fixed_standard, "rear", 0, 0, deg(90), 0.35),
        wheelAt(WheelType::steered_standard, "front", L, 0, deg(90) + delta, 0.35)};
    const Mobility m = mobility(bike);
    EXPECT_EQ(m.delta_m, 1) << delta_deg;
    EXPECT_EQ(m.delta_s, 1) << delta_deg;
    ASSERT_EQ(m.allowed_motions.cols(), 1);
    EXPECT_TRUE(m.allowed_motions.isApprox(Eigen::Vector3d(1, 0, std::tan(delta) / L), 1e-12))
        << m.allowed_motions.transpose();
    // Ride along the allowed motion at 3 m/s: both wheels spin at v_wheel/r, no residual, and
    // forward kinematics gives the motion back.
    const Eigen::Vector3d q_dot = 3.0 * m.allowed_motions.col(0);
    const InverseKinematics ik = inverseKinematics(bike, 0.0, q_dot);
    EXPECT_EQ(ik.status, KinematicsStatus::ok);
    const ForwardKinematics fk = forwardKinematics(bike, 0.0, measuredSpeeds(bike, ik));
    EXPECT_EQ(fk.status, KinematicsStatus::ok);
    EXPECT_TRUE(fk.q_dot.isApprox(q_dot, kSolveTol));
  }
}

namespace {

/// Rear fixed wheels at (0, ±w/2), front steered wheels at (L, ±w/2) steered by δ_L, δ_R.
std::vector<Wheel> car(double L, double w, double delta_left, double delta_right) {
  return {
      wheelAt(WheelType::fixed_standard, "rear_left", 0, w / 2, deg(90), 0.3),
      wheelAt(WheelType::fixed_standard, "rear_right", 0, -w / 2, deg(90), 0.3),
      wheelAt(WheelType::steered_standard, "front_left", L, w / 2, deg(90) + delta_left, 0.3),
      wheelAt(WheelType::steered_standard, "front_right", L, -w / 2, deg(90) + delta_right, 0.3)};
}

}  // namespace

TEST(RobotConstraints, AckermannCarHasOneDegreeOfMobility) {
  // Ackermann: both front axles pass through the rear axle's point (0, R):
  // tanδ_L = L/(R − w/2), tanδ_R = L/(R + w/2). The motion is a rotation about (0, R):
  // velocity of the origin θ'·ẑ × (0 − 0, 0 − R) = [R·θ', 0] → allowed motion [1, 0, 1/R].
  const double L = 2.5, w = 1.5;
  for (double R : {-20.0, -6.0, 4.0, 10.0, 50.0}) {
    const double dl = std::atan(L / (R - w / 2)), dr = std::atan(L / (R + w / 2));
    const std::vector<Wheel> wheels = car(L, w, dl, dr);
    const Mobility m = mobility(wheels);
    EXPECT_EQ(m.rank_C_1f, 1) << R;  // the two rear sliding rows are one
    EXPECT_EQ(m.delta_m, 1) << R;
    EXPECT_EQ(m.delta_s, 1) << R;  // rank C_1 − rank C_1f = 2 − 1
    ASSERT_EQ(m.allowed_motions.cols(), 1);
    EXPECT_TRUE(m.allowed_motions.isApprox(Eigen::Vector3d(1, 0, 1 / R), 1e-12));
    const Eigen::Vector3d q_dot = 5.0 * m.allowed_motions.col(0);
    const InverseKinematics ik = inverseKinematics(wheels, 0.3, inertialFromRobot(0.3) * q_dot);
    EXPECT_EQ(ik.status, KinematicsStatus::ok) << ik.residual_norm;
  }
}

TEST(RobotConstraints, WrongSteeringPairBlocksEveryMotion) {
  // Parallel steering δ_L = δ_R = 15° (not Ackermann): the front axles cross the rear axle at
  // different points, rank C_1 = 3, δ_m = 0. Then |C_1·ᴿq'| ≥ σ_min(C_1)·|ᴿq'| > 0 for every
  // ᴿq' ≠ 0: inverse kinematics reports that residual, and no non-zero wheel speeds are
  // consistent in forward kinematics.
  const std::vector<Wheel> wheels = car(2.5, 1.5, deg(15), deg(15));
  const Mobility m = mobility(wheels);
  EXPECT_EQ(m.rank_C_1, 3);
  EXPECT_EQ(m.delta_m, 0);
  EXPECT_EQ(m.allowed_motions.cols(), 0);
  const double sigma_min =
      Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::FullPivHouseholderQRPreconditioner>(m.C_1)
          .singularValues()
          .minCoeff();
  ASSERT_GT(sigma_min, 1e-3);
  for (int k = 0; k < kRandomTrials; ++k) {
    const Eigen::Vector3d q_dot_R = randomTwist();
    const InverseKinematics ik = inverseKinematics(wheels, 0.0, q_dot_R);
    EXPECT_EQ(ik.status, KinematicsStatus::inconsistent);
    EXPECT_NEAR(ik.residual_norm, (m.C_1 * q_dot_R).norm(), 1e-12);
    EXPECT_GE(ik.residual_norm, sigma_min * q_dot_R.norm() * (1 - 1e-12));

    Eigen::VectorXd omega(4);
    omega << uniform(1, 10), uniform(1, 10), uniform(1, 10), uniform(1, 10);
    const ForwardKinematics fk = forwardKinematics(wheels, 0.0, omega);
    EXPECT_EQ(fk.status, KinematicsStatus::inconsistent);
  }
  EXPECT_EQ(inverseKinematics(wheels, 0.0, Eigen::Vector3d::Zero()).status, KinematicsStatus::ok);
}

TEST(RobotConstraints, SphericalWheelFollowsTheMotion) {
  // A spherical support at (−0.2, 0) under ᴿq' = [0.1, 0, 1]: contact velocity
  // [0.1 − 1·0, 0 + 1·(−0.2)] = [0.1, −0.2]; α turns e_roll onto it, ω_r = √0.05/r ≥ 0.
  const Wheel s = spherical("ball", -0.2, 0.0, 0.02);
  const InverseKinematics ik = inverseKinematics({s}, 0.0, Eigen::Vector3d(0.1, 0, 1));
  EXPECT_EQ(ik.status, KinematicsStatus::ok);
  EXPECT_NEAR(ik.rates[0].omega_r, std::sqrt(0.05) / 0.02, 1e-12);
  const double psi = s.phi + ik.alpha[0];
  EXPECT_NEAR(std::sin(psi), 0.1 / std::sqrt(0.05), 1e-12);
  EXPECT_NEAR(-std::cos(psi), -0.2 / std::sqrt(0.05), 1e-12);
  EXPECT_EQ(mobility({s}).delta_m, 3);
  EXPECT_EQ(forwardKinematicsMap({s}).status, KinematicsStatus::underdetermined);
}

TEST(RobotConstraints, ForwardKinematicsRefusesBadInput) {
  std::vector<Wheel> wheels = seedDiffDrive({0.05, 0.05, 0.30});
  EXPECT_EQ(forwardKinematics(wheels, 0.0, Eigen::VectorXd::Zero(3)).status,
            KinematicsStatus::invalid_input);
  EXPECT_EQ(forwardKinematics(wheels, 0.0, Eigen::Vector2d(NAN, 1)).status,
            KinematicsStatus::invalid_input);
  wheels[0].r = -0.05;
  EXPECT_EQ(forwardKinematicsMap(wheels).status, KinematicsStatus::invalid_input);
  EXPECT_NE(forwardKinematicsMap(wheels).message.find("'right'"), std::string::npos);
  EXPECT_EQ(inverseKinematics(wheels, 0.0, Eigen::Vector3d::Zero()).status,
            KinematicsStatus::invalid_input);
  // One measured castor cannot tell three chassis velocities apart.
  EXPECT_EQ(forwardKinematicsMap({castorAt("c", 0.2, 0, 0, 0.03)}).status,
            KinematicsStatus::underdetermined);
}

TEST(RobotConstraints, IndependentRowsAndNullSpace) {
  Eigen::MatrixXd A(4, 3);
  A << 0, 1, 0, 0, 2, 0, 1, 0, 1, 1, 2, 1;  // row 2 = 2·row 1, row 4 = row 1·2 + row 3
  const Eigen::MatrixXd kept = independentRows(A);
  ASSERT_EQ(kept.rows(), 2);
  EXPECT_TRUE(kept.row(1).isApprox(A.row(2)));
  EXPECT_EQ(matrixRank(A), 2);
  // null = span{[1, 0, −1]}: x + z = 0, y = 0.
  EXPECT_TRUE(nullSpaceBasis(A).isApprox(Eigen::Vector3d(1, 0, -1), kMachineTol));
  EXPECT_EQ(nullSpaceBasis(Eigen::Matrix3d::Identity()).cols(), 0);
}

// ---------------------------------------------------------------------------------------------
// The seed's table "Configurações de Robôs com Rodas", every entry that these wheel types can
// write. Expected δ_m (= 3 − rank C_1) and δ_s (= rank C_1 − rank C_1f), derived per entry.

struct SeedConfiguration {
  std::string name;
  std::vector<Wheel> wheels;
  int delta_m;
  int delta_s;
};

std::ostream& operator<<(std::ostream& os, const SeedConfiguration& c) { return os << c.name; }

class SeedTable : public ::testing::TestWithParam<SeedConfiguration> {};

TEST_P(SeedTable, ExpectedMobility) {
  const SeedConfiguration& c = GetParam();
  for (const Wheel& w : c.wheels) ASSERT_TRUE(w.validate().empty()) << w.validate().front();
  const Mobility m = mobility(c.wheels);
  EXPECT_EQ(m.delta_m, c.delta_m);
  EXPECT_EQ(m.delta_s, c.delta_s);
  EXPECT_EQ(m.allowed_motions.cols(), c.delta_m);
  // Every allowed motion is admissible for every wheel (rates exist, zero residual).
  for (int j = 0; j < m.allowed_motions.cols(); ++j) {
    const Eigen::Vector3d q_dot = m.allowed_motions.col(j);
    EXPECT_LT(inverseKinematics(c.wheels, 0.0, q_dot).residual_norm, 1e-12) << j;
  }
}

namespace {

constexpr double kB = 0.30;  ///< differential-drive track [m]

std::vector<Wheel> diffDrive(double axle_x = 0.0) {
  return {wheelAt(WheelType::fixed_standard, "right", axle_x, -kB / 2, deg(90)),
          wheelAt(WheelType::fixed_standard, "left", axle_x, kB / 2, deg(90))};
}

std::vector<Wheel> plus(std::vector<Wheel> a, const std::vector<Wheel>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// The first n wheels made passive (no traction, ω_r not measured).
std::vector<Wheel> passive(std::vector<Wheel> wheels, size_t n) {
  for (size_t i = 0; i < n && i < wheels.size(); ++i) wheels[i].omega_r_measured = false;
  return wheels;
}

std::vector<SeedConfiguration> seedTable() {
  const double L = 0.5, w = 0.4;
  // Ackermann angles for R = 3 m (see AckermannCarHasOneDegreeOfMobility).
  const double R = 3.0, dl = std::atan(L / (R - w / 2)), dr = std::atan(L / (R + w / 2));
  // Four steered wheels at the corners, all axles through the ICR (0.1, 2): ψ_i points from
  // the wheel to the ICR, so the sliding rows share the null vector of rotation about it.
  const Eigen::Vector2d icr(0.1, 2.0);
  std::vector<Wheel> four_steered;
  for (const auto& p : {Eigen::Vector2d(L, w / 2), Eigen::Vector2d(L, -w / 2),
                        Eigen::Vector2d(-L, w / 2), Eigen::Vector2d(-L, -w / 2)}) {
    const Eigen::Vector2d to_icr = icr - p;
    four_steered.push_back(wheelAt(WheelType::steered_standard, "s", p.x(), p.y(),
                                   std::atan2(to_icr.y(), to_icr.x())));
  }
  std::vector<Wheel> synchro, swedish3, mecanum4, castor4;
  for (int i = 0; i < 3; ++i) {
    const double phi = deg(120.0 * i);
    // Synchro drive: all three axles point the same way (ψ = 30°).
    synchro.push_back(wheelAt(WheelType::steered_standard, "sync", 0.2 * std::cos(phi),
                              0.2 * std::sin(phi), deg(30)));
    swedish3.push_back(swedishAt("omni", 0.2 * std::cos(phi), 0.2 * std::sin(phi), phi, 0.0));
  }
  // Mecanum: axles along y, rollers at β = ±45° in the usual X pattern.
  const double sx[4] = {L, L, -L, -L}, sy[4] = {w / 2, -w / 2, w / 2, -w / 2};
  const double sb[4] = {45, -45, -45, 45};
  for (int i = 0; i < 4; ++i) {
    mecanum4.push_back(swedishAt("mec", sx[i], sy[i], deg(90), deg(sb[i])));
    castor4.push_back(castorAt("cas", sx[i], sy[i], deg(90 * i + 20), 0.04));
  }
  const Wheel front_castor = castorAt("front_castor", 0.25, 0, deg(90), -0.03);
  const Wheel rear_swedish = swedishAt("rear_swedish", -0.25, 0, deg(90), 0.0);
  return {
      // 1 wheel: one spherical tractor wheel — nothing binds the chassis.
      {"one_spherical", {spherical("ball", 0, 0, 0.1)}, 3, 0},
      // 2 wheels: bicycle (front steered, rear fixed): C_1 rank 2 → (1, 1).
      {"bicycle",
       {wheelAt(WheelType::fixed_standard, "rear", 0, 0, deg(90)),
        wheelAt(WheelType::steered_standard, "front", 1.0, 0, deg(100))},
       1,
       1},
      // 2 wheels: differential drive, the seed's example → (2, 0).
      {"differential_two_wheels", diffDrive(), 2, 0},
      // 3 wheels: centred differential drive with a third support point.
      {"differential_centred_support", plus(diffDrive(), {spherical("support", -0.2, 0)}), 2, 0},
      // 3 wheels: differential drive with an omnidirectional third wheel, front or rear:
      // Swedish, castor or spherical all leave C_1 = [0 1 0].
      {"differential_front_castor", plus(diffDrive(-0.1), {front_castor}), 2, 0},
      {"differential_rear_swedish", plus(diffDrive(), {rear_swedish}), 2, 0},
      {"differential_rear_spherical", plus(diffDrive(), {spherical("rear", -0.25, 0)}), 2, 0},
      // 3 wheels: front steered (no traction) + two connected rear tractor wheels (tricycle).
      {"tricycle_rear_drive",
       plus(diffDrive(), {wheelAt(WheelType::steered_standard, "front", 0.4, 0, deg(70))}), 1, 1},
      // 3 wheels: two passive rear wheels + a front tractor steered wheel: same C_1 → (1, 1).
      {"tricycle_front_drive",
       passive(plus(diffDrive(), {wheelAt(WheelType::steered_standard, "front", 0.4, 0, deg(110))}),
               2),
       1, 1},
      // 3 wheels: three Swedish tractor wheels at 120° → omnidirectional.
      {"three_swedish_120", swedish3, 3, 0},
      // 3 wheels: synchro drive, axles parallel: rows [cos30°, sin30°, l·sin(α_i)] with three
      // different l·sin(α_i) → rank 2: δ_m = 1, a translation along e_roll with θ' = 0
      // ("a orientação não é controlada"); δ_s = 2 kinematically (the belt that synchronises the
      // three steering angles is mechanical and not seen by the rank).
      {"synchro_drive", synchro, 1, 2},
      // 4 wheels: rear tractor + front steered at Ackermann angles → (1, 1).
      {"ackermann_rear_drive", car(L, w, dl, dr), 1, 1},
      // 4 wheels: front tractor and steered + two free rear wheels: same geometry → (1, 1).
      {"ackermann_front_drive", passive(car(L, w, dl, dr), 2), 1, 1},
      // 4 wheels: four tractor and steered wheels, axles through a common ICR → (1, 2).
      {"four_steered", four_steered, 1, 2},
      // 4 wheels: four Swedish (mecanum) wheels → omnidirectional.
      {"four_swedish", mecanum4, 3, 0},
      // 4 wheels: rear differential drive + two front omnidirectional supports (castor).
      {"differential_rear_two_castors",
       plus(diffDrive(-0.2), {castorAt("fl", 0.2, 0.15, deg(90), -0.03),
                              castorAt("fr", 0.2, -0.15, deg(90), -0.03)}),
       2, 0},
      // 4 wheels: central differential drive + two extra supports (front and rear).
      {"differential_central_two_supports",
       plus(diffDrive(), {spherical("front", 0.2, 0), spherical("rear", -0.2, 0)}), 2, 0},
      // 4 wheels: four tractor and steered castors → omnidirectional.
      {"four_castors", castor4, 3, 0},
  };
}

}  // namespace

INSTANTIATE_TEST_SUITE_P(WheelConfigurations, SeedTable, ::testing::ValuesIn(seedTable()),
                         [](const ::testing::TestParamInfo<SeedConfiguration>& info) {
                           return info.param.name;
                         });
