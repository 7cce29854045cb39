// The simulated robot behind the two motor controllers: the seed's 5th-order state equation
// [V'; q'] = f([V; q], E) augmented with the path length s (s' = v), so that the wheel angles
// are φ = ᵂT_V·[s θ]ᵀ (the integral of W = ᵂT_V·V); encoder quantisation of φ; motor currents
// i = ρ·(E − K_W·W); the supply limit |E| ≤ supply_voltage. Pure: dt passed in, no clocks.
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

class SimulatedBase {
 public:
  /// @param encoder_counts_per_rev encoder counts per MOTOR revolution (after quadrature);
  ///        counts per wheel revolution = encoder_counts_per_rev · gear_ratio.
  SimulatedBase(const RobotParameters& p, double encoder_counts_per_rev);

  /// Advances the model by dt [s] with each wheel's bridge mode and commanded voltage [V].
  void step(const std::array<BridgeMode, 2>& mode, const Eigen::Vector2d& E_command, double dt);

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
  RobotParameters p_;
  StateModel model_;
  Eigen::Matrix2d T_WV_;
  Eigen::Matrix2d rho_, K_W_;
  std::array<double, 2> ticks_per_rad_;
  StateVector x_ = StateVector::Zero();
  double s_ = 0.0;  ///< path length ∫v dt [m]
  Eigen::Vector2d E_applied_ = Eigen::Vector2d::Zero();
  std::array<bool, 2> saturated_{{false, false}};
};

}  // namespace diff_drive_can
