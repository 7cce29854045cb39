// A simulated motor controller's watchdog, bridge modes and status bits (see
// simulated_motor_controller.h).
#include "diff_drive_can/core/simulation/simulated_motor_controller.h"

namespace diff_drive_can {

int64_t dropStaleSamples(int64_t now_ns, int64_t period_ns, int64_t max_backlog_ns,
                         int64_t& next_ns) {
  if (period_ns <= 0 || now_ns - next_ns <= max_backlog_ns) return 0;
  // The first sample kept is the first one due within max_backlog_ns of now.
  const int64_t dropped = (now_ns - max_backlog_ns - next_ns + period_ns - 1) / period_ns;
  next_ns += dropped * period_ns;
  return dropped;
}

SimulatedMotorController::SimulatedMotorController(uint8_t node_id, double watchdog_timeout)
    : node_id_(node_id), watchdog_ns_(static_cast<int64_t>(1e9 * watchdog_timeout)) {}

bool SimulatedMotorController::receive(const CanFrame& frame, int64_t now_ns) {
  protocol::VoltageCommand cmd;
  if (protocol::decodeCommand(frame, node_id_, cmd) != protocol::CodecStatus::ok) return false;
  if (has_command_) lost_commands_ += protocol::counterGap(cmd.counter, command_.counter);
  command_ = cmd;
  command_ns_ = now_ns;
  has_command_ = true;
  ++commands_;
  return true;
}

BridgeCommand SimulatedMotorController::update(int64_t now_ns, bool saturated) {
  BridgeCommand bridge;
  status_ = 0;
  const bool fresh = has_command_ && now_ns - command_ns_ < watchdog_ns_;
  if (!fresh) {
    bridge.mode = BridgeMode::brake;
    status_ |= protocol::kStatusWatchdog;
  } else if (command_.brake) {
    bridge.mode = BridgeMode::brake;
  } else if (command_.enable) {
    bridge.mode = BridgeMode::drive;
    bridge.voltage = command_.voltage;
    status_ |= protocol::kStatusEnabled;
  } else {
    bridge.mode = BridgeMode::coast;
  }
  if (saturated) status_ |= protocol::kStatusSaturated;
  latched_errors_ |= status_ & ~protocol::kStatusEnabled;
  return bridge;
}

bool SimulatedMotorController::watchdogExpiry(int64_t& expiry_ns) const {
  if (!has_command_ || (status_ & protocol::kStatusWatchdog)) return false;
  expiry_ns = command_ns_ + watchdog_ns_;
  return true;
}

protocol::EncoderFeedback SimulatedMotorController::feedback(int32_t ticks,
                                                             double current_A) const {
  protocol::EncoderFeedback fb;
  fb.ticks = ticks;
  fb.current = current_A;
  fb.status = status_;
  fb.counter = feedback_counter_;
  return fb;
}

protocol::Heartbeat SimulatedMotorController::takeHeartbeat(double supply_voltage_V) {
  protocol::Heartbeat hb;
  hb.state = !boot_reported_                        ? protocol::HeartbeatState::boot
             : (status_ & protocol::kStatusEnabled) ? protocol::HeartbeatState::enabled
                                                    : protocol::HeartbeatState::disabled;
  boot_reported_ = true;
  hb.errors = latched_errors_;
  hb.supply_voltage = supply_voltage_V;
  latched_errors_ = 0;
  return hb;
}

}  // namespace diff_drive_can
