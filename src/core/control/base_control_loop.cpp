// One control period of the base: command checks, the loss reaction, limiter, standstill and
// wheel-speed PI (see base_control_loop.h).
#include "diff_drive_can/core/control/base_control_loop.h"

#include <cmath>
#include <limits>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

TwistLimiterParameters baseControllerLimits() {
  TwistLimiterParameters p;
  p.linear = SpeedLimiterParameters::symmetric(0.6, 0.8, 5.0);
  p.angular = SpeedLimiterParameters::symmetric(2.0, 3.0, 20.0);
  p.preserve_turning_radius = true;
  return p;
}

std::vector<std::string> BaseControlLoopParameters::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.atLeast("cmd_vel_timeout", cmd_vel_timeout, 0.0, "0: never times out");
  c.positive("standstill_speed", standstill_speed);
  c.positive("stop_time", stop_time);
  c.append(limits.validate(prefix));
  c.append(controller.validate(prefix + "wheel_speed_controller/"));
  return c.errors();
}

const char* toString(LossReaction reaction) {
  return reaction == LossReaction::brake ? "brake" : "coast";
}

bool parseLossReaction(const std::string& text, LossReaction& reaction) {
  if (text == "brake") {
    reaction = LossReaction::brake;
  } else if (text == "coast") {
    reaction = LossReaction::coast;
  } else {
    return false;
  }
  return true;
}

const char* toString(BaseControlState state) {
  switch (state) {
    case BaseControlState::driving:
      return "driving";
    case BaseControlState::standstill:
      return "standstill";
    case BaseControlState::offline:
      return "controller offline";
    case BaseControlState::runaway:
      return "runaway: wheels turning after the stop";
  }
  return "unknown";
}

BaseControlLoop::BaseControlLoop(const RobotParameters& control_model,
                                 const BaseControlLoopParameters& params)
    : params_(params),
      geometry_(control_model.geometry),
      limiter_(params.limits),
      controller_(control_model, params.controller) {}

void BaseControlLoop::setParameters(const BaseControlLoopParameters& params) {
  params_ = params;
  limiter_.setParameters(params.limits);
  controller_.setParameters(params.controller);
}

BaseControlOutput BaseControlLoop::step(const BaseControlInput& in) {
  BaseControlOutput out;
  ++status_.steps;

  // Reference handling: a stale command is no command, a non-finite one is a stop.
  out.timed_out = !in.has_command ||
                  (params_.cmd_vel_timeout > 0.0 && !(in.command_age <= params_.cmd_vel_timeout));
  Eigen::Vector2d V_target = Eigen::Vector2d::Zero();
  if (!out.timed_out) {
    out.command_not_finite = !in.V_target.allFinite();
    if (out.command_not_finite) {
      ++status_.non_finite_steps;
    } else {
      V_target = in.V_target;
    }
  }
  out.events.timed_out = out.timed_out && !was_timed_out_;
  if (out.events.timed_out) ++status_.timeouts;
  was_timed_out_ = out.timed_out;

  // Ŵ_meas = W_meas + ᵂT_V·V'_ref·lag, with the reference's acceleration the robot followed.
  out.W_meas =
      in.W_meas + wheelFromBody(geometry_, limiter_.acceleration()).cwiseProduct(in.W_meas_lag);

  // A wheel without a measurement (the first samples after a gap) is not online.
  const bool online = in.controllers_online[0] && in.controllers_online[1] && in.W_meas_valid[0] &&
                      in.W_meas_valid[1];
  out.events.came_online = online && !was_online_;
  out.events.went_offline = !online && was_online_;
  if (out.events.went_offline) ++status_.offline_events;
  was_online_ = online;
  if (!online) {
    ++status_.offline_steps;
    lossReaction(out);
    return out;
  }

  if (out.events.came_online && status_.offline_events > 0) {
    // Back after a loss (not the first start): bumpless, the reference restarts from the
    // measured motion V = ᵛT_W·Ŵ_meas, not from rest. After a short loss the robot still
    // rolls; a reference restarting at 0 would make the PI brake it at the supply voltage and
    // then drive it up again.
    limiter_.reset(bodyFromWheel(geometry_, out.W_meas));
  }
  // Command writing: limited reference, then rest or the PI.
  out.V_ref = limiter_.limit(V_target, in.dt);
  if (runawayCheck(V_target, out.V_ref, out.W_meas, in.dt, out)) return out;
  out.enable = true;
  const bool at_rest = V_target.isZero() && out.V_ref.isZero() &&
                       out.W_meas.cwiseAbs().maxCoeff() < params_.standstill_speed;
  if (at_rest) {
    // Commanded to rest and at rest: every setpoint and integrator at zero and 0 V, so a
    // residual integrator cannot make the robot creep below the encoders' speed resolution.
    out.state = BaseControlState::standstill;
    controller_.reset();
    return out;
  }
  out.state = BaseControlState::driving;
  out.controller = controller_.update(out.V_ref, limiter_.acceleration(), out.W_meas, in.dt);
  out.E = out.controller.E;
  out.saturated = out.controller.saturated;
  for (int i = 0; i < 2; ++i) status_.saturated_steps[i] += out.saturated[i] ? 1 : 0;
  return out;
}

