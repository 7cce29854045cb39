// The CAN protocol codec (doc/can_protocol.md): exact byte layouts derived by hand, LSB
// rounding, range limits, NaN/Inf, identifier and DLC checks, wrap-safe tick differences,
// rolling-counter gaps, round trips over random and edge values; and the can-utils text
// format of frames and `candump -L` lines.
#include "diff_drive_can/core/protocol/can_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "diff_drive_can/core/protocol/can_frame_text.h"

using namespace diff_drive_can;
using namespace diff_drive_can::protocol;

namespace {

constexpr double kHalfVoltageLsb = 0.5 * kVoltageScale;       ///< worst rounding error [V]
constexpr double kHalfCurrentLsb = 0.5 * kCurrentScale;       ///< worst rounding error [A]
constexpr double kHalfSupplyLsb = 0.5 * kSupplyVoltageScale;  ///< worst rounding error [V]
constexpr double kExactTol = 1e-12;       ///< decoded value vs. the decimal it stands for [V], [A]
constexpr double kMicrosecondTol = 1e-6;  ///< candump timestamps [s]
constexpr int kRandomTrials = 2000;
constexpr uint8_t kRight = 1, kLeft = 2;

std::mt19937& rng() {
  static std::mt19937 gen(20240601);
  return gen;
}
double uniform(double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng());
}
template <typename T>
T uniformInt(T lo, T hi) {
  return static_cast<T>(std::uniform_int_distribution<int64_t>(lo, hi)(rng()));
}

CanFrame makeFrame(uint32_t id, std::vector<uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<uint8_t>(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) f.data[i] = bytes[i];
  return f;
}

void expectBytes(const CanFrame& f, uint32_t id, std::vector<uint8_t> bytes) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.dlc, bytes.size());
  for (std::size_t i = 0; i < f.data.size(); ++i) {
    EXPECT_EQ(f.data[i], i < bytes.size() ? bytes[i] : 0) << "byte " << i;
  }
}

/// A frame no encoder produces, to see that failing calls leave their output alone.
CanFrame sentinelFrame() { return makeFrame(0x7AB, {1, 2, 3, 4, 5, 6, 7, 8}); }

bool sameFrame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.dlc == b.dlc && a.data == b.data;
}

VoltageCommand command(double voltage, bool enable = true, bool brake = false,
                       uint8_t counter = 0) {
  VoltageCommand c;
  c.voltage = voltage;
  c.enable = enable;
  c.brake = brake;
  c.counter = counter;
  return c;
}

CodecStatus encodeVoltage(double voltage) {
  CanFrame f;
  return encodeCommand(kRight, command(voltage), f);
}
CodecStatus encodeCurrent(double current) {
  EncoderFeedback fb;
  fb.current = current;
  CanFrame f;
  return encodeFeedback(kRight, fb, f);
}
CodecStatus encodeSupply(double supply_voltage) {
  Heartbeat hb;
  hb.supply_voltage = supply_voltage;
  CanFrame f;
  return encodeHeartbeat(kRight, hb, f);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Identifiers

TEST(CanProtocolIds, FrameIdsAreBasePlusNode) {
  // 0x200 + 1, 0x180 + 2, 0x700 + 127 = 0x77F.
  EXPECT_EQ(frameId(FrameType::command, 1), 0x201u);
  EXPECT_EQ(frameId(FrameType::feedback, 2), 0x182u);
  EXPECT_EQ(frameId(FrameType::heartbeat, 127), 0x77Fu);
}

TEST(CanProtocolIds, ParseInvertsFrameIdForEveryTypeAndNode) {
  for (FrameType t : {FrameType::command, FrameType::feedback, FrameType::heartbeat}) {
    for (int n = kMinNodeId; n <= kMaxNodeId; ++n) {
      FrameType type = FrameType::heartbeat;
      uint8_t node = 0;
      ASSERT_EQ(parseFrameId(frameId(t, static_cast<uint8_t>(n)), type, node), CodecStatus::ok);
      EXPECT_EQ(type, t);
      EXPECT_EQ(node, n);
    }
  }
}

TEST(CanProtocolIds, RejectsForeignIdsAndNodeZero) {
  FrameType type = FrameType::heartbeat;
  uint8_t node = 99;
  // Just outside the three blocks 0x181..0x1FF, 0x201..0x27F, 0x701..0x77F, and beyond 11 bits.
  for (uint32_t id :
       {0x000u, 0x17Fu, 0x280u, 0x300u, 0x6FFu, 0x780u, 0x7FFu, 0x800u, 0x1FFFFFFFu}) {
    EXPECT_EQ(parseFrameId(id, type, node), CodecStatus::unknown_id) << std::hex << id;
  }
  // base + 0 is inside a block but names node 0, which no controller may have.
  for (uint32_t id : {0x180u, 0x200u, 0x700u}) {
    EXPECT_EQ(parseFrameId(id, type, node), CodecStatus::invalid_node_id) << std::hex << id;
  }
  EXPECT_EQ(node, 99) << "outputs untouched on failure";
}

TEST(CanProtocolIds, EncodersRefuseNodeIdsOutside1To127) {
  CanFrame f = sentinelFrame();
  for (uint8_t n : {uint8_t{0}, uint8_t{128}, uint8_t{255}}) {
    EXPECT_EQ(encodeCommand(n, command(1.0), f), CodecStatus::invalid_node_id);
    EXPECT_EQ(encodeFeedback(n, EncoderFeedback{}, f), CodecStatus::invalid_node_id);
    EXPECT_EQ(encodeHeartbeat(n, Heartbeat{}, f), CodecStatus::invalid_node_id);
  }
  EXPECT_TRUE(sameFrame(f, sentinelFrame()));
  EXPECT_EQ(encodeCommand(127, command(1.0), f), CodecStatus::ok);
  EXPECT_EQ(f.id, 0x27Fu);  // 0x200 + 127
}

TEST(CanProtocolIds, StatusNamesAreDistinct) {
  const std::vector<CodecStatus> all = {CodecStatus::ok,           CodecStatus::invalid_node_id,
                                        CodecStatus::out_of_range, CodecStatus::not_finite,
                                        CodecStatus::wrong_dlc,    CodecStatus::unknown_id,
                                        CodecStatus::wrong_node,   CodecStatus::wrong_type};
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      EXPECT_STRNE(toString(all[i]), toString(all[j]));
    }
  }
  EXPECT_STREQ(toString(CodecStatus::wrong_dlc), "wrong_dlc");
  EXPECT_STREQ(toString(HeartbeatState::enabled), "enabled");
}

