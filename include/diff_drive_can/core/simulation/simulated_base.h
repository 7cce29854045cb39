// The simulated robot behind the two motor controllers: the seed's 5th-order state equation
// [V'; q'] = f([V; q], E) augmented with the path length s (s' = v), so that the wheel angles
// are φ = ᵂT_V·[s θ]ᵀ (the integral of W = ᵂT_V·V); encoder quantisation of φ; motor currents
// i = ρ·(E − K_W·W); the supply limit |E| ≤ supply_voltage; an external generalised force on
// the body (a push, a wall). Pure: dt passed in, no clocks.
//
// External force: F_ext = [F_x τ_z]ᵀ in the body frame [N, N·m], acting at the axle centre,
// enters Newton/Euler beside the wheels' effort, J_V·V' + β_V·V = F_V + F_ext, and therefore
// the model in V as M_V·V' + B_V·V = τ_V + F_ext, i.e. V' = A_VV·V + B_VE·E + M_V⁻¹·F_ext.
// A body-frame lateral force needs no term: the wheels' no-slip constraint takes it.
#pragma once

#include <array>
#include <cstdint>

#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/model/state_equation.h"

namespace diff_drive_can {

/// What a motor controller's H-bridge does with its armature.
enum class BridgeMode : uint8_t {
  drive,  ///< apply the commanded voltage (clipped to the supply)
  brake,  ///< armature shorted: E = 0 (dynamic braking through ρ·K_W²)
  coast,  ///< bridge off: i = 0, i.e. E equals the back-EMF K_W·ω
};

/// A wall across the world x axis: a stiff spring-damper that stops the axle centre at x = x.
/// It pushes only while the body penetrates (x_body > x) and never pulls:
///   f_x = −max(0, k·(x_body − x) + c·x_body')  (world frame), F_ext += (ᑫT_V)ᵀ·[f_x 0 0]ᵀ
/// = [f_x·cosθ, 0]ᵀ (acting at the axle centre: no torque). Evaluated in every RK4 stage.
/// The defaults stop the default robot (M11 = 8.2 kg) with ω_n = √(k/M11) ≈ 78 rad/s, damping
/// ratio c/(2√(k·M11)) ≈ 0.7, and a 50 N push compresses it 1 mm.
struct SimulatedWall {
  double x = 0.0;            ///< position of the wall in the world frame [m]
  double stiffness = 5.0e4;  ///< k [N/m], > 0
  double damping = 900.0;    ///< c [N·s/m], ≥ 0
};

class SimulatedBase {
 public:
  /// @param encoder_counts_per_rev encoder counts per MOTOR revolution (after quadrature);
  ///        counts per wheel revolution = encoder_counts_per_rev · gear_ratio.
  SimulatedBase(const RobotParameters& p, double encoder_counts_per_rev);

  /// Advances the model by dt [s] with each wheel's bridge mode and commanded voltage [V].
  void step(const std::array<BridgeMode, 2>& mode, const Eigen::Vector2d& E_command, double dt);

  /// External generalised force F_ext = [F_x τ_z]ᵀ on the body, body frame [N, N·m], held over
  /// the following steps until set again (zero-order hold). Default zero.
  void setExternalForce(const Eigen::Vector2d& F_ext) { F_ext_ = F_ext; }
  const Eigen::Vector2d& externalForce() const { return F_ext_; }  ///< as set [N, N·m]
  /// Puts a wall in the world (replacing any earlier one); removeWall() takes it away.
  void setWall(const SimulatedWall& wall);
  void removeWall() { has_wall_ = false; }
  /// The wall's generalised force on the body at the current state, body frame [N, N·m]
  /// (zero without a wall or out of contact).
  Eigen::Vector2d wallForce() const { return wallForceAt(x_); }
  /// Everything external at the current state: externalForce() + wallForce() [N, N·m].
  Eigen::Vector2d totalExternalForce() const { return F_ext_ + wallForce(); }

  const StateVector& state() const { return x_; }         ///< [v ω x y θ]
  Eigen::Vector2d twist() const { return x_.head<2>(); }  ///< V = [v ω]
  Eigen::Vector2d wheelSpeeds() const;                    ///< W = ᵂT_V·V [rad/s]
  Eigen::Vector2d wheelAngles() const;                    ///< φ = ᵂT_V·[s θ]ᵀ [rad]
  /// Encoder counts floor(φ·counts_per_rad), wrapped to int32 as a controller's counter does.
  std::array<int32_t, 2> encoderTicks() const;
  double ticksPerRadian(int wheel) const { return ticks_per_rad_[wheel]; }
  /// Armature voltages applied in the last step [V] and whether they were clipped.
  const Eigen::Vector2d& appliedVoltage() const { return E_applied_; }
  const std::array<bool, 2>& saturated() const { return saturated_; }
  /// Armature currents i = ρ·(E − K_W·W) at the current state with the last applied E [A].
  Eigen::Vector2d currents() const;

 private:
  Eigen::Vector2d wallForceAt(const StateVector& x) const;

  RobotParameters p_;
  StateModel model_;
  Eigen::Matrix2d T_WV_;
  Eigen::Matrix2d rho_, K_W_;
  Eigen::Matrix2d M_V_inv_;  ///< M_V⁻¹, for the external force's V' = M_V⁻¹·F_ext
  std::array<double, 2> ticks_per_rad_;
  StateVector x_ = StateVector::Zero();
  double s_ = 0.0;  ///< path length ∫v dt [m]
  Eigen::Vector2d E_applied_ = Eigen::Vector2d::Zero();
  std::array<bool, 2> saturated_{{false, false}};
  Eigen::Vector2d F_ext_ = Eigen::Vector2d::Zero();  ///< [N, N·m], body frame
  SimulatedWall wall_;
  bool has_wall_ = false;
};

}  // namespace diff_drive_can
