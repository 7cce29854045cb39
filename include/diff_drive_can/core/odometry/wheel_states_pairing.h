// When the two wheels' newest samples make one wheel-states message (wheel_states, the base's
// and can_driver's), and which of them carries a baseline (the rule WheelStatesAssembler in
// ros/wheel_state_conversion.h fills the message by):
//   due when both wheels have a sample newer than the last message, or one has and the other
//   is offline (its missing sample never holds the other's up, nor is its old one presented
//   as fresh);
//   a wheel's baseline flag: a baseline sample came since the last message, also when later
//   samples followed it before update() (200 Hz feedback read by a 100 Hz loop), and only in
//   the first message after it (an offline wheel's old baseline is not repeated).
// Pure: the caller says what each wheel's newest sample is and whether it is online.
#pragma once

#include <cstdint>

namespace diff_drive_can {

/// What the pairing needs of one wheel's newest sample (the driver's WheelChannelState).
struct WheelSampleMark {
  bool has_sample = false;  ///< a sample was received at all
  uint64_t sequence = 0;    ///< +1 per accepted sample: a new sample has a new sequence
  uint64_t baselines = 0;   ///< baseline samples accepted so far
  bool online = false;      ///< the wheel is online now
};

/// One update()'s decision.
struct WheelPairing {
  bool due = false;             ///< a message is due now
  bool right_baseline = false;  ///< its right wheel state carries a baseline (when due)
  bool left_baseline = false;   ///< its left wheel state carries a baseline (when due)
};

class WheelStatesPairing {
 public:
  /// The decision for the wheels' newest samples; when due, they count as sent.
  WheelPairing update(const WheelSampleMark& right, const WheelSampleMark& left);

 private:
  uint64_t right_sequence_ = 0, left_sequence_ = 0;    ///< at the last message
  uint64_t right_baselines_ = 0, left_baselines_ = 0;  ///< at the last message
};

}  // namespace diff_drive_can
