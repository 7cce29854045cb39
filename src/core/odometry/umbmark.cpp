// UMBmark's square and calibration (umbmark.h, doc/calibration.md).
#include "diff_drive_can/core/odometry/umbmark.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {

/// Below this |h| [rad] sinc(h) = sin(h)/h is its Taylor series 1 − h²/6 + h⁴/120
/// (truncation < 2e-29).
constexpr double kSincSeriesThreshold = 1e-4;
/// The Gauss–Newton fit stops when the step in (E_d, E_b) is below this [1] ...
constexpr double kStepTolerance = 1e-13;
/// ... or after this many iterations (it converges quadratically, in 3-5 from the first order).
constexpr int kMaxIterations = 50;
/// Central-difference step of the Jacobian, relative to E_d, E_b [1].
constexpr double kJacobianStep = 1e-6;

double sinc(double h) {
  if (std::abs(h) < kSincSeriesThreshold) {
    const double h2 = h * h;
    return 1.0 - h2 / 6.0 + h2 * h2 / 120.0;
  }
  return std::sin(h) / h;
}

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// The truth the fit tries: r_D/r_E = E_d at the odometry's mean radius, b = E_b·b_used.
DiffDriveGeometry candidateTruth(const DiffDriveGeometry& odometry, double E_d, double E_b) {
  const double r_mean = 0.5 * (odometry.r_D + odometry.r_E);
  DiffDriveGeometry g;
  g.r_D = 2.0 * r_mean * E_d / (E_d + 1.0);
  g.r_E = 2.0 * r_mean / (E_d + 1.0);
  g.b = E_b * odometry.b;
  return g;
}

/// Both directions' end positions of the exact model: [x_cw y_cw x_ccw y_ccw] [m].
Eigen::Vector4d modelCentres(const DiffDriveGeometry& odometry, double E_d, double E_b, double L) {
  const DiffDriveGeometry truth = candidateTruth(odometry, E_d, E_b);
  Eigen::Vector4d m;
  m.head<2>() = squareEndError(odometry, truth, L, SquareDirection::clockwise).head<2>();
  m.tail<2>() = squareEndError(odometry, truth, L, SquareDirection::counter_clockwise).head<2>();
  return m;
}

Eigen::Vector2d mean(const std::vector<Eigen::Vector2d>& v) {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& e : v) s += e;
  return s / static_cast<double>(v.size());
}

void checkRuns(ParameterCheck& c, const std::string& name, const std::vector<Eigen::Vector2d>& v,
               double perimeter) {
  if (v.empty()) c.fail(name, "(none)", "at least one run");
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string key = name + "[" + std::to_string(i) + "]/";
    for (int j = 0; j < 2; ++j) {
      const std::string axis = key + (j == 0 ? "x" : "y");
      const double e = v[i](j);
      if (!std::isfinite(e)) {
        c.finite(axis, e);
      } else {
        c.require(axis, ParameterCheck::text(e), std::abs(e) < perimeter,
                  "within the perimeter 4L = " + ParameterCheck::text(perimeter) + " m");
      }
    }
  }
}

}  // namespace

std::array<SquareSegment, 8> umbmarkSquare(double side_length, SquareDirection direction) {
  const double turn = direction == SquareDirection::counter_clockwise ? M_PI_2 : -M_PI_2;
  // Leg k runs along heading k·turn: [cos sin] as exact integers (cos(π/2) is 6e-17, not 0).
  const int cosine[4] = {1, 0, -1, 0};
  const int side = direction == SquareDirection::counter_clockwise ? 1 : -1;
  std::array<SquareSegment, 8> s;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    SquareSegment& leg = s[2 * k];
    leg.kind = SquareSegment::Kind::straight;
    leg.distance = side_length;
    pose.x() += side_length * cosine[k];
    pose.y() += side_length * side * cosine[(k + 3) % 4];
    leg.goal = pose;
    SquareSegment& rotation = s[2 * k + 1];
    rotation.kind = SquareSegment::Kind::turn;
    rotation.angle = turn;
    pose.z() = k == 3 ? 0.0 : wrapAngle(turn * (k + 1));
    rotation.goal = pose;
  }
  return s;
}

Eigen::Vector3d squareEndError(const DiffDriveGeometry& odometry, const DiffDriveGeometry& truth,
                               double side_length, SquareDirection direction) {
  // [Δs Δθ]_true = ᵛT_W(truth)·ᵂT_V(odometry)·[Δs Δθ]_odometry.
  const Eigen::Matrix2d A = T_VW(truth) * T_WV(odometry);
  double x = 0.0, y = 0.0, theta = 0.0;
  for (const SquareSegment& seg : umbmarkSquare(side_length, direction)) {
    const Eigen::Vector2d d = A * Eigen::Vector2d(seg.distance, seg.angle);
    const double h = 0.5 * d(1);
    x += d(0) * sinc(h) * std::cos(theta + h);
    y += d(0) * sinc(h) * std::sin(theta + h);
    theta += d(1);
  }
  return Eigen::Vector3d(x, y, wrapAngle(theta));
}