bool BaseControlLoop::runawayCheck(const Eigen::Vector2d& V_target, const Eigen::Vector2d& V_ref,
                                   const Eigen::Vector2d& W_meas, double dt,
                                   BaseControlOutput& out) {
  // A non-finite measurement is no evidence of rest.
  const double speed =
      W_meas.allFinite() ? W_meas.cwiseAbs().maxCoeff() : std::numeric_limits<double>::infinity();
  if (!V_target.isZero() || !V_ref.isZero() || !(dt > 0.0)) {
    zero_reference_time_ = 0.0;
    runaway_ = false;  // a new command takes over
    return false;
  }
  constexpr double kTimeTol = 1e-9;  ///< [s] sums of periods carry rounding: 10 × 0.01 < 0.1
  const bool was_checking = zero_reference_time_ > params_.stop_time + kTimeTol;
  zero_reference_time_ += dt;
  if (runaway_ && !(speed >= params_.standstill_speed)) runaway_ = false;  // at rest: done
  if (!runaway_ && zero_reference_time_ > params_.stop_time + kTimeTol) {
    decay_timer_ = was_checking ? decay_timer_ + dt : 0.0;
    if (!was_checking) {
      speed_at_check_ = speed;
    } else if (decay_timer_ + kTimeTol >= kDecayInterval) {
      // Not decaying: still above standstill and not 10 % slower than kDecayInterval ago (a
      // NaN measurement counts as not decaying).
      if (!(speed < params_.standstill_speed) && !(speed < kDecayRatio * speed_at_check_)) {
        runaway_ = true;
        out.events.runaway = true;
        ++status_.runaway_events;
      }
      speed_at_check_ = speed;
      decay_timer_ = 0.0;
    }
  }
  if (!runaway_) return false;
  // The brake reaction whatever on_controller_loss says: the wheels did not stop on 0 V_ref.
  out.state = BaseControlState::runaway;
  out.E.setZero();
  out.enable = false;
  out.brake = {{true, true}};
  controller_.reset();
  return true;
}

void BaseControlLoop::lossReaction(BaseControlOutput& out) {
  // No feedback to close the loop on: 0 V with Enable = 0 to both controllers every period,
  // and Brake = 1 (brake: the bridges short the motors) or Brake = 0 (coast: bridges off).
  // Commands keep arriving, so the controllers' watchdog does not fire; it stays the last
  // line of defence for a controller that no longer hears the bus. Both get the reaction:
  // the one that went silent may still hear us. Restart from rest when both are back.
  out.state = BaseControlState::offline;
  out.E.setZero();
  out.enable = false;
  const bool brake = params_.on_controller_loss == LossReaction::brake;
  out.brake = {{brake, brake}};
  limiter_.reset(Eigen::Vector2d::Zero());
  controller_.reset();
}

}  // namespace diff_drive_can
