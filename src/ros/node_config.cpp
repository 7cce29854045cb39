// ROS parameters → validated configuration structs for the nodes (see node_config.h).
#include "diff_drive_can/node_config.h"

#include <cmath>

#include "diff_drive_can/identification.h"

namespace diff_drive_can {

bool readPositive(const ros::NodeHandle& nh, const std::string& name, double default_value,
                  double& value, bool zero_ok) {
  value = readParam(nh, name, default_value);
  if (std::isfinite(value) && (zero_ok ? value >= 0.0 : value > 0.0)) return true;
  ROS_FATAL_STREAM(nh.resolveName(name) << " = " << value << " must be a finite number "
                                        << (zero_ok ? ">= 0" : "> 0"));
  return false;
}

bool loadRobotModel(const ros::NodeHandle& nh, RobotParameters& p) {
  const ros::NodeHandle model(nh, "robot_model");
  std::vector<std::string> used;
  bool parse_ok = true;
  p = loadRobotParameters(
      [&](const std::string& key, double& value) {
        if (!model.hasParam(key)) return false;
        if (model.getParam(key, value)) return true;
        int as_int = 0;
        if (model.getParam(key, as_int)) {
          value = as_int;
          return true;
        }
        ROS_FATAL_STREAM(model.resolveName(key) << " is not a number");
        parse_ok = false;
        return false;
      },
      &used);
  for (const std::string& line : used) ROS_INFO_STREAM(model.resolveName("") << "/" << line);
  const auto errors = p.validate();
  for (const std::string& e : errors) ROS_FATAL_STREAM("invalid robot model parameter " << e);
  return parse_ok && errors.empty();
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
  c.interface = readParam<std::string>(nh, "can/interface", c.interface);
  const int right = readParam(nh, "can/right_node_id", static_cast<int>(c.right_node_id));
  const int left = readParam(nh, "can/left_node_id", static_cast<int>(c.left_node_id));
  bool ok = true;
  for (const auto& id : {std::make_pair("can/right_node_id", right),
                         std::make_pair("can/left_node_id", left)}) {
    if (id.second < protocol::kMinNodeId || id.second > protocol::kMaxNodeId) {
      ROS_FATAL_STREAM(nh.resolveName(id.first) << " = " << id.second << " must be in "
                                                << int(protocol::kMinNodeId) << ".."
                                                << int(protocol::kMaxNodeId));
      ok = false;
    }
  }
  c.right_node_id = static_cast<uint8_t>(right);
  c.left_node_id = static_cast<uint8_t>(left);
  ok = readPositive(nh, "can/heartbeat_timeout", c.heartbeat_timeout, c.heartbeat_timeout) && ok;
  ok = readPositive(nh, "can/feedback_timeout", c.feedback_timeout, c.feedback_timeout) && ok;
  ok = loadEncoder(nh, counts_per_rev) && ok;
  for (const std::string& e : c.validate()) {
    ROS_FATAL_STREAM("invalid CAN parameter " << e);
    ok = false;
  }
  return ok;
}

}  // namespace diff_drive_can
