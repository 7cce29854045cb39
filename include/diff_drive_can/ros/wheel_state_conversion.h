// Driver state → the package's WheelState / WheelStates messages: ticks to wheel angle
// [rad] through counts_per_revolution·gear_ratio, wheel speed from the last two samples over
// their kernel receive stamps (never the loop's clock).
#pragma once

#include <diff_drive_can/WheelStates.h>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Encoder ticks per wheel radian of each wheel: counts_per_rev·gear_ratio/(2π).
struct TicksPerRadian {
  double right = 0.0, left = 0.0;
  TicksPerRadian(const RobotParameters& p, double counts_per_rev);
};

/// Fills one WheelState from a driver channel; now_real_ns [ns, realtime] for `online`;
/// `baseline` is the latest sample's flag.
void toWheelStateMsg(const WheelChannelState& wheel, double ticks_per_rad, int64_t now_real_ns,
                     WheelState& msg);

/// Tracks the sample sequences and says when a WheelStates message is due: when both wheels
/// have a sample newer than the last message, or one has and the other is offline. A wheel's
/// `baseline` says that a baseline sample came since the last message, also when later
/// samples followed it before update() (200 Hz feedback read by a 100 Hz loop), and only in
/// the first message after it: an offline wheel's old baseline is not repeated.
class WheelStatesAssembler {
 public:
  /// True when `out` was filled with a new message.
  bool update(const MotorDriver& driver, const TicksPerRadian& tpr, int64_t now_real_ns,
              WheelStates& out);

 private:
  uint64_t right_sequence_ = 0, left_sequence_ = 0;
  /// WheelChannelState::baselines at the last message.
  uint64_t right_baselines_ = 0, left_baselines_ = 0;
};

}  // namespace diff_drive_can
