// When an identification run (excite) stops: the rule that keeps a robot that differs from
// its prior model (excitation.h) from running away while it is driven open loop.
//   measured twist V = ᵂT_V⁻¹·Δφ/Δt = T_VW·(φ − φ_anchor)/(t − t_anchor), the wheel angles of
//     both-online wheel states over at least speed_window (consecutive samples' own speed
//     spikes when frames arrive in bursts); the anchor moves to each sample that closes a window
//   stop (overspeed)      when |v| > abort_fraction·max_linear_velocity
//                         or   |ω| > abort_fraction·max_angular_velocity
//   stop (states_lapsed)  when no both-online wheel state came for more than state_timeout
//   end  (finished)       at duration + fade_out, fade_out = max(fade_time, 1 s); the voltage's
//                         gain falls linearly from 1 at `duration` to 0 at the end
// The caller then sends 0 V with Enable = 0, Brake = 0: the controllers coast.
// Pure: times passed in ([ns] of one clock per kind, see the methods), no ROS, no clocks.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace diff_drive_can {

struct ExcitationGuardParameters {
  double max_linear_velocity = 0.6;   ///< v_max [m/s], base_controller's limits/linear/x
  double max_angular_velocity = 2.0;  ///< ω_max [rad/s], base_controller's limits/angular/z
  double abort_fraction = 1.5;        ///< stop beyond this multiple of a limit, > 0
  double state_timeout = 0.5;         ///< [s] no both-online wheel state this long: stop
  double speed_window = 0.05;         ///< [s] the measured twist's shortest window
  double duration = 40.0;             ///< [s] the excitation at full gain
  double fade_time = 1.0;             ///< [s] ExcitationParameters::fade_time (≥ 0)

  /// One message per invalid parameter, `prefix` + key (parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

enum class ExcitationVerdict : uint8_t {
  run,            ///< keep exciting
  finished,       ///< the run (with its fade-out) is over
  overspeed,      ///< the measured twist exceeds abort_fraction of a limit
  states_lapsed,  ///< no both-online wheel state for more than state_timeout
};
const char* toString(ExcitationVerdict v);

class ExcitationGuard {
 public:
  /// T_VW: V = T_VW·W (diff_drive_kinematics.h). @pre params.validate() is empty.
  ExcitationGuard(const ExcitationGuardParameters& params, const Eigen::Matrix2d& T_VW);

  /// A wheel state with both wheels online: angles φ = [φ_D φ_E] [rad] sampled at stamp_ns
  /// [ns, the samples' clock], received at receipt_ns [ns, the clock of check()].
  void addWheelAngles(int64_t stamp_ns, const Eigen::Vector2d& phi, int64_t receipt_ns);
  /// True once a both-online wheel state came (the run may start).
  bool hasStates() const { return has_state_; }

  /// The verdict at t [s] since the start of the run, now_ns [ns, the receipt clock]: the end
  /// first; else the peaks are updated, then the limits are checked, then the lapse.
  ExcitationVerdict check(double t, int64_t now_ns);
  /// The gain on the excitation's voltage at t [s]: 1 until duration, then linear to 0.
  double gain(double t) const;
  double fadeOut() const { return fade_out_; }  ///< [s]
  /// [s] since the last both-online wheel state at now_ns (0 before the first).
  double sinceLastState(int64_t now_ns) const;

  const Eigen::Vector2d& measuredTwist() const { return V_meas_; }  ///< [m/s, rad/s]
  double peakLinear() const { return v_peak_; }                     ///< max |v| [m/s]
  double peakAngular() const { return w_peak_; }                    ///< max |ω| [rad/s]

 private:
  ExcitationGuardParameters params_;
  Eigen::Matrix2d T_VW_;
  double fade_out_;
  bool has_state_ = false, has_anchor_ = false;
  int64_t last_receipt_ns_ = 0, anchor_stamp_ns_ = 0;
  Eigen::Vector2d phi_anchor_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d V_meas_ = Eigen::Vector2d::Zero();
  double v_peak_ = 0.0, w_peak_ = 0.0;
};

}  // namespace diff_drive_can
