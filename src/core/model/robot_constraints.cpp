// The seed's robot constraints: stacking, mobility, forward and inverse kinematics.
#include "diff_drive_can/core/model/robot_constraints.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diff_drive_can/core/model/planar_rotation.h"

namespace diff_drive_can {

namespace {

/// Entries of a null-space basis below this are rounding noise of the SVD [-].
constexpr double kBasisZero = 1e-12;

/// Two-sided Jacobi SVD; the full-pivoting QR preconditioner is the most accurate one (and
/// the one GCC 12 compiles without a false -Wmaybe-uninitialized inside Eigen). Full U, V.
using Svd = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::FullPivHouseholderQRPreconditioner>;

double rankThreshold(const Eigen::VectorXd& sigma, double tolerance = kRankTolerance) {
  const double sigma_max = sigma.size() > 0 ? sigma.maxCoeff() : 0.0;
  return tolerance * std::max(1.0, sigma_max);
}

/// Moore–Penrose pseudo-inverse with kRankTolerance (small matrices only).
Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return Eigen::MatrixXd::Zero(A.cols(), A.rows());
  const Svd svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double tol = rankThreshold(s);
  const Eigen::Index p = s.size();  // min(rows, cols)
  Eigen::VectorXd s_inv = Eigen::VectorXd::Zero(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    if (s(i) > tol) s_inv(i) = 1.0 / s(i);
  }
  return svd.matrixV().leftCols(p) * s_inv.asDiagonal() * svd.matrixU().leftCols(p).transpose();
}

int seedOrder(WheelType t) {
  switch (t) {
    case WheelType::fixed_standard:
      return 0;
    case WheelType::steered_standard:
      return 1;
    case WheelType::castor:
      return 2;
    case WheelType::swedish:
      return 3;
    case WheelType::spherical:
      return 4;
  }
  return 4;
}

bool allValid(const std::vector<Wheel>& wheels, std::string* message) {
  for (const Wheel& w : wheels) {
    const auto errors = w.validate();
    if (!errors.empty()) {
      *message = errors.front();
      return false;
    }
  }
  return true;
}

/// The rates of one wheel that its two rows contain, as columns of B in a·ᴿq' + B·z = 0.
Eigen::MatrixXd wheelRateMatrix(const WheelConstraintRows& rows, const Wheel& w) {
  const int k = (w.type == WheelType::castor || w.type == WheelType::swedish) ? 2 : 1;
  Eigen::MatrixXd B(2, k);
  B(0, 0) = rows.rolling.c_omega_r;
  B(1, 0) = rows.sliding.c_omega_r;
  if (w.type == WheelType::castor) {
    B(0, 1) = rows.rolling.c_alpha_dot;
    B(1, 1) = rows.sliding.c_alpha_dot;
  } else if (w.type == WheelType::swedish) {
    B(0, 1) = rows.rolling.c_omega_rp;
    B(1, 1) = rows.sliding.c_omega_rp;
  }
  return B;
}

}  // namespace

RobotConstraints robotConstraints(const std::vector<Wheel>& wheels) {
  RobotConstraints rc;
  for (int order = 0; order < 4; ++order) {
    for (size_t i = 0; i < wheels.size(); ++i) {
      if (seedOrder(wheels[i].type) == order) rc.wheel_index.push_back(static_cast<int>(i));
    }
  }
  const int N = static_cast<int>(rc.wheel_index.size());
  int n_zeta = 0;
  for (int i : rc.wheel_index) {
    const WheelType t = wheels[i].type;
    if (t == WheelType::fixed_standard) ++rc.N_f;
    if (t == WheelType::steered_standard) ++rc.N_d;
    if (t == WheelType::castor || t == WheelType::swedish) ++n_zeta;
  }
  rc.J_q = Eigen::MatrixXd::Zero(N, 3);
  rc.C_q = Eigen::MatrixXd::Zero(N, 3);
  rc.J_omega = Eigen::MatrixXd::Zero(N, N);
  rc.C_omega = Eigen::MatrixXd::Zero(N, N);
  rc.C_zeta = Eigen::MatrixXd::Zero(N, n_zeta);
  int zeta = 0;
  for (int row = 0; row < N; ++row) {
    const Wheel& w = wheels[rc.wheel_index[row]];
    const WheelConstraintRows rows = wheelConstraintRows(w, 0.0);
    // a·ᴿq' + c·rates = 0 → a·ᴿq' = −c·rates.
    rc.J_q.row(row) = rows.rolling.a;
    rc.C_q.row(row) = rows.sliding.a;
    rc.J_omega(row, row) = -rows.rolling.c_omega_r;
    rc.C_omega(row, row) = -rows.sliding.c_omega_r;
    if (w.type == WheelType::castor) {
      rc.C_zeta(row, zeta++) = -rows.sliding.c_alpha_dot;
      rc.zeta_names.push_back("alpha_dot(" + w.name + ")");
    } else if (w.type == WheelType::swedish) {
      rc.C_zeta(row, zeta++) = -rows.sliding.c_omega_rp;
      rc.zeta_names.push_back("omega_rp(" + w.name + ")");
    }
  }
  return rc;
}

