// The CAN link's outages, for base_controller's log lines and its "CAN link" diagnostics
// (doc/faults.md): an outage runs from the first period the link is not sendable (bus-off,
// interface down, a failed socket) to the period it is sendable again (a reopen that works, or
// CAN_ERR_RESTARTED), on the monotonic clock. Nothing is sent in between (SocketCan::send
// refuses). update() returns what changed; the node words it.
// Pure: the time is passed in; `State` is the link layer's state type (CanState), kept only to
// say which state an outage began with. No clocks, no allocation, no exceptions.
#pragma once

#include <cstdint>

namespace diff_drive_can {

/// What one update() saw change.
enum class LinkOutageEvent : uint8_t {
  none,   ///< the link is as it was
  began,  ///< the link just stopped being sendable: an outage began
  ended,  ///< the link is sendable again: lastOutageMs() and lastOutageState() describe it
};

template <typename State>
class LinkOutages {
 public:
  /// [s] an outage that ended less than this long ago counts as recent (a WARN in diagnostics).
  static constexpr double kRecoveredWarnTime = 10.0;

  /// `initial`: the State the accessors report before any outage.
  explicit LinkOutages(State initial) : down_state_(initial), last_outage_state_(initial) {}

  /// Once per period with the link's status after any recover(): whether it is sendable, its
  /// state, now [ns, monotonic].
  LinkOutageEvent update(bool sendable, State state, int64_t now_mono_ns) {
    if (!sendable && !down_) {
      down_ = true;
      down_since_mono_ns_ = now_mono_ns;
      down_state_ = state;
      ++outages_;
      return LinkOutageEvent::began;
    }
    if (sendable && down_) {
      last_outage_ms_ = 1e-6 * static_cast<double>(now_mono_ns - down_since_mono_ns_);
      last_outage_state_ = down_state_;
      recovered_ = true;
      recovered_mono_ns_ = now_mono_ns;
      down_ = false;
      return LinkOutageEvent::ended;
    }
    return LinkOutageEvent::none;
  }

  bool down() const { return down_; }  ///< an outage is under way
  /// [ms] since the outage under way began; 0 when the link is up.
  double downForMs(int64_t now_mono_ns) const {
    return down_ ? 1e-6 * static_cast<double>(now_mono_ns - down_since_mono_ns_) : 0.0;
  }
  double lastOutageMs() const { return last_outage_ms_; }  ///< [ms] of the latest ended outage
  /// The state the latest ended outage began with (`initial` before any).
  State lastOutageState() const { return last_outage_state_; }
  uint64_t outages() const { return outages_; }  ///< outages begun since construction
  /// The latest outage ended at most kRecoveredWarnTime before now_mono_ns [ns, monotonic].
  bool recentlyRecovered(int64_t now_mono_ns) const {
    return recovered_ && now_mono_ns - recovered_mono_ns_ <= kRecoveredWarnTime * 1e9;
  }
  /// [s] since the latest outage ended; 0 before any ended.
  double sinceRecovery(int64_t now_mono_ns) const {
    return recovered_ ? 1e-9 * static_cast<double>(now_mono_ns - recovered_mono_ns_) : 0.0;
  }

 private:
  bool down_ = false;
  int64_t down_since_mono_ns_ = 0;  ///< [ns, monotonic] start of the outage under way
  State down_state_;                ///< the state the outage under way began with
  bool recovered_ = false;          ///< an outage has ended
  int64_t recovered_mono_ns_ = 0;   ///< [ns, monotonic] end of the latest outage
  double last_outage_ms_ = 0.0;     ///< [ms]
  State last_outage_state_;
  uint64_t outages_ = 0;
};

}  // namespace diff_drive_can
