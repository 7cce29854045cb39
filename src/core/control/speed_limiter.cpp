// Velocity, acceleration and jerk limiting of one axis (SpeedLimiter) and of the body twist
// V = [v ω]ᵀ (TwistLimiter); the jerk-limited case samples the time-optimal S-curve.
#include "diff_drive_can/core/control/speed_limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

SpeedLimiterParameters SpeedLimiterParameters::symmetric(double max_velocity,
                                                         double max_acceleration, double max_jerk) {
  SpeedLimiterParameters l;
  l.has_velocity_limits = l.has_acceleration_limits = true;
  l.has_jerk_limits = false;
  l.max_velocity = max_velocity;
  l.min_velocity = -max_velocity;
  l.max_acceleration = max_acceleration;
  l.min_acceleration = -max_acceleration;
  l.max_jerk = max_jerk;
  l.min_jerk = -max_jerk;
  return l;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Relative tolerance of the braking check v_s ≤ v*: a profile that would end this close to
/// the goal is treated as ending on it (rounding of v_s = v + a²/(2|j|) is ~1e-16 relative).
constexpr double kBrakingTolerance = 1e-12;

struct Sample {
  double v;  ///< velocity [u/s]
  double a;  ///< acceleration [u/s²]
};

/// Time-optimal profile from (v0, a0) up to (v_goal, 0), for goals not below the braking
/// velocity (v0 + a0²/(2·j_dn) if a0 ≥ 0, v0 − a0²/(2·j_up) if a0 < 0): jerk +j_up while a
/// rises to the peak a_p, cruise at a_p = a_hi if needed, jerk −j_dn back to a = 0; sampled
/// at tau [s].
/// Peak from the velocity budget (a_p² − a0²)/(2·j_up) + a_p²/(2·j_dn) = v_goal − v0.
Sample advanceUp(double v0, double a0, double v_goal, double j_up, double j_dn, double a_hi,
                 double tau) {
  const double budget = v_goal - v0 + a0 * a0 / (2.0 * j_up);
  double a_p = std::sqrt(std::max(0.0, budget / (0.5 / j_up + 0.5 / j_dn)));
  a_p = std::max(a_p, std::max(a0, 0.0));  // rounding at the braking point: T1 = 0
  double T2 = 0.0;                         // cruise at a_hi [s]
  if (a_p > a_hi) {
    a_p = a_hi;
    const double dv13 = (a_p * a_p - a0 * a0) / (2.0 * j_up) + a_p * a_p / (2.0 * j_dn);
    T2 = std::max(0.0, (v_goal - v0 - dv13) / a_p);
  }
  const double T1 = (a_p - a0) / j_up;  // jerk +j_up [s]
  const double T3 = a_p / j_dn;         // jerk −j_dn [s]
  if (tau >= T1 + T2 + T3) return {v_goal, 0.0};
  if (tau < T1) return {v0 + a0 * tau + 0.5 * j_up * tau * tau, a0 + j_up * tau};
  const double v1 = v0 + (a_p * a_p - a0 * a0) / (2.0 * j_up);
  if (tau < T1 + T2) return {v1 + a_p * (tau - T1), a_p};
  const double t3 = tau - T1 - T2;
  return {v1 + a_p * T2 + a_p * t3 - 0.5 * j_dn * t3 * t3, a_p - j_dn * t3};
}

}  // namespace

std::vector<std::string> SpeedLimiterParameters::validate(const std::string& prefix) const {
  // min ≤ 0 ≤ max for every enabled limit, so min ≤ max needs no check of its own.
  ParameterCheck c(prefix);
  const char* kStop = "the axis must be able to stop";
  if (has_velocity_limits) {
    c.atMost("min_velocity", min_velocity, 0.0, kStop);
    c.atLeast("max_velocity", max_velocity, 0.0, kStop);
  } else {
    c.notNaN("min_velocity", min_velocity);
    c.notNaN("max_velocity", max_velocity);
  }
  if (has_acceleration_limits) {
    c.negative("min_acceleration", min_acceleration);
    c.positive("max_acceleration", max_acceleration);
  } else {
    c.notNaN("min_acceleration", min_acceleration);
    c.notNaN("max_acceleration", max_acceleration);
  }
  if (has_jerk_limits) {
    c.negative("min_jerk", min_jerk);
    c.positive("max_jerk", max_jerk);
  } else {
    c.notNaN("min_jerk", min_jerk);
    c.notNaN("max_jerk", max_jerk);
  }
  return c.errors();
}

SpeedLimiter::SpeedLimiter(const SpeedLimiterParameters& params) : params_(params) {}

void SpeedLimiter::reset(double velocity) {
  // Never a state outside the limits: the reference the limiter restarts from is the one the
  // next periods ramp from, so a measured (or garbage) speed beyond them must not become it.
  v_ = std::isfinite(velocity) ? clampVelocity(velocity) : 0.0;
  a_ = 0.0;
  status_ = LimiterStatus::ok;
}

