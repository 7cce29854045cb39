// Wheel odometry, the measurement side of the data flow:
//   encoder ticks (wrap-safe deltas, caller) → wheel angle increments Δφ_D, Δφ_E [rad]
//   + the encoder sample's stamp → Odometry → pose q = [x y θ]ᵀ and twist V = [v ω]ᵀ.
//
// Displacements: the seed's ᵛT_W applied to angle increments instead of speeds,
//   [Δs Δθ]ᵀ = ᵛT_W·[Δφ_D Δφ_E]ᵀ,  Δs = (r_D·Δφ_D + r_E·Δφ_E)/2,  Δθ = (r_D·Δφ_D − r_E·Δφ_E)/b.
// Pose: q' = ᑫT_V·V integrated exactly over the step, assuming a constant twist between two
// samples (a circular arc):
//   x += Δs·cos(θ + Δθ/2)·sinc(Δθ/2),  y += Δs·sin(θ + Δθ/2)·sinc(Δθ/2),  θ += Δθ,
// sinc(h) = sin(h)/h and sin h, cos h evaluated by their Taylor series below
// kSmallAngleThreshold, so there is no division by a tiny Δθ and a straight line (Δθ = 0) is
// x += Δs·cosθ exactly. cos(θ + h), sin(θ + h) come by angle addition from cos θ, sin θ, which
// are carried from step to step (rotated by 2h) and evaluated afresh every kTrigRefreshInterval
// steps and after any step with |h| ≥ kSmallAngleThreshold: a period costs no libm call. x, y, θ
// are compensated sums (each addition's rounding error, exact by TwoSum, carried along), so 1e5
// steps round like one: a 9.5 m circle closes to ~1e-14 m.
//
// Twist: displacement over elapsed sample time across a window of `velocity_window` seconds,
//   v = (s_now − s_old)/(t_now − t_old),  ω = (θ_now − θ_old)/(t_now − t_old),
// where s, θ are the cumulative path length and heading and t_old is the oldest sample not
// older than t_now − velocity_window (at least the previous sample). This is the exact mean
// twist over [t_old, t_now]: exact for a constant twist, whatever the sample spacing (no
// spikes from jittery intervals, since only sample stamps are used), and for a linearly
// changing twist it equals the true twist at the window's midpoint, i.e. the reported twist
// lags by (t_now − t_old)/2 ≈ velocity_window/2 (twistDelay()). A longer window averages
// more encoder quantisation (σ_v ∝ 1/window) at the cost of more lag.
//
// Covariance (seed's ᵛT_W and the Jacobians of the arc update, per step, by hand on the blocks
// of the symmetric 3×3 P: F is the identity plus a column, G = J·ᵛT_W with J's θ row [0 1]):
//   P ← F·P·Fᵀ + G·Q·Gᵀ,  F = ∂q⁺/∂q,  G = ∂q⁺/∂[Δφ_D Δφ_E],
//   Q = diag(k·|Δφ_D|, k·|Δφ_E|)  with k = slip_variance_rate (wheel slip, grows with travel).
// Encoder quantisation adds σ_q² = encoder_resolution²/12 per reading, but it does not
// accumulate: the readings telescope (Δφ_k = φ_k − φ_{k−1}), so only the baseline reading
// (propagated through F from the baseline on) and the latest reading (G₀·Σ_q·G₀ᵀ with
// G₀ = ᑫT_V(θ)·ᵛT_W, added when queried) enter; intermediate readings only through the change
// of G between consecutive steps, which is neglected. The twist covariance maps the wheel-angle
// variance over the window (two end readings, 2σ_q², plus k·|ΔΦ|) through ᵛT_W / span².
//
// Pure: stamps are passed in (int64 ns, e.g. the kernel's receive stamp), no clocks, no
// allocation (fixed-capacity ring buffer), no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

struct OdometryParameters {
  DiffDriveGeometry geometry;       ///< r_D, r_E [m], b [m]
  double velocity_window = 0.05;    ///< twist averaging window [s], ≥ 1e-6
  double encoder_resolution = 0.0;  ///< wheel angle per encoder tick [rad], ≥ 0 (0: none)
  double slip_variance_rate =
      1e-5;  ///< k: Var(Δφ) grows by k·|Δφ| [rad²/rad], ≥ 0 (odometry ~slip_variance_rate)

  /// One message per invalid parameter, named `prefix` + key (parameter_check.h):
  /// "odometry/velocity_window = 0 must be >= 1e-06".
  std::vector<std::string> validate(const std::string& prefix = "odometry/") const;
};