// ---------------------------------------------------------------------------------------------
// Exact byte layouts, derived by hand

TEST(CanProtocolLayout, CommandBytes) {
  CanFrame f;
  // 1.5 V → 1500 = 0x05DC → DC 05; enable → flags 0x01; counter 0 → "201#DC050100".
  ASSERT_EQ(encodeCommand(kRight, command(1.5, true, false, 0), f), CodecStatus::ok);
  expectBytes(f, 0x201, {0xDC, 0x05, 0x01, 0x00});
  // −1.5 V → −1500 → 2^16 − 1500 = 64036 = 0xFA24 → 24 FA; enable|brake = 0x03; counter 0xFE.
  ASSERT_EQ(encodeCommand(kLeft, command(-1.5, true, true, 0xFE), f), CodecStatus::ok);
  expectBytes(f, 0x202, {0x24, 0xFA, 0x03, 0xFE});
  // +32.767 V → 32767 = 0x7FFF → FF 7F; brake only → 0x02.
  ASSERT_EQ(encodeCommand(kRight, command(32.767, false, true, 7), f), CodecStatus::ok);
  expectBytes(f, 0x201, {0xFF, 0x7F, 0x02, 0x07});
  // −32.767 V → −32767 → 65536 − 32767 = 32769 = 0x8001 → 01 80; no flags.
  ASSERT_EQ(encodeCommand(kRight, command(-32.767, false, false, 255), f), CodecStatus::ok);
  expectBytes(f, 0x201, {0x01, 0x80, 0x00, 0xFF});
}

TEST(CanProtocolLayout, FeedbackBytes) {
  EncoderFeedback fb;
  // ticks −2 → 0xFFFFFFFE → FE FF FF FF; 2.5 A → 2500 = 0x09C4 → C4 09;
  // status enabled|saturated = 0x01|0x04 = 0x05; counter 42 = 0x2A.
  fb.ticks = -2;
  fb.current = 2.5;
  fb.status = kStatusEnabled | kStatusSaturated;
  fb.counter = 42;
  CanFrame f;
  ASSERT_EQ(encodeFeedback(kLeft, fb, f), CodecStatus::ok);
  expectBytes(f, 0x182, {0xFE, 0xFF, 0xFF, 0xFF, 0xC4, 0x09, 0x05, 0x2A});
  // ticks 0x12345678 → 78 56 34 12; −0.001 A → −1 → FF FF; watchdog|fault = 0x82.
  fb.ticks = 0x12345678;
  fb.current = -0.001;
  fb.status = kStatusWatchdog | kStatusFault;
  fb.counter = 0;
  ASSERT_EQ(encodeFeedback(kRight, fb, f), CodecStatus::ok);
  expectBytes(f, 0x181, {0x78, 0x56, 0x34, 0x12, 0xFF, 0xFF, 0x82, 0x00});
}

