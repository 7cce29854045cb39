// The seed's 5th-order state equation [V'; q'] = f([V; q], E) and its RK4 step.
#include "diff_drive_can/core/model/state_equation.h"

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"

namespace diff_drive_can {

StateModel makeStateModel(const RobotParameters& p) {
  const Eigen::Matrix2d M_inv = M_V(p).inverse();
  return StateModel{-M_inv * B_V(p), M_inv * voltageToTauV(p)};
}

StateVector stateDerivative(const StateModel& model, const StateVector& x,
                            const Eigen::Vector2d& E) {
  const Eigen::Vector2d V = x.head<2>();
  StateVector x_dot;
  x_dot.head<2>() = model.A_VV * V + model.B_VE * E;  // V' = M_V⁻¹·(−B_V·V + τ_V)
  x_dot.tail<3>() = T_qV(x(4)) * V;                   // q' = ᑫT_V·V
  return x_dot;
}

StateVector rk4Step(const StateModel& model, const StateVector& x, const Eigen::Vector2d& E,
                    double dt) {
  const StateVector k1 = stateDerivative(model, x, E);
  const StateVector k2 = stateDerivative(model, x + 0.5 * dt * k1, E);
  const StateVector k3 = stateDerivative(model, x + 0.5 * dt * k2, E);
  const StateVector k4 = stateDerivative(model, x + dt * k3, E);
  return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace diff_drive_can