int matrixRank(const Eigen::MatrixXd& A, double tolerance) {
  if (A.size() == 0) return 0;
  const Eigen::VectorXd s = singularValues(A);
  const double tol = rankThreshold(s, tolerance);
  return static_cast<int>((s.array() > tol).count());
}

Eigen::VectorXd singularValues(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return Eigen::VectorXd(0);
  return Svd(A).singularValues();
}

Eigen::MatrixXd independentRows(const Eigen::MatrixXd& A, double tolerance) {
  Eigen::MatrixXd kept(0, A.cols());
  for (int i = 0; i < A.rows(); ++i) {
    Eigen::MatrixXd candidate(kept.rows() + 1, A.cols());
    candidate << kept, A.row(i);
    if (matrixRank(candidate, tolerance) > kept.rows()) kept = candidate;
  }
  return kept;
}

Eigen::MatrixXd nullSpaceBasis(const Eigen::MatrixXd& A, double tolerance) {
  const int n = static_cast<int>(A.cols());
  if (A.rows() == 0) return Eigen::MatrixXd::Identity(n, n);
  const Svd svd(A, Eigen::ComputeFullV);
  const int rank = matrixRank(A, tolerance);
  // Rows of Nt span null(A); Gauss–Jordan brings them to reduced echelon form.
  Eigen::MatrixXd Nt = svd.matrixV().rightCols(n - rank).transpose();
  int lead_row = 0;
  for (int col = 0; col < n && lead_row < Nt.rows(); ++col) {
    int pivot = lead_row;
    for (int r = lead_row; r < Nt.rows(); ++r) {
      if (std::abs(Nt(r, col)) > std::abs(Nt(pivot, col))) pivot = r;
    }
    if (std::abs(Nt(pivot, col)) <= tolerance) continue;
    Nt.row(pivot).swap(Nt.row(lead_row));
    Nt.row(lead_row) /= Nt(lead_row, col);
    for (int r = 0; r < Nt.rows(); ++r) {
      if (r != lead_row) Nt.row(r) -= Nt(r, col) * Nt.row(lead_row);
    }
    ++lead_row;
  }
  Nt = Nt.unaryExpr([](double v) { return std::abs(v) < kBasisZero ? 0.0 : v; });
  return Nt.transpose();
}

Mobility mobility(const std::vector<Wheel>& wheels, double tolerance) {
  Mobility m;
  std::vector<Eigen::RowVector3d> fixed_rows, steered_rows;
  std::vector<int> fixed_wheels, steered_wheels;
  for (size_t i = 0; i < wheels.size(); ++i) {
    const Wheel& w = wheels[i];
    const WheelConstraintRows rows = wheelConstraintRows(w, 0.0);
    switch (w.type) {
      case WheelType::fixed_standard:
        fixed_rows.push_back(rows.sliding.a);
        fixed_wheels.push_back(static_cast<int>(i));
        break;
      case WheelType::steered_standard:
        steered_rows.push_back(rows.sliding.a);
        steered_wheels.push_back(static_cast<int>(i));
        break;
      case WheelType::castor:  // d = 0: no α' term, a steered standard wheel
        if (std::abs(w.d) <= kDegenerateTolerance) {
          steered_rows.push_back(rows.sliding.a);
          steered_wheels.push_back(static_cast<int>(i));
        }
        break;
      case WheelType::swedish:  // cosβ = 0: the rolling row holds no rate at all
        if (std::abs(std::cos(w.beta)) <= kDegenerateTolerance) {
          fixed_rows.push_back(rows.rolling.a);
          fixed_wheels.push_back(static_cast<int>(i));
        }
        break;
      case WheelType::spherical:
        break;
    }
  }
  const int n_f = static_cast<int>(fixed_rows.size());
  const int n_c = n_f + static_cast<int>(steered_rows.size());
  m.C_1 = Eigen::MatrixXd::Zero(n_c, 3);
  for (int i = 0; i < n_f; ++i) m.C_1.row(i) = fixed_rows[i];
  for (int i = n_f; i < n_c; ++i) m.C_1.row(i) = steered_rows[i - n_f];
  m.C_1_wheel = fixed_wheels;
  m.C_1_wheel.insert(m.C_1_wheel.end(), steered_wheels.begin(), steered_wheels.end());
  m.rank_C_1 = matrixRank(m.C_1, tolerance);
  m.rank_C_1f = matrixRank(m.C_1.topRows(n_f), tolerance);
  m.delta_m = 3 - m.rank_C_1;
  m.delta_s = m.rank_C_1 - m.rank_C_1f;
  m.delta_M = m.delta_m + m.delta_s;
  m.allowed_motions = nullSpaceBasis(m.C_1, tolerance);
  return m;
}

