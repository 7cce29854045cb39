// calibrate_odometry: UMBmark (doc/calibration.md). Drives ~runs squares of side ~side_length
// clockwise, then as many counter-clockwise, through cmd_vel by the odometry on `odom`
// (UmbmarkSequence), measures each run's end error against the true pose on `ground_truth`
// (nav_msgs/Odometry: motor_sim's, or a tracker's), and writes the corrected drive/ multipliers
// as a YAML fragment to ~output, printing the predicted reduction (calibrateUmbmark).
// With ~errors/clockwise and ~errors/counter_clockwise given ([x0, y0, x1, y1, ...] [m], measured
// on the floor) it drives nothing and calibrates from them. Refuses to move unless
// ~i_am_free_to_move is true. The geometry used is drive/'s (robot_description and the multipliers,
// as odometry reads it).
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "diff_drive_can/core/control/umbmark_sequence.h"
#include "diff_drive_can/core/odometry/umbmark.h"
#include "diff_drive_can/ros/drive_geometry_config.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

Eigen::Vector3d planarPose(const nav_msgs::Odometry& m) {
  const auto& q = m.pose.pose.orientation;
  const double yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  return Eigen::Vector3d(m.pose.pose.position.x, m.pose.pose.position.y, yaw);
}

/// ~name as [x0, y0, x1, y1, ...]: false when absent; a list of odd length leaves a NaN that
/// UmbmarkRuns::validate names. `invalid` is set when ~name is there but not a list of numbers.
bool readErrors(const ros::NodeHandle& pnh, const std::string& name,
                std::vector<Eigen::Vector2d>& out, bool& invalid) {
  if (!pnh.hasParam(name)) return false;
  std::vector<double> v;
  if (!pnh.getParam(name, v)) {
    ROS_FATAL("%s must be a list of numbers [x0, y0, x1, y1, ...] (m)",
              pnh.resolveName(name).c_str());
    invalid = true;
    return false;
  }
  for (std::size_t i = 0; i < v.size(); i += 2) {
    out.emplace_back(v[i], i + 1 < v.size() ? v[i + 1] : NAN);
  }
  return true;
}

/// Everything calibrate_odometry reads at start-up.
struct CalibrationSettings {
  UmbmarkParameters params;
  SquareDriverParameters driver;
  double rate = 50.0;  ///< ~control_rate [Hz]
  int runs_per_direction = 5;
  std::string output = "/tmp/drive_calibration.yaml";
};

/// ~side_length, ~control_rate, ~runs, ~output, ~linear_speed, ~angular_speed and drive/'s
/// geometry and multipliers; false (after a FATAL per bad key) when any is invalid.
bool loadSettings(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, CalibrationSettings& s) {
  DriveGeometry drive_geometry;
  if (!loadDriveGeometry(nh, drive_geometry)) return false;
  UmbmarkParameters& p = s.params;
  p.geometry = drive_geometry.geometry;
  const ros::NodeHandle drive(nh, "drive");
  bool ok = readPositive(pnh, "side_length", p.side_length, p.side_length);
  ok = readPositive(drive, "right_wheel_radius_multiplier", 1.0, p.right_wheel_radius_multiplier) &&
       ok;
  ok = readPositive(drive, "left_wheel_radius_multiplier", 1.0, p.left_wheel_radius_multiplier) &&
       ok;
  ok = readPositive(drive, "wheel_separation_multiplier", 1.0, p.wheel_separation_multiplier) && ok;
  ok = readPositive(pnh, "control_rate", s.rate, s.rate) && ok;
  s.runs_per_direction = readParam(pnh, "runs", s.runs_per_direction);
  s.output = readParam<std::string>(pnh, "output", s.output);
  ok = readPositive(pnh, "linear_speed", s.driver.linear_speed, s.driver.linear_speed) && ok;
  ok = readPositive(pnh, "angular_speed", s.driver.angular_speed, s.driver.angular_speed) && ok;
  if (!ok || !reportInvalid(p.validate(keyPrefix(pnh))) ||
      !reportInvalid(s.driver.validate(keyPrefix(pnh)))) {
    return false;
  }
  if (s.runs_per_direction < 1) {
    ROS_FATAL("%s = %d must be >= 1", pnh.resolveName("runs").c_str(), s.runs_per_direction);
    return false;
  }
  return true;
}

