// What base_controller's control loop gets each period, assembled without ROS or a bus: the
// latest cmd_vel as received (the loop decides what a NaN or a stale one means) with its age
// on the monotonic clock, the controllers' link state, and W_meas (MeasuredWheelSpeeds).
// The rule that lives here: another sender on our command ids (a bus conflict, doc/faults.md)
// takes BOTH controllers offline, since either may be obeying it instead of us.
// Pure: the time is passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>

#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/measured_wheel_speeds.h"

namespace diff_drive_can {

/// The latest cmd_vel as received.
struct CommandInput {
  Eigen::Vector2d V_target = Eigen::Vector2d::Zero();  ///< [m/s, rad/s], as received
  int64_t received_mono_ns = 0;                        ///< [ns, monotonic]; 0: never
  uint64_t rejected = 0;                               ///< NaN/Inf messages

  /// A cmd_vel V [m/s, rad/s] received at now_mono_ns [ns, monotonic], kept also when not
  /// finite (the loop stops on it); false, and counted in `rejected`, when not finite.
  bool receive(const Eigen::Vector2d& V, int64_t now_mono_ns);
};

/// Each controller (right, left) counts as ours when it is online and there is no bus
/// conflict: with another sender on our command ids, neither does.
std::array<bool, 2> controllersOnline(const std::array<bool, 2>& online, bool bus_conflict);

/// The loop's input at now_mono_ns [ns, monotonic]: the command and its age, the controllers
/// (online: right, left, from the driver's clock) after controllersOnline(), W_meas with its
/// lags and validity, and the control period dt [s].
BaseControlInput baseControlInput(const CommandInput& cmd, const std::array<bool, 2>& online,
                                  bool bus_conflict, const MeasuredWheelSpeeds& measured,
                                  int64_t now_mono_ns, double dt);

}  // namespace diff_drive_can
