// A simulated controller's feedback send times: jitter, bursts, silence (see
// feedback_transmitter.h).
#include "diff_drive_can/core/simulation/feedback_transmitter.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

std::vector<std::string> SendIrregularity::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.nonNegative("send_jitter_p99", jitter_p99);
  c.finite("send_jitter_p99", jitter_p99);
  c.inRange("burst_frames", burst_frames, 1, static_cast<int64_t>(FeedbackTransmitter::kCapacity));
  return c.errors();
}

FeedbackTransmitter::FeedbackTransmitter(const SendIrregularity& irregularity)
    : irregularity_(irregularity), state_(irregularity.seed ? irregularity.seed : 1) {}

double FeedbackTransmitter::uniform() {
  state_ ^= state_ >> 12;
  state_ ^= state_ << 25;
  state_ ^= state_ >> 27;
  const uint64_t r = state_ * 2685821657736338717ULL;
  return (static_cast<double>(r >> 11) + 0.5) / 9007199254740992.0;  // (0, 1)
}

void FeedbackTransmitter::sample(const protocol::EncoderFeedback& content, int64_t sample_ns) {
  if (size_ == kCapacity) {  // nothing leaves: the oldest is lost (a real TX buffer overflows)
    begin_ = (begin_ + 1) % kCapacity;
    --size_;
    ++overflows_;
    held_ = std::min<int>(held_, static_cast<int>(size_));
  }
  int64_t delay_ns = 0;
  if (irregularity_.jitter_p99 > 0.0) {
    const double d = -std::log(uniform()) * irregularity_.jitter_p99 / std::log(100.0);
    delay_ns = std::llround(1e9 * d);
  }
  const int64_t send_ns = std::max(sample_ns + delay_ns, last_send_ns_);
  last_send_ns_ = send_ns;
  at(size_) = Queued{content, send_ns, irregularity_.burst_frames > 1, dropped_before_next_};
  dropped_before_next_ = 0;
  ++size_;
  if (irregularity_.burst_frames > 1 && ++held_ >= irregularity_.burst_frames) {
    for (std::size_t i = size_ - held_; i < size_; ++i) {
      at(i).send_ns = send_ns;
      at(i).held = false;
    }
    held_ = 0;
  }
}

bool FeedbackTransmitter::nextSendTime(int64_t& send_ns) const {
  if (size_ == 0 || at(0).held) return false;
  send_ns = at(0).send_ns;
  return true;
}

void FeedbackTransmitter::drop(int64_t samples) {
  if (samples > 0) dropped_before_next_ += samples;
}

bool FeedbackTransmitter::take(int64_t now_ns, protocol::EncoderFeedback& frame,
                               int64_t* dropped_before) {
  while (size_ > 0 && !at(0).held && at(0).send_ns <= now_ns) {
    const Queued q = at(0);
    begin_ = (begin_ + 1) % kCapacity;
    --size_;
    if (silent(q.send_ns) || silent(now_ns)) {
      ++dropped_silent_;
      continue;
    }
    frame = q.content;
    if (dropped_before != nullptr) *dropped_before = q.dropped_before;
    return true;
  }
  return false;
}

void FeedbackTransmitter::silence(int64_t from_ns, int64_t until_ns) {
  silent_from_ns_ = from_ns;
  silent_until_ns_ = until_ns;
}

}  // namespace diff_drive_can
