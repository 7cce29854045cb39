// config/*.yaml → RobotParameters through yaml-cpp, with the same key paths as the ROS
// parameter server ("motors/right/resistance").
#include "diff_drive_can/config/robot_parameters_yaml.h"

#include <yaml-cpp/yaml.h>

#include <sstream>
#include <stdexcept>

#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

RobotParameters loadRobotParametersFromYaml(const std::string& path,
                                            std::vector<std::string>* used) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("cannot read robot parameters from '" + path + "': " + e.what());
  }
  return loadRobotParameters(
      [&](const std::string& key, double& value) {
        std::vector<YAML::Node> chain{root};
        std::stringstream ss(key);
        std::string part;
        while (std::getline(ss, part, '/')) {
          YAML::Node next = chain.back()[part];
          if (!next) return false;
          chain.push_back(next);
        }
        try {
          value = chain.back().as<double>();
        } catch (const YAML::Exception&) {
          ParameterCheck c(path + ": ");
          const YAML::Node& node = chain.back();
          c.fail(key, node.IsScalar() ? "'" + node.Scalar() + "'" : "(not a scalar)", "a number");
          throw std::runtime_error(c.errors().front());
        }
        return true;
      },
      used);
}

}  // namespace diff_drive_can
