// Rolling and sliding rows of the seed's five wheel types.
#include "diff_drive_can/core/model/wheel_constraints.h"

#include <cmath>
#include <utility>

#include "diff_drive_can/core/model/planar_rotation.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

const char* toString(WheelType type) {
  switch (type) {
    case WheelType::fixed_standard:
      return "fixed";
    case WheelType::steered_standard:
      return "steered";
    case WheelType::castor:
      return "castor";
    case WheelType::swedish:
      return "swedish";
    case WheelType::spherical:
      return "spherical";
  }
  return "unknown";
}

std::vector<std::string> Wheel::validate(const std::string& prefix) const {
  ParameterCheck c(prefix.empty() ? "wheel '" + name + "': " : prefix);
  c.nonNegative("l", l);
  c.finite("phi", phi);
  c.finite("alpha", alpha);
  c.positive("r", r);
  if (type == WheelType::castor) c.finite("d", d);
  if (type == WheelType::swedish) {
    c.finite("beta", beta);
    c.positive("r_rp", r_rp);
  }
  return c.errors();
}

namespace {

// The seed's row pair for a wheel whose axle points at ψ = φ+α (standard, castor, spherical;
// the Swedish wheel uses the same pair at α+β), multiplied by (ᴵR_R(θ))ᵀ.
WheelConstraintRows standardPair(double l, double phi, double alpha, double r, double theta) {
  const Eigen::Matrix3d R_T = robotFromInertial(theta);  // (ᴵR_R(θ))ᵀ = ᴿR_I(θ)
  WheelConstraintRows rows;
  rows.rolling.a << std::sin(phi + alpha), -std::cos(phi + alpha), -l * std::cos(alpha);
  rows.rolling.a = rows.rolling.a * R_T;
  rows.rolling.c_omega_r = -r;
  rows.sliding.a << std::cos(phi + alpha), std::sin(phi + alpha), l * std::sin(alpha);
  rows.sliding.a = rows.sliding.a * R_T;
  return rows;
}

}  // namespace

WheelConstraintRows fixedStandardRows(double l, double phi, double alpha, double r, double theta) {
  return standardPair(l, phi, alpha, r, theta);
}

WheelConstraintRows steeredStandardRows(double l, double phi, double alpha_t, double r,
                                        double theta) {
  return standardPair(l, phi, alpha_t, r, theta);
}

WheelConstraintRows castorRows(double l, double phi, double alpha_t, double r, double d,
                               double theta) {
  WheelConstraintRows rows = standardPair(l, phi, alpha_t, r, theta);
  rows.sliding.c_alpha_dot = d;
  return rows;
}

WheelConstraintRows swedishRows(double l, double phi, double alpha, double beta, double r,
                                double r_rp, double theta) {
  WheelConstraintRows rows = standardPair(l, phi, alpha + beta, r, theta);
  rows.rolling.c_omega_r = -r * std::cos(beta);
  rows.sliding.c_omega_r = r * std::sin(beta);  // the seed prints −: a misprint (header)
  rows.sliding.c_omega_rp = -r_rp;
  return rows;
}

WheelConstraintRows sphericalRows(double l, double phi, double alpha_t, double r, double theta) {
  return standardPair(l, phi, alpha_t, r, theta);
}

WheelConstraintRows wheelConstraintRows(const Wheel& w, double theta) {
  switch (w.type) {
    case WheelType::fixed_standard:
      return fixedStandardRows(w.l, w.phi, w.alpha, w.r, theta);
    case WheelType::steered_standard:
      return steeredStandardRows(w.l, w.phi, w.alpha, w.r, theta);
    case WheelType::castor:
      return castorRows(w.l, w.phi, w.alpha, w.r, w.d, theta);
    case WheelType::swedish:
      return swedishRows(w.l, w.phi, w.alpha, w.beta, w.r, w.r_rp, theta);
    case WheelType::spherical:
      return sphericalRows(w.l, w.phi, w.alpha, w.r, theta);
  }
  return WheelConstraintRows{};
}

double constraintResidual(const ConstraintRow& row, const Eigen::Vector3d& q_dot,
                          const WheelRates& rates) {
  return row.a.dot(q_dot) + row.c_omega_r * rates.omega_r + row.c_alpha_dot * rates.alpha_dot +
         row.c_omega_rp * rates.omega_rp;
}

double wrapAngle(double angle) {
  double a = std::remainder(angle, 2.0 * M_PI);  // [−π, π]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

Wheel placeWheel(Wheel wheel, const Eigen::Vector2d& contact, double psi) {
  wheel.l = contact.norm();
  wheel.phi = wheel.l > 0.0 ? std::atan2(contact.y(), contact.x()) : 0.0;
  wheel.alpha = wrapAngle(psi - wheel.phi);
  return wheel;
}

Wheel placeCastor(Wheel wheel, const Eigen::Vector2d& steering_axis, double psi, double d) {
  const Eigen::Vector2d e_roll(std::sin(psi), -std::cos(psi));
  wheel.d = d;
  return placeWheel(std::move(wheel), steering_axis + d * e_roll, psi);
}

}  // namespace diff_drive_can
