// Savitzky–Golay weights on unevenly spaced stamps: least-squares polynomial fit per window.
#include "diff_drive_can/core/identification/savitzky_golay.h"

#include <cmath>
#include <sstream>

namespace diff_drive_can {

namespace {
constexpr int kMinOrder = 2;  // y'' is 2·c₂/h²
constexpr int kMaxOrder = 6;  // beyond this the fit rings more than it gains
}  // namespace

std::vector<std::string> SavitzkyGolayParameters::validate(const std::string& prefix) const {
  std::vector<std::string> errors;
  if (!std::isfinite(half_window) || half_window <= 0.0) {
    std::ostringstream m;
    m << prefix << "half_window = " << half_window << " must be a finite number > 0 [s]";
    errors.push_back(m.str());
  }
  if (order < kMinOrder || order > kMaxOrder) {
    std::ostringstream m;
    m << prefix << "order = " << order << " must be in " << kMinOrder << ".." << kMaxOrder;
    errors.push_back(m.str());
  }
  return errors;
}

Eigen::Vector3d SavitzkyGolayWeights::apply(const std::vector<double>& y) const {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (Eigen::Index j = 0; j < w.cols(); ++j) out += w.col(j) * y[first + j];
  return out;
}

bool savitzkyGolayWeights(const std::vector<double>& t, std::size_t k,
                          const SavitzkyGolayParameters& p, SavitzkyGolayWeights& out) {
  const double h = p.half_window;
  const double t_k = t[k];
  std::size_t first = k, last = k;
  while (first > 0 && t[first - 1] >= t_k - h) --first;
  while (last + 1 < t.size() && t[last + 1] <= t_k + h) ++last;
  const std::size_t n_samples = last - first + 1;
  if (n_samples < static_cast<std::size_t>(p.order) + 2) return false;
  if (t[first] > t_k - 0.5 * h || t[last] < t_k + 0.5 * h) return false;

  // Vandermonde matrix in the normalised time s = (t − t_k)/h ∈ [−1, 1] (well conditioned).
  Eigen::MatrixXd A(n_samples, p.order + 1);
  for (std::size_t j = 0; j < n_samples; ++j) {
    const double s = (t[first + j] - t_k) / h;
    double power = 1.0;
    for (int i = 0; i <= p.order; ++i) {
      A(j, i) = power;
      power *= s;
    }
  }
  // c = A⁺·y; the first three rows of A⁺, scaled to value, d/dt and d²/dt².
  const Eigen::MatrixXd pinv =
      A.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(n_samples, n_samples));
  out.first = first;
  out.w.resize(3, n_samples);
  out.w.row(0) = pinv.row(0);
  out.w.row(1) = pinv.row(1) / h;
  out.w.row(2) = pinv.row(2) * (2.0 / (h * h));
  return true;
}

}  // namespace diff_drive_can
