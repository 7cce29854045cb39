// The seed's full 5th-order state equation ("Modelo dinâmico completo"):
//   [V'; q'] = [[−M_V⁻¹·B_V, 0], [ᑫT_V, 0]]·[V; q] + [M_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W; 0]·E
// with state x = [v ω x y θ]ᵀ and input E = [e_D e_E]ᵀ, and a classic RK4 step for it.
#pragma once

#include <Eigen/Dense>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

using StateVector = Eigen::Matrix<double, 5, 1>;  ///< [v m/s, ω rad/s, x m, y m, θ rad]

/// The constant matrices of the state equation, computed once from the parameters.
struct StateModel {
  Eigen::Matrix2d A_VV;  ///< −M_V⁻¹·B_V [1/s]
  Eigen::Matrix2d B_VE;  ///< M_V⁻¹·(ᵂT_V)ᵀ·ρ·K_W
};
StateModel makeStateModel(const RobotParameters& p);

/// x' = f(x, E).
StateVector stateDerivative(const StateModel& model, const StateVector& x,
                            const Eigen::Vector2d& E);

/// One fourth-order Runge–Kutta step of length dt [s] with E held constant.
StateVector rk4Step(const StateModel& model, const StateVector& x, const Eigen::Vector2d& E,
                    double dt);

}  // namespace diff_drive_can