TEST(CanProtocolLayout, HeartbeatBytes) {
  Heartbeat hb;
  // enabled = 2; errors watchdog = 0x02; 24.00 V → 2400 = 0x0960 → 60 09 → "702#02026009".
  hb.state = HeartbeatState::enabled;
  hb.errors = kStatusWatchdog;
  hb.supply_voltage = 24.0;
  CanFrame f;
  ASSERT_EQ(encodeHeartbeat(kLeft, hb, f), CodecStatus::ok);
  expectBytes(f, 0x702, {0x02, 0x02, 0x60, 0x09});
  // fault = 3; overcurrent|undervoltage = 0x18; 12.34 V → 1234 = 0x04D2 → D2 04.
  hb.state = HeartbeatState::fault;
  hb.errors = kStatusOvercurrent | kStatusUndervoltage;
  hb.supply_voltage = 12.34;
  ASSERT_EQ(encodeHeartbeat(kRight, hb, f), CodecStatus::ok);
  expectBytes(f, 0x701, {0x03, 0x18, 0xD2, 0x04});
}

TEST(CanProtocolLayout, DecodesHandBuiltFrames) {
  VoltageCommand c;
  // 24 FA → 0xFA24 = 64036 → −1500 → −1.5 V; flags 0x03; counter 9.
  ASSERT_EQ(decodeCommand(makeFrame(0x201, {0x24, 0xFA, 0x03, 0x09}), kRight, c), CodecStatus::ok);
  EXPECT_NEAR(c.voltage, -1.5, kExactTol);
  EXPECT_TRUE(c.enable);
  EXPECT_TRUE(c.brake);
  EXPECT_EQ(c.counter, 9);

  EncoderFeedback fb;
  // 00 00 00 80 → 0x80000000 → INT32_MIN; 18 FC → 0xFC18 = 64536 → −1000 → −1.0 A.
  ASSERT_EQ(decodeFeedback(makeFrame(0x181, {0, 0, 0, 0x80, 0x18, 0xFC, 0x11, 0xC8}), kRight, fb),
            CodecStatus::ok);
  EXPECT_EQ(fb.ticks, std::numeric_limits<int32_t>::min());
  EXPECT_NEAR(fb.current, -1.0, kExactTol);
  EXPECT_EQ(fb.status, kStatusEnabled | kStatusUndervoltage);  // 0x11
  EXPECT_EQ(fb.counter, 200);                                  // 0xC8

  Heartbeat hb;
  // state 1 = disabled; FF FF → 65535 → 655.35 V.
  ASSERT_EQ(decodeHeartbeat(makeFrame(0x702, {0x01, 0x80, 0xFF, 0xFF}), kLeft, hb),
            CodecStatus::ok);
  EXPECT_EQ(hb.state, HeartbeatState::disabled);
  EXPECT_EQ(hb.errors, kStatusFault);
  EXPECT_NEAR(hb.supply_voltage, 655.35, kExactTol);
}

TEST(CanProtocolLayout, ReservedFlagBitsAreIgnoredOnDecode) {
  VoltageCommand c;
  // flags 0xFC: bits 2..7 reserved, enable (bit 0) and brake (bit 1) clear.
  ASSERT_EQ(decodeCommand(makeFrame(0x201, {0, 0, 0xFC, 0}), kRight, c), CodecStatus::ok);
  EXPECT_FALSE(c.enable);
  EXPECT_FALSE(c.brake);
}

// ---------------------------------------------------------------------------------------------
// Rounding and limits

TEST(CanProtocolLimits, VoltageRoundsToNearestMillivolt) {
  CanFrame f;
  VoltageCommand c;
  // 1.0004 V → 1000.4 → 1000 → 1.000 V; 1.0006 V → 1000.6 → 1001 → 1.001 V; symmetric below 0.
  const std::vector<std::pair<double, double>> cases = {{1.0004, 1.000},   {1.0006, 1.001},
                                                        {-1.0004, -1.000}, {-1.0006, -1.001},
                                                        {0.0004, 0.0},     {32.7674, 32.767}};
  for (const auto& [sent, expected] : cases) {
    ASSERT_EQ(encodeCommand(kRight, command(sent), f), CodecStatus::ok) << sent;
    ASSERT_EQ(decodeCommand(f, kRight, c), CodecStatus::ok);
    EXPECT_NEAR(c.voltage, expected, kExactTol) << sent;
  }
}

