// base_controller's live parameters (cfg/BaseController.cfg, dynamic_reconfigure) and the
// loop's parameter set: the two conversions and the names. A reconfigure name is its start-up
// key without '/' (dynamic_reconfigure allows none):
//   linear/x/<key>  → linear_x_<key>      wheel_speed_controller/<key> → <key>
//   angular/z/<key> → angular_z_<key>     cmd_vel_timeout, standstill_speed,
//   preserve_turning_radius
// A set is checked by the start-up's BaseControlLoopParameters::validate(); its messages name
// the reconfigure key the user set, in parameter_check.h's one format
// ("linear_x_min_velocity = 0.5 must be <= 0 (the axis must be able to stop)").
#pragma once

#include <diff_drive_can/BaseControllerConfig.h>

#include <string>
#include <vector>

#include "diff_drive_can/core/control/base_control_loop.h"

namespace diff_drive_can {

/// The loop's set as the reconfigure server shows it.
BaseControllerConfig toConfig(const BaseControlLoopParameters& p);

/// A reconfigure request as the loop's set (not validated: see validateReconfigured()).
BaseControlLoopParameters fromConfig(const BaseControllerConfig& c);

/// The reconfigure name of a start-up key of the loop ("linear/x/max_velocity" →
/// "linear_x_max_velocity", "wheel_speed_controller/kp" → "kp").
std::string reconfigureName(const std::string& startup_key);

/// validate()'s messages for a reconfigured set, each naming the reconfigure key; empty when
/// the set may go to the loop.
std::vector<std::string> validateReconfigured(const BaseControlLoopParameters& p);

/// One line with every live value, reconfigure names: "linear_x_max_velocity = 0.3, ...".
std::string describe(const BaseControlLoopParameters& p);

}  // namespace diff_drive_can
