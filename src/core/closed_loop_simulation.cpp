// The base controller's loop on SimulatedBase, in model steps (see closed_loop_simulation.h).
#include "diff_drive_can/closed_loop_simulation.h"

#include <cmath>

#include "diff_drive_can/can_protocol.h"
#include "diff_drive_can/parameter_check.h"

namespace diff_drive_can {

namespace {

/// Model steps per period of `rate` [Hz]: inner_rate/rate, 0 when that is not a whole number.
int64_t stepsPer(double inner_rate, double rate) {
  constexpr double kWholeTol = 1e-9;  ///< relative: 1000 Hz / 200 Hz is 5 within rounding
  const double n = inner_rate / rate;
  const double whole = std::round(n);
  return whole >= 1.0 && std::abs(n - whole) <= kWholeTol * n ? static_cast<int64_t>(whole) : 0;
}

/// Velocity and acceleration limits on, the jerk limit off (as in base_controller.yaml); each
/// min_* = −max_*.
SpeedLimiterParameters symmetricLimits(double max_velocity, double max_acceleration,
                                       double max_jerk) {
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

}  // namespace

std::vector<std::string> ClosedLoopSimulationParameters::validate() const {
  ParameterCheck c;
  c.positive("inner_rate", inner_rate);
  c.positive("feedback_rate", feedback_rate);
  c.positive("control_rate", control_rate);
  c.positive("measured_velocity_window", measured_velocity_window);
  c.positive("watchdog_timeout", watchdog_timeout);
  c.positive("encoder_counts_per_rev", encoder_counts_per_rev);
  c.inRange("right_node_id", right_node_id, 1, 127);
  c.inRange("left_node_id", left_node_id, 1, 127);
  if (!c.ok()) return c.errors();
  const std::string divides = "a divisor of inner_rate = " + ParameterCheck::text(inner_rate);
  c.require("feedback_rate", ParameterCheck::text(feedback_rate),
            stepsPer(inner_rate, feedback_rate) > 0, divides);
  c.require("control_rate", ParameterCheck::text(control_rate),
            stepsPer(inner_rate, control_rate) > 0, divides);
  return c.errors();
}

BaseControlLoopParameters baseControllerYamlParameters() {
  BaseControlLoopParameters p;
  p.limits.linear = symmetricLimits(0.6, 0.8, 5.0);    // [m/s, m/s², m/s³], no jerk limit
  p.limits.angular = symmetricLimits(2.0, 3.0, 20.0);  // [rad/s, rad/s², rad/s³], no jerk limit
  p.limits.preserve_turning_radius = true;
  p.controller.kp = 0.5;
  p.controller.ki = 5.0;
  p.controller.open_loop = false;
  p.cmd_vel_timeout = 0.5;
  p.standstill_speed = 0.05;
  p.on_controller_loss = LossReaction::brake;
  return p;
}

ClosedLoopSimulation::ClosedLoopSimulation(const RobotParameters& truth,
                                           const RobotParameters& control_model,
                                           const BaseControlLoopParameters& loop,
                                           const ClosedLoopSimulationParameters& sim)
    : sim_(sim),
      base_(truth, sim.encoder_counts_per_rev),
      loop_(control_model, loop),
      measured_(control_model.geometry, sim.measured_velocity_window),
      controllers_{{SimulatedMotorController(sim.right_node_id, sim.watchdog_timeout),
                    SimulatedMotorController(sim.left_node_id, sim.watchdog_timeout)}},
      step_ns_(std::llround(1e9 / sim.inner_rate)),
      steps_per_feedback_(stepsPer(sim.inner_rate, sim.feedback_rate)),
      steps_per_control_(stepsPer(sim.inner_rate, sim.control_rate)) {
  sampleFeedback(true);  // the first sample of each wheel starts the window
}

void ClosedLoopSimulation::sampleFeedback(bool baseline) {
  const std::array<int32_t, 2> ticks = base_.encoderTicks();
  const Eigen::Vector2d phi(ticks[0] / base_.ticksPerRadian(0), ticks[1] / base_.ticksPerRadian(1));
  measured_.addSample(phi, now_ns_, baseline);
}

ClosedLoopSample ClosedLoopSimulation::step(const Eigen::Vector2d& V_target) {
  BaseControlInput in;
  in.V_target = V_target;
  in.has_command = true;
  in.command_age = 0.0;
  in.controllers_online = {{true, true}};
  in.W_meas = measured_.speeds();
  in.W_meas_lag = measured_.lag();
  in.dt = controlPeriod();
  const BaseControlOutput out = loop_.step(in);

  // The two command frames, as MotorDriver::sendCommands encodes them, to the controllers.
  for (int i = 0; i < 2; ++i) {
    protocol::VoltageCommand command;
    command.voltage = out.E(i);
    command.enable = out.enable;
    command.brake = out.brake[i];
    command.counter = command_counters_[i]++;
    CanFrame frame;
    if (protocol::encodeCommand(controllers_[i].nodeId(), command, frame) ==
        protocol::CodecStatus::ok) {
      controllers_[i].receive(frame, now_ns_);
    }
  }

  ClosedLoopSample sample;
  sample.t = time();
  sample.V_ref = out.V_ref;
  sample.W_ref = out.controller.W_ref;  // 0 at standstill, where V_ref = 0
  sample.W_meas = out.W_meas;
  sample.E = out.E;
  sample.state = out.state;
  sample.W = base_.wheelSpeeds();
  for (int64_t k = 0; k < steps_per_control_; ++k) {
    std::array<BridgeMode, 2> mode;
    Eigen::Vector2d E;
    for (int i = 0; i < 2; ++i) {
      const BridgeCommand bridge = controllers_[i].update(now_ns_, base_.saturated()[i]);
      mode[i] = bridge.mode;
      E(i) = bridge.voltage;
    }
    base_.step(mode, E, 1.0 / sim_.inner_rate);
    ++steps_;
    now_ns_ = steps_ * step_ns_;
    if (steps_ % steps_per_feedback_ == 0) sampleFeedback(false);
  }
  return sample;
}

}  // namespace diff_drive_can
