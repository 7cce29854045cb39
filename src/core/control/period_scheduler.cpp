// base_controller's control periods and the overrun rule (period_scheduler.h).
#include "diff_drive_can/core/control/period_scheduler.h"

namespace diff_drive_can {

PeriodScheduler::PeriodScheduler(int64_t period_ns, int64_t start_mono_ns)
    : period_ns_(period_ns), next_mono_ns_(start_mono_ns + period_ns) {}

int64_t PeriodScheduler::periodNs(double rate_hz) {
  const double dt = 1.0 / rate_hz;  // [s]
  return static_cast<int64_t>(1e9 * dt);
}

bool PeriodScheduler::start(int64_t now_mono_ns) {
  if (now_mono_ns < next_mono_ns_) return false;
  next_mono_ns_ += period_ns_;
  if (next_mono_ns_ <= now_mono_ns) {  // a whole period late: no burst, restart
    ++overruns_;
    next_mono_ns_ = now_mono_ns + period_ns_;
  }
  return true;
}

}  // namespace diff_drive_can
