// Wheel-speed reference ᵂT_V·V_ref, inverse-dynamics feed-forward and the per-wheel PI with
// conditional-integration anti-windup.
#include "diff_drive_can/core/control/wheel_speed_controller.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

namespace {

double clamp(double value, double limit) { return std::min(std::max(value, -limit), limit); }

}  // namespace

std::vector<std::string> WheelSpeedControllerParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.nonNegative("kp", kp);
  c.nonNegative("ki", ki);
  c.require("feed_forward", feed_forward ? "true" : "false", feed_forward || !open_loop,
            "true with open_loop = true (neither feed-forward nor PI: E = 0)");
  return c.errors();
}

WheelSpeedController::WheelSpeedController(const RobotParameters& robot,
                                           const WheelSpeedControllerParameters& params)
    : params_(params),
      T_WV_(T_WV(robot.geometry)),
      M_V_(M_V(robot)),
      B_V_(B_V(robot)),
      E_from_tau_(voltageToTauV(robot).inverse()),
      voltage_limit_(robot.supply_voltage) {}

void WheelSpeedController::setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V) {
  M_V_ = M_V;
  B_V_ = B_V;
}

void WheelSpeedController::setParameters(const WheelSpeedControllerParameters& params) {
  params_ = params;
  if (params_.open_loop) integrator_.setZero();
}

void WheelSpeedController::reset() { integrator_.setZero(); }

WheelSpeedControllerOutput WheelSpeedController::update(const Eigen::Vector2d& V_ref,
                                                        const Eigen::Vector2d& V_dot_ref,
                                                        const Eigen::Vector2d& W_meas, double dt) {
  WheelSpeedControllerOutput out;
  if (!V_ref.allFinite() || !V_dot_ref.allFinite()) {
    out.status = WheelSpeedControllerStatus::invalid_reference;
    out.integrator = integrator_;
    return out;  // E = 0
  }
  const bool integrate = dt > 0.0 && std::isfinite(dt) && !params_.open_loop;
  if (!(dt > 0.0) || !std::isfinite(dt)) out.status = WheelSpeedControllerStatus::invalid_period;
  out.W_ref = wheelReference(V_ref);
  if (params_.feed_forward) out.E_ff = feedForward(V_ref, V_dot_ref);
  const double E_max = voltage_limit_;
  for (int i = 0; i < 2; ++i) {
    out.feedback_valid[i] = std::isfinite(W_meas(i));
    if (!out.feedback_valid[i]) out.status = WheelSpeedControllerStatus::invalid_feedback;
    const double e = out.feedback_valid[i] ? out.W_ref(i) - W_meas(i) : 0.0;
    out.error(i) = e;
    double u = out.E_ff(i);
    if (!params_.open_loop) {
      const double p_term = params_.kp * e;
      if (integrate && out.feedback_valid[i]) {
        // Conditional integration: skip the step that would push a saturated command further.
        const double dI = params_.ki * e * dt;
        const double u_candidate = u + p_term + integrator_(i) + dI;
        const bool winds_up =
            (u_candidate > E_max && dI > 0.0) || (u_candidate < -E_max && dI < 0.0);
        if (!winds_up) integrator_(i) = clamp(integrator_(i) + dI, E_max);
      }
      u += p_term + integrator_(i);
    }
    out.E(i) = clamp(u, E_max);
    out.saturated[i] = std::abs(u) > E_max;
  }
  out.integrator = integrator_;
  return out;
}

}  // namespace diff_drive_can
