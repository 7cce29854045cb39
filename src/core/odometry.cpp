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

/// sin h, cos h and sinc h = sin(h)/h of the half step angle h [rad]: Taylor series in h² (Horner,
/// constant coefficients, no divisions) below kSmallAngleThreshold, so a step costs no libm call
/// and there is no division by a tiny h:
///   sinc h = 1 − h²/6 + h⁴/120 − h⁶/5040 + h⁸/362880      (truncation h¹⁰/11! < 3e-18)
///   cos h  = 1 − h²/2 + h⁴/24 − h⁶/720 + h⁸/40320 − h¹⁰/10!  (truncation h¹²/12! < 3e-21)
struct HalfAngle {
  double sin, cos, sinc;
  bool series;  ///< |h| < kSmallAngleThreshold
};
HalfAngle halfAngle(double h) {
  if (std::abs(h) < Odometry::kSmallAngleThreshold) {
    constexpr double s1 = -1.0 / 6, s2 = 1.0 / 120, s3 = -1.0 / 5040, s4 = 1.0 / 362880;
    constexpr double c1 = -1.0 / 2, c2 = 1.0 / 24, c3 = -1.0 / 720, c4 = 1.0 / 40320,
                     c5 = -1.0 / 3628800;
    const double h2 = h * h;
    const double sinc = 1.0 + h2 * (s1 + h2 * (s2 + h2 * (s3 + h2 * s4)));
    const double cos = 1.0 + h2 * (c1 + h2 * (c2 + h2 * (c3 + h2 * (c4 + h2 * c5))));
    return HalfAngle{h * sinc, cos, sinc, true};
  }
  const double sin = std::sin(h);
  return HalfAngle{sin, std::cos(h), sin / h, false};
}

