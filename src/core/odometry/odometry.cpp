// Wheel odometry: ᵛT_W on angle increments, exact-arc pose integration with a Taylor-series
// sinc, windowed twist from sample stamps, and Jacobian-propagated covariances. The per-sample
// path (update) works on 2-vectors ([x y], [cos sin], the Jacobians' x, y rows, the blocks of P)
// so that it runs as 2-wide SIMD (Eigen's SSE2/NEON packets) with short dependency chains.
#include "diff_drive_can/core/odometry/odometry.h"

#include <cmath>

#include "diff_drive_can/core/parameter_check.h"

// The per-sample helpers (windowAt, integratePose, propagateCovariance, pushWindowSample) are
// forced inline into update(): in the shared core library a call to an out-of-line member goes
// through the PLT (the symbol could be interposed), spills the caller's registers and keeps the
// compiler from scheduling the pose, covariance and twist arithmetic together, which costs more
// than their math. `inline` alone is a hint that GCC declines for integratePose.
#if defined(__GNUC__)
#define ODOMETRY_HOT inline __attribute__((always_inline))
#else
#define ODOMETRY_HOT inline
#endif

namespace diff_drive_can {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPiHi = 6.283185307179586;       ///< 2π rounded to double [rad]
constexpr double kTwoPiLo = 2.4492935982947064e-16;  ///< 2π − kTwoPiHi [rad]
constexpr double kNanosecond = 1e-9;                 ///< [s/ns]
constexpr double kMinVelocityWindow = 1e-6;          ///< [s] shortest twist window (1000 ns)

/// sin h, cos h and sinc h = sin(h)/h of the half step angle h [rad]: Taylor series in z = h²
/// (constant coefficients, no divisions) below kSmallAngleThreshold, so a step costs no libm call
/// and there is no division by a tiny h:
///   sinc h = 1 − h²/6 + h⁴/120 − h⁶/5040 + h⁸/362880      (truncation h¹⁰/11! < 3e-18)
///   cos h  = 1 − h²/2 + h⁴/24 − h⁶/720 + h⁸/40320 − h¹⁰/10!  (truncation h¹²/12! < 3e-21)
/// both at once as [sinc h, cos h] = 1 + C₁·z + z²·(C₂ + C₃·z) + z⁴·(C₄ + C₅·z) with 2-vector
/// coefficients (grouped in powers of z², for a short chain of dependent operations); below
/// kTinyAngle (a 100 Hz sample up to 1.5 rad/s) the terms from h⁶ (sinc) and h⁸ (cos) on are
/// below half an ulp (truncation < 5e-17, 4e-22) and left out.
constexpr double kTinyAngle = 0.0078125;  ///< 2⁻⁷ [rad]
struct HalfAngle {
  double sin, cos, sinc;
  bool series;  ///< |h| < kSmallAngleThreshold
  bool tiny;    ///< |h| < kTinyAngle
};
HalfAngle halfAngle(double h) {
  const double abs_h = std::abs(h);
  if (abs_h < Odometry::kSmallAngleThreshold) {
    // Columns [sinc cos]: C_k = [(−1)ᵏ/(2k+1)!, (−1)ᵏ/(2k)!].
    const Eigen::Array2d C1(-1.0 / 6, -1.0 / 2), C2(1.0 / 120, 1.0 / 24);
    const double z = h * h, z2 = z * z;
    Eigen::Array2d sinc_cos;
    const bool tiny = abs_h < kTinyAngle;
    if (tiny) {
      const Eigen::Array2d C3(0.0, -1.0 / 720);  // sinc's h⁶ term left out
      sinc_cos = 1.0 + (C1 * z + z2 * (C2 + C3 * z));
    } else {
      const Eigen::Array2d C3(-1.0 / 5040, -1.0 / 720), C4(1.0 / 362880, 1.0 / 40320),
          C5(0.0, -1.0 / 3628800);
      sinc_cos = 1.0 + ((C1 * z + z2 * (C2 + C3 * z)) + (z2 * z2) * (C4 + C5 * z));
    }
    return HalfAngle{h * sinc_cos(0), sinc_cos(1), sinc_cos(0), true, tiny};
  }
  const double sin = std::sin(h);
  return HalfAngle{sin, std::cos(h), sin / h, false, false};
}

/// sinc'(h) = (h·cos h − sin h)/h², by its Taylor series below kSmallAngleThreshold (no
/// cancellation, no division):
///   sinc'h = −h/3·(1 − h²/10 + h⁴/280 − h⁶/15120)   (truncation h⁸/1330560 < 8e-17 relative),
/// below kTinyAngle to h⁴ (truncation < 2e-17 relative). Only the slip covariance uses it.
double sincDerivative(double h, const HalfAngle& a) {
  constexpr double d1 = -1.0 / 10, d2 = 1.0 / 280, d3 = -1.0 / 15120;
  const double z = h * h;
  if (a.tiny) return h * (-1.0 / 3.0) * (1.0 + z * (d1 + z * d2));
  if (a.series) return h * (-1.0 / 3.0) * (1.0 + z * (d1 + z * (d2 + z * d3)));
  return (h * a.cos - a.sin) / (h * h);
}

/// θ wrapped to [−π, π] (for resetPose; the integration wraps its compensated sum itself).
double wrapAngle(double theta) { return std::remainder(theta, 2.0 * kPi); }

/// sum + c += v, compensated: the rounding error of every addition is kept in c, so a pose
/// summed over 1e6 steps carries ~1 rounding error instead of ~1e6. The error is Knuth's
/// TwoSum, exact whatever the magnitudes and branch-free (the same error as Neumaier's
/// |sum| ≥ |v| test picks):  t = sum + v,  w = t − sum,  err = (sum − (t − w)) + (v − w).
/// For a double or, element-wise, a 2-vector (x and y at once).
template <typename T>
void addCompensated(T& sum, T& c, const T& v) {
  const T t = sum + v;
  const T w = t - sum;
  c += (sum - (t - w)) + (v - w);
  sum = t;
}

/// v turned by +90°: [−v_y, v_x].
Eigen::Vector2d perp(const Eigen::Vector2d& v) {
  return v.reverse().cwiseProduct(Eigen::Vector2d(-1.0, 1.0));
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
      T_VW_half_(Eigen::Vector2d(1.0, 0.5).asDiagonal() * T_VW_),
      sigma_q2_(params.encoder_resolution * params.encoder_resolution / 12.0),
      window_ns_(std::llround(params.velocity_window / kNanosecond)),
      covariance_enabled_(params.encoder_resolution > 0.0 || params.slip_variance_rate > 0.0),
      T_WV_(T_VW_.inverse()) {
  // Slip: M = ᵛT_W·Q·ᵀᵛT_W = Σ_w k·|Δφ_w|·t_w·t_wᵀ, t_D = [t₀₀ t₁₀]ᵀ, t_E = [t₀₁ t₁₁]ᵀ.
  const double k = params.slip_variance_rate;
  slip_enabled_ = k > 0.0;
  slip_D_ = k * T_VW_(0, 0) * T_VW_.col(0);
  slip_E_ = k * T_VW_(0, 1) * T_VW_.col(1);
  slip_tt_D_ = k * T_VW_(1, 0) * T_VW_(1, 0);
  slip_tt_E_ = k * T_VW_(1, 1) * T_VW_(1, 1);
  // G₀·Σ_q·G₀ᵀ with G₀ = ᑫT_V(θ)·ᵛT_W = [c·t₀ᵀ; s·t₀ᵀ; t₁ᵀ] (t₀ᵀ, t₁ᵀ the rows of ᵛT_W):
  // σ_q²·|t₀|², σ_q²·t₀·t₁, σ_q²·|t₁|² times c², c·s, s², c, s, 1 (readingCovariance).
  reading_ss_ = sigma_q2_ * T_VW_.row(0).squaredNorm();
  reading_st_ = sigma_q2_ * T_VW_.row(0).dot(T_VW_.row(1));
  reading_tt_ = sigma_q2_ * T_VW_.row(1).squaredNorm();
}

void Odometry::refreshHeadingTrig() {
  const double theta = heading();
  heading_dir_ = Eigen::Vector2d(std::cos(theta), std::sin(theta));
  trig_age_ = 0;
}

ODOMETRY_HOT const Odometry::WindowSample& Odometry::windowAt(std::size_t i) const {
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
  position_ = Eigen::Vector2d(x, y);
  position_c_.setZero();
  heading_ = wrapAngle(heading);
  heading_c_ = 0.0;
  refreshHeadingTrig();
  // The pose is now known exactly relative to the current reading, whose error stays.
  P_ = SymmetricCovariance();
  if (has_baseline_) addReadingCovariance(P_);
  baseline_counted_ = has_baseline_;
}

ODOMETRY_HOT void Odometry::integratePose(double ds, double h, double dphi_D, double dphi_E) {
  const double dtheta = 2.0 * h;
  const HalfAngle a = halfAngle(h);
  // n = [cos α sin α] of the mean heading α = θ + h: e = [cos θ sin θ] turned by h (angle
  // addition), n = cos h·e + sin h·e⊥, with sin h·e⊥ = sinc h·(h·e⊥) (h·e⊥ ahead of the series).
  const Eigen::Vector2d& e = heading_dir_;
  const Eigen::Vector2d n = a.cos * e + a.sinc * (h * perp(e));
  // The arc's displacement: its chord Δs·sinc h along α.
  const Eigen::Vector2d d = (ds * a.sinc) * n;
  if (covariance_enabled_) {
    const double dsinc_h = slip_enabled_ ? sincDerivative(h, a) : 0.0;
    propagateCovariance(ds, d, n, a.sinc, dsinc_h, dphi_D, dphi_E);
  }
  addCompensated(position_, position_c_, d);
  addCompensated(heading_, heading_c_, dtheta);
  // Wrap to [−π, π]: heading_ ∓ 2π_hi is exact (Sterbenz), the low part goes to the sum.
  if (heading_ > kPi || heading_ < -kPi) {
    const double turns = std::nearbyint(heading_ / (2.0 * kPi));
    heading_ -= turns * kTwoPiHi;
    heading_c_ -= turns * kTwoPiLo;
  }
  // [cos sin] of θ + 2h: n turned by h once more; evaluated afresh after a large step and every
  // kTrigRefreshInterval steps, so the rotations' rounding never accumulates.
  if (!a.series || ++trig_age_ >= kTrigRefreshInterval) {
    refreshHeadingTrig();
  } else {
    heading_dir_ = a.cos * n + a.sinc * (h * perp(n));
  }
}

ODOMETRY_HOT void Odometry::propagateCovariance(double ds, const Eigen::Vector2d& d,
                                                const Eigen::Vector2d& n, double sinc_h,
                                                double dsinc_h, double dphi_D, double dphi_E) {
  // P ← F·P·Fᵀ + G·Q·Gᵀ, the increments of both summed before they are added to P.
  // F = ∂q⁺/∂q = I + u·e_θᵀ, u = ∂[x y θ]⁺/∂θ − e_θ = [−Δy, Δx, 0]ᵀ:
  //   F·P·Fᵀ = P + u·pᵀ + p·uᵀ + P_θθ·u·uᵀ,  p = P·e_θ = [P_xθ P_yθ P_θθ]ᵀ,
  // i.e. with r = [P_xθ P_yθ]ᵀ + P_θθ/2·u (u_θ = 0: column θ changes by u·P_θθ, P_θθ not at all):
  //   P_xy-block += u·rᵀ + r·uᵀ,  [P_xθ P_yθ]ᵀ += P_θθ·u.
  SymmetricCovariance& P = P_;
  const Eigen::Vector2d u = perp(d);
  const Eigen::Vector2d r = P.cross + (0.5 * P.tt) * u;
  Eigen::Vector2d dP_x = u * r.x() + r * u.x();  // increment of column x of the x, y block
  Eigen::Vector2d dP_y = u * r.y() + r * u.y();  // increment of column y
  Eigen::Vector2d dP_cross = P.tt * u;
  // P += G·Q·Gᵀ, G = J·ᵛT_W, J = ∂q⁺/∂[Δs Δθ], Q = diag(k·|Δφ_D|, k·|Δφ_E|), as J·M·Jᵀ with
  // M = ᵛT_W·Q·ᵀᵛT_W = |Δφ_D|·k·t_D·t_Dᵀ + |Δφ_E|·k·t_E·t_Eᵀ (2×2, symmetric; k·t·tᵀ constant)
  // and J = [j_s j_θ; 0 1], its x, y rows the columns
  //   j_s = ∂[x y]⁺/∂Δs = sinc h·n,
  //   j_θ = ∂[x y]⁺/∂Δθ = Δs/2·(sinc h·n⊥ + sinc'h·n) = u/2 + Δs/2·sinc'h·n:
  //   P_xy-block += w_s·j_sᵀ + w_θ·j_θᵀ,  [P_xθ P_yθ]ᵀ += w_θ,  P_θθ += M_θθ,
  // with [w_s w_θ] = [j_s j_θ]·M: w_s = M_ss·j_s + M_sθ·j_θ, w_θ = M_sθ·j_s + M_θθ·j_θ.
  double dP_tt = 0.0;
  if (slip_enabled_) {
    const double aD = std::abs(dphi_D), aE = std::abs(dphi_E);
    const Eigen::Vector2d m = aD * slip_D_ + aE * slip_E_;  // [M_ss M_sθ]
    const double m_ss = m.x(), m_st = m.y(), m_tt = aD * slip_tt_D_ + aE * slip_tt_E_;
    const Eigen::Vector2d j_s = sinc_h * n;
    const Eigen::Vector2d j_t = 0.5 * u + (0.5 * ds * dsinc_h) * n;
    const Eigen::Vector2d w_s = m_ss * j_s + m_st * j_t, w_t = m_st * j_s + m_tt * j_t;
    dP_x += w_s * j_s.x() + w_t * j_t.x();
    dP_y += w_s * j_s.y() + w_t * j_t.y();
    dP_cross += w_t;
    dP_tt = m_tt;
  }
  P.xy.col(0) += dP_x;
  P.xy.col(1) += dP_y;
  P.cross += dP_cross;
  P.tt += dP_tt;
}

ODOMETRY_HOT void Odometry::pushWindowSample(int64_t stamp_ns) {
  // Ring indices in locals: the int64 stamps written to window_ may alias size_t members.
  std::size_t begin = window_begin_, size = window_size_;
  if (size == kWindowCapacity) {  // full: the oldest sample drops out
    begin = (begin + 1) % kWindowCapacity;
    --size;
  }
  window_[(begin + size) % kWindowCapacity] = WindowSample{stamp_ns, s_total_, theta_total_};
  ++size;
  // Keep the oldest sample not older than t_now − window, and always the previous one.
  const int64_t oldest_allowed = stamp_ns - window_ns_;
  while (size > 2 && window_[begin].stamp_ns < oldest_allowed) {
    begin = (begin + 1) % kWindowCapacity;
    --size;
  }
  window_begin_ = begin;
  window_size_ = size;
  const WindowSample& oldest = window_[begin];
  const int64_t span_ns = stamp_ns - oldest.stamp_ns;
  if (span_ns != span_ns_) {  // 1/span changes only with the window's span
    span_ns_ = span_ns;
    inv_span_ = 1.0 / (static_cast<double>(span_ns) * kNanosecond);
  }
  linear_ = (s_total_ - oldest.s) * inv_span_;
  angular_ = (theta_total_ - oldest.theta) * inv_span_;
}

OdometryStatus Odometry::update(double dphi_D, double dphi_E, int64_t stamp_ns) {
  if (!std::isfinite(dphi_D) || !std::isfinite(dphi_E)) return OdometryStatus::non_finite_input;
  if (!has_baseline_) {
    setBaseline(stamp_ns);
    return OdometryStatus::baseline_set;
  }
  // [Δs Δθ/2]ᵀ = diag(1, ½)·ᵛT_W·[Δφ_D Δφ_E]ᵀ: the half step angle h = Δθ/2 straight away
  // (Δθ = 2h exactly: halving commutes with the rounding).
  const Eigen::Vector2d ds_h = T_VW_half_.col(0) * dphi_D + T_VW_half_.col(1) * dphi_E;
  const double ds = ds_h.x(), dtheta = 2.0 * ds_h.y();
  integratePose(ds, ds_h.y(), dphi_D, dphi_E);
  baseline_counted_ = false;
  s_total_ += ds;
  theta_total_ += dtheta;
  if (stamp_ns <= stamp_ns_) {
    // No time to divide by: the displacement joins the newest window sample.
    WindowSample& newest = window_[(window_begin_ + window_size_ - 1) % kWindowCapacity];
    newest.s = s_total_;
    newest.theta = theta_total_;
    return OdometryStatus::non_increasing_stamp;
  }
  stamp_ns_ = stamp_ns;
  pushWindowSample(stamp_ns);
  return OdometryStatus::updated;
}

double Odometry::twistDelay() const {
  if (window_size_ < 2) return 0.0;
  return 0.5 * static_cast<double>(stamp_ns_ - windowAt(0).stamp_ns) * kNanosecond;
}

void Odometry::addReadingCovariance(SymmetricCovariance& P) const {
  const Eigen::Vector2d& e = heading_dir_;  // [cos θ sin θ]
  P.xy.col(0) += (reading_ss_ * e.x()) * e;
  P.xy.col(1) += (reading_ss_ * e.y()) * e;
  P.cross += reading_st_ * e;
  P.tt += reading_tt_;
}

Eigen::Matrix3d Odometry::poseCovariance() const {
  SymmetricCovariance P = P_;
  if (has_baseline_) addReadingCovariance(P);
  Eigen::Matrix3d M;
  // clang-format off
  M << P.xy(0, 0), P.xy(1, 0), P.cross.x(),
       P.xy(1, 0), P.xy(1, 1), P.cross.y(),
       P.cross.x(), P.cross.y(), P.tt;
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

#undef ODOMETRY_HOT