const char* toString(KinematicsStatus status) {
  switch (status) {
    case KinematicsStatus::ok:
      return "ok";
    case KinematicsStatus::inconsistent:
      return "inconsistent";
    case KinematicsStatus::underdetermined:
      return "underdetermined";
    case KinematicsStatus::invalid_input:
      return "invalid input";
  }
  return "unknown";
}

ForwardKinematicsMap forwardKinematicsMap(const std::vector<Wheel>& wheels) {
  ForwardKinematicsMap map;
  if (!allValid(wheels, &map.message)) {
    map.status = KinematicsStatus::invalid_input;
    return map;
  }
  map.unknowns = {"x'_R", "y'_R", "theta'"};
  std::vector<int> rows_of;  // non-spherical wheels, input order
  for (size_t i = 0; i < wheels.size(); ++i) {
    const Wheel& w = wheels[i];
    if (w.type == WheelType::spherical) continue;
    rows_of.push_back(static_cast<int>(i));
    if (w.omega_r_measured) {
      map.measured_wheels.push_back(static_cast<int>(i));
    } else {
      map.unknowns.push_back("omega_r(" + w.name + ")");
    }
    if (w.type == WheelType::castor) map.unknowns.push_back("alpha_dot(" + w.name + ")");
    if (w.type == WheelType::swedish) map.unknowns.push_back("omega_rp(" + w.name + ")");
  }
  const int n_rows = 2 * static_cast<int>(rows_of.size());
  const int n_x = static_cast<int>(map.unknowns.size());
  const int n_omega = static_cast<int>(map.measured_wheels.size());
  map.M = Eigen::MatrixXd::Zero(n_rows, n_x);
  map.E = Eigen::MatrixXd::Zero(n_rows, n_omega);
  int col = 3, measured = 0;
  for (size_t k = 0; k < rows_of.size(); ++k) {
    const Wheel& w = wheels[rows_of[k]];
    const WheelConstraintRows rows = wheelConstraintRows(w, 0.0);
    const ConstraintRow* pair[2] = {&rows.rolling, &rows.sliding};
    const int r0 = 2 * static_cast<int>(k);
    for (int j = 0; j < 2; ++j) map.M.block(r0 + j, 0, 1, 3) = pair[j]->a;
    // a·ᴿq' + (free rates) = −c_omega_r·ω_r for a measured ω_r.
    if (w.omega_r_measured) {
      for (int j = 0; j < 2; ++j) map.E(r0 + j, measured) = -pair[j]->c_omega_r;
      ++measured;
    } else {
      for (int j = 0; j < 2; ++j) map.M(r0 + j, col) = pair[j]->c_omega_r;
      ++col;
    }
    if (w.type == WheelType::castor) {
      for (int j = 0; j < 2; ++j) map.M(r0 + j, col) = pair[j]->c_alpha_dot;
      ++col;
    } else if (w.type == WheelType::swedish) {
      for (int j = 0; j < 2; ++j) map.M(r0 + j, col) = pair[j]->c_omega_rp;
      ++col;
    }
  }
  if (n_rows == 0) {
    map.status = KinematicsStatus::underdetermined;
    map.message = "no wheel with a rolling constraint (spherical wheels only)";
    map.F = Eigen::MatrixXd::Zero(3, 0);
    map.Z = Eigen::MatrixXd::Zero(0, 0);
    return map;
  }
  // ᴿq' is determined iff no null vector of M moves it.
  const Svd svd(map.M, Eigen::ComputeFullV);
  const int rank = matrixRank(map.M);
  const Eigen::MatrixXd null_q = svd.matrixV().rightCols(n_x - rank).topRows(3);
  if (null_q.size() > 0 && null_q.norm() > kRankTolerance) {
    map.status = KinematicsStatus::underdetermined;
    std::ostringstream msg;
    msg << "the measured wheel speeds leave " << matrixRank(null_q)
        << " chassis velocity component(s) undetermined";
    map.message = msg.str();
  }
  const Eigen::MatrixXd x_of_omega = pseudoInverse(map.M) * map.E;
  map.F = x_of_omega.topRows(3);
  map.Z = x_of_omega.bottomRows(n_x - 3);
  return map;
}

