// Driver state → the package's WheelState / WheelStates messages: ticks to wheel angle
// [rad] through TicksPerRadian (core/model/ticks_per_radian.h), wheel speed from the last two
// samples over their kernel receive stamps (never the loop's clock). When a message is due and
// which wheel carries a baseline is WheelStatesPairing's rule (core/odometry/
// wheel_states_pairing.h); this is the message conversion only.
#pragma once

#include <diff_drive_can/WheelStates.h>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/model/ticks_per_radian.h"
#include "diff_drive_can/core/odometry/wheel_states_pairing.h"

namespace diff_drive_can {

/// Fills one WheelState from a driver channel; now_real_ns [ns, realtime] for `online`;
/// `baseline` is the latest sample's flag.
void toWheelStateMsg(const WheelChannelState& wheel, double ticks_per_rad, int64_t now_real_ns,
                     WheelState& msg);

/// WheelStatesPairing on the driver's channels: fills a WheelStates message when one is due.
class WheelStatesAssembler {
 public:
  /// True when `out` was filled with a new message.
  bool update(const MotorDriver& driver, const TicksPerRadian& tpr, int64_t now_real_ns,
              WheelStates& out);

 private:
  WheelStatesPairing pairing_;
};

}  // namespace diff_drive_can
