// Wheel odometry: ᵛT_W on angle increments, exact-arc pose integration with a Taylor-series
// sinc, windowed twist from sample stamps, and Jacobian-propagated covariances.
#include "diff_drive_can/odometry.h"

#include <cmath>

#include "diff_drive_can/parameter_check.h"

namespace diff_drive_can {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPiHi = 6.283185307179586;       ///< 2π rounded to double [rad]
constexpr double kTwoPiLo = 2.4492935982947064e-16;  ///< 2π − kTwoPiHi [rad]
constexpr double kNanosecond = 1e-9;                 ///< [s/ns]
constexpr double kMinVelocityWindow = 1e-6;          ///< [s] shortest twist window (1000 ns)

/// sinc(h) = sin(h)/h, by its Taylor series 1 − h²/6 + h⁴/120 near 0.
double sinc(double h) {
  if (std::abs(h) < Odometry::kSmallAngleThreshold) {
    const double h2 = h * h;
    return 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0);
  }
  return std::sin(h) / h;
}

/// sinc'(h) = (h·cos h − sin h)/h², by its Taylor series −h/3 + h³/30 near 0.
double sincDerivative(double h) {
  if (std::abs(h) < Odometry::kSmallAngleThreshold) return -h / 3.0 * (1.0 - h * h / 10.0);
  return (h * std::cos(h) - std::sin(h)) / (h * h);
}

/// θ wrapped to [−π, π] (for resetPose; the integration wraps its compensated sum itself).
double wrapAngle(double theta) { return std::remainder(theta, 2.0 * kPi); }

/// sum + c += v, compensated (Neumaier): the rounding error of every addition is kept in c,
/// so a pose summed over 1e6 steps carries ~1 rounding error instead of ~1e6.
void addCompensated(double& sum, double& c, double v) {
  const double t = sum + v;
  c += std::abs(sum) >= std::abs(v) ? (sum - t) + v : (v - t) + sum;
  sum = t;
}

}  // namespace

std::vector<std::string> OdometryParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("wheel_radius_right", geometry.r_D);
  c.positive("wheel_radius_left", geometry.r_E);
  c.positive("wheel_separation", geometry.b);
  c.atLeast("velocity_window", velocity_window, kMinVelocityWindow);
  c.nonNegative("encoder_resolution", encoder_resolution);
  c.nonNegative("slip_variance_rate", slip_variance_rate);
  return c.errors();
}

Odometry::Odometry(const OdometryParameters& params)
    : params_(params),
      T_VW_(T_VW(params.geometry)),
      sigma_q2_(params.encoder_resolution * params.encoder_resolution / 12.0),
      window_ns_(std::llround(params.velocity_window / kNanosecond)),
      covariance_enabled_(params.encoder_resolution > 0.0 || params.slip_variance_rate > 0.0),
      P_(Eigen::Matrix3d::Zero()) {}

const Odometry::WindowSample& Odometry::windowAt(std::size_t i) const {
  return window_[(window_begin_ + i) % kWindowCapacity];
}

void Odometry::setBaseline(int64_t stamp_ns) {
  has_baseline_ = true;
  stamp_ns_ = stamp_ns;
  s_total_ = 0.0;
  theta_total_ = 0.0;
  window_begin_ = 0;
  window_size_ = 1;
  window_[0] = WindowSample{stamp_ns, 0.0, 0.0};
  linear_ = 0.0;
  angular_ = 0.0;
  if (!baseline_counted_) P_ += readingCovariance(heading());  // error of the baseline reading
  baseline_counted_ = true;
}

void Odometry::clearBaseline() {
  has_baseline_ = false;
  window_size_ = 0;
  linear_ = 0.0;
  angular_ = 0.0;
}

void Odometry::resetPose(double x, double y, double heading) {
  x_ = x;
  y_ = y;
  heading_ = wrapAngle(heading);
  x_c_ = y_c_ = heading_c_ = 0.0;
  // The pose is now known exactly relative to the current reading, whose error stays.
  P_ = has_baseline_ ? readingCovariance(heading_) : Eigen::Matrix3d::Zero();
  baseline_counted_ = has_baseline_;
}

OdometryStatus Odometry::update(double dphi_D, double dphi_E, int64_t stamp_ns) {
  if (!std::isfinite(dphi_D) || !std::isfinite(dphi_E)) return OdometryStatus::kNonFiniteInput;
  if (!has_baseline_) {
    setBaseline(stamp_ns);
    return OdometryStatus::kBaselineSet;
  }
  // [Δs Δθ]ᵀ = ᵛT_W·[Δφ_D Δφ_E]ᵀ.
  const double ds = T_VW_(0, 0) * dphi_D + T_VW_(0, 1) * dphi_E;
  const double dtheta = T_VW_(1, 0) * dphi_D + T_VW_(1, 1) * dphi_E;
  integratePose(ds, dtheta, dphi_D, dphi_E);
  baseline_counted_ = false;
  s_total_ += ds;
  theta_total_ += dtheta;
  if (stamp_ns <= stamp_ns_) {
    // No time to divide by: the displacement joins the newest window sample.
    WindowSample& newest = window_[(window_begin_ + window_size_ - 1) % kWindowCapacity];
    newest.s = s_total_;
    newest.theta = theta_total_;
    return OdometryStatus::kNonIncreasingStamp;
  }
  stamp_ns_ = stamp_ns;
  pushWindowSample(stamp_ns);
  return OdometryStatus::kUpdated;
}

