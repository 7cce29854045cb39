// The send side of a simulated motor controller: when each sampled feedback frame reaches the
// bus. motor_sim and ClosedLoopSimulation would otherwise be regular and polite; real
// controllers, USB adapters and loaded hosts are not. Three irregularities, each optional:
//   send jitter: a frame sampled at t_s leaves at t_s + d, d exponential with the given 99th
//                percentile (d = −ln(1 − u)·p99/ln 100, u uniform), never before the previous
//                frame (one transmit FIFO: the order is kept);
//   bursts:      frames are held until burst_frames are queued, then leave together at the
//                last one's time (an adapter's bulk transfer, a stalled sender catching up);
//   silence:     a transmitter that cannot send (blocked, disconnected) while the controller
//                keeps running and obeying commands: every frame due in [from, until) is
//                dropped unsent, so the controller's rolling counter, which advances per
//                frame sent, pauses (its first frame afterwards carries counter + 1).
// The controller samples on its own regular clock; only the leaving times are irregular.
// Pure: time comes in, a fixed queue, a seeded generator, no allocation, no exceptions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {

struct SendIrregularity {
  double jitter_p99 = 0.0;  ///< [s] 99th percentile of the send delay, ≥ 0; 0: sent at once
  int burst_frames = 1;     ///< [frames] held and sent together, 1..FeedbackTransmitter::kCapacity
  uint64_t seed = 1;        ///< the delays' generator (a run is repeatable)

  /// One message per invalid parameter, `prefix` + key (parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

class FeedbackTransmitter {
 public:
  static constexpr std::size_t kCapacity =
      1024;  ///< frames queued (> 1 s at 1 kHz); beyond it the oldest is lost

  /// @pre irregularity.validate() is empty.
  explicit FeedbackTransmitter(const SendIrregularity& irregularity = SendIrregularity());

  /// A frame sampled at sample_ns [ns] with this content (its counter is set when it leaves).
  void sample(const protocol::EncoderFeedback& content, int64_t sample_ns);
  /// The earliest time a queued frame leaves [ns]; false when none is ready (queue empty, or
  /// a burst still being filled).
  bool nextSendTime(int64_t& send_ns) const;
  /// The oldest frame due at now_ns [ns]: true and its content. Frames due inside a silence
  /// are dropped here, unsent.
  /// dropped_before: the samples its controller dropped just before this one (drop()).
  bool take(int64_t now_ns, protocol::EncoderFeedback& frame, int64_t* dropped_before = nullptr);
  /// The controller dropped this many samples before its next one (its transmit queue
  /// overflowed while its simulator was descheduled): the frame after them says so in take(),
  /// in order behind the frames queued before, so the counter can count them as lost.
  void drop(int64_t samples);

  /// The transmitter cannot send in [from_ns, until_ns).
  void silence(int64_t from_ns, int64_t until_ns);
  bool silent(int64_t now_ns) const {
    return now_ns >= silent_from_ns_ && now_ns < silent_until_ns_;
  }

  uint64_t droppedSilent() const { return dropped_silent_; }  ///< frames a silence dropped
  uint64_t overflows() const { return overflows_; }           ///< frames lost to a full queue

 private:
  struct Queued {
    protocol::EncoderFeedback content;
    int64_t send_ns;
    bool held;               ///< part of a burst not yet complete
    int64_t dropped_before;  ///< samples dropped just before this one (drop())
  };
  Queued& at(std::size_t i) { return queue_[(begin_ + i) % kCapacity]; }
  const Queued& at(std::size_t i) const { return queue_[(begin_ + i) % kCapacity]; }
  double uniform();  ///< (0, 1), xorshift64*

  SendIrregularity irregularity_;
  uint64_t state_;
  std::array<Queued, kCapacity> queue_{};
  std::size_t begin_ = 0, size_ = 0;
  int held_ = 0;              ///< frames of the burst being filled
  int64_t last_send_ns_ = 0;  ///< the latest send time given (the FIFO order)
  int64_t silent_from_ns_ = 0, silent_until_ns_ = 0;
  int64_t dropped_before_next_ = 0;
  uint64_t dropped_silent_ = 0, overflows_ = 0;
};

}  // namespace diff_drive_can
