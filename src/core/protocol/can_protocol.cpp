// Pure codec of the base ↔ motor-controller CAN protocol (doc/can_protocol.md,
// doc/diff_drive_can.dbc). All multi-byte fields are little-endian (Intel byte order).
#include "diff_drive_can/core/protocol/can_protocol.h"

#include <cmath>
#include <limits>

namespace diff_drive_can {
namespace protocol {
namespace {

bool validNode(uint8_t node_id) { return node_id >= kMinNodeId && node_id <= kMaxNodeId; }

/// Two's-complement reinterpretation of a 32-bit pattern, without implementation-defined
/// narrowing: u ≤ INT32_MAX maps to itself, otherwise to −(~u) − 1 = u − 2^32.
int32_t toSigned32(uint32_t u) {
  if (u <= static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    return static_cast<int32_t>(u);
  }
  return -static_cast<int32_t>(~u) - 1;
}

int16_t toSigned16(uint16_t u) {
  return static_cast<int16_t>(u <= 0x7FFF ? static_cast<int>(u) : static_cast<int>(u) - 0x10000);
}

/// All scales are 10^−k, so their inverse 10^k is an exact integer: dividing by it (rather
/// than multiplying by the inexact 0.001) gives the double nearest to the decimal, 1500 → 1.5.
/// constexpr (1/scale rounded to the nearest integer), so the codecs divide by a constant.
constexpr double lsbPerUnit(double scale) {
  return static_cast<double>(static_cast<long long>(1.0 / scale + 0.5));
}
constexpr double kVoltageLsb = lsbPerUnit(kVoltageScale);              ///< [1/V]
constexpr double kCurrentLsb = lsbPerUnit(kCurrentScale);              ///< [1/A]
constexpr double kSupplyVoltageLsb = lsbPerUnit(kSupplyVoltageScale);  ///< [1/V]

double fromRaw(long raw, double lsb_per_unit) { return static_cast<double>(raw) / lsb_per_unit; }

void putU16(std::array<uint8_t, 8>& data, int offset, uint16_t value) {
  data[offset] = static_cast<uint8_t>(value & 0xFF);
  data[offset + 1] = static_cast<uint8_t>(value >> 8);
}

void putU32(std::array<uint8_t, 8>& data, int offset, uint32_t value) {
  for (int i = 0; i < 4; ++i) data[offset + i] = static_cast<uint8_t>(value >> (8 * i));
}

uint16_t getU16(const std::array<uint8_t, 8>& data, int offset) {
  return static_cast<uint16_t>(data[offset] | (data[offset + 1] << 8));
}

uint32_t getU32(const std::array<uint8_t, 8>& data, int offset) {
  uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= static_cast<uint32_t>(data[offset + i]) << (8 * i);
  return value;
}

/// raw = round(value·lsb_per_unit), halves away from zero (as std::round, without its libm
/// call), checked against [raw_min, raw_max] after rounding.
CodecStatus quantize(double value, double lsb_per_unit, long raw_min, long raw_max, long& raw) {
  if (!std::isfinite(value)) return CodecStatus::not_finite;
  const double x = value * lsb_per_unit;
  // Outside (raw_min − 1, raw_max + 1) it rounds out of range (and may not fit a long).
  if (!(x > static_cast<double>(raw_min) - 1.0 && x < static_cast<double>(raw_max) + 1.0)) {
    return CodecStatus::out_of_range;
  }
  long r = static_cast<long>(x);                // toward zero
  const double f = x - static_cast<double>(r);  // exact: |x| < 2^52
  if (f >= 0.5) {
    ++r;
  } else if (f <= -0.5) {
    --r;
  }
  if (r < raw_min || r > raw_max) return CodecStatus::out_of_range;
  raw = r;
  return CodecStatus::ok;
}

/// The identifier of a frame type for a node, and its inverse (frameId, parseFrameId; here
/// for the codecs, which then make no call through the shared library's PLT).
uint32_t idOf(FrameType type, uint8_t node_id) {
  switch (type) {
    case FrameType::command:
      return kCommandBaseId + node_id;
    case FrameType::feedback:
      return kFeedbackBaseId + node_id;
    case FrameType::heartbeat:
      return kHeartbeatBaseId + node_id;
  }
  return 0;
}

CodecStatus parseId(uint32_t id, FrameType& type, uint8_t& node_id) {
  // Each type owns the 128 identifiers base + 0 .. base + 127; base + 0 is no valid node.
  constexpr uint32_t kBlock = 0x80;
  FrameType t;
  uint32_t base;
  if (id >= kFeedbackBaseId && id < kFeedbackBaseId + kBlock) {
    t = FrameType::feedback;
    base = kFeedbackBaseId;
  } else if (id >= kCommandBaseId && id < kCommandBaseId + kBlock) {
    t = FrameType::command;
    base = kCommandBaseId;
  } else if (id >= kHeartbeatBaseId && id < kHeartbeatBaseId + kBlock) {
    t = FrameType::heartbeat;
    base = kHeartbeatBaseId;
  } else {
    return CodecStatus::unknown_id;
  }
  const auto node = static_cast<uint8_t>(id - base);
  if (!validNode(node)) return CodecStatus::invalid_node_id;
  type = t;
  node_id = node;
  return CodecStatus::ok;
}

/// Common identifier / DLC checks of the decoders.
CodecStatus checkFrame(const CanFrame& frame, FrameType expected_type, uint8_t node_id,
                       uint8_t expected_dlc) {
  if (!validNode(node_id)) return CodecStatus::invalid_node_id;
  FrameType type;
  uint8_t frame_node = 0;
  const CodecStatus id_status = parseId(frame.id, type, frame_node);
  if (id_status != CodecStatus::ok) return id_status;
  if (type != expected_type) return CodecStatus::wrong_type;
  if (frame_node != node_id) return CodecStatus::wrong_node;
  if (frame.dlc != expected_dlc) return CodecStatus::wrong_dlc;
  return CodecStatus::ok;
}

/// Makes `frame` an all-zero frame with this identifier and length; the encoders call it only
/// after every check has passed and then fill the payload in place (no frame copied through
/// the stack, whose unaligned 13-byte layout defeats store forwarding).
CanFrame& startFrame(CanFrame& frame, uint32_t id, uint8_t dlc) {
  frame.id = id;
  frame.dlc = dlc;
  frame.data.fill(0);
  return frame;
}

}  // namespace

const char* toString(CodecStatus status) {
  switch (status) {
    case CodecStatus::ok:
      return "ok";
    case CodecStatus::invalid_node_id:
      return "invalid_node_id";
    case CodecStatus::out_of_range:
      return "out_of_range";
    case CodecStatus::not_finite:
      return "not_finite";
    case CodecStatus::wrong_dlc:
      return "wrong_dlc";
    case CodecStatus::unknown_id:
      return "unknown_id";
    case CodecStatus::wrong_node:
      return "wrong_node";
    case CodecStatus::wrong_type:
      return "wrong_type";
  }
  return "unknown";
}

const char* toString(HeartbeatState state) {
  switch (state) {
    case HeartbeatState::boot:
      return "boot";
    case HeartbeatState::disabled:
      return "disabled";
    case HeartbeatState::enabled:
      return "enabled";
    case HeartbeatState::fault:
      return "fault";
  }
  return "unknown";
}

uint32_t frameId(FrameType type, uint8_t node_id) { return idOf(type, node_id); }

CodecStatus parseFrameId(uint32_t id, FrameType& type, uint8_t& node_id) {
  return parseId(id, type, node_id);
}

CodecStatus encodeCommand(uint8_t node_id, const VoltageCommand& command, CanFrame& frame) {
  if (!validNode(node_id)) return CodecStatus::invalid_node_id;
  long raw = 0;
  constexpr long raw_limit = static_cast<long>(kMaxCommandVoltage * kVoltageLsb + 0.5);  // 32767
  const CodecStatus status = quantize(command.voltage, kVoltageLsb, -raw_limit, raw_limit, raw);
  if (status != CodecStatus::ok) return status;
  CanFrame& out = startFrame(frame, idOf(FrameType::command, node_id), kCommandDlc);
  putU16(out.data, 0, static_cast<uint16_t>(raw & 0xFFFF));
  out.data[2] =
      static_cast<uint8_t>((command.enable ? kFlagEnable : 0) | (command.brake ? kFlagBrake : 0));
  out.data[3] = command.counter;
  return CodecStatus::ok;
}

CodecStatus decodeCommand(const CanFrame& frame, uint8_t node_id, VoltageCommand& command) {
  const CodecStatus status = checkFrame(frame, FrameType::command, node_id, kCommandDlc);
  if (status != CodecStatus::ok) return status;
  const int16_t raw = toSigned16(getU16(frame.data, 0));
  if (raw == std::numeric_limits<int16_t>::min()) return CodecStatus::out_of_range;
  VoltageCommand out;
  out.voltage = fromRaw(raw, kVoltageLsb);
  out.enable = (frame.data[2] & kFlagEnable) != 0;
  out.brake = (frame.data[2] & kFlagBrake) != 0;
  out.counter = frame.data[3];
  command = out;
  return CodecStatus::ok;
}

CodecStatus encodeFeedback(uint8_t node_id, const EncoderFeedback& feedback, CanFrame& frame) {
  if (!validNode(node_id)) return CodecStatus::invalid_node_id;
  long raw_current = 0;
  const CodecStatus status =
      quantize(feedback.current, kCurrentLsb, std::numeric_limits<int16_t>::min(),
               std::numeric_limits<int16_t>::max(), raw_current);
  if (status != CodecStatus::ok) return status;
  CanFrame& out = startFrame(frame, idOf(FrameType::feedback, node_id), kFeedbackDlc);
  putU32(out.data, 0, static_cast<uint32_t>(feedback.ticks));
  putU16(out.data, 4, static_cast<uint16_t>(raw_current & 0xFFFF));
  out.data[6] = feedback.status;
  out.data[7] = feedback.counter;
  return CodecStatus::ok;
}

CodecStatus decodeFeedback(const CanFrame& frame, uint8_t node_id, EncoderFeedback& feedback) {
  const CodecStatus status = checkFrame(frame, FrameType::feedback, node_id, kFeedbackDlc);
  if (status != CodecStatus::ok) return status;
  EncoderFeedback out;
  out.ticks = toSigned32(getU32(frame.data, 0));
  out.current = fromRaw(toSigned16(getU16(frame.data, 4)), kCurrentLsb);
  out.status = frame.data[6];
  out.counter = frame.data[7];
  feedback = out;
  return CodecStatus::ok;
}

CodecStatus encodeHeartbeat(uint8_t node_id, const Heartbeat& heartbeat, CanFrame& frame) {
  if (!validNode(node_id)) return CodecStatus::invalid_node_id;
  const auto state = static_cast<uint8_t>(heartbeat.state);
  if (state > static_cast<uint8_t>(HeartbeatState::fault)) return CodecStatus::out_of_range;
  long raw_supply = 0;
  const CodecStatus status = quantize(heartbeat.supply_voltage, kSupplyVoltageLsb, 0,
                                      std::numeric_limits<uint16_t>::max(), raw_supply);
  if (status != CodecStatus::ok) return status;
  CanFrame& out = startFrame(frame, idOf(FrameType::heartbeat, node_id), kHeartbeatDlc);
  out.data[0] = state;
  out.data[1] = heartbeat.errors;
  putU16(out.data, 2, static_cast<uint16_t>(raw_supply));
  return CodecStatus::ok;
}

CodecStatus decodeHeartbeat(const CanFrame& frame, uint8_t node_id, Heartbeat& heartbeat) {
  const CodecStatus status = checkFrame(frame, FrameType::heartbeat, node_id, kHeartbeatDlc);
  if (status != CodecStatus::ok) return status;
  if (frame.data[0] > static_cast<uint8_t>(HeartbeatState::fault)) {
    return CodecStatus::out_of_range;
  }
  Heartbeat out;
  out.state = static_cast<HeartbeatState>(frame.data[0]);
  out.errors = frame.data[1];
  out.supply_voltage = fromRaw(getU16(frame.data, 2), kSupplyVoltageLsb);
  heartbeat = out;
  return CodecStatus::ok;
}

int32_t tickDelta(int32_t now, int32_t before) {
  return toSigned32(static_cast<uint32_t>(now) - static_cast<uint32_t>(before));
}

uint8_t counterGap(uint8_t now, uint8_t before) {
  return static_cast<uint8_t>(static_cast<uint8_t>(now - before) - 1u);
}

}  // namespace protocol
}  // namespace diff_drive_can
