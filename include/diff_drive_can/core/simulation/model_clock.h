// The simulated robot on a clock (motor_sim): SimulatedBase advanced to a given time in fixed
// steps of 1/inner_rate and a last partial one, so that a frame sent right after samples the
// model at the time it leaves. After a stall the model catches up step by step (a real robot
// does not freeze while its simulator is descheduled: a skipped interval would be a
// discontinuity in the physics that identification sees); only beyond kMaxCatchUpSteps steps
// (5 s at 1 kHz: a suspended process) does it skip ahead, the state held over the gap.
// Pure: time passed in [ns, one clock], no clocks read.
#pragma once

#include <array>
#include <cstdint>

#include "diff_drive_can/core/simulation/simulated_base.h"

namespace diff_drive_can {

class ModelClock {
 public:
  static constexpr int kMaxCatchUpSteps = 5000;  ///< full steps per advanceTo(), then a skip

  /// inner_rate [Hz] > 0; the model's state is at start_ns [ns].
  ModelClock(SimulatedBase& sim, double inner_rate, int64_t start_ns);
  /// Advances the model to t_ns [ns] with the bridge state that held until then (nothing when
  /// t_ns is not after the model's time).
  void advanceTo(int64_t t_ns, const std::array<BridgeMode, 2>& mode, const Eigen::Vector2d& E);
  /// [ns] the time the model's state is at.
  int64_t modelNs() const { return sim_ns_; }

 private:
  SimulatedBase& sim_;
  double dt_;      ///< [s] 1/inner_rate
  int64_t dt_ns_;  ///< [ns] the same, truncated
  int64_t sim_ns_;
};

}  // namespace diff_drive_can
