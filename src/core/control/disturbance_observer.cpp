// The generalised-momentum disturbance observer r' = K_O·(τ_ext − r), one period at a time.
#include "diff_drive_can/core/control/disturbance_observer.h"

#include <cmath>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

std::vector<std::string> DisturbanceObserverParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("bandwidth_linear", bandwidth_linear);
  c.positive("bandwidth_angular", bandwidth_angular);
  return c.errors();
}

DisturbanceObserver::DisturbanceObserver(const RobotParameters& robot,
                                         const DisturbanceObserverParameters& params)
    : T_VW_(T_VW(robot.geometry)),
      M_V_(M_V(robot)),
      B_V_(B_V(robot)),
      tau_from_E_(voltageToTauV(robot)),
      voltage_limit_(robot.supply_voltage),
      K_O_(params.bandwidth_linear, params.bandwidth_angular) {}

DisturbanceObserverStatus DisturbanceObserver::update(const Eigen::Vector2d& V_meas,
                                                      const Eigen::Vector2d& E_applied, double dt) {
  if (!V_meas.allFinite() || !E_applied.allFinite() || !std::isfinite(dt) || dt <= 0.0) {
    return DisturbanceObserverStatus::invalid_input;
  }
  if (!has_previous_) {
    V_previous_ = V_meas;
    has_previous_ = true;
    return DisturbanceObserverStatus::baseline_set;
  }
  if (dt != dt_of_a_) {  // a loop at a fixed period pays the exponential once
    a_ = 1.0 - (-K_O_ * dt).exp();
    dt_of_a_ = dt;
  }
  // The bridges clip as the simulator and the controllers do: |E| ≤ supply_voltage.
  const Eigen::Vector2d E = E_applied.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
  const Eigen::Vector2d tau_V = tau_from_E_ * E;                          // [N, N·m]
  const Eigen::Vector2d damping = B_V_ * (0.5 * (V_meas + V_previous_));  // B_V·V, trapezoid
  d_ = M_V_ * (V_meas - V_previous_) / dt - (tau_V - damping);  // Δp/dt − (τ_V − B_V·V)
  r_ = (r_.array() + a_ * (d_ - r_).array()).matrix();          // r += a∘(d − r)
  V_previous_ = V_meas;
  return DisturbanceObserverStatus::ok;
}

DisturbanceObserverStatus DisturbanceObserver::updateFromWheelSpeeds(
    const Eigen::Vector2d& W_meas, const Eigen::Vector2d& E_applied, double dt) {
  return update(T_VW_ * W_meas, E_applied, dt);  // V = ᵛT_W·W
}

void DisturbanceObserver::reset() {
  has_previous_ = false;
  r_.setZero();
  d_.setZero();
}

void DisturbanceObserver::setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V) {
  M_V_ = M_V;
  B_V_ = B_V;
}

}  // namespace diff_drive_can