std::vector<std::string> UmbmarkParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.positive("side_length", side_length);
  c.positive("wheel_radius_right", geometry.r_D);
  c.positive("wheel_radius_left", geometry.r_E);
  c.positive("wheel_separation", geometry.b);
  c.positive("right_wheel_radius_multiplier", right_wheel_radius_multiplier);
  c.positive("left_wheel_radius_multiplier", left_wheel_radius_multiplier);
  c.positive("wheel_separation_multiplier", wheel_separation_multiplier);
  return c.errors();
}

std::vector<std::string> UmbmarkRuns::validate(double side_length,
                                               const std::string& prefix) const {
  ParameterCheck c(prefix);
  const double perimeter = 4.0 * side_length;
  checkRuns(c, "clockwise", clockwise, perimeter);
  checkRuns(c, "counter_clockwise", counter_clockwise, perimeter);
  return c.errors();
}

UmbmarkCalibration calibrateUmbmark(const UmbmarkParameters& params, const UmbmarkRuns& runs) {
  const double L = params.side_length;
  const DiffDriveGeometry& used = params.geometry;
  UmbmarkCalibration cal;
  cal.cg_cw = mean(runs.clockwise);
  cal.cg_ccw = mean(runs.counter_clockwise);

  // The paper's first order (doc/calibration.md): x_ccw = 2L(β − α), x_cw = −2L(β + α).
  UmbmarkFirstOrder& f = cal.first_order;
  f.alpha = (cal.cg_cw.x() + cal.cg_ccw.x()) / (-4.0 * L);
  f.beta = (cal.cg_cw.x() - cal.cg_ccw.x()) / (-4.0 * L);
  f.R = 0.5 * L / std::sin(0.5 * f.beta);
  f.E_d = (f.R + 0.5 * used.b) / (f.R - 0.5 * used.b) * (used.r_D / used.r_E);
  f.E_b = M_PI_2 / (M_PI_2 - f.alpha);

  // Gauss–Newton on u = (E_d, E_b): min |m − modelCentres(u)|², from the first order.
  Eigen::Vector4d measured;
  measured << cal.cg_cw, cal.cg_ccw;
  Eigen::Vector2d u(f.E_d, f.E_b);
  if (!(u.allFinite() && u.minCoeff() > 0.0)) u = Eigen::Vector2d(used.r_D / used.r_E, 1.0);
  for (cal.iterations = 0; cal.iterations < kMaxIterations && !cal.converged; ++cal.iterations) {
    const Eigen::Vector4d r = measured - modelCentres(used, u(0), u(1), L);
    Eigen::Matrix<double, 4, 2> J;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d du = Eigen::Vector2d::Zero();
      du(j) = kJacobianStep * u(j);
      J.col(j) = (modelCentres(used, u(0) + du(0), u(1) + du(1), L) -
                  modelCentres(used, u(0) - du(0), u(1) - du(1), L)) /
                 (2.0 * du(j));
    }
    Eigen::Vector2d step = (J.transpose() * J).ldlt().solve(J.transpose() * r);
    // Keep both ratios positive: at most halve them in one step.
    for (int j = 0; j < 2; ++j) step(j) = std::max(step(j), -0.5 * u(j));
    if (!step.allFinite()) break;
    u += step;
    cal.converged = step.lpNorm<Eigen::Infinity>() < kStepTolerance;
  }
  cal.E_d = u(0);
  cal.E_b = u(1);

  const DiffDriveGeometry truth = candidateTruth(used, cal.E_d, cal.E_b);
  const Eigen::Vector2d turn = T_VW(truth) * T_WV(used) * Eigen::Vector2d(0.0, M_PI_2);
  const Eigen::Vector2d leg = T_VW(truth) * T_WV(used) * Eigen::Vector2d(L, 0.0);
  cal.alpha = M_PI_2 - turn(1);
  cal.beta = leg(1);

  cal.geometry = truth;
  cal.right_wheel_radius_multiplier = params.right_wheel_radius_multiplier * truth.r_D / used.r_D;
  cal.left_wheel_radius_multiplier = params.left_wheel_radius_multiplier * truth.r_E / used.r_E;
  cal.wheel_separation_multiplier = params.wheel_separation_multiplier * truth.b / used.b;

  const Eigen::Vector4d model = modelCentres(used, cal.E_d, cal.E_b, L);
  cal.model_cw = model.head<2>();
  cal.model_ccw = model.tail<2>();
  cal.residual_cw = cal.cg_cw - cal.model_cw;
  cal.residual_ccw = cal.cg_ccw - cal.model_ccw;
  cal.error_before = std::max(cal.cg_cw.norm(), cal.cg_ccw.norm());
  cal.error_after = std::max(cal.residual_cw.norm(), cal.residual_ccw.norm());
  return cal;
}

std::string umbmarkYaml(const UmbmarkCalibration& c) {
  char text[512];
  std::snprintf(
      text, sizeof(text),
      "# UMBmark: E_d = r_D/r_E = %.6f, E_b = b_actual/b_used = %.6f; E_max,syst %.4f m,\n"
      "# predicted after the correction %.4f m\n"
      "drive:\n"
      "  right_wheel_radius_multiplier: %.6f\n"
      "  left_wheel_radius_multiplier: %.6f\n"
      "  wheel_separation_multiplier: %.6f\n",
      c.E_d, c.E_b, c.error_before, c.error_after, c.right_wheel_radius_multiplier,
      c.left_wheel_radius_multiplier, c.wheel_separation_multiplier);
  return text;
}

}  // namespace diff_drive_can
