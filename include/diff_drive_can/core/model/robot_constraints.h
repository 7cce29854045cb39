// The seed's "Restrições Cinemáticas de um Robô": the rows of N wheels stacked into
//   [J_q(α_d); C_q(α_d)]·(ᴵR_R(θ))ᵀ·q' = [J_ω·ω_r; 0],
// extended to the castor and Swedish wheels, whose rows carry their free rates ζ (α', ω_rp):
//   J_q·ᴿq' = J_ω·ω_r,   C_q·ᴿq' = C_ω·ω_r + C_ζ·ζ,   ᴿq' = (ᴵR_R(θ))ᵀ·q'.
// Only fixed and steered standard wheels constrain the chassis (the seed); their sliding rows
// form C_1, the degree of mobility is δ_m = 3 − rank(C_1) and the allowed motions are
// null(C_1). Forward kinematics solves the stacked rows for ᴿq' (least squares), inverse
// kinematics gives each wheel the rates a chassis motion needs.
// These functions allocate (Eigen::MatrixXd): they are for start-up checks and tools.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/wheel_constraints.h"

namespace diff_drive_can {

/// Singular values below kRankTolerance·max(1, σ_max) count as zero (default of rank and
/// null-space functions; the pseudo-inverses of the kinematics always use it).
constexpr double kRankTolerance = 1e-9;
/// Default bound on a constraint residual [m/s] below which wheel rates count as consistent.
constexpr double kConsistencyTolerance = 1e-9;
/// |d| [m] or |cos β| [-] below which a castor or Swedish wheel degenerates (see mobility()).
constexpr double kDegenerateTolerance = 1e-9;

/// The stacked rows of the non-spherical wheels, in the seed's order: fixed standard, steered
/// standard (the seed's N = N_f + N_d), then castor, then Swedish; spherical wheels have no
/// rows (their α adapts to any motion).
struct RobotConstraints {
  std::vector<int> wheel_index;  ///< input wheel of each row
  int N_f = 0;                   ///< fixed standard wheels (rows 0..N_f−1)
  int N_d = 0;                   ///< steered standard wheels (rows N_f..N_f+N_d−1)
  Eigen::MatrixXd J_q;           ///< N×3 rolling rows, acting on ᴿq' [-, -, m]
  Eigen::MatrixXd C_q;           ///< N×3 sliding rows, acting on ᴿq' [-, -, m]
  Eigen::MatrixXd J_omega;       ///< N×N diagonal: r, r·cosβ for Swedish [m]
  Eigen::MatrixXd C_omega;       ///< N×N diagonal: −r·sinβ for Swedish, else 0 [m]
  Eigen::MatrixXd C_zeta;        ///< N×N_ζ: −d in a castor's α' column, r_rp in a Swedish
                                 ///< wheel's ω_rp column [m]
  std::vector<std::string> zeta_names;  ///< "alpha_dot(<wheel>)", "omega_rp(<wheel>)"
};

/// Stacks the rows of wheelConstraintRows(wheel, θ = 0) (each wheel's α is its current α(t)).
RobotConstraints robotConstraints(const std::vector<Wheel>& wheels);

/// The rows of A that raise the rank, in order (the seed merges the differential drive's two
/// identical sliding rows this way).
Eigen::MatrixXd independentRows(const Eigen::MatrixXd& A, double tolerance = kRankTolerance);

/// Rank of A: the singular values above tolerance·max(1, σ_max).
int matrixRank(const Eigen::MatrixXd& A, double tolerance = kRankTolerance);

/// A basis of null(A) (A has 3 columns), in reduced column-echelon form: each basis vector
/// has a leading 1 and zeros in the other vectors' leading entries. 3×0 when A has rank 3.
Eigen::MatrixXd nullSpaceBasis(const Eigen::MatrixXd& A, double tolerance = kRankTolerance);

/// Singular values of A, largest first (how close C_1 is to losing or gaining a rank).
Eigen::VectorXd singularValues(const Eigen::MatrixXd& A);

/// Degree of mobility and steerability (Siegwart's δ_m, δ_s in the seed's notation).
struct Mobility {
  /// C_1: the sliding rows of the fixed and steered standard wheels (ᴿq' frame), plus the
  /// rows that bind the chassis for degenerate wheels: a castor with d = 0 is a steered
  /// standard wheel, a Swedish wheel with cosβ = 0 (β = 90°) has a rolling row free of ω_r,
  /// which is a fixed wheel's sliding row [cos(φ+α) sin(φ+α) l·sin(α)].
  Eigen::MatrixXd C_1;
  std::vector<int> C_1_wheel;  ///< input wheel of each row of C_1
  int rank_C_1 = 0;
  int rank_C_1f = 0;  ///< rank of the rows with a constant α (fixed, Swedish)
  int delta_m = 3;    ///< δ_m = 3 − rank(C_1)
  /// δ_s = rank(C_1) − rank(C_1f): the steering angles that move the instantaneous centre of
  /// rotation. Equals Siegwart's rank(C_1s) when the steered rows are independent of the fixed
  /// ones (bicycle, tricycle, steered-only robots) and counts Ackermann's coupled pair once.
  int delta_s = 0;
  int delta_M = 3;                  ///< maneuverability δ_M = δ_m + δ_s
  Eigen::MatrixXd allowed_motions;  ///< 3×δ_m, nullSpaceBasis(C_1): admissible ᴿq'
};

/// @param tolerance relative rank tolerance; values typed with a few digits (angles in a YAML
///        file, a URDF's rpy = 1.5708) need a looser one than kRankTolerance.
Mobility mobility(const std::vector<Wheel>& wheels, double tolerance = kRankTolerance);

enum class KinematicsStatus {
  ok,
  inconsistent,     ///< residual above tolerance: the rates (or the motion) violate a row
  underdetermined,  ///< the measured wheel speeds do not determine ᴿq'
  invalid_input,    ///< a wheel fails validate(), a vector has the wrong size or a NaN
};
const char* toString(KinematicsStatus status);

/// The forward kinematics as a matrix: ᴿq' = F·ω, ω = the measured ω_r (wheels with
/// omega_r_measured, spherical wheels excluded) in input order. Unknowns x = [ᴿq'; ζ], ζ =
/// castor α', Swedish ω_rp and unmeasured ω_r; the 2 rows of every non-spherical wheel give
/// M·x = E·ω, solved by least squares x = M⁺·E·ω. For the seed's differential drive,
/// F = [[r_D/2, r_E/2], [0, 0], [r_D/b, −r_E/b]] and q' = ᴵR_R(θ)·F·ω.
struct ForwardKinematicsMap {
  KinematicsStatus status = KinematicsStatus::ok;  ///< ok, underdetermined, invalid_input
  std::string message;                             ///< why, when not ok
  std::vector<int> measured_wheels;                ///< input wheel of each entry of ω
  std::vector<std::string> unknowns;  ///< names of x: "x'_R", "y'_R", "theta'", then ζ
  Eigen::MatrixXd M;                  ///< 2N×(3+N_ζ): [-, -, m] on ᴿq', [m] on ζ
  Eigen::MatrixXd E;                  ///< 2N×n_ω [m]
  Eigen::MatrixXd F;                  ///< 3×n_ω: ᴿq' = F·ω, rows [m], [m], [-]
  /// N_ζ×n_ω: ζ = Z·ω, the free rates (unknowns after ᴿq': castor α', Swedish ω_rp,
  /// unmeasured ω_r) the measured speeds imply [-]; the minimum-norm ones where not determined.
  Eigen::MatrixXd Z;
};
ForwardKinematicsMap forwardKinematicsMap(const std::vector<Wheel>& wheels);

struct ForwardKinematics {
  KinematicsStatus status = KinematicsStatus::ok;
  Eigen::Vector3d q_dot_robot = Eigen::Vector3d::Zero();  ///< ᴿq' [m/s, m/s, rad/s]
  Eigen::Vector3d q_dot = Eigen::Vector3d::Zero();        ///< q' = ᴵR_R(θ)·ᴿq'
  Eigen::VectorXd zeta;        ///< solved free rates, named by the map's unknowns [rad/s]
  Eigen::VectorXd residual;    ///< M·x − E·ω, one entry per row [m/s]
  double residual_norm = 0.0;  ///< |residual| [m/s]: > tolerance → inconsistent
};

/// q' from the measured wheel speeds ω [rad/s] (ForwardKinematicsMap::measured_wheels order)
/// at heading θ [rad]. Over-determined: least squares, and the residual says whether the
/// speeds are consistent (ok) or not (inconsistent, q' is then the least-squares estimate).
ForwardKinematics forwardKinematics(const std::vector<Wheel>& wheels, double theta,
                                    const Eigen::VectorXd& omega,
                                    double tolerance = kConsistencyTolerance);

struct InverseKinematics {
  KinematicsStatus status = KinematicsStatus::ok;  ///< ok, inconsistent, invalid_input
  std::vector<WheelRates> rates;  ///< per input wheel: ω_r, α' (castor), ω_rp (Swedish)
  std::vector<double> alpha;      ///< per input wheel, α [rad]: the spherical wheel's is the α
                                  ///< the motion chooses (its rolling direction), ω_r ≥ 0
  Eigen::VectorXd residual;       ///< per wheel, what no rate of it can meet [m/s], ≥ 0
  double residual_norm = 0.0;     ///< [m/s]: > tolerance → inconsistent
};

/// The wheel rates for a chassis motion q' [m/s, m/s, rad/s] at heading θ [rad]: each wheel's
/// two rows a·ᴿq' + B·z = 0 solved for its rates z by least squares (minimum norm when a
/// degenerate wheel leaves a rate free); the residual is then the violated sliding constraint
/// of a fixed or steered wheel, e.g. |[cos(φ+α) sin(φ+α) l·sin(α)]·ᴿq'|.
InverseKinematics inverseKinematics(const std::vector<Wheel>& wheels, double theta,
                                    const Eigen::Vector3d& q_dot,
                                    double tolerance = kConsistencyTolerance);

}  // namespace diff_drive_can