enum class OdometryStatus {
  updated,               ///< pose and twist advanced
  baseline_set,          ///< first sample (or first after clearBaseline()): stamp taken as the
                         ///< baseline, its increments ignored, pose unchanged
  non_increasing_stamp,  ///< stamp ≤ previous stamp (duplicate/reordered frame): increments
                         ///< still integrated into the pose (distance is never lost), stamp
                         ///< ignored, twist window unchanged in time
  non_finite_input,      ///< NaN/inf increment: sample skipped, nothing changed
  held,                  ///< a wheel is missing: pose held, nothing integrated (WheelAngleFeed)
};

class Odometry {
 public:
  /// Ring-buffer capacity: the window holds at most this many samples (0.05 s at up to
  /// ~10 kHz). Beyond it the oldest samples drop out and the window span shrinks.
  static constexpr std::size_t kWindowCapacity = 512;
  /// Below this |Δθ/2| [rad] (a turn of 2 rad/s over 0.1 s), sinc, sin and cos of h are Taylor
  /// series to h⁸ (sinc, truncation < 3e-18) and h¹⁰ (cos, < 3e-21); above it, libm.
  static constexpr double kSmallAngleThreshold = 0.1;
  /// cos θ, sin θ are evaluated afresh after this many rotations by the step angle [steps].
  static constexpr int kTrigRefreshInterval = 64;

  /// @pre params.validate() is empty (checked at start-up, not here).
  explicit Odometry(const OdometryParameters& params = OdometryParameters());

  /// Integrates one encoder sample: wheel angle increments since the previous sample
  /// dphi_D (right), dphi_E (left) [rad], taken at stamp_ns [ns].
  OdometryStatus update(double dphi_D, double dphi_E, int64_t stamp_ns);

  /// Takes stamp_ns [ns] as the baseline now; the next update() integrates from it. Pose
  /// kept, twist window restarted. Calling it again before any update() only moves the stamp.
  void setBaseline(int64_t stamp_ns);
  /// Forgets the baseline (e.g. the encoder counters restarted): the next update() only sets
  /// it again, so a restart never makes the pose jump. Pose kept, twist window cleared.
  void clearBaseline();
  bool hasBaseline() const { return has_baseline_; }

  /// Sets the pose (x, y [m], θ [rad]); its covariance restarts from the current reading's
  /// quantisation (zero without encoder_resolution). The twist window holds
  /// path length and heading change, not pose, so the twist is unaffected.
  void resetPose(double x, double y, double heading);

  double x() const { return position_.x() + position_c_.x(); }  ///< [m]
  double y() const { return position_.y() + position_c_.y(); }  ///< [m]
  double heading() const { return heading_ + heading_c_; }  ///< θ in [−π, π] (to rounding) [rad]
  double linear() const { return linear_; }                 ///< v, mean over the window [m/s]
  double angular() const { return angular_; }               ///< ω, mean over the window [rad/s]
  int64_t stamp() const { return stamp_ns_; }               ///< stamp of the latest sample [ns]
  /// (t_now − t_old)/2: how far the twist lags the latest sample [s]; 0 without a twist.
  double twistDelay() const;

  /// Pose covariance of [x y θ] [m², m², rad², cross terms m·rad].
  Eigen::Matrix3d poseCovariance() const;
  /// Twist covariance of [v ω] from the quantisation of the window's end readings
  /// [(m/s)², (rad/s)², m·rad/s²]; zero until two samples are in the window.
  Eigen::Matrix2d twistCovariance() const;

  const OdometryParameters& parameters() const { return params_; }

 private:
  /// Symmetric 3×3 covariance of [x y θ] in blocks for 2-wide arithmetic: the x, y block (both
  /// triangles, so that its updates are column operations), the x, y entries of column θ and
  /// P_θθ. poseCovariance() takes P_xy from the lower triangle.
  struct SymmetricCovariance {
    Eigen::Matrix2d xy = Eigen::Matrix2d::Zero();     ///< [P_xx P_xy; P_yx P_yy] [m²]
    Eigen::Vector2d cross = Eigen::Vector2d::Zero();  ///< [P_xθ P_yθ] [m·rad]
    double tt = 0.0;                                  ///< P_θθ [rad²]
  };
  struct WindowSample {
    int64_t stamp_ns;  ///< sample stamp [ns]
    double s;          ///< cumulative path length since the baseline [m]
    double theta;      ///< cumulative heading change since the baseline [rad]
  };

