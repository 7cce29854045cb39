// config/*.yaml → RobotParameters (yaml-cpp): the loader the tools, the bench and the tests use
// where there is no ROS parameter server. Library diff_drive_can_config.
#pragma once

#include <string>
#include <vector>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Loads a YAML file (config/robot.yaml layout). Throws std::runtime_error naming the file
/// when it cannot be read or a present key is not a number ("config/robot.yaml: body/mass =
/// 'heavy' must be a number"; start-up only, never in a loop). Does not validate().
RobotParameters loadRobotParametersFromYaml(const std::string& path,
                                            std::vector<std::string>* used = nullptr);

}  // namespace diff_drive_can