void Odometry::integratePose(double ds, double dtheta, double dphi_D, double dphi_E) {
  const double h = 0.5 * dtheta;
  const double sinc_h = sinc(h);
  const double alpha = heading() + h;  // mean heading over the arc
  const double c = std::cos(alpha), s = std::sin(alpha);
  if (covariance_enabled_) propagateCovariance(ds, h, c, s, sinc_h, dphi_D, dphi_E);
  const double dx = ds * c * sinc_h, dy = ds * s * sinc_h;
  addCompensated(x_, x_c_, dx);
  addCompensated(y_, y_c_, dy);
  addCompensated(heading_, heading_c_, dtheta);
  // Wrap to [−π, π]: heading_ ∓ 2π_hi is exact (Sterbenz), the low part goes to the sum.
  if (heading_ > kPi || heading_ < -kPi) {
    const double turns = std::nearbyint(heading_ / (2.0 * kPi));
    heading_ -= turns * kTwoPiHi;
    heading_c_ -= turns * kTwoPiLo;
  }
}

void Odometry::propagateCovariance(double ds, double h, double c, double s, double sinc_h,
                                   double dphi_D, double dphi_E) {
  // P ← F·P·Fᵀ with F = I + u·e_θᵀ, u = ∂[x y θ]⁺/∂θ − e_θ = [−Δy, Δx, 0]ᵀ:
  //   F·P·Fᵀ = P + u·pᵀ + p·uᵀ + P_θθ·u·uᵀ,  p = P·e_θ.
  const Eigen::Vector3d u(-ds * s * sinc_h, ds * c * sinc_h, 0.0);
  const Eigen::Vector3d p = P_.col(2);
  P_ += u * p.transpose() + p * u.transpose() + P_(2, 2) * u * u.transpose();
  // P += G·Q·Gᵀ, G = [∂q⁺/∂Δs ∂q⁺/∂Δθ]·ᵛT_W, Q = diag(k·|Δφ_D|, k·|Δφ_E|).
  const double k = params_.slip_variance_rate;
  if (k == 0.0) return;
  const double dsinc_h = sincDerivative(h);
  Eigen::Matrix<double, 3, 2> dq_dsdtheta;
  // clang-format off
  dq_dsdtheta << c * sinc_h, 0.5 * ds * (-s * sinc_h + c * dsinc_h),
                 s * sinc_h, 0.5 * ds * (c * sinc_h + s * dsinc_h),
                 0.0,        1.0;
  // clang-format on
  const Eigen::Matrix<double, 3, 2> G = dq_dsdtheta * T_VW_;
  P_ += (k * std::abs(dphi_D)) * G.col(0) * G.col(0).transpose() +
        (k * std::abs(dphi_E)) * G.col(1) * G.col(1).transpose();
}

void Odometry::pushWindowSample(int64_t stamp_ns) {
  if (window_size_ == kWindowCapacity) {  // full: the oldest sample drops out
    window_begin_ = (window_begin_ + 1) % kWindowCapacity;
    --window_size_;
  }
  window_[(window_begin_ + window_size_) % kWindowCapacity] =
      WindowSample{stamp_ns, s_total_, theta_total_};
  ++window_size_;
  // Keep the oldest sample not older than t_now − window, and always the previous one.
  const int64_t oldest_allowed = stamp_ns - window_ns_;
  while (window_size_ > 2 && windowAt(0).stamp_ns < oldest_allowed) {
    window_begin_ = (window_begin_ + 1) % kWindowCapacity;
    --window_size_;
  }
  const WindowSample& oldest = windowAt(0);
  const double span = static_cast<double>(stamp_ns - oldest.stamp_ns) * kNanosecond;
  linear_ = (s_total_ - oldest.s) / span;
  angular_ = (theta_total_ - oldest.theta) / span;
}

double Odometry::twistDelay() const {
  if (window_size_ < 2) return 0.0;
  return 0.5 * static_cast<double>(stamp_ns_ - windowAt(0).stamp_ns) * kNanosecond;
}

Eigen::Matrix3d Odometry::readingCovariance(double heading) const {
  const Eigen::Matrix<double, 3, 2> G0 = T_qV(heading) * T_VW_;
  return sigma_q2_ * G0 * G0.transpose();
}

Eigen::Matrix3d Odometry::poseCovariance() const {
  if (!has_baseline_) return P_;
  return P_ + readingCovariance(heading());
}

Eigen::Matrix2d Odometry::twistCovariance() const {
  if (window_size_ < 2) return Eigen::Matrix2d::Zero();
  const WindowSample& oldest = windowAt(0);
  const double span = static_cast<double>(stamp_ns_ - oldest.stamp_ns) * kNanosecond;
  // Wheel angles travelled over the window: [ΔΦ_D ΔΦ_E]ᵀ = ᵂT_V·[Δs Δθ]ᵀ.
  const Eigen::Vector2d dPhi =
      T_VW_.inverse() * Eigen::Vector2d(s_total_ - oldest.s, theta_total_ - oldest.theta);
  const double k = params_.slip_variance_rate;
  const Eigen::Vector2d Q(2.0 * sigma_q2_ + k * std::abs(dPhi(0)),
                          2.0 * sigma_q2_ + k * std::abs(dPhi(1)));
  return T_VW_ * Q.asDiagonal() * T_VW_.transpose() / (span * span);
}

}  // namespace diff_drive_can
