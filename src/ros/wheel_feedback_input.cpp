// Each wheel's new samples into its WheelSpeedEstimator, from the driver or from wheel_states
// (wheel_feedback_input.h).
#include "diff_drive_can/ros/wheel_feedback_input.h"

namespace diff_drive_can {

WheelFeedbackInput::WheelFeedbackInput(const WheelSpeedEstimatorParameters& params)
    : measured_(params) {}

void WheelFeedbackInput::add(const MotorDriver& driver, const TicksPerRadian& tpr) {
  const std::array<WheelChannelState, 2> wheel{{driver.right(), driver.left()}};
  const std::array<double, 2> ticks_per_rad{{tpr.right, tpr.left}};
  for (int i = 0; i < 2; ++i) {
    const WheelChannelState& w = wheel[i];
    if (w.sequence == sequence_[i]) continue;
    measured_.addSample(i, static_cast<double>(w.position_ticks) / ticks_per_rad[i], w.counter,
                        w.stamp_real_ns, w.baselines != baselines_[i]);
    sequence_[i] = w.sequence;
    baselines_[i] = w.baselines;
  }
}

void WheelFeedbackInput::add(const WheelStates& m) {
  const WheelState* wheels[2] = {&m.right, &m.left};
  for (int i = 0; i < 2; ++i) {
    const int64_t t = static_cast<int64_t>(wheels[i]->stamp.toNSec());
    if (t == stamp_ns_[i]) continue;
    stamp_ns_[i] = t;
    measured_.addSample(i, wheels[i]->position, wheels[i]->counter, t, wheels[i]->baseline);
  }
}

}  // namespace diff_drive_can
