// One simulated DC-motor controller as the base sees it on the bus (doc/can_protocol.md), the
// part of motor_sim that decides; the robot behind it is SimulatedBase:
//   command frame 0x200+id → the newest command and its receive time (lost ones counted)
//   bridge mode per update(now), in this order:
//     no command for watchdog_timeout (or none yet) → brake, status Watchdog
//     Brake flag                                    → brake
//     Enable flag                                   → drive with the command's E, status Enabled
//     neither                                       → coast (bridge off)
//   status bits (+ Saturated when the supply clipped E) → each feedback frame; every bit but
//   Enabled latched until the next heartbeat, which carries them as its errors.
// Heartbeat state: enabled while the bridge drives, disabled otherwise.
// Pure: time comes in (now_ns, one clock for every call), no allocation, no exceptions.
#pragma once

#include <cstdint>

#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/core/simulation/simulated_base.h"

namespace diff_drive_can {

/// What the bridge does from now on.
struct BridgeCommand {
  BridgeMode mode = BridgeMode::brake;
  double voltage = 0.0;  ///< E [V] when mode is drive, 0 otherwise
};

/// The controllers' sampling schedule after their simulator stalled until now_ns [ns]: the
/// samples due more than max_backlog_ns before now are dropped, the rest are still taken at
/// their times (a burst). next_ns advances by whole periods, so the controller's sample clock
/// keeps its phase. Returns how many samples were dropped (0 without a stall).
int64_t dropStaleSamples(int64_t now_ns, int64_t period_ns, int64_t max_backlog_ns,
                         int64_t& next_ns);

class SimulatedMotorController {
 public:
  /// node_id 1..127; watchdog_timeout [s] > 0 (checked at start-up).
  SimulatedMotorController(uint8_t node_id, double watchdog_timeout);

  /// Takes the frame when it is a valid command for this node, received at now_ns [ns]; the
  /// newest command always wins (it is an absolute voltage). False for any other frame.
  bool receive(const CanFrame& frame, int64_t now_ns);

  /// The bridge from now_ns [ns] on; saturated: the supply clipped E in the model's last step.
  BridgeCommand update(int64_t now_ns, bool saturated);

  /// Time [ns] at which the watchdog fires if no command comes; false when it already has
  /// (or nothing was received yet): no wake-up needed for it.
  bool watchdogExpiry(int64_t& expiry_ns) const;

  /// The next feedback frame's content for the encoder count and current of the model.
  protocol::EncoderFeedback feedback(int32_t ticks, double current_A) const;
  /// The rolling counter the next feedback frame carries.
  uint8_t feedbackCounter() const { return feedback_counter_; }
  /// The feedback frame went out: the rolling counter advances (never for an unsent frame).
  void feedbackSent() { ++feedback_counter_; }
  /// Samples the controller took but could not send (its transmit queue overflowed while the
  /// simulator was descheduled): the counter advances by them, so the base sees lost frames
  /// (a counted gap), not a controller whose clock paused.
  void feedbackDropped(int64_t frames) { feedback_counter_ += static_cast<uint8_t>(frames & 0xFF); }

  /// The next heartbeat with the errors latched since the previous one, which it clears. The
  /// first one after construction (power-up) is in state `boot`, as a real controller's: it
  /// tells the base that the encoder count restarted (its next sample is a baseline).
  protocol::Heartbeat takeHeartbeat(double supply_voltage_V);

  uint8_t nodeId() const { return node_id_; }
  uint8_t status() const { return status_; }  ///< protocol::kStatus* bits from the last update
  uint64_t commands() const { return commands_; }
  uint64_t lostCommands() const { return lost_commands_; }  ///< Σ counterGap of the commands

 private:
  uint8_t node_id_;
  int64_t watchdog_ns_;
  bool has_command_ = false;
  protocol::VoltageCommand command_;
  int64_t command_ns_ = 0;  ///< receive time of the newest command [ns]
  uint8_t status_ = protocol::kStatusWatchdog;
  uint8_t latched_errors_ = 0;
  bool boot_reported_ = false;  ///< the first heartbeat (state boot) was taken
  uint8_t feedback_counter_ = 0;
  uint64_t commands_ = 0;
  uint64_t lost_commands_ = 0;
};

}  // namespace diff_drive_can
