// excite's parameters (excite_config.h), in the order the log shows them.
#include "diff_drive_can/ros/excite_config.h"

#include <cstring>

#include "diff_drive_can/ros/node_config.h"

namespace diff_drive_can {

bool loadExciteConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, int argc, char** argv,
                      ExciteConfig& cfg) {
  for (int i = 1; i < argc; ++i) cfg.confirmed |= std::strcmp(argv[i], "--i-am-free-to-move") == 0;
  cfg.confirmed = readParam(pnh, "i_am_free_to_move", cfg.confirmed);

  bool ok = loadRobotModel(nh, cfg.robot);
  ExcitationParameters& ex = cfg.excitation;
  ExcitationGuardParameters& guard = cfg.guard;
  double fraction = 0;
  ok = readPositive(pnh, "duration", 40.0, guard.duration) && ok;
  ok = readPositive(pnh, "rate", 100.0, cfg.rate) && ok;
  ok = readPositive(pnh, "limit_fraction", 0.8, fraction) && ok;
  ok = readPositive(pnh, "abort_fraction", 1.5, guard.abort_fraction) && ok;
  ok = readPositive(pnh, "start_timeout", 30.0, cfg.start_timeout) && ok;
  ok = readPositive(pnh, "state_timeout", 0.5, guard.state_timeout) && ok;
  ok = readPositive(pnh, "period", ex.period, ex.period) && ok;
  ok = readPositive(pnh, "min_frequency", ex.min_frequency, ex.min_frequency) && ok;
  ok = readPositive(pnh, "max_frequency", ex.max_frequency, ex.max_frequency) && ok;
  ok = readNonNegative(pnh, "fade_time", ex.fade_time, ex.fade_time) && ok;
  guard.fade_time = ex.fade_time;
  double a_max = 0, alpha_max = 0;
  ok = readPositive(pnh, "limits/linear/x/max_velocity", 0.6, guard.max_linear_velocity) && ok;
  ok = readPositive(pnh, "limits/angular/z/max_velocity", 2.0, guard.max_angular_velocity) && ok;
  ok = readPositive(pnh, "limits/linear/x/max_acceleration", 0.8, a_max) && ok;
  ok = readPositive(pnh, "limits/angular/z/max_acceleration", 3.0, alpha_max) && ok;
  ok = readPositive(pnh, "max_voltage", 0.75 * cfg.robot.supply_voltage, ex.max_voltage) && ok;
  cfg.bag_path = readParam<std::string>(pnh, "bag", "");
  if (cfg.bag_path.empty()) {
    ROS_FATAL("excite: ~bag (the bag to record into) is not set");
    ok = false;
  }
  ex.max_linear_velocity = fraction * guard.max_linear_velocity;
  ex.max_angular_velocity = fraction * guard.max_angular_velocity;
  ex.max_linear_acceleration = fraction * a_max;
  ex.max_angular_acceleration = fraction * alpha_max;
  for (const std::string& e : ex.validate()) {
    ROS_FATAL_STREAM("invalid parameter " << pnh.resolveName("") << "/" << e);
    ok = false;
  }
  if (ok) ok = reportInvalid(guard.validate(keyPrefix(pnh)));
  if (!ok) return false;
  if (!cfg.confirmed) {
    ROS_FATAL(
        "excite: refusing to move the robot. It will drive back and forth and turn for "
        "%.0f s (|v| up to %.2f m/s, |w| up to %.2f rad/s, about a metre each way). Lift it "
        "or clear the floor, then start with --i-am-free-to-move (or "
        "_i_am_free_to_move:=true).",
        guard.duration, ex.max_linear_velocity, ex.max_angular_velocity);
    return false;
  }
  return true;
}

}  // namespace diff_drive_can