  /// ds = Δs [m], h = Δθ/2 [rad], dphi_D, dphi_E = Δφ_D, Δφ_E [rad].
  void integratePose(double ds, double h, double dphi_D, double dphi_E);
  /// P ← F·P·Fᵀ + G·Q·Gᵀ for one arc step: ds = Δs [m], d = [Δx Δy] [m], n = [cos α sin α]
  /// of the mean heading α = θ + h (h = Δθ/2 [rad]), sinc_h = sinc(h), dsinc_h = sinc'(h) (used
  /// only with slip), dphi_D, dphi_E = Δφ_D, Δφ_E [rad].
  void propagateCovariance(double ds, const Eigen::Vector2d& d, const Eigen::Vector2d& n,
                           double sinc_h, double dsinc_h, double dphi_D, double dphi_E);
  void pushWindowSample(int64_t stamp_ns);
  /// heading_dir_ from heading().
  void refreshHeadingTrig();
  /// P += G₀·Σ_q·G₀ᵀ: one reading's quantisation mapped to the pose at the current heading.
  void addReadingCovariance(SymmetricCovariance& P) const;
  const WindowSample& windowAt(std::size_t i) const;  ///< 0 = oldest

  OdometryParameters params_;
  Eigen::Matrix2d T_VW_;       ///< ᵛT_W: [Δφ_D Δφ_E] [rad] → [Δs Δθ] [m, rad]
  Eigen::Matrix2d T_VW_half_;  ///< diag(1, ½)·ᵛT_W: [Δφ_D Δφ_E] [rad] → [Δs Δθ/2] [m, rad]
  double sigma_q2_ = 0.0;      ///< quantisation variance of one reading [rad²]
  double reading_ss_ = 0.0;  ///< σ_q²·|row 0 of ᵛT_W|² [m²] (addReadingCovariance)
  double reading_st_ = 0.0;  ///< σ_q²·row 0 · row 1 of ᵛT_W [m·rad]
  double reading_tt_ = 0.0;  ///< σ_q²·|row 1 of ᵛT_W|² [rad²]
  int64_t window_ns_ = 0;    ///< velocity_window [ns]
  bool covariance_enabled_;  ///< encoder_resolution or slip_variance_rate set
  Eigen::Matrix2d T_WV_;  ///< ᵂT_V = (ᵛT_W)⁻¹: [Δs Δθ] [m, rad] → [Δφ_D Δφ_E] [rad]
  /// M = ᵛT_W·Q·ᵀᵛT_W = |Δφ_D|·k·t_D·t_Dᵀ + |Δφ_E|·k·t_E·t_Eᵀ (t_D, t_E the columns of ᵛT_W):
  /// the constant k·t·tᵀ of each wheel per radian, [M_ss M_sθ] [m²/rad, m/rad] and M_θθ [1/rad].
  Eigen::Vector2d slip_D_, slip_E_;
  double slip_tt_D_ = 0.0, slip_tt_E_ = 0.0;
  bool slip_enabled_ = false;  ///< slip_variance_rate > 0

  // Pose as compensated sums value + rounding error (see addCompensated in the source).
  Eigen::Vector2d position_ = Eigen::Vector2d::Zero();       ///< [x y] [m]
  Eigen::Vector2d position_c_ = Eigen::Vector2d::Zero();     ///< rounding error of position_ [m]
  Eigen::Vector2d heading_dir_ = Eigen::Vector2d(1.0, 0.0);  ///< [cos θ sin θ] of heading() [1]
  double heading_ = 0.0;                                     ///< [rad], wrapped to [−π, π]
  int trig_age_ = 0;  ///< rotations since heading_dir_ was evaluated
  // Not next to heading_: GCC would fuse their two updates into one 16-byte access, which the
  // next update's load cannot forward from the two 8-byte stores (a stall on every sample).
  double heading_c_ = 0.0;  ///< rounding error carried with heading_ [rad]
  double linear_ = 0.0;     ///< [m/s]
  double angular_ = 0.0;    ///< [rad/s]
  SymmetricCovariance P_;   ///< propagated pose covariance (without the latest reading)

  bool has_baseline_ = false;
  bool baseline_counted_ = false;  ///< its reading's covariance is in P_, no update since
  int64_t stamp_ns_ = 0;           ///< latest accepted stamp [ns]
  double s_total_ = 0.0;           ///< cumulative path length since the baseline [m]
  double theta_total_ = 0.0;       ///< cumulative heading change since the baseline [rad]

  std::array<WindowSample, kWindowCapacity> window_;
  std::size_t window_begin_ = 0;  ///< index of the oldest sample in window_
  std::size_t window_size_ = 0;   ///< number of samples in window_
  int64_t span_ns_ = 0;           ///< t_now − t_old of the latest twist [ns]
  double inv_span_ = 0.0;         ///< 1/(t_now − t_old) [1/s]
};

}  // namespace diff_drive_can
