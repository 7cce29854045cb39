// The base controller's per-period math, after the TwistLimiter in the data flow:
//   V_ref, V'_ref (limited twist and its derivative) + W_meas (measured wheel speeds)
//     → W_ref = ᵂT_V·V_ref                                   wheel-speed reference
//     → E_ff  = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·(M_V·V'_ref + B_V·V_ref)   seed's inverse dynamics in V
//     → E     = sat(E_ff + k_p·e + k_i·∫e dt),  e = W_ref − W_meas,  |E| ≤ supply_voltage
// E_ff alone makes the nominal model (seed's state equation) follow V_ref; at steady state
// steadyStateTwist(p, E_ff) = V_ref. The per-wheel PI removes what the model gets wrong.
// Anti-windup by conditional integration: a wheel's integrator does not move while its
// command is saturated in the direction the integration would push, and its authority is
// bounded to |k_i·∫e dt| ≤ supply_voltage. Saturation is per wheel (clipping).
// Pure: dt is passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

struct WheelSpeedControllerParameters {
  double kp = 0.5;         ///< proportional gain k_p [V·s/rad], ≥ 0
  double ki = 5.0;         ///< integral gain k_i [V/rad], ≥ 0
  bool open_loop = false;  ///< feed-forward only: E = sat(E_ff), integrators held at 0
  /// false: PI only, the feed-forward term is dropped: E = sat(k_p·e + k_i·∫e dt), E_ff = 0
  /// (for comparison with the same gains, bench/tracking.cpp). Not together with open_loop.
  bool feed_forward = true;

  /// One message per invalid parameter ("wheel_speed_controller/kp = -1 must be >= 0").
  std::vector<std::string> validate(const std::string& prefix = "wheel_speed_controller/") const;
};

enum class WheelSpeedControllerStatus {
  ok,
  invalid_reference,  ///< V_ref or V'_ref not finite: E = 0, integrators held
  invalid_period,     ///< dt ≤ 0 or not finite: E computed, integrators held
  invalid_feedback,   ///< a W_meas entry not finite: that wheel runs feed-forward + held
                      ///< integrator, the other wheel is unaffected
};

/// Everything one period computed; index 0 = right wheel (D), 1 = left wheel (E).
struct WheelSpeedControllerOutput {
  Eigen::Vector2d W_ref = Eigen::Vector2d::Zero();       ///< ᵂT_V·V_ref [rad/s]
  Eigen::Vector2d E_ff = Eigen::Vector2d::Zero();        ///< feed-forward voltage [V] (0: off)
  Eigen::Vector2d error = Eigen::Vector2d::Zero();       ///< e = W_ref − W_meas [rad/s]
  Eigen::Vector2d integrator = Eigen::Vector2d::Zero();  ///< k_i·∫e dt after this period [V]
  Eigen::Vector2d E = Eigen::Vector2d::Zero();           ///< saturated command [V]
  std::array<bool, 2> saturated{{false, false}};         ///< |unsaturated E| > supply
  std::array<bool, 2> feedback_valid{{true, true}};      ///< W_meas entry finite
  WheelSpeedControllerStatus status = WheelSpeedControllerStatus::ok;
};

class WheelSpeedController {
 public:
  /// Precomputes ᵂT_V, M_V, B_V and [(ᵂT_V)ᵀ·ρ·K_W]⁻¹ from `robot`.
  /// @pre robot.validate() and params.validate() are empty (checked at start-up).
  WheelSpeedController(const RobotParameters& robot, const WheelSpeedControllerParameters& params);

  /// One control period of dt [s]: V_ref [m/s, rad/s], V_dot_ref [m/s², rad/s²],
  /// W_meas [rad/s] (right, left).
  WheelSpeedControllerOutput update(const Eigen::Vector2d& V_ref, const Eigen::Vector2d& V_dot_ref,
                                    const Eigen::Vector2d& W_meas, double dt);

  /// W_ref = ᵂT_V·V_ref [rad/s]. (Defined here, as feedForward, so that update() inlines them.)
  Eigen::Vector2d wheelReference(const Eigen::Vector2d& V_ref) const { return T_WV_ * V_ref; }
  /// E_ff = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·(M_V·V'_ref + B_V·V_ref) [V] (unsaturated).
  Eigen::Vector2d feedForward(const Eigen::Vector2d& V_ref,
                              const Eigen::Vector2d& V_dot_ref) const {
    return E_from_tau_ * (M_V_ * V_dot_ref + B_V_ * V_ref);  // τ_V = M_V·V' + B_V·V
  }

  /// Replaces the feed-forward's M_V and B_V (those computed from robot_model) with identified
  /// ones (identification.h). @pre both symmetric positive definite (checked at start-up).
  void setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V);

  /// New gains between two update() calls. The integrators hold k_i·∫e dt in volts, so a new
  /// k_i changes the slope of the integral, not its value: the voltage does not jump; a new k_p
  /// changes k_p·e at once. open_loop turned on zeroes the integrators (held at 0 while open).
  /// @pre params.validate() is empty.
  void setParameters(const WheelSpeedControllerParameters& params);

  /// Zeroes both integrators (e.g. when the motors were disabled or the robot e-stopped).
  void reset();
  const Eigen::Vector2d& integrator() const { return integrator_; }  ///< [V]
  const WheelSpeedControllerParameters& parameters() const { return params_; }

 private:
  WheelSpeedControllerParameters params_;
  Eigen::Matrix2d T_WV_;        ///< ᵂT_V [rad/m, rad]
  Eigen::Matrix2d M_V_;         ///< M_V [kg, kg·m, kg·m²]
  Eigen::Matrix2d B_V_;         ///< B_V [N·s/m, N·s, N·m·s/rad]
  Eigen::Matrix2d E_from_tau_;  ///< [(ᵂT_V)ᵀ·ρ·K_W]⁻¹ [V/N, V/(N·m)]
  double voltage_limit_;        ///< supply_voltage [V]
  Eigen::Vector2d integrator_ = Eigen::Vector2d::Zero();  ///< k_i·∫e dt per wheel [V]
};

}  // namespace diff_drive_can
