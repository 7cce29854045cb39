// Electrical and mechanical DC-motor equations of the seed, per wheel.
#include "diff_drive_can/core/model/dc_motor.h"

namespace diff_drive_can {

WheelMotorMatrices wheelMotorMatrices(const RobotParameters& p) {
  const WheelMotor D = wheelSideMotor(p.motor_right), E = wheelSideMotor(p.motor_left);
  WheelMotorMatrices m;
  m.rho = Eigen::Vector2d(D.rho, E.rho).asDiagonal();
  m.K_W = Eigen::Vector2d(D.K, E.K).asDiagonal();
  m.J_W = Eigen::Vector2d(D.J, E.J).asDiagonal();
  m.beta_W = Eigen::Vector2d(D.beta, E.beta).asDiagonal();
  return m;
}

Eigen::Vector2d motorCurrent(const WheelMotorMatrices& m, const Eigen::Vector2d& E,
                             const Eigen::Vector2d& W) {
  return m.rho * (E - m.K_W * W);
}

Eigen::Vector2d motorLoadTorque(const WheelMotorMatrices& m, const Eigen::Vector2d& i,
                                const Eigen::Vector2d& W, const Eigen::Vector2d& W_dot) {
  return m.K_W * i - m.J_W * W_dot - m.beta_W * W;
}

Eigen::Vector2d motorVoltage(const WheelMotorMatrices& m, const Eigen::Vector2d& i,
                             const Eigen::Vector2d& W) {
  return m.rho.inverse() * i + m.K_W * W;
}

}  // namespace diff_drive_can
