// The base controller's loop closed on the simulated robot in simulated time, without a bus,
// a clock or ROS: the classes base_controller and motor_sim run, wired as the nodes wire them.
//   every model step (1/inner_rate, motor_sim's 1 kHz):
//     SimulatedMotorController::update → bridge mode, E → SimulatedBase::step
//   every feedback period (1/feedback_rate, motor_sim's 200 Hz), on the controllers' clock:
//     encoder ticks → FeedbackTransmitter (send jitter, bursts, silence; the counter advances
//     per frame sent) → at its send time the base's newest sample of that wheel (the receive
//     stamp: the model step it leaves in)
//   every control period (1/control_rate, base_controller's 100 Hz), step(V_target):
//     each wheel's newest sample, if new → MeasuredWheelSpeeds (counter clock, its lag);
//     a wheel is online while its newest sample is younger than feedback_timeout
//     BaseControlLoop::step(cmd_vel, W_meas, lag)   (limiter, standstill, PI + feed-forward;
//       it predicts the measurement to now: Ŵ_meas = W_meas + ᵂT_V·V'_ref·lag)
//     → E, Enable, Brake → encodeCommand (the bus's 1 mV resolution)
//     → SimulatedMotorController::receive → the bridges from then on
// Without send irregularity a frame reaches the base in the model step it is sampled in (zero
// bus latency); the command is a fresh cmd_vel every period. Heartbeats are not modelled (a
// silent transmitter shows as feedback older than feedback_timeout, as in the driver). The
// bus's own latency and the nodes' scheduling are the vcan runs' part.
// Encoder counts are not unwrapped: a run stays far below the int32 wrap (2^31 counts).
// Time is an integer count of model steps, so a run is deterministic and its rates exact.
// Used by identification_benchmark and bench/tracking.cpp.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/measured_wheel_speeds.h"
#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/simulation/feedback_transmitter.h"
#include "diff_drive_can/core/simulation/simulated_base.h"
#include "diff_drive_can/core/simulation/simulated_motor_controller.h"

namespace diff_drive_can {

/// The nodes' settings the simulation needs; defaults are those of config/*.yaml and motor_sim.
struct ClosedLoopSimulationParameters {
  double inner_rate = 1000.0;              ///< [Hz] motor_sim ~inner_rate, the model step
  double feedback_rate = 200.0;            ///< [Hz] motor_sim ~feedback_rate
  double control_rate = 100.0;             ///< [Hz] base_controller ~control_rate
  double measured_velocity_window = 0.02;  ///< [s] base_controller ~measured_velocity_window
  int measured_velocity_min_samples = 3;   ///< base_controller ~measured_velocity_min_samples
  double feedback_timeout = 0.1;           ///< [s] can/feedback_timeout
  SendIrregularity send;                   ///< both controllers' (each its own seed: seed, seed+1)
  double watchdog_timeout = 0.05;          ///< [s] motor_sim ~watchdog_timeout
  double encoder_counts_per_rev = 2048;    ///< encoder/counts_per_revolution (per motor rev)
  uint8_t right_node_id = 1;               ///< can/right_node_id
  uint8_t left_node_id = 2;                ///< can/left_node_id

  /// One message per invalid parameter; the feedback and control rates must divide the inner
  /// rate (a whole number of model steps per period).
  std::vector<std::string> validate() const;
};

/// One control period; index 0 = right wheel (D), 1 = left wheel (E).
struct ClosedLoopSample {
  double t = 0.0;                                    ///< [s] the control instant
  Eigen::Vector2d V_ref = Eigen::Vector2d::Zero();   ///< limited reference [m/s, rad/s]
  Eigen::Vector2d W_ref = Eigen::Vector2d::Zero();   ///< ᵂT_V·V_ref [rad/s]
  Eigen::Vector2d W_meas = Eigen::Vector2d::Zero();  ///< Ŵ_meas the loop used [rad/s]
  Eigen::Vector2d E = Eigen::Vector2d::Zero();       ///< voltages sent [V]
  /// True wheel speeds at t [rad/s]: W_ref − W is the error e = W_ref − Ŵ_meas the PI works
  /// on, with the true speed in place of the measured one (the tracking error).
  Eigen::Vector2d W = Eigen::Vector2d::Zero();
  BaseControlState state = BaseControlState::offline;
  std::array<bool, 2> W_meas_valid{{false, false}};  ///< the loop had a measurement per wheel
};

class ClosedLoopSimulation {
 public:
  /// truth: the simulated robot; control_model: the model the feed-forward uses.
  /// @pre truth, control_model, loop and sim validate() empty.
  ClosedLoopSimulation(
      const RobotParameters& truth, const RobotParameters& control_model,
      const BaseControlLoopParameters& loop,
      const ClosedLoopSimulationParameters& sim = ClosedLoopSimulationParameters());

  /// Replaces the feed-forward's M_V, B_V (BaseControlLoop::setDynamics).
  void setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V) {
    loop_.setDynamics(M_V, B_V);
  }

  /// One control period with cmd_vel = V_target [m/s, rad/s] received just now: the loop
  /// steps at time(), then the model runs one control period with what it sent.
  ClosedLoopSample step(const Eigen::Vector2d& V_target);

  double time() const { return 1e-9 * static_cast<double>(now_ns_); }  ///< [s] since start
  double controlPeriod() const { return 1.0 / sim_.control_rate; }     ///< [s]
  const SimulatedBase& base() const { return base_; }
  const MeasuredWheelSpeeds& measured() const { return measured_; }
  const BaseControlLoop& loop() const { return loop_; }

  /// Wheel i's transmitter (0 right, 1 left) cannot send for `duration` [s] from now: the
  /// controller keeps obeying, its counter pauses (FeedbackTransmitter::silence).
  void silenceTransmitter(int i, double duration);

 private:
  /// The controllers sample the encoders; frames due by now reach the base's newest samples.
  void sampleFeedback();
  void deliverFeedback();

  struct Received {  ///< the base's newest sample of one wheel
    double phi = 0.0;
    uint8_t counter = 0;
    int64_t stamp_ns = 0;
    uint64_t sequence = 0;
  };

  ClosedLoopSimulationParameters sim_;
  SimulatedBase base_;
  BaseControlLoop loop_;
  MeasuredWheelSpeeds measured_;
  std::array<SimulatedMotorController, 2> controllers_;
  std::array<FeedbackTransmitter, 2> transmitters_;
  std::array<Received, 2> received_{};
  std::array<uint64_t, 2> fed_sequence_{{0, 0}};  ///< the last sequence given to measured_
  std::array<uint8_t, 2> command_counters_{{0, 0}};
  int64_t step_ns_;             ///< model step [ns]
  int64_t steps_per_feedback_;  ///< model steps per feedback period
  int64_t steps_per_control_;   ///< model steps per control period
  int64_t steps_ = 0;           ///< model steps since start
  int64_t now_ns_ = 0;          ///< steps_·step_ns_ [ns]
};

}  // namespace diff_drive_can
