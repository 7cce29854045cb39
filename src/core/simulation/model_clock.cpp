// The simulated robot advanced to a time (model_clock.h).
#include "diff_drive_can/core/simulation/model_clock.h"

namespace diff_drive_can {

ModelClock::ModelClock(SimulatedBase& sim, double inner_rate, int64_t start_ns)
    : sim_(sim),
      dt_(1.0 / inner_rate),
      dt_ns_(static_cast<int64_t>(1e9 * dt_)),
      sim_ns_(start_ns) {}

void ModelClock::advanceTo(int64_t t_ns, const std::array<BridgeMode, 2>& mode,
                           const Eigen::Vector2d& E) {
  int steps = 0;
  while (sim_ns_ + dt_ns_ <= t_ns && steps < kMaxCatchUpSteps) {
    sim_.step(mode, E, dt_);
    sim_ns_ += dt_ns_;
    ++steps;
  }
  if (sim_ns_ + dt_ns_ <= t_ns) sim_ns_ = t_ns;  // stalled beyond the catch-up: skip ahead
  if (t_ns > sim_ns_) {
    sim_.step(mode, E, 1e-9 * static_cast<double>(t_ns - sim_ns_));
    sim_ns_ = t_ns;
  }
}

}  // namespace diff_drive_can
