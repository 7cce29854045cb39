// excite: drives the motors open loop through a bounded multi-sine (excitation.h) for
// identification, and records what `identify` needs into a bag: the voltages sent
// (wheel_voltages, WheelVoltages, stamped when sent) and the wheel states (wheel_states, the
// kernel-stamped encoder samples). Talks to can_driver (wheel_voltages → CAN), never to
// base_controller: only one node may command the bus.
// Refuses to move unless started with --i-am-free-to-move (or ~i_am_free_to_move: true).
// Limits: base_controller's velocity and acceleration limits (~limits/..., the same keys as
// config/base_controller.yaml) times ~limit_fraction, on the robot_model's prediction; stops
// (0 V, Enable = 0, Brake = 0: the controllers coast) and exits 3 when ExcitationGuard says so
// (excitation_guard.h: the measured twist beyond ~abort_fraction of a limit, or the wheel
// states stopped for ~state_timeout). One progress line per second. The parameters:
// excite_config.h; this node wires them to the bag and the topics.
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <ros/ros.h>
#include <rosbag/bag.h>

#include <string>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/ros/excite_config.h"

using namespace diff_drive_can;

namespace {

/// The bag and the topics: every wheel state received and every voltage sent is recorded;
/// the both-online wheel states feed the guard.
class ExciteIo {
 public:
  ExciteIo(ros::NodeHandle& nh, rosbag::Bag& bag, ExcitationGuard& guard)
      : bag_(bag),
        states_sub_(nh.subscribe<WheelStates>(
            "wheel_states", 100,
            [this, &guard](const WheelStates::ConstPtr& m) {
              bag_.write("wheel_states", ros::Time::now(), *m);
              ++states_;
              if (!m->right.online || !m->left.online) return;
              guard.addWheelAngles(static_cast<int64_t>(m->header.stamp.toNSec()),
                                   Eigen::Vector2d(m->right.position, m->left.position),
                                   static_cast<int64_t>(ros::Time::now().toNSec()));
            })),
        voltages_pub_(nh.advertise<WheelVoltages>("wheel_voltages", 10)) {}

  /// E [V] with Enable; disabled: 0 V, Enable = 0, Brake = 0 (the controllers coast).
  void send(const Eigen::Vector2d& E, bool enable) {
    WheelVoltages v;
    v.header.stamp = ros::Time::now();
    v.right = enable ? E(0) : 0.0;
    v.left = enable ? E(1) : 0.0;
    v.enable = enable;
    voltages_pub_.publish(v);
    bag_.write("wheel_voltages", v.header.stamp, v);
  }
  uint64_t states() const { return states_; }  ///< wheel states received

 private:
  rosbag::Bag& bag_;
  ros::Subscriber states_sub_;
  ros::Publisher voltages_pub_;
  uint64_t states_ = 0;
};

/// Disabled voltages until both controllers' wheel states come; false after start_timeout.
bool waitForStates(ExciteIo& io, const ExcitationGuard& guard, double start_timeout) {
  const ros::WallTime wait_until = ros::WallTime::now() + ros::WallDuration(start_timeout);
  ros::WallRate poll(20.0);
  while (ros::ok() && !guard.hasStates() && ros::WallTime::now() < wait_until) {
    io.send(Eigen::Vector2d::Zero(), false);
    ros::spinOnce();
    poll.sleep();
  }
  if (guard.hasStates()) return true;
  ROS_FATAL(
      "excite: no wheel_states from online controllers within %.0f s (is can_driver running?)",
      start_timeout);
  return false;
}

/// The excitation at cfg.rate until the guard ends or stops it: 0, or 3 when stopped.
int excite(ExciteIo& io, ExcitationGuard& guard, const VoltageExcitation& excitation,
           const ExciteConfig& cfg) {
  const double duration = cfg.guard.duration;
  const ros::Time start = ros::Time::now();
  ros::Rate loop(cfg.rate);
  double next_progress = 1.0;
  while (ros::ok()) {
    ros::spinOnce();
    const ros::Time now = ros::Time::now();
    const double t = (now - start).toSec();
    const ExcitationVerdict verdict = guard.check(t, static_cast<int64_t>(now.toNSec()));
    const Eigen::Vector2d& V = guard.measuredTwist();
    if (verdict == ExcitationVerdict::finished) return 0;
    if (verdict == ExcitationVerdict::overspeed) {
      ROS_ERROR(
          "excite: measured v = %.2f m/s, w = %.2f rad/s exceeds %.1f x the limits "
          "(%.2f m/s, %.2f rad/s): stopping. The robot differs from robot_model: lower "
          "~limit_fraction.",
          V(0), V(1), cfg.guard.abort_fraction, cfg.guard.max_linear_velocity,
          cfg.guard.max_angular_velocity);
      return 3;
    }
    if (verdict == ExcitationVerdict::states_lapsed) {
      ROS_ERROR("excite: no wheel_states from online controllers for %.2f s: stopping",
                guard.sinceLastState(static_cast<int64_t>(now.toNSec())));
      return 3;
    }
    const Eigen::Vector2d E = guard.gain(t) * excitation.voltage(t);
    io.send(E, true);
    if (t >= next_progress) {
      next_progress += 1.0;
      ROS_INFO(
          "excite: %5.1f/%.0f s  E = [%+5.2f %+5.2f] V  v = %+.2f m/s  w = %+.2f rad/s  "
          "(peaks %.2f m/s, %.2f rad/s)  %lu wheel states",
          t, duration, E(0), E(1), V(0), V(1), guard.peakLinear(), guard.peakAngular(),
          static_cast<unsigned long>(io.states()));
    }
    loop.sleep();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "excite");
  ros::NodeHandle nh, pnh("~");
  ExciteConfig cfg;
  if (!loadExciteConfig(nh, pnh, argc, argv, cfg)) return 1;
  const ExcitationParameters& ex = cfg.excitation;
  const VoltageExcitation excitation(ex, cfg.robot);
  const VoltageExcitation::Peaks& peak = excitation.predictedPeaks();
  ROS_INFO(
      "excite: multi-sine %.2f..%.2f Hz, period %.1f s, for %.1f s; robot_model predicts "
      "|v| <= %.2f m/s, |w| <= %.2f rad/s, |v'| <= %.2f m/s^2, |w'| <= %.2f rad/s^2, "
      "|E| <= %.2f V",
      ex.min_frequency, ex.max_frequency, ex.period, cfg.guard.duration, peak.v, peak.w, peak.v_dot,
      peak.w_dot, peak.E);

  rosbag::Bag bag;
  try {
    bag.open(cfg.bag_path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    ROS_FATAL("excite: cannot write bag %s: %s", cfg.bag_path.c_str(), e.what());
    return 1;
  }
  ExcitationGuard guard(cfg.guard, T_VW(cfg.robot.geometry));
  ExciteIo io(nh, bag, guard);
  if (!waitForStates(io, guard, cfg.start_timeout)) return 1;
  const int rc = excite(io, guard, excitation, cfg);
  for (int i = 0; i < 5; ++i) {  // disabled (Enable = 0, Brake = 0): the controllers coast
    io.send(Eigen::Vector2d::Zero(), false);
    ros::WallDuration(0.01).sleep();
  }
  bag.close();
  ROS_INFO("excite: %s %s (%lu wheel states)", rc == 0 ? "recorded" : "aborted; partial run in",
           cfg.bag_path.c_str(), static_cast<unsigned long>(io.states()));
  return rc;
}
