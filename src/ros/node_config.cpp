// ROS parameters → validated configuration structs for the nodes (see node_config.h).
#include "diff_drive_can/ros/node_config.h"

#include <sstream>

#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

std::string keyPrefix(const ros::NodeHandle& nh, const std::string& sub) {
  std::string ns = nh.getNamespace();
  if (ns.empty() || ns.back() != '/') ns += '/';
  return sub.empty() ? ns : ns + sub + "/";
}

bool reportInvalid(const std::vector<std::string>& errors) {
  for (const std::string& e : errors) ROS_FATAL_STREAM(e);
  return errors.empty();
}

bool readPositive(const ros::NodeHandle& nh, const std::string& name, double default_value,
                  double& value, bool zero_ok) {
  value = readParam(nh, name, default_value);
  ParameterCheck c(keyPrefix(nh));
  zero_ok ? c.nonNegative(name, value) : c.positive(name, value);
  return reportInvalid(c.errors());
}

bool loadRobotModel(const ros::NodeHandle& nh, RobotParameters& p) {
  const ros::NodeHandle model(nh, "robot_model");
  ParameterCheck types(keyPrefix(model));
  std::vector<std::string> used;
  p = loadRobotParameters(
      [&](const std::string& key, double& value) {
        if (!model.hasParam(key)) return false;
        if (model.getParam(key, value)) return true;
        int as_int = 0;
        if (model.getParam(key, as_int)) {
          value = as_int;
          return true;
        }
        XmlRpc::XmlRpcValue given;
        model.getParam(key, given);
        std::ostringstream text;
        text << "'" << given << "'";
        types.fail(key, text.str(), "a number");
        return false;
      },
      &used);
  for (const std::string& line : used) ROS_INFO_STREAM(keyPrefix(model) << line);
  // A key that is not a number kept its (valid) default: one message for it, from `types`.
  const bool types_ok = reportInvalid(types.errors());
  return reportInvalid(p.validate(keyPrefix(model))) && types_ok;
}

bool loadIdentifiedDynamics(const ros::NodeHandle& nh, bool& present, Eigen::Matrix2d& M_V,
                            Eigen::Matrix2d& B_V) {
  const ros::NodeHandle model(nh, "robot_model");
  present = model.hasParam("identified");
  if (!present) {
    ROS_INFO_STREAM(model.resolveName("identified") << ": absent, M_V and B_V from robot_model");
    return true;
  }
  std::vector<double> M_list, B_list;
  if (!model.getParam("identified/M_V", M_list) || !model.getParam("identified/B_V", B_list)) {
    ROS_FATAL_STREAM(model.resolveName("identified")
                     << " needs M_V and B_V, each a list of 4 numbers (row-major)");
    return false;
  }
  const auto errors =
      identifiedDynamics(M_list, B_list, M_V, B_V, model.resolveName("identified") + "/");
  for (const std::string& e : errors) ROS_FATAL_STREAM("invalid identified model: " << e);
  if (!errors.empty()) return false;
  ROS_INFO_STREAM(model.resolveName("identified")
                  << "/M_V = [" << M_V(0, 0) << ", " << M_V(0, 1) << ", " << M_V(1, 0) << ", "
                  << M_V(1, 1) << "], B_V = [" << B_V(0, 0) << ", " << B_V(0, 1) << ", "
                  << B_V(1, 0) << ", " << B_V(1, 1)
                  << "]: these override the M_V, B_V computed from robot_model");
  return true;
}

bool loadEncoder(const ros::NodeHandle& nh, double& counts_per_rev) {
  return readPositive(nh, "encoder/counts_per_revolution", 2048.0, counts_per_rev);
}

bool loadCanLink(const ros::NodeHandle& nh, MotorDriverConfig& c, double& counts_per_rev) {
  const ros::NodeHandle can(nh, "can");
  c.interface = readParam<std::string>(can, "interface", c.interface);
  c.right_node_id = readParam(can, "right_node_id", c.right_node_id);
  c.left_node_id = readParam(can, "left_node_id", c.left_node_id);
  c.heartbeat_timeout = readParam(can, "heartbeat_timeout", c.heartbeat_timeout);
  c.feedback_timeout = readParam(can, "feedback_timeout", c.feedback_timeout);
  const bool encoder_ok = loadEncoder(nh, counts_per_rev);
  return reportInvalid(c.validate(keyPrefix(can))) && encoder_ok;
}

}  // namespace diff_drive_can
