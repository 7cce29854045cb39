// Schroeder-phased multi-sines on disjoint lines, scaled to the limits on the prior model.
#include "diff_drive_can/core/identification/excitation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/model/state_equation.h"

namespace diff_drive_can {

namespace {

constexpr double kPeakSearchStep = 1e-3;  ///< [s] sampling of one period to find a peak
constexpr double kSimulationStep = 1e-3;  ///< [s] RK4 step of the prior model

/// Lines k/T in [f_min, f_max], alternately to channel 0 and 1.
std::vector<int> channelLines(const ExcitationParameters& p, int channel) {
  std::vector<int> lines;
  const int k_min = static_cast<int>(std::ceil(p.min_frequency * p.period - 1e-9));
  const int k_max = static_cast<int>(std::floor(p.max_frequency * p.period + 1e-9));
  for (int k = std::max(k_min, 1); k <= k_max; ++k) {
    if ((k - k_min) % 2 == channel) lines.push_back(k);
  }
  return lines;
}

}  // namespace

std::vector<std::string> ExcitationParameters::validate() const {
  std::vector<std::string> errors;
  auto positive = [&](const char* key, double value) {
    if (std::isfinite(value) && value > 0.0) return;
    std::ostringstream m;
    m << key << " = " << value << " must be a finite number > 0";
    errors.push_back(m.str());
  };
  positive("period", period);
  positive("min_frequency", min_frequency);
  positive("max_frequency", max_frequency);
  positive("max_linear_velocity", max_linear_velocity);
  positive("max_angular_velocity", max_angular_velocity);
  positive("max_linear_acceleration", max_linear_acceleration);
  positive("max_angular_acceleration", max_angular_acceleration);
  positive("max_voltage", max_voltage);
  if (!(fade_time >= 0.0) || !std::isfinite(fade_time)) {
    errors.push_back("fade_time = " + std::to_string(fade_time) + " must be >= 0");
  }
  if (errors.empty() && channelLines(*this, 1).empty()) {
    std::ostringstream m;
    m << "min_frequency .. max_frequency = " << min_frequency << " .. " << max_frequency
      << " Hz holds fewer than 2 lines k/period (period = " << period << " s)";
    errors.push_back(m.str());
  }
  return errors;
}

Multisine::Multisine(const std::vector<int>& lines, double period) {
  const double K = static_cast<double>(lines.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const double k = static_cast<double>(i + 1);
    omega_.push_back(2.0 * M_PI * lines[i] / period);
    phase_.push_back(-M_PI * k * (k - 1.0) / K);
  }
  double peak = 0.0;
  for (double t = 0.0; t < period; t += kPeakSearchStep) peak = std::max(peak, std::abs(value(t)));
  gain_ = peak > 0.0 ? 1.0 / peak : 0.0;
}

double Multisine::value(double t) const {
  double sum = 0.0;
  for (std::size_t i = 0; i < omega_.size(); ++i) {
    sum += omega_[0] / omega_[i] * std::cos(omega_[i] * t + phase_[i]);  // amplitude ∝ 1/f
  }
  return gain_ * sum;
}

VoltageExcitation::VoltageExcitation(const ExcitationParameters& params,
                                     const RobotParameters& prior)
    : params_(params),
      prior_(prior),
      E_from_tau_(voltageToTauV(prior).inverse()),
      u_f_(channelLines(params, 0), params.period),
      u_theta_(channelLines(params, 1), params.period) {
  // The response is linear in the amplitudes: scale each channel to its own limits, then
  // both together to the voltage limit (and once more for the small coupling M12, B12).
  amplitude_ = Eigen::Vector2d::Ones();
  for (int pass = 0; pass < 3; ++pass) {
    const Peaks p = simulatePeaks();
    const double k_f =
        std::min(params_.max_linear_velocity / p.v, params_.max_linear_acceleration / p.v_dot);
    const double k_theta =
        std::min(params_.max_angular_velocity / p.w, params_.max_angular_acceleration / p.w_dot);
    amplitude_(0) *= k_f;
    amplitude_(1) *= k_theta;
    const Peaks q = simulatePeaks();
    if (q.E > params_.max_voltage) amplitude_ *= params_.max_voltage / q.E;
  }
  peaks_ = simulatePeaks();
  const double over =
      std::max({peaks_.v / params_.max_linear_velocity, peaks_.w / params_.max_angular_velocity,
                peaks_.v_dot / params_.max_linear_acceleration,
                peaks_.w_dot / params_.max_angular_acceleration, 1.0});
  amplitude_ /= over;  // the coupled response may still touch a limit: stay inside all
  peaks_ = simulatePeaks();
}

Eigen::Vector2d VoltageExcitation::voltage(double t) const {
  const double fade = params_.fade_time > 0.0 ? std::min(1.0, t / params_.fade_time) : 1.0;
  const Eigen::Vector2d tau(amplitude_(0) * u_f_.value(t), amplitude_(1) * u_theta_.value(t));
  return fade * (E_from_tau_ * tau);
}

VoltageExcitation::Peaks VoltageExcitation::simulatePeaks() const {
  // From rest through the fade and one full period after it.
  const StateModel model = makeStateModel(prior_);
  StateVector x = StateVector::Zero();
  Peaks p;
  const double t_end = params_.fade_time + 2.0 * params_.period;
  for (double t = 0.0; t < t_end; t += kSimulationStep) {
    const Eigen::Vector2d E = voltage(t);
    const StateVector x_dot = stateDerivative(model, x, E);
    p.v = std::max(p.v, std::abs(x(0)));
    p.w = std::max(p.w, std::abs(x(1)));
    p.v_dot = std::max(p.v_dot, std::abs(x_dot(0)));
    p.w_dot = std::max(p.w_dot, std::abs(x_dot(1)));
    p.E = std::max(p.E, E.cwiseAbs().maxCoeff());
    x = rk4Step(model, x, E, kSimulationStep);
  }
  return p;
}

}  // namespace diff_drive_can