/// Drives the bidirectional square through cmd_vel by `odom`, measuring each run against
/// `ground_truth`; false when ROS shut down first.
bool driveSquares(ros::NodeHandle& nh, const CalibrationSettings& s, UmbmarkRuns& runs) {
  UmbmarkSequence sequence(s.params.side_length, s.runs_per_direction, s.driver);
  nav_msgs::Odometry odom, truth;
  bool have_odom = false, have_truth = false;
  const ros::Subscriber odom_sub =
      nh.subscribe<nav_msgs::Odometry>("odom", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
        odom = *m;
        have_odom = true;
      });
  const ros::Subscriber truth_sub = nh.subscribe<nav_msgs::Odometry>(
      "ground_truth", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
        truth = *m;
        have_truth = true;
      });
  const ros::Publisher cmd_pub = nh.advertise<geometry_msgs::Twist>("cmd_vel", 1);
  ros::Rate loop(s.rate);
  int reported = -1;
  while (ros::ok() && !sequence.done()) {
    ros::spinOnce();
    geometry_msgs::Twist cmd;
    if (have_odom && have_truth) {
      const Eigen::Vector2d V = sequence.step(planarPose(odom), planarPose(truth), 1.0 / s.rate);
      cmd.linear.x = V(0);
      cmd.angular.z = V(1);
      if (sequence.run() != reported) {
        reported = sequence.run();
        if (!sequence.done()) {
          ROS_INFO("run %d of %d (%s)", reported + 1, 2 * s.runs_per_direction,
                   sequence.direction() == SquareDirection::clockwise ? "clockwise"
                                                                      : "counter-clockwise");
        }
      }
    }
    cmd_pub.publish(cmd);
    loop.sleep();
  }
  cmd_pub.publish(geometry_msgs::Twist());
  if (!sequence.done()) return false;
  runs = sequence.runs();
  return true;
}

/// Calibrates from the runs, logs the result and writes the YAML fragment; the exit status.
int calibrateAndWrite(const ros::NodeHandle& pnh, const CalibrationSettings& s,
                      const UmbmarkRuns& runs) {
  if (!reportInvalid(runs.validate(s.params.side_length, keyPrefix(pnh, "errors")))) return 1;
  for (const Eigen::Vector2d& e : runs.clockwise) {
    ROS_INFO("cw  end error (%+.4f, %+.4f) m", e.x(), e.y());
  }
  for (const Eigen::Vector2d& e : runs.counter_clockwise) {
    ROS_INFO("ccw end error (%+.4f, %+.4f) m", e.x(), e.y());
  }
  const UmbmarkCalibration cal = calibrateUmbmark(s.params, runs);
  if (!cal.converged) {
    ROS_ERROR("the UMBmark fit did not converge in %d iterations: E_d = %g, E_b = %g",
              cal.iterations, cal.E_d, cal.E_b);
    return 2;
  }
  ROS_INFO("alpha = %.3f deg, beta = %.3f deg; E_d = %.6f, E_b = %.6f", cal.alpha * 180.0 / M_PI,
           cal.beta * 180.0 / M_PI, cal.E_d, cal.E_b);
  ROS_INFO("E_max,syst %.4f m, predicted after the correction %.4f m (%.0fx smaller)",
           cal.error_before, cal.error_after, cal.error_before / std::max(cal.error_after, 1e-12));
  const std::string yaml = umbmarkYaml(cal);
  std::ofstream file(s.output);
  file << yaml;
  if (!file) {
    ROS_ERROR("cannot write %s", s.output.c_str());
    return 1;
  }
  ROS_INFO("wrote %s:\n%s", s.output.c_str(), yaml.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "calibrate_odometry");
  ros::NodeHandle nh, pnh("~");
  CalibrationSettings settings;
  if (!loadSettings(nh, pnh, settings)) return 1;

  UmbmarkRuns runs;
  bool invalid = false;
  const bool typed_cw = readErrors(pnh, "errors/clockwise", runs.clockwise, invalid);
  const bool typed_ccw =
      readErrors(pnh, "errors/counter_clockwise", runs.counter_clockwise, invalid);
  if (invalid) return 1;
  if (!typed_cw && !typed_ccw) {
    if (!readParam(pnh, "i_am_free_to_move", false)) {
      ROS_FATAL(
          "calibrate_odometry drives %d squares of %.1f m each way (about %.0f m of floor to "
          "the front, left and right of the start). Clear the floor, then start with "
          "_i_am_free_to_move:=true (calibrate_odometry.launch i_am_free_to_move:=true).",
          2 * settings.runs_per_direction, settings.params.side_length,
          settings.params.side_length);
      return 1;
    }
    if (!driveSquares(nh, settings, runs)) return 1;
  }
  return calibrateAndWrite(pnh, settings, runs);
}