TEST(CanProtocolLimits, VoltageRangeIsSymmetric32767mV) {
  EXPECT_EQ(encodeVoltage(32.767), CodecStatus::ok);
  EXPECT_EQ(encodeVoltage(-32.767), CodecStatus::ok);
  // 32.768 V → 32768 > INT16_MAX; −32.768 V → −32768 fits int16 but is outside the symmetric
  // command range (raw 0x8000 is reserved); 32.7676 rounds to 32768.
  EXPECT_EQ(encodeVoltage(32.768), CodecStatus::out_of_range);
  EXPECT_EQ(encodeVoltage(-32.768), CodecStatus::out_of_range);
  EXPECT_EQ(encodeVoltage(32.7676), CodecStatus::out_of_range);
  EXPECT_EQ(encodeVoltage(1e9), CodecStatus::out_of_range);
  // And a frame carrying 0x8000 is refused by the controller's decoder.
  VoltageCommand c;
  EXPECT_EQ(decodeCommand(makeFrame(0x201, {0x00, 0x80, 0x01, 0x00}), kRight, c),
            CodecStatus::out_of_range);
}

TEST(CanProtocolLimits, CurrentAndSupplyRanges) {
  // Current: full int16, −32.768 .. 32.767 A.
  EXPECT_EQ(encodeCurrent(-32.768), CodecStatus::ok);
  EXPECT_EQ(encodeCurrent(32.767), CodecStatus::ok);
  EXPECT_EQ(encodeCurrent(32.768), CodecStatus::out_of_range);
  EXPECT_EQ(encodeCurrent(-32.769), CodecStatus::out_of_range);
  // Supply: uint16 × 0.01 V, 0 .. 655.35 V; −0.004 V rounds to raw 0 (ok), −0.006 V to −1.
  EXPECT_EQ(encodeSupply(0.0), CodecStatus::ok);
  EXPECT_EQ(encodeSupply(655.35), CodecStatus::ok);
  EXPECT_EQ(encodeSupply(-0.004), CodecStatus::ok);
  EXPECT_EQ(encodeSupply(-0.006), CodecStatus::out_of_range);
  EXPECT_EQ(encodeSupply(655.36), CodecStatus::out_of_range);
}

TEST(CanProtocolLimits, NaNAndInfinityAreNotFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double v : {nan, inf, -inf}) {
    EXPECT_EQ(encodeVoltage(v), CodecStatus::not_finite);
    EXPECT_EQ(encodeCurrent(v), CodecStatus::not_finite);
    EXPECT_EQ(encodeSupply(v), CodecStatus::not_finite);
  }
  CanFrame f = sentinelFrame();
  EXPECT_EQ(encodeCommand(kRight, command(nan), f), CodecStatus::not_finite);
  EXPECT_TRUE(sameFrame(f, sentinelFrame())) << "a NaN must never reach the bus as a frame";
}

TEST(CanProtocolLimits, UnknownControllerStateIsOutOfRange) {
  Heartbeat hb;
  hb.state = static_cast<HeartbeatState>(4);
  CanFrame f = sentinelFrame();
  EXPECT_EQ(encodeHeartbeat(kRight, hb, f), CodecStatus::out_of_range);
  EXPECT_TRUE(sameFrame(f, sentinelFrame()));
  Heartbeat decoded;
  decoded.errors = 0x55;
  for (uint8_t state : {uint8_t{4}, uint8_t{0x80}, uint8_t{0xFF}}) {
    EXPECT_EQ(decodeHeartbeat(makeFrame(0x701, {state, 0, 0, 0}), kRight, decoded),
              CodecStatus::out_of_range);
  }
  EXPECT_EQ(decoded.errors, 0x55) << "output untouched on failure";
}

// ---------------------------------------------------------------------------------------------
// Decoder checks: identifier, node, type, DLC

TEST(CanProtocolDecode, WrongDlcIsRefusedForEveryType) {
  VoltageCommand c;
  EncoderFeedback fb;
  Heartbeat hb;
  for (uint8_t dlc = 0; dlc <= 8; ++dlc) {
    CanFrame f;
    f.dlc = dlc;
    f.id = 0x201;
    EXPECT_EQ(decodeCommand(f, kRight, c), dlc == 4 ? CodecStatus::ok : CodecStatus::wrong_dlc);
    f.id = 0x181;
    EXPECT_EQ(decodeFeedback(f, kRight, fb), dlc == 8 ? CodecStatus::ok : CodecStatus::wrong_dlc);
    f.id = 0x701;
    EXPECT_EQ(decodeHeartbeat(f, kRight, hb), dlc == 4 ? CodecStatus::ok : CodecStatus::wrong_dlc);
  }
}

