// M_V, B_V, τ_V ↔ E, M_q, B_q and the regressors Φ_V, Φ_q of the seed's dynamic model.
#include "diff_drive_can/core/model/robot_dynamics.h"

namespace diff_drive_can {

Eigen::Matrix2d J_V(const RobotParameters& p) {
  return Eigen::Vector2d(p.mass, p.inertia).asDiagonal();
}

Eigen::Matrix2d beta_V(const RobotParameters& p) {
  return Eigen::Vector2d(p.linear_friction, p.angular_friction).asDiagonal();
}

Eigen::Matrix2d M_V(const RobotParameters& p) {
  const WheelMotorMatrices m = wheelMotorMatrices(p);
  const Eigen::Matrix2d T = T_WV(p.geometry);
  return J_V(p) + T.transpose() * m.J_W * T;
}

Eigen::Matrix2d B_V(const RobotParameters& p) {
  const WheelMotorMatrices m = wheelMotorMatrices(p);
  const Eigen::Matrix2d T = T_WV(p.geometry);
  return beta_V(p) + T.transpose() * (m.rho * m.K_W * m.K_W + m.beta_W) * T;
}

Eigen::Matrix2d voltageToTauV(const RobotParameters& p) {
  const WheelMotorMatrices m = wheelMotorMatrices(p);
  return T_WV(p.geometry).transpose() * m.rho * m.K_W;
}

Eigen::Vector2d tauVFromVoltage(const RobotParameters& p, const Eigen::Vector2d& E) {
  return voltageToTauV(p) * E;
}

Eigen::Vector2d voltageFromTauV(const RobotParameters& p, const Eigen::Vector2d& tau_V) {
  return voltageToTauV(p).inverse() * tau_V;
}

Eigen::Vector2d tauVFromMotion(const RobotParameters& p, const Eigen::Vector2d& V,
                               const Eigen::Vector2d& V_dot) {
  return M_V(p) * V_dot + B_V(p) * V;
}

Eigen::Matrix3d M_q(const RobotParameters& p, double theta) {
  const auto T = T_qV(theta);
  return T * M_V(p) * T.transpose();
}

Eigen::Matrix3d B_q(const RobotParameters& p, double theta) {
  const auto T = T_qV(theta);
  return T * B_V(p) * T.transpose();
}

Phi_VMatrix Phi_V(const Eigen::Vector2d& V, const Eigen::Vector2d& V_dot) {
  Phi_VMatrix phi;
  phi << V_dot(0), V_dot(1), 0.0, V(0), V(1), 0.0, 0.0, V_dot(0), V_dot(1), 0.0, V(0), V(1);
  return phi;
}

Phi_qMatrix Phi_q(double theta, const Eigen::Vector2d& V, const Eigen::Vector2d& V_dot) {
  return T_qV(theta) * Phi_V(V, V_dot);
}

Vector6d parameterVector(const Eigen::Matrix2d& M, const Eigen::Matrix2d& B) {
  Vector6d P;
  P << M(0, 0), M(0, 1), M(1, 1), B(0, 0), B(0, 1), B(1, 1);
  return P;
}

const char* parameterName(int j) {
  static const char* const names[6] = {"M11", "M12", "M22", "B11", "B12", "B22"};
  return j >= 0 && j < 6 ? names[j] : "?";
}

Eigen::Vector2d steadyStateTwist(const RobotParameters& p, const Eigen::Vector2d& E) {
  return B_V(p).ldlt().solve(tauVFromVoltage(p, E));
}

}  // namespace diff_drive_can
