// When an identification run stops (excitation_guard.h).
#include "diff_drive_can/core/identification/excitation_guard.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

std::vector<std::string> ExcitationGuardParameters::validate(const std::string& prefix) const {
  // The keys excite reads (the limits under base_controller's names).
  ParameterCheck check(prefix);
  check.positive("limits/linear/x/max_velocity", max_linear_velocity);
  check.positive("limits/angular/z/max_velocity", max_angular_velocity);
  check.positive("abort_fraction", abort_fraction);
  check.positive("state_timeout", state_timeout);
  check.positive("speed_window", speed_window);
  check.positive("duration", duration);
  check.nonNegative("fade_time", fade_time);
  return check.errors();
}

const char* toString(ExcitationVerdict v) {
  switch (v) {
    case ExcitationVerdict::run:
      return "run";
    case ExcitationVerdict::finished:
      return "finished";
    case ExcitationVerdict::overspeed:
      return "overspeed";
    case ExcitationVerdict::states_lapsed:
      return "states_lapsed";
  }
  return "unknown";
}

ExcitationGuard::ExcitationGuard(const ExcitationGuardParameters& params,
                                 const Eigen::Matrix2d& T_VW)
    : params_(params), T_VW_(T_VW), fade_out_(std::max(params.fade_time, 1.0)) {}

void ExcitationGuard::addWheelAngles(int64_t stamp_ns, const Eigen::Vector2d& phi,
                                     int64_t receipt_ns) {
  has_state_ = true;
  last_receipt_ns_ = receipt_ns;
  const double dt = 1e-9 * static_cast<double>(stamp_ns - anchor_stamp_ns_);  // [s]
  if (has_anchor_ && dt < params_.speed_window) return;
  if (has_anchor_) V_meas_ = T_VW_ * (phi - phi_anchor_) / dt;
  has_anchor_ = true;
  anchor_stamp_ns_ = stamp_ns;
  phi_anchor_ = phi;
}

double ExcitationGuard::sinceLastState(int64_t now_ns) const {
  return has_state_ ? 1e-9 * static_cast<double>(now_ns - last_receipt_ns_) : 0.0;
}

ExcitationVerdict ExcitationGuard::check(double t, int64_t now_ns) {
  if (t >= params_.duration + fade_out_) return ExcitationVerdict::finished;
  v_peak_ = std::max(v_peak_, std::abs(V_meas_(0)));
  w_peak_ = std::max(w_peak_, std::abs(V_meas_(1)));
  if (std::abs(V_meas_(0)) > params_.abort_fraction * params_.max_linear_velocity ||
      std::abs(V_meas_(1)) > params_.abort_fraction * params_.max_angular_velocity) {
    return ExcitationVerdict::overspeed;
  }
  if (!has_state_ || sinceLastState(now_ns) > params_.state_timeout) {
    return ExcitationVerdict::states_lapsed;
  }
  return ExcitationVerdict::run;
}

double ExcitationGuard::gain(double t) const {
  if (t <= params_.duration) return 1.0;
  return std::max(0.0, 1.0 - (t - params_.duration) / fade_out_);
}

}  // namespace diff_drive_can
