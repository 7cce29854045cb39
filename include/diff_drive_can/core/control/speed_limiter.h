// Command limiting, the first block of the base controller's data flow:
//   cmd_vel → TwistLimiter → V_ref = [v ω]ᵀ, V'_ref → WheelSpeedController.
// One SpeedLimiter per axis (linear/x in m, angular/z in rad), with the parameter names of
// diff_drive_controller (linear/x/has_velocity_limits, ...). Velocity, acceleration and
// jerk bounds are signed: min_* ≤ quantity ≤ max_*.
//
// Without jerk limits the output is v_k = v_{k−1} + clamp(v* − v_{k−1}, a_min·dt, a_max·dt)
// with v* = clamp(v_target, v_min, v_max), so a step becomes the ramp v = a_max·t exactly,
// period after period (the state is the limiter's own previous output, never the command).
//
// With jerk limits the state is (v, a) and the limiter follows, every period, the
// time-optimal continuous profile from (v, a) to (v*, 0) under a_min ≤ a ≤ a_max,
// j_min ≤ a' ≤ j_max (an S-curve: jerk ramp, optional constant-acceleration cruise, jerk
// ramp back to a = 0) and samples it at t = dt. The first segment is bang-bang jerk with a
// braking check: acceleration keeps growing only while the velocity gained by bringing it
// back to zero at the jerk limit, a²/(2|j|), does not carry v past v*. Consequences:
//   * |a_k − a_{k−1}| ≤ j·dt, with equality while the jerk limit is active (not 2·j·dt);
//   * a stop (v* = 0) from a ≥ 0 cruise is monotone, ends at exactly 0 with a = 0 and
//     stays there: no overshoot, no backing up, no oscillation;
//   * the samples coincide with the closed-form S-curve, whatever dt is.
// Pure: dt is passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace diff_drive_can {

/// Limits of one axis. Units: [u], [u/s], [u/s²], [u/s³] with u = m (linear/x) or rad
/// (angular/z).
struct SpeedLimiterParameters {
  bool has_velocity_limits = false;
  double min_velocity = -1.0;  ///< lowest velocity [u/s], ≤ 0
  double max_velocity = 1.0;   ///< highest velocity [u/s], ≥ 0
  bool has_acceleration_limits = false;
  double min_acceleration = -1.0;  ///< lowest (most negative) acceleration [u/s²], < 0
  double max_acceleration = 1.0;   ///< highest acceleration [u/s²], > 0
  bool has_jerk_limits = false;
  double min_jerk = -5.0;  ///< lowest jerk [u/s³], < 0
  double max_jerk = 5.0;   ///< highest jerk [u/s³], > 0

  /// One message per invalid parameter, named as `prefix` + key ("linear/x/max_jerk = nan
  /// must be finite", parameter_check.h); empty when valid. NaN is refused even for a
  /// disabled limit.
  std::vector<std::string> validate(const std::string& prefix = "") const;

  /// Velocity and acceleration limits on, the jerk limit off; each min_* = −max_*.
  static SpeedLimiterParameters symmetric(double max_velocity, double max_acceleration,
                                          double max_jerk);
};

/// What the last limit() call did with its input.
enum class LimiterStatus {
  ok,
  non_finite_target,  ///< target was NaN or ±inf: treated as 0 (decelerate within the limits)
  invalid_period,     ///< dt ≤ 0 or not finite: state held, previous velocity returned
};

class SpeedLimiter {
 public:
  /// @pre params.validate() is empty (checked at start-up, not here).
  explicit SpeedLimiter(const SpeedLimiterParameters& params = SpeedLimiterParameters());

  /// Advances the limiter by dt [s] towards v_target [u/s]; returns the limited velocity.
  double limit(double v_target, double dt);

  /// Sets the state to (velocity, 0 acceleration), e.g. to the measured speed on start-up,
  /// clamped into the velocity limits (0 for a non-finite velocity): whatever a measurement
  /// says, the limiter never restarts outside its limits.
  void reset(double velocity = 0.0);

  /// Takes new limits between two limit() calls and keeps the state (v, a): the next period
  /// moves from the last output towards the new bounds within them (a velocity above a new
  /// max_velocity ramps down at the acceleration limit), the output never jumps.
  /// @pre params.validate() is empty.
  void setParameters(const SpeedLimiterParameters& params) { params_ = params; }

  double velocity() const { return v_; }      ///< last limited velocity [u/s]
  double acceleration() const { return a_; }  ///< its derivative at the last sample [u/s²]
  LimiterStatus lastStatus() const { return status_; }
  const SpeedLimiterParameters& parameters() const { return params_; }

  /// Clamps v to [min_velocity, max_velocity] when velocity limits are enabled [u/s].
  double clampVelocity(double v) const;

 private:
  /// One period of the jerk-limited profile towards v_goal (already velocity-clamped).
  void stepJerkLimited(double v_goal, double dt);

  SpeedLimiterParameters params_;
  double v_ = 0.0;  ///< previous output velocity [u/s]
  double a_ = 0.0;  ///< acceleration at the previous output [u/s²]
  LimiterStatus status_ = LimiterStatus::ok;
};

/// Both axes of the body twist V = [v ω]ᵀ.
struct TwistLimiterParameters {
  SpeedLimiterParameters linear;   ///< linear/x: [m/s], [m/s²], [m/s³]
  SpeedLimiterParameters angular;  ///< angular/z: [rad/s], [rad/s²], [rad/s³]
  /// When the velocity limit of either axis scales the command down, scale both axes by the
  /// same factor so the turning radius v/ω is kept (e.g. a full-speed arc stays that arc).
  bool preserve_turning_radius = false;

  /// Messages name `prefix` + "linear/x/..." and "angular/z/..." (parameter_check.h).
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

class TwistLimiter {
 public:
  explicit TwistLimiter(const TwistLimiterParameters& params = TwistLimiterParameters());

  /// Limits V_target = [v ω]ᵀ [m/s, rad/s] over dt [s]; returns V_ref. If either component
  /// is not finite the whole command is replaced by 0 (decelerate), lastStatus() tells.
  /// preserve_turning_radius acts on the velocity limits only: while acceleration or jerk
  /// limits are active the two axes ramp independently (v/ω is exact again once settled).
  Eigen::Vector2d limit(const Eigen::Vector2d& V_target, double dt);

  /// Restarts from V [m/s, rad/s] inside both velocity limits (SpeedLimiter::reset; with
  /// preserve_turning_radius one common scale first), 0 when V is not finite.
  void reset(const Eigen::Vector2d& V = Eigen::Vector2d::Zero());

  /// New limits of both axes between two limit() calls, the state kept (SpeedLimiter's).
  void setParameters(const TwistLimiterParameters& params);
  const TwistLimiterParameters& parameters() const { return params_; }

  Eigen::Vector2d velocity() const;      ///< V_ref [m/s, rad/s]
  Eigen::Vector2d acceleration() const;  ///< V'_ref [m/s², rad/s²]
  LimiterStatus lastStatus() const { return status_; }

 private:
  /// Common factor in [0, 1] that brings V inside both velocity limits.
  double turningRadiusScale(const Eigen::Vector2d& V) const;

  TwistLimiterParameters params_;
  SpeedLimiter linear_;
  SpeedLimiter angular_;
  LimiterStatus status_ = LimiterStatus::ok;
};

}  // namespace diff_drive_can