ForwardKinematics forwardKinematics(const std::vector<Wheel>& wheels, double theta,
                                    const Eigen::VectorXd& omega, double tolerance) {
  ForwardKinematics fk;
  const ForwardKinematicsMap map = forwardKinematicsMap(wheels);
  if (map.status == KinematicsStatus::invalid_input || omega.size() != map.E.cols() ||
      !omega.allFinite() || !std::isfinite(theta)) {
    fk.status = KinematicsStatus::invalid_input;
    return fk;
  }
  const Eigen::VectorXd b = map.E * omega;
  const Eigen::VectorXd x = pseudoInverse(map.M) * b;
  fk.q_dot_robot = x.head<3>();
  fk.q_dot = inertialFromRobot(theta) * fk.q_dot_robot;
  fk.zeta = x.tail(x.size() - 3);
  fk.residual = map.M * x - b;
  fk.residual_norm = fk.residual.norm();
  if (map.status != KinematicsStatus::ok) {
    fk.status = map.status;
  } else if (fk.residual_norm > tolerance) {
    fk.status = KinematicsStatus::inconsistent;
  }
  return fk;
}

InverseKinematics inverseKinematics(const std::vector<Wheel>& wheels, double theta,
                                    const Eigen::Vector3d& q_dot, double tolerance) {
  InverseKinematics ik;
  std::string message;
  if (!allValid(wheels, &message) || !q_dot.allFinite() || !std::isfinite(theta)) {
    ik.status = KinematicsStatus::invalid_input;
    return ik;
  }
  const Eigen::Vector3d q_dot_R = robotFromInertial(theta) * q_dot;
  ik.rates.resize(wheels.size());
  ik.alpha.resize(wheels.size());
  ik.residual = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(wheels.size()));
  for (size_t i = 0; i < wheels.size(); ++i) {
    Wheel w = wheels[i];
    if (w.type == WheelType::spherical) {
      // Contact-point velocity [ᴿx' − θ'·l·sinφ, ᴿy' + θ'·l·cosφ]; the free α turns the
      // rolling direction e_roll = [sin(φ+α) −cos(φ+α)] onto it, so the sliding row is 0.
      const Eigen::Vector2d v(q_dot_R(0) - q_dot_R(2) * w.l * std::sin(w.phi),
                              q_dot_R(1) + q_dot_R(2) * w.l * std::cos(w.phi));
      if (v.norm() > 0.0) w.alpha = wrapAngle(std::atan2(v.x(), -v.y()) - w.phi);
    }
    const WheelConstraintRows rows = wheelConstraintRows(w, 0.0);
    const Eigen::Vector2d a_q(rows.rolling.a.dot(q_dot_R), rows.sliding.a.dot(q_dot_R));
    const Eigen::MatrixXd B = wheelRateMatrix(rows, w);
    const Eigen::VectorXd z = pseudoInverse(B) * (-a_q);
    ik.rates[i].omega_r = z(0);
    if (w.type == WheelType::castor) ik.rates[i].alpha_dot = z(1);
    if (w.type == WheelType::swedish) ik.rates[i].omega_rp = z(1);
    ik.alpha[i] = w.alpha;
    ik.residual(static_cast<Eigen::Index>(i)) = (a_q + B * z).norm();
  }
  ik.residual_norm = ik.residual.norm();
  if (ik.residual_norm > tolerance) ik.status = KinematicsStatus::inconsistent;
  return ik;
}

}  // namespace diff_drive_can