TEST(CanProtocolDecode, UnknownIdWrongTypeWrongNode) {
  VoltageCommand c;
  EncoderFeedback fb;
  Heartbeat hb;
  EXPECT_EQ(decodeCommand(makeFrame(0x300, {0, 0, 0, 0}), kRight, c), CodecStatus::unknown_id);
  EXPECT_EQ(decodeFeedback(makeFrame(0x100, {0, 0, 0, 0, 0, 0, 0, 0}), kRight, fb),
            CodecStatus::unknown_id);
  EXPECT_EQ(decodeCommand(makeFrame(0x200, {0, 0, 0, 0}), kRight, c), CodecStatus::invalid_node_id);
  // A feedback frame of the right node offered to the command decoder, and so on.
  EXPECT_EQ(decodeCommand(makeFrame(0x181, {0, 0, 0, 0, 0, 0, 0, 0}), kRight, c),
            CodecStatus::wrong_type);
  EXPECT_EQ(decodeFeedback(makeFrame(0x701, {0, 0, 0, 0}), kRight, fb), CodecStatus::wrong_type);
  EXPECT_EQ(decodeHeartbeat(makeFrame(0x201, {0, 0, 0, 0}), kRight, hb), CodecStatus::wrong_type);
  // The left wheel's frames are not the right wheel's.
  EXPECT_EQ(decodeCommand(makeFrame(0x202, {0, 0, 0, 0}), kRight, c), CodecStatus::wrong_node);
  EXPECT_EQ(decodeFeedback(makeFrame(0x182, {0, 0, 0, 0, 0, 0, 0, 0}), kRight, fb),
            CodecStatus::wrong_node);
  EXPECT_EQ(decodeHeartbeat(makeFrame(0x702, {0, 0, 0, 0}), kRight, hb), CodecStatus::wrong_node);
  // The id is checked before the DLC: a wrong-node frame of wrong length is wrong_node.
  EXPECT_EQ(decodeCommand(makeFrame(0x202, {0}), kRight, c), CodecStatus::wrong_node);
  // The decoder's own node id is validated first.
  EXPECT_EQ(decodeCommand(makeFrame(0x201, {0, 0, 0, 0}), 0, c), CodecStatus::invalid_node_id);
  EXPECT_EQ(decodeHeartbeat(makeFrame(0x701, {0, 0, 0, 0}), 128, hb), CodecStatus::invalid_node_id);
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(CanProtocolRoundTrip, RandomCommandsWithinHalfLsb) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const uint8_t node = uniformInt<uint8_t>(kMinNodeId, kMaxNodeId);
    const VoltageCommand sent =
        command(uniform(-kMaxCommandVoltage, kMaxCommandVoltage), uniformInt(0, 1) == 1,
                uniformInt(0, 1) == 1, uniformInt<uint8_t>(0, 255));
    CanFrame f;
    ASSERT_EQ(encodeCommand(node, sent, f), CodecStatus::ok) << sent.voltage;
    VoltageCommand got;
    ASSERT_EQ(decodeCommand(f, node, got), CodecStatus::ok);
    EXPECT_NEAR(got.voltage, sent.voltage, kHalfVoltageLsb + kExactTol);
    EXPECT_EQ(got.enable, sent.enable);
    EXPECT_EQ(got.brake, sent.brake);
    EXPECT_EQ(got.counter, sent.counter);
  }
}

TEST(CanProtocolRoundTrip, RandomFeedbackAndHeartbeatWithinHalfLsb) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const uint8_t node = uniformInt<uint8_t>(kMinNodeId, kMaxNodeId);
    EncoderFeedback fb;
    fb.ticks = uniformInt<int32_t>(std::numeric_limits<int32_t>::min(),
                                   std::numeric_limits<int32_t>::max());
    fb.current = uniform(kMinCurrent, kMaxCurrent);
    fb.status = uniformInt<uint8_t>(0, 255);
    fb.counter = uniformInt<uint8_t>(0, 255);
    CanFrame f;
    ASSERT_EQ(encodeFeedback(node, fb, f), CodecStatus::ok);
    EncoderFeedback got;
    ASSERT_EQ(decodeFeedback(f, node, got), CodecStatus::ok);
    EXPECT_EQ(got.ticks, fb.ticks);
    EXPECT_NEAR(got.current, fb.current, kHalfCurrentLsb + kExactTol);
    EXPECT_EQ(got.status, fb.status);
    EXPECT_EQ(got.counter, fb.counter);

    Heartbeat hb;
    hb.state = static_cast<HeartbeatState>(uniformInt<uint8_t>(0, 3));
    hb.errors = uniformInt<uint8_t>(0, 255);
    hb.supply_voltage = uniform(0.0, kMaxSupplyVoltage);
    ASSERT_EQ(encodeHeartbeat(node, hb, f), CodecStatus::ok);
    Heartbeat got_hb;
    ASSERT_EQ(decodeHeartbeat(f, node, got_hb), CodecStatus::ok);
    EXPECT_EQ(got_hb.state, hb.state);
    EXPECT_EQ(got_hb.errors, hb.errors);
    EXPECT_NEAR(got_hb.supply_voltage, hb.supply_voltage, kHalfSupplyLsb + kExactTol);
  }
}

