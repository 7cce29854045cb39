// RLS with forgetting and a covariance-trace cap, in the scaled coordinates of identification.h.
#include "diff_drive_can/core/identification/recursive_least_squares.h"

#include <cmath>
#include <sstream>

namespace diff_drive_can {

std::vector<std::string> RecursiveLeastSquaresParameters::validate(
    const std::string& prefix) const {
  std::vector<std::string> errors;
  auto check = [&](bool ok, const char* key, double value, const char* rule) {
    if (ok) return;
    std::ostringstream m;
    m << prefix << key << " = " << value << " must be " << rule;
    errors.push_back(m.str());
  };
  check(forgetting_factor > 0.0 && forgetting_factor <= 1.0, "forgetting_factor", forgetting_factor,
        "in (0, 1]");
  check(std::isfinite(initial_relative_std) && initial_relative_std > 0.0, "initial_relative_std",
        initial_relative_std, "a finite number > 0");
  check(std::isfinite(max_trace) && max_trace > 0.0, "max_trace", max_trace, "a finite number > 0");
  return errors;
}

RecursiveLeastSquares::RecursiveLeastSquares(const Vector6d& P0, const Vector6d& scale,
                                             const Eigen::Vector2d& tau_ref,
                                             const RecursiveLeastSquaresParameters& params)
    : params_(params),
      scale_(scale),
      row_weight_(tau_ref.cwiseInverse()),
      theta_(P0.cwiseQuotient(scale)),
      C_(Matrix6d::Identity() * params.initial_relative_std * params.initial_relative_std) {}

Eigen::Vector2d RecursiveLeastSquares::update(const Eigen::Vector2d& V,
                                              const Eigen::Vector2d& V_dot,
                                              const Eigen::Vector2d& tau_V) {
  const Eigen::Matrix<double, 2, 6> A =
      row_weight_.asDiagonal() * Phi_V(V, V_dot) * scale_.asDiagonal();
  const Eigen::Vector2d y = row_weight_.cwiseProduct(tau_V);
  const Eigen::Vector2d e = y - A * theta_;
  const bool forget = C_.trace() < params_.max_trace;
  const double lambda = forget ? params_.forgetting_factor : 1.0;
  const Eigen::Matrix<double, 6, 2> CAt = C_ * A.transpose();
  const Eigen::Matrix2d S = lambda * Eigen::Matrix2d::Identity() + A * CAt;
  const Eigen::Matrix<double, 6, 2> K = CAt * S.inverse();
  theta_ += K * e;
  C_ = (C_ - K * A * C_) / lambda;
  C_ = 0.5 * (C_ + C_.transpose());  // keep it symmetric against rounding
  const Eigen::Vector2d e_post = y - A * theta_;
  noise_sum_ = lambda * noise_sum_ + e_post.squaredNorm();
  noise_weight_ = lambda * noise_weight_ + 2.0;
  ++updates_;
  return e.cwiseQuotient(row_weight_);
}

Matrix6d RecursiveLeastSquares::covariance() const {
  const double sigma2 = noise_weight_ > 0.0 ? noise_sum_ / noise_weight_ : 1.0;
  return sigma2 * scale_.asDiagonal() * C_ * scale_.asDiagonal();
}

}  // namespace diff_drive_can
