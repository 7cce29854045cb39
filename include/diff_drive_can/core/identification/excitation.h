// Persistently exciting, bounded input for identification.h: two multi-sines (Schroeder
// phases, low crest factor) on disjoint frequency lines k/T in [f_min, f_max], one on each
// channel of the generalised effort, mapped to voltages through the prior model:
//   τ_V,ref(t) = [a_f·u_f(t), a_θ·u_θ(t)]ᵀ,   E(t) = [(ᵂT_V)ᵀ·ρ·K_W]⁻¹·τ_V,ref(t)
//   u(t) = Σₖ (f₁/fₖ)·cos(2π·fₖ·t + φₖ)/peak,  φₖ = −π·k·(k − 1)/K (Schroeder), |u| ≤ 1
// The 1/f amplitudes put the speed in the slow lines and the acceleration in the fast ones:
// with equal amplitudes the lines above the robot's corner frequency (B/M/2π = 1.3 Hz for
// robot.yaml) use up the acceleration limit while v stays at a tenth of its limit.
// Disjoint lines make the two channels uncorrelated over a period T, so v and ω (and their
// derivatives) are excited independently: the condition Φ_V needs. The amplitudes a_f, a_θ
// are the largest for which the prior model (state equation, from rest) keeps |v|, |ω|, |v'|,
// |ω'| and |E| within the limits over one period; a fade of `fade_time` at the start keeps the
// first voltage at 0. The real robot differs from the prior: keep a margin in the limits.
// Pure: t passed in, no clocks.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

struct ExcitationParameters {
  double period = 10.0;                   ///< T [s]: frequency resolution 1/T
  double min_frequency = 0.2;             ///< f_min [Hz]
  double max_frequency = 3.0;             ///< f_max [Hz]
  double fade_time = 1.0;                 ///< [s] linear fade-in of the amplitude
  double max_linear_velocity = 0.6;       ///< |v| limit [m/s]
  double max_angular_velocity = 2.0;      ///< |ω| limit [rad/s]
  double max_linear_acceleration = 0.8;   ///< |v'| limit [m/s²]
  double max_angular_acceleration = 3.0;  ///< |ω'| limit [rad/s²]
  double max_voltage = 9.0;               ///< |e_D|, |e_E| limit [V]

  /// One message per invalid parameter, naming it.
  std::vector<std::string> validate() const;
};

/// One unit-peak multi-sine on the frequency lines k/T, k in `lines`.
class Multisine {
 public:
  Multisine(const std::vector<int>& lines, double period);
  double value(double t) const;  ///< |value| ≤ 1 (peak normalised over one period)

 private:
  std::vector<double> omega_;  ///< [rad/s]
  std::vector<double> phase_;  ///< [rad]
  double gain_ = 1.0;
};

class VoltageExcitation {
 public:
  /// @pre params.validate() and prior.validate() are empty.
  VoltageExcitation(const ExcitationParameters& params, const RobotParameters& prior);

  Eigen::Vector2d voltage(double t) const;  ///< E(t) = [e_D e_E] [V], t ≥ 0 [s]
  /// a_f [N], a_θ [N·m]: the amplitudes on the two channels of τ_V.
  const Eigen::Vector2d& amplitude() const { return amplitude_; }
  /// Peaks over one period of the prior model's response: |v|, |ω|, |v'|, |ω'|, max |E|.
  struct Peaks {
    double v = 0, w = 0, v_dot = 0, w_dot = 0, E = 0;
  };
  const Peaks& predictedPeaks() const { return peaks_; }

 private:
  Peaks simulatePeaks() const;

  ExcitationParameters params_;
  RobotParameters prior_;
  Eigen::Matrix2d E_from_tau_;  ///< [(ᵂT_V)ᵀ·ρ·K_W]⁻¹ [V/N, V/(N·m)]
  Multisine u_f_, u_theta_;
  Eigen::Vector2d amplitude_ = Eigen::Vector2d::Ones();
  Peaks peaks_;
};

}  // namespace diff_drive_can
