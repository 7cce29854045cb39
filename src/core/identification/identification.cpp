// Least-squares identification of M_V and B_V from τ_V = Φ_V·P (see identification.h).
#include "diff_drive_can/core/identification/identification.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

namespace {

/// Index of the voltage in force at t (the last one with stamp ≤ t), or −1 before the first.
long voltageIndexAt(const std::vector<VoltageSample>& voltages, double t) {
  const auto it =
      std::upper_bound(voltages.begin(), voltages.end(), t,
                       [](double value, const VoltageSample& v) { return value < v.t; });
  return static_cast<long>(it - voltages.begin()) - 1;
}

Eigen::Vector2d clipToSupply(const Eigen::Vector2d& E, double supply) {
  return E.cwiseMax(-supply).cwiseMin(supply);
}

/// R² and RMS of `residual` against `signal`, per channel.
ChannelFit channelFit(const std::vector<Eigen::Vector2d>& signal,
                      const std::vector<Eigen::Vector2d>& residual) {
  ChannelFit fit;
  const double n = static_cast<double>(signal.size());
  if (signal.empty()) return fit;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& s : signal) mean += s / n;
  Eigen::Vector2d ss_tot = Eigen::Vector2d::Zero(), ss_res = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < signal.size(); ++i) {
    ss_tot += (signal[i] - mean).cwiseAbs2();
    ss_res += residual[i].cwiseAbs2();
  }
  for (int c = 0; c < 2; ++c) {
    fit.r_squared(c) = ss_tot(c) > 0.0 ? 1.0 - ss_res(c) / ss_tot(c) : 0.0;
    fit.rms(c) = std::sqrt(ss_res(c) / n);
  }
  return fit;
}

bool symmetricPositiveDefinite(const Eigen::Matrix2d& A) {
  return A(0, 0) > 0.0 && A(1, 1) > 0.0 && A.determinant() > 0.0;
}

}  // namespace

std::vector<std::string> IdentificationParameters::validate() const {
  std::vector<std::string> errors = differentiator.validate("differentiator/");
  auto check = [&](bool ok, const std::string& key, double value, const char* rule) {
    if (ok) return;
    std::ostringstream m;
    m << key << " = " << value << " must be " << rule;
    errors.push_back(m.str());
  };
  check(validation_fraction >= 0.0 && validation_fraction <= 0.9, "validation_fraction",
        validation_fraction, "in 0..0.9");
  check(std::isfinite(max_condition_number) && max_condition_number > 1.0, "max_condition_number",
        max_condition_number, "a finite number > 1");
  check(std::isfinite(max_voltage_age) && max_voltage_age > 0.0, "max_voltage_age", max_voltage_age,
        "a finite number > 0 [s]");
  return errors;
}

const char* toString(IdentificationStatus s) {
  switch (s) {
    case IdentificationStatus::ok:
      return "ok";
    case IdentificationStatus::too_few_samples:
      return "too few samples";
    case IdentificationStatus::ill_conditioned:
      return "ill-conditioned";
    case IdentificationStatus::not_positive_definite:
      return "not positive definite";
  }
  return "unknown";
}

std::vector<RegressionSample> regressionSamples(const std::vector<EncoderSample>& encoders,
                                                const std::vector<VoltageSample>& voltages,
                                                const RobotParameters& model,
                                                const IdentificationParameters& params) {
  // τ_V enters through its integral I(t) = ∫τ_V dt, exact for the held voltages, and the same
  // first-derivative weights that turn φ into W: τ̂_V = I' is τ_V through the filter V sees.
  // (Sampling the held τ_V at the encoder stamps instead would alias the voltage steps: at
  // 100 Hz commands and 200 Hz samples it reads τ_V about 2.5 ms early, which biases M by
  // about +2.5 ms·B, a few per cent.)
  const std::size_t n = encoders.size();
  std::vector<double> t(n), phi_D(n), phi_E(n), I_f(n), I_theta(n);
  std::vector<bool> has_voltage(n, false);
  const Eigen::Matrix2d Gamma = voltageToTauV(model);  // (ᵂT_V)ᵀ·ρ·K_W
  Eigen::Vector2d I = Eigen::Vector2d::Zero();         // ∫τ_V dt up to voltages[v].t
  long v = -1;
  double t_I = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = encoders[k].t;
    phi_D[k] = encoders[k].phi(0);
    phi_E[k] = encoders[k].phi(1);
    // Advance the integral over the voltage changes up to t_k (encoder stamps increase).
    while (v + 1 < static_cast<long>(voltages.size()) && voltages[v + 1].t <= t[k]) {
      if (v >= 0)
        I += Gamma * clipToSupply(voltages[v].E, model.supply_voltage) * (voltages[v + 1].t - t_I);
      ++v;
      t_I = voltages[v].t;
    }
    if (v < 0) continue;
    has_voltage[k] = t[k] - voltages[v].t <= params.max_voltage_age;
    const Eigen::Vector2d I_k =
        I + Gamma * clipToSupply(voltages[v].E, model.supply_voltage) * (t[k] - t_I);
    I_f[k] = I_k(0);
    I_theta[k] = I_k(1);
  }
  const Eigen::Matrix2d T_vw = T_VW(model.geometry);
  std::vector<RegressionSample> out;
  out.reserve(n);
  SavitzkyGolayWeights w;
  for (std::size_t k = 0; k < n; ++k) {
    if (!savitzkyGolayWeights(t, k, params.differentiator, w)) continue;
    bool voltages_known = true;  // throughout the window
    for (Eigen::Index j = 0; j < w.w.cols(); ++j) voltages_known &= has_voltage[w.first + j];
    if (!voltages_known) continue;
    const Eigen::Vector3d d_D = w.apply(phi_D), d_E = w.apply(phi_E);
    RegressionSample s;
    s.t = t[k];
    s.V = T_vw * Eigen::Vector2d(d_D(1), d_E(1));      // V = ᵛT_W·W
    s.V_dot = T_vw * Eigen::Vector2d(d_D(2), d_E(2));  // V' = ᵛT_W·W'
    s.tau_V = Eigen::Vector2d(w.apply(I_f)(1), w.apply(I_theta)(1));
    out.push_back(s);
  }
  return out;
}

