// excite: drives the motors open loop through a bounded multi-sine (excitation.h) for
// identification, and records what `identify` needs into a bag: the voltages sent
// (wheel_voltages, WheelVoltages, stamped when sent) and the wheel states (wheel_states, the
// kernel-stamped encoder samples). Talks to can_driver (wheel_voltages → CAN), never to
// base_controller: only one node may command the bus.
// Refuses to move unless started with --i-am-free-to-move (or ~i_am_free_to_move: true).
// Limits: base_controller's velocity and acceleration limits (~limits/..., the same keys as
// config/base_controller.yaml) times ~limit_fraction, on the robot_model's prediction; stops
// (0 V, disabled) and exits 3 when the measured twist exceeds ~abort_fraction of a limit or the
// wheel states stop for ~state_timeout (measured twist: wheel angles over 50 ms). One progress
// line per second.
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <ros/ros.h>
#include <rosbag/bag.h>

#include <cmath>
#include <cstring>
#include <string>

#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

int main(int argc, char** argv) {
  ros::init(argc, argv, "excite");
  ros::NodeHandle nh, pnh("~");
  bool confirmed = false;
  for (int i = 1; i < argc; ++i) confirmed |= std::strcmp(argv[i], "--i-am-free-to-move") == 0;
  confirmed = readParam(pnh, "i_am_free_to_move", confirmed);

  RobotParameters robot;
  bool ok = loadRobotModel(nh, robot);
  ExcitationParameters ex;
  double duration = 0, rate = 0, fraction = 0, abort_fraction = 0, start_timeout = 0;
  ok = readPositive(pnh, "duration", 40.0, duration) && ok;
  ok = readPositive(pnh, "rate", 100.0, rate) && ok;
  ok = readPositive(pnh, "limit_fraction", 0.8, fraction) && ok;
  ok = readPositive(pnh, "abort_fraction", 1.5, abort_fraction) && ok;
  ok = readPositive(pnh, "start_timeout", 30.0, start_timeout) && ok;
  double state_timeout = 0;
  ok = readPositive(pnh, "state_timeout", 0.5, state_timeout) && ok;
  ok = readPositive(pnh, "period", ex.period, ex.period) && ok;
  ok = readPositive(pnh, "min_frequency", ex.min_frequency, ex.min_frequency) && ok;
  ok = readPositive(pnh, "max_frequency", ex.max_frequency, ex.max_frequency) && ok;
  ok = readPositive(pnh, "fade_time", ex.fade_time, ex.fade_time, true) && ok;
  double v_max = 0, w_max = 0, a_max = 0, alpha_max = 0;
  ok = readPositive(pnh, "limits/linear/x/max_velocity", 0.6, v_max) && ok;
  ok = readPositive(pnh, "limits/angular/z/max_velocity", 2.0, w_max) && ok;
  ok = readPositive(pnh, "limits/linear/x/max_acceleration", 0.8, a_max) && ok;
  ok = readPositive(pnh, "limits/angular/z/max_acceleration", 3.0, alpha_max) && ok;
  ok = readPositive(pnh, "max_voltage", 0.75 * robot.supply_voltage, ex.max_voltage) && ok;
  const std::string bag_path = readParam<std::string>(pnh, "bag", "");
  if (bag_path.empty()) {
    ROS_FATAL("excite: ~bag (the bag to record into) is not set");
    ok = false;
  }
  ex.max_linear_velocity = fraction * v_max;
  ex.max_angular_velocity = fraction * w_max;
  ex.max_linear_acceleration = fraction * a_max;
  ex.max_angular_acceleration = fraction * alpha_max;
  for (const std::string& e : ex.validate()) {
    ROS_FATAL_STREAM("invalid parameter " << pnh.resolveName("") << "/" << e);
    ok = false;
  }
  if (!ok) return 1;
  if (!confirmed) {
    ROS_FATAL(
        "excite: refusing to move the robot. It will drive back and forth and turn for "
        "%.0f s (|v| up to %.2f m/s, |w| up to %.2f rad/s, about a metre each way). Lift it "
        "or clear the floor, then start with --i-am-free-to-move (or "
        "_i_am_free_to_move:=true).",
        duration, ex.max_linear_velocity, ex.max_angular_velocity);
    return 1;
  }

  const VoltageExcitation excitation(ex, robot);
  const VoltageExcitation::Peaks& peak = excitation.predictedPeaks();
  ROS_INFO(
      "excite: multi-sine %.2f..%.2f Hz, period %.1f s, for %.1f s; robot_model predicts "
      "|v| <= %.2f m/s, |w| <= %.2f rad/s, |v'| <= %.2f m/s^2, |w'| <= %.2f rad/s^2, "
      "|E| <= %.2f V",
      ex.min_frequency, ex.max_frequency, ex.period, duration, peak.v, peak.w, peak.v_dot,
      peak.w_dot, peak.E);

  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    ROS_FATAL("excite: cannot write bag %s: %s", bag_path.c_str(), e.what());
    return 1;
  }
  // The measured twist for the abort check, from the wheel angles over >= 50 ms: the states'
  // own velocity (two consecutive samples) spikes when frames arrive in bursts.
  constexpr double kSpeedWindow = 0.05;  // [s]
  const Eigen::Matrix2d T_vw = T_VW(robot.geometry);
  Eigen::Vector2d V_meas = Eigen::Vector2d::Zero(), phi_anchor = Eigen::Vector2d::Zero();
  ros::Time last_state, anchor_stamp;
  uint64_t states = 0;
  ros::Subscriber states_sub =
      nh.subscribe<WheelStates>("wheel_states", 100, [&](const WheelStates::ConstPtr& m) {
        bag.write("wheel_states", ros::Time::now(), *m);
        ++states;
        if (!m->right.online || !m->left.online) return;
        last_state = ros::Time::now();
        const Eigen::Vector2d phi(m->right.position, m->left.position);
        const double dt = (m->header.stamp - anchor_stamp).toSec();
        if (anchor_stamp.isZero() || dt >= kSpeedWindow) {
          if (!anchor_stamp.isZero()) V_meas = T_vw * (phi - phi_anchor) / dt;
          anchor_stamp = m->header.stamp;
          phi_anchor = phi;
        }
      });
  ros::Publisher voltages_pub = nh.advertise<WheelVoltages>("wheel_voltages", 10);
  auto send = [&](const Eigen::Vector2d& E, bool enable) {
    WheelVoltages v;
    v.header.stamp = ros::Time::now();
    v.right = enable ? E(0) : 0.0;
    v.left = enable ? E(1) : 0.0;
    v.enable = enable;
    voltages_pub.publish(v);
    bag.write("wheel_voltages", v.header.stamp, v);
  };

  // Wait for both controllers (their wheel states) before moving.
  const ros::WallTime wait_until = ros::WallTime::now() + ros::WallDuration(start_timeout);
  ros::WallRate poll(20.0);
  while (ros::ok() && last_state.isZero() && ros::WallTime::now() < wait_until) {
    send(Eigen::Vector2d::Zero(), false);
    ros::spinOnce();
    poll.sleep();
  }
  if (last_state.isZero()) {
    ROS_FATAL(
        "excite: no wheel_states from online controllers within %.0f s (is can_driver "
        "running?)",
        start_timeout);
    return 1;
  }

  int rc = 0;
  const ros::Time start = ros::Time::now();
  ros::Rate loop(rate);
  double next_progress = 1.0, v_peak = 0, w_peak = 0;
  const double fade_out = std::max(ex.fade_time, 1.0);
  while (ros::ok()) {
    ros::spinOnce();
    const ros::Time now = ros::Time::now();
    const double t = (now - start).toSec();
    if (t >= duration + fade_out) break;
    const double gain = t <= duration ? 1.0 : 1.0 - (t - duration) / fade_out;
    const Eigen::Vector2d E = gain * excitation.voltage(t);
    v_peak = std::max(v_peak, std::abs(V_meas(0)));
    w_peak = std::max(w_peak, std::abs(V_meas(1)));
    if (std::abs(V_meas(0)) > abort_fraction * v_max ||
        std::abs(V_meas(1)) > abort_fraction * w_max) {
      ROS_ERROR(
          "excite: measured v = %.2f m/s, w = %.2f rad/s exceeds %.1f x the limits "
          "(%.2f m/s, %.2f rad/s): stopping. The robot differs from robot_model: lower "
          "~limit_fraction.",
          V_meas(0), V_meas(1), abort_fraction, v_max, w_max);
      rc = 3;
      break;
    }
    if ((now - last_state).toSec() > state_timeout) {
      ROS_ERROR("excite: no wheel_states from online controllers for %.2f s: stopping",
                (now - last_state).toSec());
      rc = 3;
      break;
    }
    send(E, true);
    if (t >= next_progress) {
      next_progress += 1.0;
      ROS_INFO(
          "excite: %5.1f/%.0f s  E = [%+5.2f %+5.2f] V  v = %+.2f m/s  w = %+.2f rad/s  "
          "(peaks %.2f m/s, %.2f rad/s)  %lu wheel states",
          t, duration, E(0), E(1), V_meas(0), V_meas(1), v_peak, w_peak,
          static_cast<unsigned long>(states));
    }
    loop.sleep();
  }
  for (int i = 0; i < 5; ++i) {  // disabled: the controllers brake
    send(Eigen::Vector2d::Zero(), false);
    ros::WallDuration(0.01).sleep();
  }
  bag.close();
  ROS_INFO("excite: %s %s (%lu wheel states)", rc == 0 ? "recorded" : "aborted; partial run in",
           bag_path.c_str(), static_cast<unsigned long>(states));
  return rc;
}
