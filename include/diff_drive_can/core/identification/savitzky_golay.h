// Savitzky–Golay differentiation (Savitzky & Golay, 1964) generalised to sample times that are
// not evenly spaced, as kernel-stamped CAN feedback is: at sample k, fit a polynomial of degree
// n by least squares to the samples within the window |t_j − t_k| ≤ h,
//   y(t) ≈ Σᵢ cᵢ·sⁱ,   s = (t − t_k)/h,
// and read the value and the first two derivatives at the window's centre:
//   y(t_k) ≈ c₀,   y'(t_k) ≈ c₁/h,   y''(t_k) ≈ 2·c₂/h².
// The estimates are linear in the samples, ŷ⁽ᵈ⁾(t_k) = Σⱼ w_dj·y_j, with weights wᵀ = rows of the
// pseudo-inverse of the Vandermonde matrix; on evenly spaced samples they are the classic
// Savitzky–Golay convolution weights. They are exact for polynomials of degree ≤ n. The
// weights depend only on the stamps, so one set serves every channel sampled at those stamps
// (both wheel angles and the generalised effort τ_V in identification.h).
// Defaults (n = 4, h = 50 ms, at 200 Hz: 21 samples): on a symmetric window the even and odd
// estimates of degrees 4 and 5 coincide, so value, y' and y'' are all exact through degree 5;
// their gains at 3 Hz differ from 1 by ≤ 2·10⁻³ (they matter only through their mismatch,
// see identification.h), and y'' of a quantised angle (σ = 1 tick/√12 = 4.4·10⁻⁵ rad,
// config/can.yaml) has a noise of σ·‖w₂‖ = 0.09 rad/s² (0.02 rad/s² in ω'). A cubic fit of the
// same window has ≤ 7 % error in y'' at 3 Hz, which reads as a few per cent too much inertia.
// Pure: no clocks, no ROS.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

namespace diff_drive_can {

struct SavitzkyGolayParameters {
  double half_window = 0.05;  ///< h [s]; the window is [t_k − h, t_k + h]
  int order = 4;              ///< n, polynomial degree, 2..6 (2 at least: y'' needs c₂)

  /// One message per invalid parameter, naming it ("half_window = -1 must be > 0").
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// Weights of one window: value, first and second derivative at its centre are
/// w.row(d)·y[first .. first + w.cols()), in [1], [1/s] and [1/s²].
struct SavitzkyGolayWeights {
  std::size_t first = 0;
  Eigen::Matrix<double, 3, Eigen::Dynamic> w;

  /// Applies the weights to samples y (the same indexing as the stamps the weights came from):
  /// [y(t_k), y'(t_k), y''(t_k)].
  Eigen::Vector3d apply(const std::vector<double>& y) const;
};

/// Weights of the window centred on sample k of the (increasing) stamps t [s]. False at the
/// ends of the record and across gaps: when the window holds fewer than order + 2 samples or
/// does not reach h/2 on both sides of t_k (the fit would extrapolate).
bool savitzkyGolayWeights(const std::vector<double>& t, std::size_t k,
                          const SavitzkyGolayParameters& p, SavitzkyGolayWeights& out);

}  // namespace diff_drive_can
