// The disturbance observer: the generalised effort the seed's model does not explain, estimated
// from the measured twist and the applied voltages without differentiating the twist.
//
// Model (the seed's, doc/model.md) with an external effort τ_ext = [F_x τ_z]ᵀ on the body
// (body frame, at the axle centre) added to Newton/Euler, J_V·V' + β_V·V = F_V + τ_ext:
//   M_V·V' + B_V·V = τ_V + τ_ext,        τ_V = (ᵂT_V)ᵀ·ρ·K_W·E
// Generalised momentum p = M_V·V (M_V constant): p' = τ_V − B_V·V + τ_ext. The observer
// (a generalised-momentum observer, De Luca's residual) is
//   r = K_O·(p − p(0) − ∫₀ᵗ (τ_V − B_V·V + r) dt),    K_O = diag(k_v, k_ω) [1/s]
//   ⇒ r' = K_O·(τ_ext − r):  each axis a first-order lag of bandwidth k, r → τ_ext;
// a step of τ_ext is 63 % through after 1/k, 50 % after ln2/k.
// Discrete, one control period [t_{k−1}, t_k] of length dt, E held over it:
//   d_k = (M_V·(V_k − V_{k−1}) − (τ_V(E) − B_V·(V_k + V_{k−1})/2)·dt)/dt    momentum the model
//                                                       does not explain, per second [N, N·m]
//   r_k = r_{k−1} + a∘(d_k − r_{k−1}),    a = 1 − e^(−K_O·dt)
// which is r' = K_O·(d − r) solved exactly for d constant over the period. (The integral form
// above with r held over the period is the same recursion with a = K_O·dt, stable only for
// K_O·dt < 2; the exact a is stable for any dt and equals K_O·dt to first order.) Only the
// momentum difference enters, never V' itself; the encoders' quantisation enters as
// K_O·M_V·σ_V, not as M_V·σ_V/dt.
//
// Assumptions (doc/observer.md): the model's M_V, B_V and input matrix are right (what they get
// wrong reads as τ_ext: a 10 % error of B11 is 0.1·67.7·v N at cruise); E is the voltage the
// bridges applied, so E is clipped to ±supply_voltage here as they do, and a braked (E = 0) or
// coasting (E = K_W·W) bridge must be reported as such; the wheels do not slip (V = ᵛT_W·W).
// It cannot tell a push from a wall, a slope, a tow rope or a heavier payload: all are τ_ext.
// Pure: dt is passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

struct DisturbanceObserverParameters {
  /// K_O = diag(bandwidth_linear, bandwidth_angular) [1/s], > 0. The default 1/0.03 s: 63 % of a
  /// step in 30 ms, half of it in 21 ms, so that a collision at half the threshold's step is
  /// seen within 60 ms at a 100 Hz loop (doc/observer.md derives it).
  double bandwidth_linear = 1.0 / 0.03;
  double bandwidth_angular = 1.0 / 0.03;

  /// One message per invalid parameter ("disturbance_observer/bandwidth_linear = 0 must be > 0").
  std::vector<std::string> validate(const std::string& prefix = "disturbance_observer/") const;
};

enum class DisturbanceObserverStatus {
  ok,
  baseline_set,   ///< first sample after construction or reset(): V_{k−1} set, r unchanged
  invalid_input,  ///< V or E not finite, or dt ≤ 0 or not finite: nothing changes
};

class DisturbanceObserver {
 public:
  /// Precomputes ᵛT_W, M_V, B_V and (ᵂT_V)ᵀ·ρ·K_W from `robot`.
  /// @pre robot.validate() and params.validate() are empty (checked at start-up).
  DisturbanceObserver(const RobotParameters& robot, const DisturbanceObserverParameters& params);

  /// One period of dt [s]: V_meas = [v ω] [m/s, rad/s] at its end, E_applied [V] (right, left)
  /// the voltages held over it. Returns what was done; estimate() is r after it.
  DisturbanceObserverStatus update(const Eigen::Vector2d& V_meas, const Eigen::Vector2d& E_applied,
                                   double dt);
  /// The same with V_meas = ᵛT_W·W_meas, W_meas [rad/s] (right, left).
  DisturbanceObserverStatus updateFromWheelSpeeds(const Eigen::Vector2d& W_meas,
                                                  const Eigen::Vector2d& E_applied, double dt);

  /// r ≈ τ_ext = [F_x τ_z] [N, N·m], body frame.
  const Eigen::Vector2d& estimate() const { return r_; }
  /// d_k of the last period: the unfiltered mean unexplained effort [N, N·m] (noisy).
  const Eigen::Vector2d& unexplainedEffort() const { return d_; }

  /// Forgets the previous sample and zeroes r (after a gap, a restart, a lost controller).
  void reset();
  /// Replaces M_V and B_V (those computed from robot_model) with identified ones.
  /// @pre both symmetric positive definite (checked at start-up).
  void setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V);

 private:
  Eigen::Matrix2d T_VW_;                                  ///< ᵛT_W [m, m/rad]
  Eigen::Matrix2d M_V_;                                   ///< M_V [kg, kg·m, kg·m²]
  Eigen::Matrix2d B_V_;                                   ///< B_V [N·s/m, N·s, N·m·s/rad]
  Eigen::Matrix2d tau_from_E_;                            ///< (ᵂT_V)ᵀ·ρ·K_W [N/V, N·m/V]
  double voltage_limit_;                                  ///< supply_voltage [V]
  Eigen::Array2d K_O_;                                    ///< [1/s]
  Eigen::Array2d a_ = Eigen::Array2d::Zero();             ///< 1 − e^(−K_O·dt) for dt_of_a_
  double dt_of_a_ = 0.0;                                  ///< [s], 0: a not computed yet
  Eigen::Vector2d V_previous_ = Eigen::Vector2d::Zero();  ///< V_{k−1} [m/s, rad/s]
  bool has_previous_ = false;
  Eigen::Vector2d r_ = Eigen::Vector2d::Zero();  ///< [N, N·m]
  Eigen::Vector2d d_ = Eigen::Vector2d::Zero();  ///< [N, N·m]
};

}  // namespace diff_drive_can