/// sinc'(h) = (h·cos h − sin h)/h², by its Taylor series −h/3 + h³/30 below
/// kSmallAngleThreshold (truncation h⁵/840: < 4e-7 relative, it only enters the covariance).
double sincDerivative(double h, const HalfAngle& a) {
  if (a.series) return -h * (1.0 / 3.0) * (1.0 - h * h * (1.0 / 10.0));
  return (h * a.cos - a.sin) / (h * h);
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
      T_WV_(T_VW_.inverse()),
      T_VW_sq_{{T_VW_(0, 0) * T_VW_(0, 0), T_VW_(0, 1) * T_VW_(0, 1), T_VW_(0, 0) * T_VW_(1, 0),
                T_VW_(0, 1) * T_VW_(1, 1), T_VW_(1, 0) * T_VW_(1, 0), T_VW_(1, 1) * T_VW_(1, 1)}} {
  // G₀·Σ_q·G₀ᵀ with G₀ = ᑫT_V(θ)·ᵛT_W = [c·t₀ᵀ; s·t₀ᵀ; t₁ᵀ] (t₀ᵀ, t₁ᵀ the rows of ᵛT_W):
  // σ_q²·|t₀|², σ_q²·t₀·t₁, σ_q²·|t₁|² times c², c·s, s², c, s, 1 (readingCovariance).
  reading_ss_ = sigma_q2_ * T_VW_.row(0).squaredNorm();
  reading_st_ = sigma_q2_ * T_VW_.row(0).dot(T_VW_.row(1));
  reading_tt_ = sigma_q2_ * T_VW_.row(1).squaredNorm();
}

void Odometry::refreshHeadingTrig() {
  const double theta = heading();
  cos_heading_ = std::cos(theta);
  sin_heading_ = std::sin(theta);
  trig_age_ = 0;
}

// The per-sample helpers (windowAt, integratePose, propagateCovariance, pushWindowSample) are
// `inline`: in the shared core library a call to an ordinary member function goes through the
// PLT and cannot be inlined (the symbol could be interposed), which costs more than their math.
inline const Odometry::WindowSample& Odometry::windowAt(std::size_t i) const {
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
  if (!baseline_counted_) addReadingCovariance(P_);  // error of the baseline reading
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
  refreshHeadingTrig();
  // The pose is now known exactly relative to the current reading, whose error stays.
  P_ = SymmetricCovariance();
  if (has_baseline_) addReadingCovariance(P_);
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

inline void Odometry::integratePose(double ds, double dtheta, double dphi_D, double dphi_E) {
  const double h = 0.5 * dtheta;
  const HalfAngle a = halfAngle(h);
  // cos, sin of the mean heading α = θ + h by angle addition from cos θ, sin θ.
  const double c = cos_heading_ * a.cos - sin_heading_ * a.sin;
  const double s = sin_heading_ * a.cos + cos_heading_ * a.sin;
  if (covariance_enabled_) {
    const double dsinc_h = params_.slip_variance_rate != 0.0 ? sincDerivative(h, a) : 0.0;
    propagateCovariance(ds, c, s, a.sinc, dsinc_h, dphi_D, dphi_E);
  }
  const double dx = ds * c * a.sinc, dy = ds * s * a.sinc;
  addCompensated(x_, x_c_, dx);
  addCompensated(y_, y_c_, dy);
  addCompensated(heading_, heading_c_, dtheta);
  // Wrap to [−π, π]: heading_ ∓ 2π_hi is exact (Sterbenz), the low part goes to the sum.
  if (heading_ > kPi || heading_ < -kPi) {
    const double turns = std::nearbyint(heading_ / (2.0 * kPi));
    heading_ -= turns * kTwoPiHi;
    heading_c_ -= turns * kTwoPiLo;
  }
  // cos, sin of θ + 2h: α rotated by h once more; evaluated afresh after a large step and every
  // kTrigRefreshInterval steps, so the rotations' rounding never accumulates.
  if (!a.series || ++trig_age_ >= kTrigRefreshInterval) {
    refreshHeadingTrig();
  } else {
    cos_heading_ = c * a.cos - s * a.sin;
    sin_heading_ = s * a.cos + c * a.sin;
  }
}

inline void Odometry::propagateCovariance(double ds, double c, double s, double sinc_h,
                                          double dsinc_h, double dphi_D, double dphi_E) {
  // P ← F·P·Fᵀ with F = I + u·e_θᵀ, u = ∂[x y θ]⁺/∂θ − e_θ = [−Δy, Δx, 0]ᵀ:
  //   F·P·Fᵀ = P + u·pᵀ + p·uᵀ + P_θθ·u·uᵀ,  p = P·e_θ = [P_xθ P_yθ P_θθ]ᵀ,
  // element by element (u_θ = 0: column θ changes only by u·P_θθ, P_θθ not at all).
  SymmetricCovariance& P = P_;
  const double u0 = -ds * s * sinc_h, u1 = ds * c * sinc_h;
  const double p0 = P.xt, p1 = P.yt, p2 = P.tt;
  P.xx += u0 * (2.0 * p0 + p2 * u0);
  P.xy += u0 * p1 + u1 * (p0 + p2 * u0);
  P.yy += u1 * (2.0 * p1 + p2 * u1);
  P.xt += u0 * p2;
  P.yt += u1 * p2;
  // P += G·Q·Gᵀ, G = J·ᵛT_W, J = ∂q⁺/∂[Δs Δθ], Q = diag(k·|Δφ_D|, k·|Δφ_E|), as J·M·Jᵀ with
  // M = ᵛT_W·Q·ᵀᵛT_W (2×2, symmetric) and J = [a b; c d; 0 1]:
  //   a = cos α·sinc h, b = Δs/2·(−sin α·sinc h + cos α·sinc'h), c = sin α·sinc h,
  //   d = Δs/2·(cos α·sinc h + sin α·sinc'h)   (α = θ + h, the mean heading).
  const double k = params_.slip_variance_rate;
  if (k == 0.0) return;
  const double qD = k * std::abs(dphi_D), qE = k * std::abs(dphi_E);
  const double m_ss = qD * T_VW_sq_[0] + qE * T_VW_sq_[1];  // M_11
  const double m_st = qD * T_VW_sq_[2] + qE * T_VW_sq_[3];  // M_12
  const double m_tt = qD * T_VW_sq_[4] + qE * T_VW_sq_[5];  // M_22
  const double ja = c * sinc_h, jc = s * sinc_h;
  const double jb = 0.5 * ds * (-jc + c * dsinc_h), jd = 0.5 * ds * (ja + s * dsinc_h);
  const double w0 = m_ss * ja + m_st * jb, w1 = m_st * ja + m_tt * jb;  // M·[a b]ᵀ
  const double v0 = m_ss * jc + m_st * jd, v1 = m_st * jc + m_tt * jd;  // M·[c d]ᵀ
  P.xx += ja * w0 + jb * w1;
  P.xy += jc * w0 + jd * w1;
  P.yy += jc * v0 + jd * v1;
  P.xt += w1;
  P.yt += v1;
  P.tt += m_tt;
}

inline void Odometry::pushWindowSample(int64_t stamp_ns) {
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
  const double inv_span = 1.0 / (static_cast<double>(stamp_ns - oldest.stamp_ns) * kNanosecond);
  linear_ = (s_total_ - oldest.s) * inv_span;
  angular_ = (theta_total_ - oldest.theta) * inv_span;
}

double Odometry::twistDelay() const {
  if (window_size_ < 2) return 0.0;
  return 0.5 * static_cast<double>(stamp_ns_ - windowAt(0).stamp_ns) * kNanosecond;
}

void Odometry::addReadingCovariance(SymmetricCovariance& P) const {
  const double c = cos_heading_, s = sin_heading_;
  P.xx += c * c * reading_ss_;
  P.xy += c * s * reading_ss_;
  P.yy += s * s * reading_ss_;
  P.xt += c * reading_st_;
  P.yt += s * reading_st_;
  P.tt += reading_tt_;
}

Eigen::Matrix3d Odometry::poseCovariance() const {
  SymmetricCovariance P = P_;
  if (has_baseline_) addReadingCovariance(P);
  Eigen::Matrix3d M;
  // clang-format off
  M << P.xx, P.xy, P.xt,
       P.xy, P.yy, P.yt,
       P.xt, P.yt, P.tt;
  // clang-format on
  return M;
}

Eigen::Matrix2d Odometry::twistCovariance() const {
  if (window_size_ < 2) return Eigen::Matrix2d::Zero();
  const WindowSample& oldest = windowAt(0);
  const double span = static_cast<double>(stamp_ns_ - oldest.stamp_ns) * kNanosecond;
  // Wheel angles travelled over the window: [ΔΦ_D ΔΦ_E]ᵀ = ᵂT_V·[Δs Δθ]ᵀ.
  const Eigen::Vector2d dPhi =
      T_WV_ * Eigen::Vector2d(s_total_ - oldest.s, theta_total_ - oldest.theta);
  const double k = params_.slip_variance_rate;
  const Eigen::Vector2d Q(2.0 * sigma_q2_ + k * std::abs(dPhi(0)),
                          2.0 * sigma_q2_ + k * std::abs(dPhi(1)));
  return T_VW_ * Q.asDiagonal() * T_VW_.transpose() / (span * span);
}

}  // namespace diff_drive_can