TEST(CanProtocolRoundTrip, EveryValidPayloadDecodesAndReencodesToTheSameBytes) {
  // decode ∘ encode is the identity on bytes: every int16 voltage except 0x8000, every
  // current, every supply voltage, with random flags, counters and ticks.
  for (int raw = -32768; raw <= 32767; ++raw) {
    const auto u = static_cast<uint16_t>(raw & 0xFFFF);
    const uint8_t lo = u & 0xFF, hi = u >> 8;
    const uint8_t flags = uniformInt<uint8_t>(0, 3), counter = uniformInt<uint8_t>(0, 255);
    CanFrame re;
    if (raw != -32768) {
      const CanFrame cmd = makeFrame(0x205, {lo, hi, flags, counter});
      VoltageCommand c;
      ASSERT_EQ(decodeCommand(cmd, 5, c), CodecStatus::ok) << raw;
      ASSERT_EQ(encodeCommand(5, c, re), CodecStatus::ok) << raw;
      ASSERT_TRUE(sameFrame(re, cmd)) << raw;
    }
    const uint8_t t0 = uniformInt<uint8_t>(0, 255), t3 = uniformInt<uint8_t>(0, 255);
    const CanFrame feedback = makeFrame(0x185, {t0, 0x34, 0x56, t3, lo, hi, flags, counter});
    EncoderFeedback fb;
    ASSERT_EQ(decodeFeedback(feedback, 5, fb), CodecStatus::ok);
    ASSERT_EQ(encodeFeedback(5, fb, re), CodecStatus::ok);
    ASSERT_TRUE(sameFrame(re, feedback)) << raw;

    const CanFrame heartbeat = makeFrame(0x77F, {static_cast<uint8_t>(raw & 3), counter, lo, hi});
    Heartbeat hb;
    ASSERT_EQ(decodeHeartbeat(heartbeat, 127, hb), CodecStatus::ok);
    ASSERT_EQ(encodeHeartbeat(127, hb, re), CodecStatus::ok);
    ASSERT_TRUE(sameFrame(re, heartbeat)) << raw;
  }
}