double SpeedLimiter::clampVelocity(double v) const {
  if (!params_.has_velocity_limits) return v;
  return std::min(std::max(v, params_.min_velocity), params_.max_velocity);
}

double SpeedLimiter::limit(double v_target, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    status_ = LimiterStatus::invalid_period;
    return v_;
  }
  status_ = LimiterStatus::ok;
  if (!std::isfinite(v_target)) {
    status_ = LimiterStatus::non_finite_target;
    v_target = 0.0;
  }
  const double v_goal = clampVelocity(v_target);
  if (params_.has_jerk_limits) {
    stepJerkLimited(v_goal, dt);
    return v_;
  }
  double dv = v_goal - v_;
  if (params_.has_acceleration_limits) {
    dv = std::min(std::max(dv, params_.min_acceleration * dt), params_.max_acceleration * dt);
  }
  // A step that lands on the goal lands on it exactly (no v + (goal − v) rounding).
  const double v_new = dv == v_goal - v_ ? v_goal : v_ + dv;
  a_ = dv / dt;
  v_ = v_new;
  return v_;
}

void SpeedLimiter::stepJerkLimited(double v_goal, double dt) {
  const double j_up = params_.max_jerk;   // raises a [u/s³]
  const double j_dn = -params_.min_jerk;  // lowers a, magnitude [u/s³]
  const double a_hi = params_.has_acceleration_limits ? params_.max_acceleration : kInf;
  const double a_lo = params_.has_acceleration_limits ? params_.min_acceleration : -kInf;
  const double a0 = std::min(std::max(a_, a_lo), a_hi);
  // Braking check: velocity reached when a is brought to 0 as fast as the jerk allows.
  const double v_brake = v_ + (a0 >= 0.0 ? a0 * a0 / (2.0 * j_dn) : -a0 * a0 / (2.0 * j_up));
  const double tol = kBrakingTolerance * (1.0 + std::abs(v_) + std::abs(v_goal));
  Sample s;
  if (v_brake <= v_goal + tol) {
    s = advanceUp(v_, a0, v_goal, j_up, j_dn, a_hi, dt);
  } else {  // mirror v → −v: the roles of the two jerk and acceleration bounds swap
    s = advanceUp(-v_, -a0, -v_goal, j_dn, j_up, -a_lo, dt);
    s.v = -s.v;
    s.a = -s.a;
  }
  v_ = s.v;
  a_ = s.a;
}

std::vector<std::string> TwistLimiterParameters::validate(const std::string& prefix) const {
  ParameterCheck c;
  c.append(linear.validate(prefix + "linear/x/"));
  c.append(angular.validate(prefix + "angular/z/"));
  return c.errors();
}

TwistLimiter::TwistLimiter(const TwistLimiterParameters& params)
    : params_(params), linear_(params.linear), angular_(params.angular) {}

double TwistLimiter::turningRadiusScale(const Eigen::Vector2d& V) const {
  double scale = 1.0;
  const SpeedLimiterParameters* axes[2] = {&params_.linear, &params_.angular};
  for (int i = 0; i < 2; ++i) {
    const SpeedLimiterParameters& p = *axes[i];
    if (!p.has_velocity_limits) continue;
    if (V(i) > p.max_velocity) scale = std::min(scale, p.max_velocity / V(i));
    if (V(i) < p.min_velocity) scale = std::min(scale, p.min_velocity / V(i));
  }
  return scale;
}

Eigen::Vector2d TwistLimiter::limit(const Eigen::Vector2d& V_target, double dt) {
  Eigen::Vector2d V = V_target;
  const bool finite = std::isfinite(V(0)) && std::isfinite(V(1));
  if (!finite) V.setZero();
  if (finite && params_.preserve_turning_radius) V *= turningRadiusScale(V);
  const double v = linear_.limit(V(0), dt);
  const double w = angular_.limit(V(1), dt);
  status_ = !finite ? LimiterStatus::non_finite_target : linear_.lastStatus();
  return Eigen::Vector2d(v, w);
}

void TwistLimiter::reset(const Eigen::Vector2d& V) {
  // Inside both velocity limits (one common scale with preserve_turning_radius), 0 if not finite.
  Eigen::Vector2d V_in = V.allFinite() ? V : Eigen::Vector2d::Zero();
  if (params_.preserve_turning_radius) V_in *= turningRadiusScale(V_in);
  linear_.reset(V_in(0));
  angular_.reset(V_in(1));
  status_ = LimiterStatus::ok;
}

void TwistLimiter::setParameters(const TwistLimiterParameters& params) {
  params_ = params;
  linear_.setParameters(params.linear);
  angular_.setParameters(params.angular);
}

Eigen::Vector2d TwistLimiter::velocity() const {
  return Eigen::Vector2d(linear_.velocity(), angular_.velocity());
}

Eigen::Vector2d TwistLimiter::acceleration() const {
  return Eigen::Vector2d(linear_.acceleration(), angular_.acceleration());
}

}  // namespace diff_drive_can
