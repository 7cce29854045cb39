// base_controller's control periods on the monotonic clock: period k is due at
// start + k·period, and the socket loop sleeps until deadline() (or a frame). A period that
// starts a whole period late is an overrun: it is counted, and the schedule restarts one
// period after now instead of running a burst of late periods to catch up (the limiter and
// the PI step by the nominal period; a burst would send stale commands back to back).
// Pure: the time is passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <cstdint>

namespace diff_drive_can {

class PeriodScheduler {
 public:
  /// period_ns [ns] > 0; the first period is due at start_mono_ns + period_ns [ns, monotonic].
  PeriodScheduler(int64_t period_ns, int64_t start_mono_ns);

  /// [ns] the period of rate_hz [Hz] > 0: 1e9/rate_hz, truncated to whole nanoseconds.
  static int64_t periodNs(double rate_hz);

  /// The first period from now on is due at start_mono_ns + period [ns, monotonic]; the
  /// overrun count is kept.
  void restart(int64_t start_mono_ns) { next_mono_ns_ = start_mono_ns + period_ns_; }

  /// True when a period starts at now_mono_ns [ns, monotonic] (its deadline has passed); the
  /// deadline then moves one period on, or, when that is not after now (a whole period late:
  /// an overrun), to now + one period. False (nothing changes) before the deadline.
  bool start(int64_t now_mono_ns);

  int64_t deadline() const { return next_mono_ns_; }  ///< [ns, monotonic] the next period's
  int64_t periodNs() const { return period_ns_; }     ///< [ns]
  uint64_t overruns() const { return overruns_; }     ///< periods started a whole period late

 private:
  int64_t period_ns_;
  int64_t next_mono_ns_;
  uint64_t overruns_ = 0;
};

}  // namespace diff_drive_can
