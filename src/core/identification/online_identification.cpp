// Online RLS of τ_V = Φ_V·P on streamed samples and the drift verdict: see
// online_identification.h.
#include "diff_drive_can/core/identification/online_identification.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {

/// The base's usual speeds [m/s, rad/s]: the RLS weighs each channel's rows by 1/(B_ii·V_i).
const Eigen::Vector2d kReferenceTwist(0.5, 1.5);

/// The regular clock the encoder stamps came from (online_identification.h, timing gate).
struct RegularClock {
  std::vector<double> stamps;  ///< t_j [s]
  std::vector<double> grid;    ///< g_j = t₀ + n_j·T [s]
  double jitter_variance = 0;  ///< σ_t² [s²]
};

/// T = the median interval, n_j − n_{j−1} = max(1, round(d_j/T)), g_j = t₀ + n_j·T; σ_t² over
/// the intervals ≤ h.
RegularClock regularClock(const std::vector<EncoderSample>& e, double half_window) {
  RegularClock c;
  c.stamps.resize(e.size());
  for (std::size_t j = 0; j < e.size(); ++j) c.stamps[j] = e[j].t;
  c.grid = c.stamps;
  if (e.size() < 2) return c;
  std::vector<double> d(e.size() - 1);
  for (std::size_t j = 1; j < e.size(); ++j) d[j - 1] = c.stamps[j] - c.stamps[j - 1];
  std::vector<double> sorted = d;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  const double T = *mid;
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t j = 1; j < e.size(); ++j) {
    const double periods = std::max(1.0, std::round(d[j - 1] / T));
    c.grid[j] = c.grid[j - 1] + periods * T;
    if (d[j - 1] > half_window) continue;  // a gap no window spans (savitzky_golay.h)
    sum += (d[j - 1] - periods * T) * (d[j - 1] - periods * T);
    ++count;
  }
  c.jitter_variance = count > 0 ? 0.5 * sum / static_cast<double>(count) : 0.0;
  return c;
}

/// The selected parameters' names, space-separated.
std::string names(const std::array<bool, 6>& selected) {
  std::string out;
  for (int j = 0; j < 6; ++j) {
    if (!selected[j]) continue;
    if (!out.empty()) out += ' ';
    out += parameterName(j);
  }
  return out;
}

/// noise/power, 0 without noise (also without power: nothing to attenuate), ∞ with noise only.
double ratio(double noise, double power) {
  if (!(noise > 0.0)) return 0.0;
  return power > 0.0 ? noise / power : std::numeric_limits<double>::infinity();
}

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
    case DriftStatus::too_poor_to_judge:
      return "record too poor to judge";
  }
  return "?";
}

std::string DriftVerdict::driftedNames() const { return names(drifted); }

std::string DriftVerdict::unjudgeableNames() const {
  std::array<bool, 6> not_judgeable{};
  for (int j = 0; j < 6; ++j) not_judgeable[j] = !judgeable[j];
  return names(not_judgeable);
}

double DriftVerdict::largestUnjudgeableBias() const {
  double largest = 0.0;
  for (int j = 0; j < 6; ++j) {
    if (!judgeable[j]) largest = std::max(largest, predicted_bias(j));
  }
  return largest;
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
  const RegularClock clock = regularClock(e, params_.regression.differentiator.half_window);
  const Eigen::Matrix2d T_vw = T_VW(robot_.geometry);
  std::vector<double> phi_D(e.size()), phi_E(e.size());
  for (std::size_t k = 0; k < e.size(); ++k) {
    phi_D[k] = e[k].phi(0);
    phi_E[k] = e[k].phi(1);
  }
  const double lambda = params_.rls.forgetting_factor;
  SavitzkyGolayWeights w;
  int n = 0;
  for (const RegressionSample& s : regressionSamples(e, v, robot_, params_.regression)) {
    if (s.t <= last_row_t_) continue;
    last_row_t_ = s.t;
    rls_.update(s.V, s.V_dot, s.tau_V);
    ++n;
    // The timing gate: this row's V, V' again with its samples on the regular clock.
    const std::size_t k = static_cast<std::size_t>(
        std::lower_bound(clock.stamps.begin(), clock.stamps.end(), s.t) - clock.stamps.begin());
    if (!savitzkyGolayWeights(clock.grid, k, params_.regression.differentiator, w)) continue;
    const Eigen::Vector3d d_D = w.apply(phi_D), d_E = w.apply(phi_E);
    const Eigen::Vector2d u_V = s.V - T_vw * Eigen::Vector2d(d_D(1), d_E(1));
    const Eigen::Vector2d u_V_dot = s.V_dot - T_vw * Eigen::Vector2d(d_D(2), d_E(2));
    noise_V_dot_ = lambda * noise_V_dot_ + u_V_dot.cwiseAbs2();
    power_V_dot_ = lambda * power_V_dot_ + s.V_dot.cwiseAbs2();
    noise_V_ = lambda * noise_V_ + u_V.cwiseAbs2();
    power_V_ = lambda * power_V_ + s.V.cwiseAbs2();
    sigma2_sum_ = lambda * sigma2_sum_ + clock.jitter_variance;
    row_weight_sum_ = lambda * row_weight_sum_ + 1.0;
  }
  return n;
}

DriftVerdict OnlineIdentification::drift() const {
  DriftVerdict d;
  d.updates = rls_.updates();
  d.relative_error = (rls_.parameters() - P_model_).cwiseQuotient(scale_);
  const double a_v = ratio(noise_V_dot_(0), power_V_dot_(0));
  const double a_w = ratio(noise_V_dot_(1), power_V_dot_(1));
  const double b_v = ratio(noise_V_(0), power_V_(0));
  const double b_w = ratio(noise_V_(1), power_V_(1));
  d.predicted_bias << a_v, std::max(a_v, a_w), a_w, b_v, std::max(b_v, b_w), b_w;
  d.stamp_sigma = row_weight_sum_ > 0.0 ? std::sqrt(sigma2_sum_ / row_weight_sum_) : 0.0;
  bool any_drifted = false, all_judgeable = true;
  for (int j = 0; j < 6; ++j) {
    d.judgeable[j] = d.predicted_bias(j) <= 0.5 * params_.drift_fraction;
    d.drifted[j] = d.judgeable[j] && std::abs(d.relative_error(j)) > params_.drift_fraction;
    any_drifted = any_drifted || d.drifted[j];
    all_judgeable = all_judgeable && d.judgeable[j];
  }
  if (d.updates < static_cast<uint64_t>(params_.min_updates)) {
    d.status = DriftStatus::warming_up;
  } else if (any_drifted) {
    d.status = DriftStatus::drifted;
  } else {
    d.status = all_judgeable ? DriftStatus::matches : DriftStatus::too_poor_to_judge;
  }
  return d;
}

}  // namespace diff_drive_can
