// The CAN protocol between the base and its two DC-motor controllers (doc/can_protocol.md,
// doc/diff_drive_can.dbc is the source of truth for the signal layout). Pure functions: a
// CanFrame in, a decoded struct and a status out; no sockets, no ROS, no exceptions.
//
//   command    base → controller   0x200 + node_id  DLC 4   voltage, enable/brake, counter
//   feedback   controller → base   0x180 + node_id  DLC 8   ticks, current, status, counter
//   heartbeat  controller → base   0x700 + node_id  DLC 4   state, errors, supply voltage
#pragma once

#include <array>
#include <cstdint>

namespace diff_drive_can {

/// A classic CAN 2.0A data frame, independent of <linux/can.h>.
struct CanFrame {
  uint32_t id = 0;                ///< 11-bit identifier
  uint8_t dlc = 0;                ///< data length code 0..8
  std::array<uint8_t, 8> data{};  ///< payload, bytes beyond dlc are zero
};

namespace protocol {

constexpr uint32_t kFeedbackBaseId = 0x180;
constexpr uint32_t kCommandBaseId = 0x200;
constexpr uint32_t kHeartbeatBaseId = 0x700;
constexpr uint8_t kMinNodeId = 1;
constexpr uint8_t kMaxNodeId = 127;
constexpr uint8_t kCommandDlc = 4;
constexpr uint8_t kFeedbackDlc = 8;
constexpr uint8_t kHeartbeatDlc = 4;
constexpr double kVoltageScale = 0.001;       ///< command voltage [V] per bit (int16)
constexpr double kCurrentScale = 0.001;       ///< feedback current [A] per bit (int16)
constexpr double kSupplyVoltageScale = 0.01;  ///< heartbeat supply voltage [V] per bit (uint16)
/// Representable ranges after rounding to the LSB (anything outside is out_of_range). The
/// command voltage is symmetric, so raw −32768 (0x8000) is not a valid command.
constexpr double kMaxCommandVoltage = 32.767;  ///< |E| limit [V], raw ±32767
constexpr double kMinCurrent = -32.768;        ///< [A], raw −32768
constexpr double kMaxCurrent = 32.767;         ///< [A], raw 32767
constexpr double kMaxSupplyVoltage = 655.35;   ///< [V], raw 65535 (minimum 0 V)

/// Command flags (byte 2).
constexpr uint8_t kFlagEnable = 0x01;  ///< bridge on, apply the voltage
constexpr uint8_t kFlagBrake = 0x02;   ///< short the armature (0 V), overrides enable

/// Feedback status bits (byte 6) and heartbeat error bits (byte 1).
constexpr uint8_t kStatusEnabled = 0x01;   ///< bridge is driving
constexpr uint8_t kStatusWatchdog = 0x02;  ///< no command within the watchdog time: braking
constexpr uint8_t kStatusSaturated =
    0x04;  ///< commanded |E| above supply, clipped by the controller
constexpr uint8_t kStatusOvercurrent = 0x08;
constexpr uint8_t kStatusUndervoltage = 0x10;
constexpr uint8_t kStatusFault = 0x80;

enum class HeartbeatState : uint8_t { boot = 0, disabled = 1, enabled = 2, fault = 3 };
/// "boot", "disabled", "enabled", "fault" (the DBC's value table), "unknown" otherwise.
const char* toString(HeartbeatState state);

struct VoltageCommand {
  double voltage = 0.0;  ///< armature voltage E [V], |E| ≤ 32.767
  bool enable = false;
  bool brake = false;
  uint8_t counter = 0;  ///< rolling, +1 per frame
};

struct EncoderFeedback {
  int32_t ticks = 0;     ///< encoder count, wraps modulo 2^32
  double current = 0.0;  ///< armature current [A]
  uint8_t status = 0;    ///< kStatus* bits
  uint8_t counter = 0;   ///< rolling, +1 per frame
};

struct Heartbeat {
  HeartbeatState state = HeartbeatState::boot;
  uint8_t errors = 0;           ///< kStatus* bits latched since the last heartbeat
  double supply_voltage = 0.0;  ///< [V]
};

enum class FrameType : uint8_t { command, feedback, heartbeat };

enum class CodecStatus : uint8_t {
  ok,
  invalid_node_id,  ///< node id outside [kMinNodeId, kMaxNodeId]
  out_of_range,     ///< value not representable (never clamped silently)
  not_finite,       ///< NaN or Inf
  wrong_dlc,        ///< frame length does not match its type
  unknown_id,       ///< identifier is not one of this protocol's
  wrong_node,       ///< valid frame, but for another node
  wrong_type,       ///< valid frame, but of another type
};
const char* toString(CodecStatus status);

/// Identifier of a frame type for a node (no range check; see encode*).
uint32_t frameId(FrameType type, uint8_t node_id);
/// Splits an identifier into type and node; unknown_id / invalid_node_id otherwise.
CodecStatus parseFrameId(uint32_t id, FrameType& type, uint8_t& node_id);

/// Encoders round each value to the nearest LSB and check the node id, finiteness and range;
/// decoders check, in order, the node id argument, the identifier (unknown_id, wrong_type,
/// wrong_node), the DLC and the values. On any status but ok the output is left unchanged.
/// Reserved bits are sent as 0 and ignored on decode.
CodecStatus encodeCommand(uint8_t node_id, const VoltageCommand& command, CanFrame& frame);
CodecStatus decodeCommand(const CanFrame& frame, uint8_t node_id, VoltageCommand& command);
CodecStatus encodeFeedback(uint8_t node_id, const EncoderFeedback& feedback, CanFrame& frame);
CodecStatus decodeFeedback(const CanFrame& frame, uint8_t node_id, EncoderFeedback& feedback);
CodecStatus encodeHeartbeat(uint8_t node_id, const Heartbeat& heartbeat, CanFrame& frame);
CodecStatus decodeHeartbeat(const CanFrame& frame, uint8_t node_id, Heartbeat& heartbeat);

/// Wrap-safe difference now − before of two encoder counts (modulo 2^32, as int32).
int32_t tickDelta(int32_t now, int32_t before);
/// Frames missed between two rolling counters (0 when `now` follows `before` directly),
/// (now − before − 1) mod 256; a repeated counter (now == before) gives 255.
uint8_t counterGap(uint8_t now, uint8_t before);

}  // namespace protocol
}  // namespace diff_drive_can