Vector6d parameterScale(const Eigen::Matrix2d& M, const Eigen::Matrix2d& B) {
  Vector6d s;
  s << M(0, 0), std::sqrt(M(0, 0) * M(1, 1)), M(1, 1), B(0, 0), std::sqrt(B(0, 0) * B(1, 1)),
      B(1, 1);
  return s;
}

void matricesFromParameters(const Vector6d& P, Eigen::Matrix2d& M, Eigen::Matrix2d& B) {
  M << P(0), P(1), P(1), P(2);
  B << P(3), P(4), P(4), P(5);
}

LeastSquaresResult leastSquaresFit(const std::vector<RegressionSample>& samples, std::size_t begin,
                                   std::size_t end, const Vector6d& scale,
                                   double max_condition_number) {
  LeastSquaresResult r;
  end = std::min(end, samples.size());
  r.samples = end > begin ? end - begin : 0;
  if (r.samples * 2 < 6 + 2) {
    std::ostringstream m;
    m << r.samples << " usable samples: at least 4 are needed for 6 parameters";
    r.message = m.str();
    return r;
  }
  // Row weights: 1 / RMS of each τ channel.
  Eigen::Vector2d tau_ms = Eigen::Vector2d::Zero();
  for (std::size_t k = begin; k < end; ++k) tau_ms += samples[k].tau_V.cwiseAbs2();
  tau_ms /= static_cast<double>(r.samples);
  Eigen::Vector2d row_weight;
  for (int c = 0; c < 2; ++c) row_weight(c) = tau_ms(c) > 0.0 ? 1.0 / std::sqrt(tau_ms(c)) : 1.0;

  const Eigen::Index rows = static_cast<Eigen::Index>(2 * r.samples);
  Eigen::MatrixXd A(rows, 6);
  Eigen::VectorXd y(rows);
  for (std::size_t k = begin; k < end; ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(2 * (k - begin));
    const Phi_VMatrix phi = Phi_V(samples[k].V, samples[k].V_dot);
    A.block<2, 6>(i, 0) = row_weight.asDiagonal() * phi * scale.asDiagonal();
    y.segment<2>(i) = row_weight.cwiseProduct(samples[k].tau_V);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sigma = svd.singularValues();
  r.condition_number = sigma(5) > 0.0 ? sigma(0) / sigma(5) : INFINITY;
  if (!(r.condition_number <= max_condition_number)) {
    std::ostringstream m;
    m << "ill-conditioned: the scaled regressor's condition number is " << r.condition_number
      << " (limit " << max_condition_number
      << "); the run does not excite every parameter: vary v and omega, and accelerate";
    r.status = IdentificationStatus::ill_conditioned;
    r.message = m.str();
    return r;
  }
  const Vector6d theta = svd.solve(y);
  r.P = scale.cwiseProduct(theta);
  matricesFromParameters(r.P, r.M_V, r.B_V);

  // Residuals, fit quality and the parameters' standard deviations σ²·(AᵀA)⁻¹ (scaled back).
  std::vector<Eigen::Vector2d> tau(r.samples), residual(r.samples);
  for (std::size_t k = begin; k < end; ++k) {
    tau[k - begin] = samples[k].tau_V;
    residual[k - begin] = samples[k].tau_V - Phi_V(samples[k].V, samples[k].V_dot) * r.P;
  }
  r.tau_fit = channelFit(tau, residual);
  const double dof = static_cast<double>(rows - 6);
  const double sigma2 = (A * theta - y).squaredNorm() / dof;
  const Eigen::MatrixXd V = svd.matrixV();
  const Eigen::VectorXd inv_s2 = sigma.array().square().inverse();
  const Eigen::MatrixXd cov_theta = V * inv_s2.asDiagonal() * V.transpose() * sigma2;
  r.P_std = scale.cwiseProduct(cov_theta.diagonal().cwiseSqrt());

  if (!symmetricPositiveDefinite(r.M_V) || !symmetricPositiveDefinite(r.B_V)) {
    r.status = IdentificationStatus::not_positive_definite;
    r.message =
        "the estimated M_V or B_V is not positive definite: not a physical robot "
        "(check the motor constants, the wheel radii and the voltage stamps)";
    return r;
  }
  r.status = IdentificationStatus::ok;
  return r;
}

ValidationResult simulateValidation(const Eigen::Matrix2d& M, const Eigen::Matrix2d& B,
                                    const Eigen::Matrix2d& Gamma,
                                    const std::vector<RegressionSample>& samples, std::size_t begin,
                                    std::size_t end, const std::vector<VoltageSample>& voltages,
                                    double max_step) {
  ValidationResult out;
  end = std::min(end, samples.size());
  if (end <= begin) return out;
  const Eigen::Matrix2d M_inv = M.inverse();
  auto f = [&](const Eigen::Vector2d& V, const Eigen::Vector2d& E) {
    return Eigen::Vector2d(M_inv * (Gamma * E - B * V));  // V' = M_V⁻¹·(τ_V − B_V·V)
  };
  auto voltageAt = [&](double t) {
    const long i = voltageIndexAt(voltages, t);
    return i < 0 ? Eigen::Vector2d::Zero() : voltages[i].E;
  };
  Eigen::Vector2d V = samples[begin].V;
  double t = samples[begin].t;
  std::vector<Eigen::Vector2d> residual;
  for (std::size_t k = begin; k < end; ++k) {
    const double t_next = samples[k].t;
    while (t < t_next) {
      // Up to the next voltage change, the sample or max_step, whichever comes first.
      const long i = voltageIndexAt(voltages, t);
      double t_stop = std::min(t_next, t + max_step);
      if (i + 1 < static_cast<long>(voltages.size())) t_stop = std::min(t_stop, voltages[i + 1].t);
      if (t_stop <= t) t_stop = std::min(t_next, t + max_step);
      const double h = t_stop - t;
      const Eigen::Vector2d E = voltageAt(t);
      const Eigen::Vector2d k1 = f(V, E), k2 = f(V + 0.5 * h * k1, E), k3 = f(V + 0.5 * h * k2, E),
                            k4 = f(V + h * k3, E);
      V += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      t = t_stop;
    }
    out.t.push_back(t_next);
    out.V_measured.push_back(samples[k].V);
    out.V_simulated.push_back(V);
    residual.push_back(samples[k].V - V);
  }
  out.fit = channelFit(out.V_measured, residual);
  return out;
}

IdentificationResult identify(const std::vector<EncoderSample>& encoders,
                              const std::vector<VoltageSample>& voltages,
                              const RobotParameters& prior,
                              const IdentificationParameters& params) {
  IdentificationResult result;
  const std::vector<RegressionSample> samples =
      regressionSamples(encoders, voltages, prior, params);
  const std::size_t n = samples.size();
  const std::size_t n_fit =
      n - static_cast<std::size_t>(std::floor(params.validation_fraction * static_cast<double>(n)));
  result.fit_samples = n_fit;
  result.validation_samples = n - n_fit;
  if (n > 0) {
    result.fit_begin = samples.front().t;
    result.fit_end = samples[n_fit > 0 ? n_fit - 1 : 0].t;
    result.validation_end = samples.back().t;
  }
  result.fit = leastSquaresFit(samples, 0, n_fit, parameterScale(M_V(prior), B_V(prior)),
                               params.max_condition_number);
  if (result.fit.status != IdentificationStatus::ok) return result;
  if (n_fit < n) {
    // Apply the supply clipping the fit applied.
    std::vector<VoltageSample> clipped = voltages;
    for (VoltageSample& v : clipped) v.E = clipToSupply(v.E, prior.supply_voltage);
    result.validation = simulateValidation(result.fit.M_V, result.fit.B_V, voltageToTauV(prior),
                                           samples, n_fit, n, clipped);
  }
  return result;
}

std::vector<VoltageSample> delayedVoltages(std::vector<VoltageSample> voltages, double delay) {
  for (VoltageSample& v : voltages) v.t += delay;
  return voltages;
}

double estimateVoltageDelay(const std::vector<EncoderSample>& encoders,
                            const std::vector<VoltageSample>& voltages,
                            const RobotParameters& prior, const IdentificationParameters& params,
                            double max_delay, double step) {
  double best_delay = 0.0, best_cost = INFINITY;
  const int steps = static_cast<int>(std::floor(max_delay / step + 1e-9));
  for (int i = 0; i <= steps; ++i) {
    const double d = i * step;
    const std::vector<RegressionSample> samples =
        regressionSamples(encoders, delayedVoltages(voltages, d), prior, params);
    const std::size_t n_fit =
        samples.size() -
        static_cast<std::size_t>(std::floor(params.validation_fraction * samples.size()));
    const LeastSquaresResult r = leastSquaresFit(
        samples, 0, n_fit, parameterScale(M_V(prior), B_V(prior)), params.max_condition_number);
    if (r.status != IdentificationStatus::ok) continue;
    const double cost = (Eigen::Vector2d::Ones() - r.tau_fit.r_squared).sum();
    if (cost < best_cost) {
      best_cost = cost;
      best_delay = d;
    }
  }
  return best_delay;
}

std::string identifiedYaml(const IdentificationResult& r, const std::string& date,
                           const std::string& source) {
  const LeastSquaresResult& f = r.fit;
  std::ostringstream y;
  y << std::setprecision(4);
  y << "# M_V and B_V identified by `identify` on " << date << "\n"
    << "# from " << source << ": " << r.fit_samples << " samples fitted (" << r.fit_begin << " .. "
    << r.fit_end << " s), " << r.validation_samples << " held out (.. " << r.validation_end
    << " s)\n"
    << "# fit of tau_V: R2 = " << f.tau_fit.r_squared(0) << " (f_L), " << f.tau_fit.r_squared(1)
    << " (tau_theta); residual RMS = " << f.tau_fit.rms(0) << " N, " << f.tau_fit.rms(1)
    << " N*m; condition number " << f.condition_number << "\n";
  if (!r.validation.t.empty()) {
    const ChannelFit& v = r.validation.fit;
    y << "# validation (simulated V vs measured): R2 = " << v.r_squared(0) << " (v), "
      << v.r_squared(1) << " (omega); RMS = " << v.rms(0) << " m/s, " << v.rms(1) << " rad/s\n";
  }
  y << std::setprecision(6);
  y << "# P = [M11 M12 M22 B11 B12 B22] = [" << f.P(0) << ", " << f.P(1) << ", " << f.P(2) << ", "
    << f.P(3) << ", " << f.P(4) << ", " << f.P(5) << "]\n"
    << "#  +- [" << f.P_std(0) << ", " << f.P_std(1) << ", " << f.P_std(2) << ", " << f.P_std(3)
    << ", " << f.P_std(4) << ", " << f.P_std(5) << "] (1 sigma, white residuals)\n"
    << "identified:\n"
    << "  M_V: [" << f.M_V(0, 0) << ", " << f.M_V(0, 1) << ", " << f.M_V(1, 0) << ", "
    << f.M_V(1, 1) << "]   # row-major [kg, kg*m; kg*m, kg*m^2]\n"
    << "  B_V: [" << f.B_V(0, 0) << ", " << f.B_V(0, 1) << ", " << f.B_V(1, 0) << ", "
    << f.B_V(1, 1) << "]   # row-major [N*s/m, N*s; N*s, N*m*s/rad]\n";
  return y.str();
}

std::vector<std::string> identifiedDynamics(const std::vector<double>& M_list,
                                            const std::vector<double>& B_list, Eigen::Matrix2d& M,
                                            Eigen::Matrix2d& B, const std::string& prefix) {
  std::vector<std::string> errors;
  auto read = [&](const std::vector<double>& list, const char* key, Eigen::Matrix2d& A) {
    const std::string name = prefix + key;
    if (list.size() != 4) {
      errors.push_back(name + " has " + std::to_string(list.size()) +
                       " numbers; it needs 4 (row-major 2x2)");
      return;
    }
    A << list[0], list[1], list[2], list[3];
    if (!A.allFinite()) {
      errors.push_back(name + " is not finite");
    } else if (std::abs(A(0, 1) - A(1, 0)) > 1e-9 * A.cwiseAbs().maxCoeff()) {
      errors.push_back(name + " is not symmetric");
    } else if (!symmetricPositiveDefinite(A)) {
      errors.push_back(name + " is not positive definite");
    }
  };
  read(M_list, "M_V", M);
  read(B_list, "B_V", B);
  return errors;
}

}  // namespace diff_drive_can
