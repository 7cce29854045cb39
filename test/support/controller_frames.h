// The bus's frames (doc/can_protocol.md) built for the tests through the package's own codec, so
// a test writes what a controller (feedback 0x180+n, heartbeat 0x700+n) or the base (command
// 0x200+n) would send.
#pragma once

#include <cstdint>

#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {
namespace test {

/// Feedback of node `node`: encoder ticks, rolling counter, motor current [A], status bits.
/// False when the codec refuses (an invalid node id).
inline bool feedbackFrame(uint8_t node, int32_t ticks, uint8_t counter, CanFrame& frame,
                          double current_A = 0.0, uint8_t status = protocol::kStatusEnabled) {
  protocol::EncoderFeedback fb;
  fb.ticks = ticks;
  fb.counter = counter;
  fb.current = current_A;
  fb.status = status;
  return protocol::encodeFeedback(node, fb, frame) == protocol::CodecStatus::ok;
}

/// Heartbeat of node `node` in `state` with the supply voltage [V] it reports.
inline bool heartbeatFrame(uint8_t node, CanFrame& frame,
                           protocol::HeartbeatState state = protocol::HeartbeatState::enabled,
                           double supply_voltage_V = 12.0) {
  protocol::Heartbeat hb;
  hb.state = state;
  hb.supply_voltage = supply_voltage_V;
  return protocol::encodeHeartbeat(node, hb, frame) == protocol::CodecStatus::ok;
}

/// The base's command to node `node`: armature voltage [V], Enable, Brake, rolling counter.
inline bool commandFrame(uint8_t node, double voltage_V, bool enable, bool brake, uint8_t counter,
                         CanFrame& frame) {
  protocol::VoltageCommand c;
  c.voltage = voltage_V;
  c.enable = enable;
  c.brake = brake;
  c.counter = counter;
  return protocol::encodeCommand(node, c, frame) == protocol::CodecStatus::ok;
}

}  // namespace test
}  // namespace diff_drive_can