TEST(CanProtocolRoundTrip, EdgeValuesSurviveExactly) {
  const double v_edges[] = {0.0, kVoltageScale, -kVoltageScale, kMaxCommandVoltage,
                            -kMaxCommandVoltage};
  for (double v : v_edges) {
    CanFrame f;
    VoltageCommand got;
    ASSERT_EQ(encodeCommand(kLeft, command(v), f), CodecStatus::ok);
    ASSERT_EQ(decodeCommand(f, kLeft, got), CodecStatus::ok);
    EXPECT_NEAR(got.voltage, v, kExactTol);
  }
  const int32_t tick_edges[] = {0, 1, -1, std::numeric_limits<int32_t>::max(),
                                std::numeric_limits<int32_t>::min()};
  for (int32_t t : tick_edges) {
    for (double i : {kMinCurrent, kMaxCurrent, 0.0}) {
      EncoderFeedback fb;
      fb.ticks = t;
      fb.current = i;
      CanFrame f;
      EncoderFeedback got;
      ASSERT_EQ(encodeFeedback(kLeft, fb, f), CodecStatus::ok);
      ASSERT_EQ(decodeFeedback(f, kLeft, got), CodecStatus::ok);
      EXPECT_EQ(got.ticks, t);
      EXPECT_NEAR(got.current, i, kExactTol);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Tick differences and rolling counters

TEST(CanProtocolCounters, TickDeltaIsWrapSafe) {
  constexpr int32_t kMax = std::numeric_limits<int32_t>::max();
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  EXPECT_EQ(tickDelta(5, 3), 2);
  EXPECT_EQ(tickDelta(-3, 5), -8);
  // Forward across the wrap: INT32_MAX + 1 ≡ INT32_MIN (mod 2^32), so the delta is +1.
  EXPECT_EQ(tickDelta(kMin, kMax), 1);
  EXPECT_EQ(tickDelta(kMax, kMin), -1);
  // MAX−10 → MAX is 10 ticks, → MIN is 11, → MIN+10 is 21.
  EXPECT_EQ(tickDelta(kMin + 10, kMax - 10), 21);
  EXPECT_EQ(tickDelta(kMax - 10, kMin + 10), -21);
  // The largest representable steps: 2^31 − 1 forward and −2^31.
  EXPECT_EQ(tickDelta(kMax, 0), kMax);
  EXPECT_EQ(tickDelta(kMin, 0), kMin);
}

TEST(CanProtocolCounters, TickDeltaInvertsWrappingAddition) {
  for (int k = 0; k < kRandomTrials; ++k) {
    const auto before = uniformInt<int32_t>(std::numeric_limits<int32_t>::min(),
                                            std::numeric_limits<int32_t>::max());
    const auto d = uniformInt<int32_t>(std::numeric_limits<int32_t>::min(),
                                       std::numeric_limits<int32_t>::max());
    // now = before + d (mod 2^32), computed on unsigned so the wrap is defined.
    const uint32_t now_bits = static_cast<uint32_t>(before) + static_cast<uint32_t>(d);
    int32_t now = 0;
    std::memcpy(&now, &now_bits, sizeof now);
    EXPECT_EQ(tickDelta(now, before), d);
  }
}

TEST(CanProtocolCounters, CounterGapModulo256) {
  EXPECT_EQ(counterGap(1, 0), 0);    // consecutive
  EXPECT_EQ(counterGap(0, 255), 0);  // consecutive across the wrap
  EXPECT_EQ(counterGap(5, 1), 3);    // 2, 3, 4 missed
  EXPECT_EQ(counterGap(1, 254), 2);  // 255, 0 missed
  EXPECT_EQ(counterGap(7, 7), 255);  // repeated: a duplicate (or 256 lost)
  EXPECT_EQ(counterGap(6, 7), 254);  // one step back: 254 "lost", i.e. reordered
  for (int b = 0; b < 256; ++b) {
    for (int gap = 0; gap < 256; ++gap) {
      const auto before = static_cast<uint8_t>(b);
      const auto now = static_cast<uint8_t>(b + gap + 1);
      ASSERT_EQ(counterGap(now, before), gap);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// can-utils text format

TEST(CanFrameText, FormatsLikeCansend) {
  CanFrame f;
  ASSERT_EQ(encodeCommand(kRight, command(1.5, true, false, 0), f), CodecStatus::ok);
  EXPECT_EQ(toCanUtilsText(f), "201#DC050100");  // the example of doc/can_protocol.md
  EXPECT_EQ(toCanUtilsText(makeFrame(0x7FF, {})), "7FF#");
  EXPECT_EQ(toCanUtilsText(makeFrame(0x00A, {0x0B})), "00A#0B");
  EXPECT_EQ(toCanUtilsText(makeFrame(0x800, {0x00})), "");  // not an 11-bit id
  CanFrame long_frame = makeFrame(0x123, {});
  long_frame.dlc = 9;
  EXPECT_EQ(toCanUtilsText(long_frame), "");
}

TEST(CanFrameText, ParsesCansendSyntax) {
  CanFrame f;
  ASSERT_TRUE(parseCanUtilsText("123#DEADBEEF", f));
  expectBytes(f, 0x123, {0xDE, 0xAD, 0xBE, 0xEF});
  ASSERT_TRUE(parseCanUtilsText("1ab#de.ad.be.ef", f));  // lower case, "." between bytes
  expectBytes(f, 0x1AB, {0xDE, 0xAD, 0xBE, 0xEF});
  ASSERT_TRUE(parseCanUtilsText("7FF#", f));  // no data
  expectBytes(f, 0x7FF, {});
  ASSERT_TRUE(parseCanUtilsText("182#FEFFFFFFC409052A", f));
  expectBytes(f, 0x182, {0xFE, 0xFF, 0xFF, 0xFF, 0xC4, 0x09, 0x05, 0x2A});
}

TEST(CanFrameText, RejectsMalformedText) {
  const CanFrame before = sentinelFrame();
  for (const char* bad : {"", "201", "201DC05", "20#00", "2010#00", "800#00", "G01#00", "201#0",
                          "201#GG", "201#001122334455667788", "12345678#00", "201#R", "201##100",
                          "201#00.", "201#.00", "201#00..11", " 201#00", "201#00 ", "201#0011_9"}) {
    CanFrame f = before;
    EXPECT_FALSE(parseCanUtilsText(bad, f)) << '"' << bad << '"';
    EXPECT_TRUE(sameFrame(f, before)) << bad;
  }
}

TEST(CanFrameText, TextRoundTripOfRandomFrames) {
  for (int k = 0; k < kRandomTrials; ++k) {
    CanFrame f;
    f.id = uniformInt<uint32_t>(0, 0x7FF);
    f.dlc = uniformInt<uint8_t>(0, 8);
    for (std::size_t i = 0; i < f.dlc; ++i) f.data[i] = uniformInt<uint8_t>(0, 255);
    CanFrame back;
    ASSERT_TRUE(parseCanUtilsText(toCanUtilsText(f), back)) << toCanUtilsText(f);
    EXPECT_TRUE(sameFrame(back, f)) << toCanUtilsText(f);
  }
}

TEST(CandumpLine, ParsesTimestampInterfaceAndFrame) {
  CandumpRecord r;
  ASSERT_TRUE(parseCandumpLine("(1700000000.123456) vcan0 123#DEADBEEF\n", r));
  EXPECT_NEAR(r.timestamp, 1700000000.123456, kMicrosecondTol);
  EXPECT_EQ(r.interface, "vcan0");
  expectBytes(r.frame, 0x123, {0xDE, 0xAD, 0xBE, 0xEF});
  ASSERT_TRUE(parseCandumpLine("(0000000012.500000) can0 701#02006009\r\n", r));
  EXPECT_NEAR(r.timestamp, 12.5, kMicrosecondTol);
  EXPECT_EQ(r.interface, "can0");
  Heartbeat hb;
  ASSERT_EQ(decodeHeartbeat(r.frame, kRight, hb), CodecStatus::ok);
  EXPECT_NEAR(hb.supply_voltage, 24.0, kExactTol);  // 60 09 → 0x0960 = 2400 → 24.00 V
}

TEST(CandumpLine, AcceptsTheDirectionFlagOfCandumpX) {
  // `candump -L -x` and asc2log append R (received) or T (transmitted by this host).
  CandumpRecord r;
  ASSERT_TRUE(parseCandumpLine("(1797166609.954274) can0 201#DC050100 R", r));
  EXPECT_EQ(r.direction, 'R');
  expectBytes(r.frame, 0x201, {0xDC, 0x05, 0x01, 0x00});
  EXPECT_EQ(toCandumpLine(r), "(1797166609.954274) can0 201#DC050100 R");
  ASSERT_TRUE(parseCandumpLine("(1797166609.954274) can0 201#DC050100 T\n", r));
  EXPECT_EQ(r.direction, 'T');
  ASSERT_TRUE(parseCandumpLine("(1797166609.954274) can0 201#DC050100", r));
  EXPECT_EQ(r.direction, '\0');
  r.direction = 'x';
  EXPECT_EQ(toCandumpLine(r), "");
}

TEST(CandumpLine, FormatsWhatItParses) {
  const std::string line = "(1700000000.123456) vcan0 201#DC050100";
  CandumpRecord r;
  ASSERT_TRUE(parseCandumpLine(line, r));
  EXPECT_EQ(toCandumpLine(r), line);
  r.timestamp = 0.5;
  r.interface = "can1";
  EXPECT_EQ(toCandumpLine(r), "(0000000000.500000) can1 201#DC050100");  // candump's %010lu.%06lu
  r.interface = "";
  EXPECT_EQ(toCandumpLine(r), "");
  r.interface = "can0";
  r.timestamp = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(toCandumpLine(r), "");
}

TEST(CandumpLine, RejectsMalformedLines) {
  for (const char* bad :
       {"", "vcan0 123#00", "(1700000000.123456) 123#00", "1700000000.123456 vcan0 123#00",
        "(1700000000) vcan0 123#00", "(17000x0000.1) vcan0 123#00", "(.123456) vcan0 123#00",
        "(1700000000.123456) vcan0 123#0", "(1700000000.123456)  vcan0 123#00",
        "(1700000000.123456) vcan0 123#00 X", "(1700000000.123456) vcan0 123#00 R T",
        "(1700000000.123456) vcan0 123#00  R", "(1700000000.123456) averyveryverylongname 123#00",
        "(1700000000.1234567890) vcan0 123#00"}) {
    CandumpRecord r;
    r.interface = "untouched";
    EXPECT_FALSE(parseCandumpLine(bad, r)) << '"' << bad << '"';
    EXPECT_EQ(r.interface, "untouched");
  }
}
