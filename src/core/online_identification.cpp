// Online RLS of τ_V = Φ_V·P on streamed samples and the drift verdict: see
// online_identification.h.
#include "diff_drive_can/online_identification.h"

#include <cmath>
#include <limits>

#include "diff_drive_can/parameter_check.h"
#include "diff_drive_can/robot_dynamics.h"

namespace diff_drive_can {

namespace {

/// The base's usual speeds [m/s, rad/s]: the RLS weighs each channel's rows by 1/(B_ii·V_i).
const Eigen::Vector2d kReferenceTwist(0.5, 1.5);

}  // namespace

std::vector<std::string> OnlineIdentificationParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.append(rls.validate(prefix));
  for (const std::string& e : regression.validate()) c.append({prefix + e});
  c.positive("drift_fraction", drift_fraction);
  c.atMost("drift_fraction", drift_fraction, 10.0);
  c.inRange("min_updates", min_updates, 1, std::numeric_limits<int32_t>::max());
  c.atLeast("buffer_time", buffer_time, 2.0 * regression.differentiator.half_window,
            "a whole Savitzky-Golay window");
  c.inRange("batch", batch, 1, 1000);
  return c.errors();
}

const char* toString(DriftStatus s) {
  switch (s) {
    case DriftStatus::warming_up:
      return "warming up";
    case DriftStatus::matches:
      return "matches the model";
    case DriftStatus::drifted:
      return "drifted from the model";
  }
  return "?";
}

std::string DriftVerdict::driftedNames() const {
  std::string names;
  for (int j = 0; j < 6; ++j) {
    if (!drifted[j]) continue;
    if (!names.empty()) names += ' ';
    names += parameterName(j);
  }
  return names;
}

OnlineIdentification::OnlineIdentification(const RobotParameters& robot,
                                           const Eigen::Matrix2d& M_model,
                                           const Eigen::Matrix2d& B_model,
                                           const OnlineIdentificationParameters& params)
    : robot_(robot),
      params_(params),
      P_model_(parameterVector(M_model, B_model)),
      scale_(parameterScale(M_model, B_model)),
      rls_(P_model_, scale_, B_model.diagonal().cwiseProduct(kReferenceTwist), params.rls),
      last_row_t_(-std::numeric_limits<double>::infinity()) {}

void OnlineIdentification::addVoltage(double t, const Eigen::Vector2d& E) {
  if (!voltages_.empty() && t <= voltages_.back().t) return;
  voltages_.push_back({t, E});
  // Without encoder samples (controllers offline) only the voltage in force is needed.
  while (voltages_.size() > 1 && voltages_[1].t <= t - params_.buffer_time) voltages_.pop_front();
}

int OnlineIdentification::addEncoder(double t, const Eigen::Vector2d& phi) {
  if (!encoders_.empty() && t <= encoders_.back().t) return 0;
  encoders_.push_back({t, phi});
  while (encoders_.front().t < t - params_.buffer_time) encoders_.pop_front();
  // Keep the voltage in force at the oldest encoder sample.
  while (voltages_.size() > 1 && voltages_[1].t <= encoders_.front().t) voltages_.pop_front();
  if (++pending_ < params_.batch) return 0;
  pending_ = 0;
  const std::vector<EncoderSample> e(encoders_.begin(), encoders_.end());
  const std::vector<VoltageSample> v(voltages_.begin(), voltages_.end());
  int n = 0;
  for (const RegressionSample& s : regressionSamples(e, v, robot_, params_.regression)) {
    if (s.t <= last_row_t_) continue;
    last_row_t_ = s.t;
    rls_.update(s.V, s.V_dot, s.tau_V);
    ++n;
  }
  return n;
}

DriftVerdict OnlineIdentification::drift() const {
  DriftVerdict d;
  d.updates = rls_.updates();
  d.relative_error = (rls_.parameters() - P_model_).cwiseQuotient(scale_);
  bool any = false;
  for (int j = 0; j < 6; ++j) {
    d.drifted[j] = std::abs(d.relative_error(j)) > params_.drift_fraction;
    any = any || d.drifted[j];
  }
  if (d.updates < static_cast<uint64_t>(params_.min_updates)) {
    d.status = DriftStatus::warming_up;
  } else {
    d.status = any ? DriftStatus::drifted : DriftStatus::matches;
  }
  return d;
}

}  // namespace diff_drive_can
