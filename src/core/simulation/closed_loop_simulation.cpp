// The base controller's loop on SimulatedBase, in model steps (see closed_loop_simulation.h).
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"

#include <cmath>

#include "diff_drive_can/core/parameter_check.h"
#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {

namespace {

/// Model steps per period of `rate` [Hz]: inner_rate/rate, 0 when that is not a whole number.
int64_t stepsPer(double inner_rate, double rate) {
  constexpr double kWholeTol = 1e-9;  ///< relative: 1000 Hz / 200 Hz is 5 within rounding
  const double n = inner_rate / rate;
  const double whole = std::round(n);
  return whole >= 1.0 && std::abs(n - whole) <= kWholeTol * n ? static_cast<int64_t>(whole) : 0;
}

}  // namespace

std::vector<std::string> ClosedLoopSimulationParameters::validate() const {
  ParameterCheck c;
  c.positive("inner_rate", inner_rate);
  c.positive("feedback_rate", feedback_rate);
  c.positive("control_rate", control_rate);
  c.positive("measured_velocity_window", measured_velocity_window);
  c.inRange("measured_velocity_min_samples", measured_velocity_min_samples, 2,
            static_cast<int64_t>(WheelSpeedEstimator::kCapacity));
  c.positive("feedback_timeout", feedback_timeout);
  c.append(send.validate("send/"));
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

namespace {

/// The base's estimator settings from the simulation's.
WheelSpeedEstimatorParameters estimatorParameters(const ClosedLoopSimulationParameters& sim) {
  WheelSpeedEstimatorParameters p;
  p.window = sim.measured_velocity_window;
  p.min_samples = sim.measured_velocity_min_samples;
  p.gap = sim.feedback_timeout;
  return p;
}

SendIrregularity seeded(SendIrregularity s, uint64_t offset) {
  s.seed += offset;
  return s;
}

}  // namespace

ClosedLoopSimulation::ClosedLoopSimulation(const RobotParameters& truth,
                                           const RobotParameters& control_model,
                                           const BaseControlLoopParameters& loop,
                                           const ClosedLoopSimulationParameters& sim)
    : sim_(sim),
      base_(truth, sim.encoder_counts_per_rev),
      loop_(control_model, loop),
      measured_(estimatorParameters(sim)),
      controllers_{{SimulatedMotorController(sim.right_node_id, sim.watchdog_timeout),
                    SimulatedMotorController(sim.left_node_id, sim.watchdog_timeout)}},
      transmitters_{
          {FeedbackTransmitter(seeded(sim.send, 0)), FeedbackTransmitter(seeded(sim.send, 1))}},
      step_ns_(std::llround(1e9 / sim.inner_rate)),
      steps_per_feedback_(stepsPer(sim.inner_rate, sim.feedback_rate)),
      steps_per_control_(stepsPer(sim.inner_rate, sim.control_rate)) {
  sampleFeedback();  // the first sample of each wheel starts the window
}

void ClosedLoopSimulation::sampleFeedback() {
  const std::array<int32_t, 2> ticks = base_.encoderTicks();
  for (int i = 0; i < 2; ++i) {
    protocol::EncoderFeedback content;
    content.ticks = ticks[i];
    transmitters_[i].sample(content, now_ns_);
  }
  deliverFeedback();
}

void ClosedLoopSimulation::deliverFeedback() {
  for (int i = 0; i < 2; ++i) {
    protocol::EncoderFeedback frame;
    while (transmitters_[i].take(now_ns_, frame)) {
      Received& r = received_[i];
      r.phi = frame.ticks / base_.ticksPerRadian(i);
      r.counter = controllers_[i].feedbackCounter();
      controllers_[i].feedbackSent();  // +1 per frame that left
      r.stamp_ns = now_ns_;
      ++r.sequence;
    }
  }
}

void ClosedLoopSimulation::silenceTransmitter(int i, double duration) {
  transmitters_[i].silence(now_ns_, now_ns_ + std::llround(1e9 * duration));
}

ClosedLoopSample ClosedLoopSimulation::step(const Eigen::Vector2d& V_target) {
  BaseControlInput in;
  in.V_target = V_target;
  in.has_command = true;
  in.command_age = 0.0;
  const int64_t timeout_ns = std::llround(1e9 * sim_.feedback_timeout);
  for (int i = 0; i < 2; ++i) {
    const Received& r = received_[i];
    if (r.sequence != fed_sequence_[i]) {
      measured_.addSample(i, r.phi, r.counter, r.stamp_ns, fed_sequence_[i] == 0);
      fed_sequence_[i] = r.sequence;
    }
    in.controllers_online[i] = r.sequence > 0 && now_ns_ - r.stamp_ns <= timeout_ns;
  }
  in.W_meas = measured_.speeds();
  in.W_meas_lag = measured_.lags();
  in.W_meas_valid = measured_.valid();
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
  sample.W_meas_valid = in.W_meas_valid;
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
    if (steps_ % steps_per_feedback_ == 0) {
      sampleFeedback();
    } else {
      deliverFeedback();
    }
  }
  return sample;
}

}  // namespace diff_drive_can
