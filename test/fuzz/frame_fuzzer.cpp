// libFuzzer target over the bus-facing code (scripts/fuzz builds and runs it): the frame
// decoders and the driver's frame-to-sample path (MotorDriver::processFrame, no socket).
// The input is a stream of records [id_lo id_hi dlc dt_ms data×8]; each becomes a CAN frame
// received dt_ms after the previous one. Besides the sanitizers (address, undefined) it
// checks what the driver promises whatever arrives:
//   - a decoded frame re-encodes to the same signal values;
//   - an accepted, non-baseline sample's step is within the physical bound over its Δt;
//   - a rejected sample changes neither the unwrapped count nor the sample sequence
//     (unless it ends an implausible run as a new baseline).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/core/protocol/feedback_plausibility.h"

using namespace diff_drive_can;

namespace {

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "frame_fuzzer: invariant violated: %s\n", what);
    std::abort();
  }
}

void roundTrip(const CanFrame& frame) {
  protocol::FrameType type;
  uint8_t node = 0;
  if (protocol::parseFrameId(frame.id, type, node) != protocol::CodecStatus::ok) return;
  CanFrame again;
  if (type == protocol::FrameType::feedback) {
    protocol::EncoderFeedback a, b;
    if (protocol::decodeFeedback(frame, node, a) != protocol::CodecStatus::ok) return;
    check(protocol::encodeFeedback(node, a, again) == protocol::CodecStatus::ok, "re-encode fb");
    check(protocol::decodeFeedback(again, node, b) == protocol::CodecStatus::ok, "re-decode fb");
    check(a.ticks == b.ticks && a.counter == b.counter && a.status == b.status &&
              a.current == b.current,
          "feedback round trip");
  } else if (type == protocol::FrameType::heartbeat) {
    protocol::Heartbeat a, b;
    if (protocol::decodeHeartbeat(frame, node, a) != protocol::CodecStatus::ok) return;
    check(protocol::encodeHeartbeat(node, a, again) == protocol::CodecStatus::ok, "re-encode hb");
    check(protocol::decodeHeartbeat(again, node, b) == protocol::CodecStatus::ok, "re-decode hb");
    check(a.state == b.state && a.errors == b.errors && a.supply_voltage == b.supply_voltage,
          "heartbeat round trip");
  } else {
    protocol::VoltageCommand a, b;
    if (protocol::decodeCommand(frame, node, a) != protocol::CodecStatus::ok) return;
    check(std::isfinite(a.voltage), "decoded voltage finite");
    check(protocol::encodeCommand(node, a, again) == protocol::CodecStatus::ok, "re-encode cmd");
    check(protocol::decodeCommand(again, node, b) == protocol::CodecStatus::ok, "re-decode cmd");
    check(a.voltage == b.voltage && a.enable == b.enable && a.brake == b.brake &&
              a.counter == b.counter,
          "command round trip");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kRecord = 12;
  MotorDriverConfig config;
  config.max_ticks_per_second = 20000.0;
  MotorDriver driver(config);
  const FeedbackPlausibilityLimits limits = config.plausibilityLimits();
  int64_t t = 1700000000LL * 1000000000LL;
  for (size_t at = 0; at + kRecord <= size; at += kRecord) {
    const uint8_t* r = data + at;
    CanFrame frame;
    frame.id = (static_cast<uint32_t>(r[1]) << 8 | r[0]) & 0x7FF;
    // Anything from 0 to 15 as the kernel would never deliver, clamped to the struct's 8.
    frame.dlc = static_cast<uint8_t>(r[2] & 0x0F);
    if (frame.dlc > 8) frame.dlc = 8;
    std::memcpy(frame.data.data(), r + 4, frame.dlc);
    t += static_cast<int64_t>(static_cast<int8_t>(r[3])) * 1000000;  // may step back
    roundTrip(frame);
    const WheelChannelState right0 = driver.right(), left0 = driver.left();
    driver.processFrame(frame, t);
    for (const auto& pair :
         {std::make_pair(right0, driver.right()), std::make_pair(left0, driver.left())}) {
      const WheelChannelState& a = pair.first;
      const WheelChannelState& b = pair.second;
      if (b.rejected_samples != a.rejected_samples && !b.baseline) {
        check(b.position_ticks == a.position_ticks && b.sequence == a.sequence,
              "a rejected sample changed the wheel state");
      }
      if (b.sequence != a.sequence && !b.baseline && b.has_previous) {
        const double dt_s = 1e-9 * static_cast<double>(b.stamp_real_ns - b.previous_stamp_real_ns);
        check(dt_s > 0, "accepted sample with a stamp not advancing");
        check(std::abs(static_cast<double>(b.position_ticks - b.previous_position_ticks)) <=
                  maxPlausibleTickStep(limits, dt_s),
              "accepted step above the physical bound");
      }
    }
  }
  return 0;
}
