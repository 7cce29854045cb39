// Recursive least squares with exponential forgetting for the seed's τ_V = Φ_V·P (online
// identification), in the scaled coordinates of identification.h: θ = S⁻¹·P, A = W·Φ_V·S,
// y = W·τ_V (S: parameterScale of the prior, W = diag(1/τ_ref) per channel):
//   e_k = y_k − A_k·θ_{k−1}                          a-priori error (2 channels)
//   K_k = C_{k−1}·A_kᵀ·(λ·I + A_k·C_{k−1}·A_kᵀ)⁻¹
//   θ_k = θ_{k−1} + K_k·e_k
//   C_k = (C_{k−1} − K_k·A_k·C_{k−1})/λ
// λ < 1 forgets old rows with a memory of about 1/(1 − λ) updates. Without excitation C would
// grow as λ⁻ᵏ (covariance wind-up, then a burst when excitation returns): forgetting stops
// while trace(C) is above max_trace. Fixed-size Eigen only: no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_dynamics.h"

namespace diff_drive_can {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct RecursiveLeastSquaresParameters {
  double forgetting_factor = 0.9995;  ///< λ in (0, 1] [-]; memory 1/(1 − λ) updates
  double initial_relative_std = 1.0;  ///< prior σ of each θ_j = P_j/s_j [-]: C₀ = σ²·I
  double max_trace = 1.0e3;           ///< trace(C) above which forgetting pauses [-]

  std::vector<std::string> validate(const std::string& prefix = "") const;
};

class RecursiveLeastSquares {
 public:
  /// @param P0 initial estimate (the prior's parameterVector); @param scale S (parameterScale);
  /// @param tau_ref per-channel effort scale [N, N·m] for the row weights W = diag(1/tau_ref).
  RecursiveLeastSquares(const Vector6d& P0, const Vector6d& scale, const Eigen::Vector2d& tau_ref,
                        const RecursiveLeastSquaresParameters& params);

  /// One row pair τ_V = Φ_V(V, V')·P. Returns the a-priori error τ_V − Φ_V·P_{k−1} [N, N·m].
  Eigen::Vector2d update(const Eigen::Vector2d& V, const Eigen::Vector2d& V_dot,
                         const Eigen::Vector2d& tau_V);

  Vector6d parameters() const { return scale_.cwiseProduct(theta_); }  ///< P
  /// Covariance of P: σ̂²·S·C·S, σ̂² the forgetting-weighted mean square of the scaled
  /// a-posteriori errors (white-noise assumption).
  Matrix6d covariance() const;
  uint64_t updates() const { return updates_; }

 private:
  RecursiveLeastSquaresParameters params_;
  Vector6d scale_;
  Eigen::Vector2d row_weight_;
  Vector6d theta_;
  Matrix6d C_;
  double noise_sum_ = 0.0, noise_weight_ = 0.0;  ///< forgetting-weighted Σ‖e‖², Σ 2
  uint64_t updates_ = 0;
};

}  // namespace diff_drive_can
