// motor_sim's timing policy, the part that decides when things happen on the simulated bus
// (motor_sim_node.cpp does the I/O):
//   arrival of a command frame: its kernel receive stamp taken to the monotonic clock,
//     t = now_mono − max(0, now_real − stamp_real), then clamped: never before the model's
//     time or the previous frame's arrival in this wake-up, never after now (ArrivalStamper);
//   every wake-up, advance(arrivals, now): the controllers' samples due more than
//     max_feedback_backlog ago are dropped and counted (dropStaleSamples: a controller whose
//     transmit queue overflowed while its simulator was descheduled); then the commands and
//     the samples in time order (a command first at a tie), the model advanced to each
//     (ModelClock) with the bridges that held until then; then to now, the bridges from now
//     on (the watchdog);
//   heartbeats at heartbeat_rate and the ground truth at ground_truth_rate (PeriodicEvent: no
//     burst after a stall, the schedule restarts from now);
//   the feedback frames leave when their FeedbackTransmitter says, each carrying the counter
//     of the frames its controller sent before it (the samples dropped before it count);
//   the next wake-up: the earliest of those times and the watchdogs' expiries.
// Pure: time passed in ([ns]; *_mono_ns monotonic, *_real_ns realtime), no clocks, no I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/simulation/feedback_transmitter.h"
#include "diff_drive_can/core/simulation/model_clock.h"
#include "diff_drive_can/core/simulation/simulated_base.h"
#include "diff_drive_can/core/simulation/simulated_motor_controller.h"

namespace diff_drive_can {

/// The arrival times [ns, monotonic] of the command frames read in one wake-up.
class ArrivalStamper {
 public:
  /// floor_mono_ns: no frame arrives before it (the model's time); now_*: the wake-up's one
  /// read of both clocks.
  ArrivalStamper(int64_t floor_mono_ns, int64_t now_mono_ns, int64_t now_real_ns)
      : earliest_mono_ns_(floor_mono_ns), now_mono_ns_(now_mono_ns), now_real_ns_(now_real_ns) {}
  /// The next frame's arrival from its kernel receive stamp [ns, realtime]: monotone, ≤ now.
  int64_t arrival(int64_t stamp_real_ns);

 private:
  int64_t earliest_mono_ns_, now_mono_ns_, now_real_ns_;
};

/// Due every period_ns from first_ns; after a stall longer than max_backlog periods the
/// schedule restarts from now instead of bursting.
class PeriodicEvent {
 public:
  PeriodicEvent(int64_t period_ns, int64_t first_ns, int max_backlog = 0)
      : period_ns_(period_ns), next_ns_(first_ns), max_backlog_(max_backlog) {}
  /// True when due at now_ns; the next time advances by one period.
  bool take(int64_t now_ns);
  int64_t next() const { return next_ns_; }  ///< [ns]

 private:
  int64_t period_ns_, next_ns_;
  int max_backlog_;
};

struct MotorSimTimingParameters {
  double inner_rate = 1000.0;       ///< [Hz] ~inner_rate, the model's step
  double feedback_rate = 200.0;     ///< [Hz] ~feedback_rate, samples per controller
  double heartbeat_rate = 10.0;     ///< [Hz] ~heartbeat_rate
  double ground_truth_rate = 50.0;  ///< [Hz] ~ground_truth_rate
  double watchdog_timeout = 0.05;   ///< [s] ~watchdog_timeout
  /// [s] how far the controllers' sampling catches up after a stall (the samples owed leave in
  /// a burst); older ones are dropped, counted. Kept short: the base stamps feedback on
  /// receipt, and a burst of stale samples would put that much lateness on /odom's stamps.
  double max_feedback_backlog = 0.05;
  uint8_t right_node_id = 1, left_node_id = 2;  ///< can/right_node_id, can/left_node_id
  SendIrregularity send;  ///< the right controller's; the left one's has seed + 1

  /// One message per invalid parameter, `prefix` + key (parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// A command frame and the time it arrived [ns, monotonic].
struct CommandArrival {
  CanFrame frame;
  int64_t t_mono_ns = 0;
};

/// The two simulated controllers (index 0 right, 1 left), their robot and their schedule.
class MotorSimTimeline {
 public:
  /// @pre params.validate() and robot.validate() are empty.
  MotorSimTimeline(const RobotParameters& robot, double encoder_counts_per_rev,
                   const MotorSimTimingParameters& params, int64_t start_mono_ns);

  /// This wake-up's arrival stamps (from the model's time on).
  ArrivalStamper stamper(int64_t now_mono_ns, int64_t now_real_ns) const {
    return ArrivalStamper(clock_.modelNs(), now_mono_ns, now_real_ns);
  }
  /// Applies the arrivals (in order, times non-decreasing) and the samples due by now_mono_ns
  /// in time order, and advances the model to now_mono_ns.
  void advance(const CommandArrival* arrivals, std::size_t n, int64_t now_mono_ns);

  /// [ns, monotonic] the next time something is due (sleep until then or a frame).
  int64_t nextEvent() const;
  /// True (once per period) when the heartbeats are due at now.
  bool heartbeatDue(int64_t now_mono_ns) { return heartbeat_.take(now_mono_ns); }
  /// The heartbeat frames of the controllers whose transmitter is not silent; returns how many.
  std::size_t heartbeatFrames(int64_t now_mono_ns, double supply_voltage_V, CanFrame frames[2]);
  /// The feedback frames whose send time has come, at most one per controller (owner[k]: the
  /// controller of frames[k]), in `n`. False when no frame was due (call until false).
  bool takeFeedback(int64_t now_mono_ns, CanFrame frames[2], int owner[2], std::size_t& n);
  /// Frame k of the last takeFeedback() went out: its controller's counter advances.
  void feedbackSent(int owner) { ctl_[owner].feedbackSent(); }
  /// True (once per period) when the ground truth is due at now.
  bool groundTruthDue(int64_t now_mono_ns) { return truth_.take(now_mono_ns); }

  /// Controller i's transmitter cannot send in [from, until) (FeedbackTransmitter::silence).
  void silence(int i, int64_t from_mono_ns, int64_t until_mono_ns) {
    tx_[i].silence(from_mono_ns, until_mono_ns);
  }

  const SimulatedBase& base() const { return base_; }
  int64_t modelMonoNs() const { return clock_.modelNs(); }  ///< [ns] the base's state is at
  int64_t nextSampleMonoNs() const { return next_sample_mono_ns_; }
  const SimulatedMotorController& controller(int i) const { return ctl_[i]; }
  const FeedbackTransmitter& transmitter(int i) const { return tx_[i]; }

 private:
  void updateBridges(int64_t t_mono_ns);
  void sample(int64_t t_mono_ns);

  SimulatedBase base_;
  ModelClock clock_;
  std::array<SimulatedMotorController, 2> ctl_;
  std::array<FeedbackTransmitter, 2> tx_;
  int64_t sample_period_ns_, max_backlog_ns_;
  int64_t next_sample_mono_ns_;
  PeriodicEvent heartbeat_, truth_;
  std::array<BridgeMode, 2> mode_{{BridgeMode::brake, BridgeMode::brake}};
  Eigen::Vector2d E_ = Eigen::Vector2d::Zero();
};

}  // namespace diff_drive_can
