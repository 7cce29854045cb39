// The measurement side shared by base_controller (W_meas for the control loop) and odometry
// (its twist): each wheel's newest encoder sample into its own WheelSpeedEstimator
// (MeasuredWheelSpeeds, on its controller's counter clock and receive stamps), once per sample,
// with the baseline flag that restarts the wheel's estimate. Both sources repeat samples: the
// driver's snapshot holds a wheel's sample until the next one (new by its sequence), and a
// wheel_states message carries the other wheel's last sample when only one is new (new by
// its stamp).
#pragma once

#include <diff_drive_can/WheelStates.h>

#include <array>
#include <cstdint>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/measured_wheel_speeds.h"
#include "diff_drive_can/core/model/ticks_per_radian.h"

namespace diff_drive_can {

class WheelFeedbackInput {
 public:
  /// @pre params.validate() is empty (checked at start-up).
  explicit WheelFeedbackInput(const WheelSpeedEstimatorParameters& params);

  /// base_controller, at every wake: each wheel's newest accepted sample in the driver, its
  /// angle position_ticks/ticks per radian; a baseline among the wheel's samples since the
  /// last call (WheelChannelState::baselines moved) restarts its estimate.
  void add(const MotorDriver& driver, const TicksPerRadian& tpr);

  /// odometry, per wheel_states message: each wheel's sample that is new, with its flag.
  void add(const WheelStates& m);

  const MeasuredWheelSpeeds& measured() const { return measured_; }

 private:
  MeasuredWheelSpeeds measured_;
  // Driver source: the sequence and baseline count of the last sample added, per wheel.
  std::array<uint64_t, 2> sequence_{{0, 0}}, baselines_{{0, 0}};
  // Message source: the stamp [ns] of the last sample added, per wheel; −1: none.
  std::array<int64_t, 2> stamp_ns_{{-1, -1}};
};

}  // namespace diff_drive_can
