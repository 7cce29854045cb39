// odometry: wheel_states → Odometry (exact arc of q' = ᑫT_V·V over each encoder sample; the
// twist V = ᵛT_W·W from each wheel's WheelSpeedEstimator, on its controller's counter clock) →
// nav_msgs/Odometry on `odom`, tf odom→base_footprint (the URDF's root; switchable) and
// sensor_msgs/JointState of the two wheel joints (and a trail of poses on `odom_path` for rviz).
// Everything is stamped with the encoder sample's kernel receive time, never this node's clock; a
// tf is never sent twice with one stamp. The first sample, and a sample flagged `baseline` (a
// controller restarted or its heartbeats lapsed), only set the baseline (WheelAngleFeed).
// `reset_odometry` (std_srvs/Empty) sets the pose to zero at the next sample, inside the
// callback thread that integrates (single-threaded spinner).
#include <diff_drive_can/WheelStates.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/wheel_speed_estimator.h"
#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/ticks_per_radian.h"
#include "diff_drive_can/core/odometry/odometry.h"
#include "diff_drive_can/core/odometry/wheel_angle_feed.h"
#include "diff_drive_can/core/parameter_check.h"
#include "diff_drive_can/ros/drive_geometry_config.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

std::string stripLeadingSlash(std::string frame) {
  while (!frame.empty() && frame.front() == '/') frame.erase(0, 1);
  return frame;
}

/// Reads an optional 6-element covariance diagonal; empty vector when not given.
bool readDiagonal(const ros::NodeHandle& pnh, const std::string& name, std::vector<double>& d) {
  d.clear();
  if (!pnh.hasParam(name)) return true;
  ParameterCheck c(keyPrefix(pnh));
  if (!pnh.getParam(name, d) || d.size() != 6) {
    XmlRpc::XmlRpcValue given;
    pnh.getParam(name, given);
    std::ostringstream text;
    text << given;
    c.fail(name, text.str(), "a list of 6 numbers");
  } else {
    for (std::size_t i = 0; i < d.size(); ++i) {
      c.nonNegative(name + "[" + std::to_string(i) + "]", d[i]);
    }
  }
  if (!reportInvalid(c.errors())) return false;
  ROS_INFO_STREAM(pnh.resolveName(name) << " given: fixed covariance instead of propagated");
  return true;
}

/// nav_msgs/Odometry of the current pose and twist. Covariance 6×6 row-major
/// [x y z roll pitch yaw]: the propagated x, y, yaw (with cross terms) and v, ω; 1e6 for what
/// wheel odometry does not observe; 1e-9 for the lateral speed (zero by the sliding
/// constraint). A fixed diagonal given (6 entries) replaces the whole matrix.
nav_msgs::Odometry toOdometryMsg(const Odometry& odometry, const ros::Time& stamp,
                                 const std::string& odom_frame, const std::string& base_frame,
                                 const std::vector<double>& pose_cov,
                                 const std::vector<double>& twist_cov) {
  const double th = odometry.heading();
  nav_msgs::Odometry odom;
  odom.header.stamp = stamp;
  odom.header.frame_id = odom_frame;
  odom.child_frame_id = base_frame;
  odom.pose.pose.position.x = odometry.x();
  odom.pose.pose.position.y = odometry.y();
  odom.pose.pose.orientation.z = std::sin(th / 2);
  odom.pose.pose.orientation.w = std::cos(th / 2);
  odom.twist.twist.linear.x = odometry.linear();
  odom.twist.twist.angular.z = odometry.angular();
  const Eigen::Matrix3d P = odometry.poseCovariance();
  const Eigen::Matrix2d Q = odometry.twistCovariance();
  const int pose_idx[3] = {0, 1, 5};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) odom.pose.covariance[6 * pose_idx[i] + pose_idx[j]] = P(i, j);
  }
  const int twist_idx[2] = {0, 5};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) odom.twist.covariance[6 * twist_idx[i] + twist_idx[j]] = Q(i, j);
  }
  for (int i : {2, 3, 4}) {
    odom.pose.covariance[7 * i] = 1e6;  // unobserved by wheel odometry
    odom.twist.covariance[7 * i] = 1e6;
  }
  odom.twist.covariance[7 * 1] = 1e-9;  // lateral speed is zero by the sliding constraint
  if (!pose_cov.empty()) {
    odom.pose.covariance.fill(0.0);
    for (int i = 0; i < 6; ++i) odom.pose.covariance[7 * i] = pose_cov[i];
  }
  if (!twist_cov.empty()) {
    odom.twist.covariance.fill(0.0);
    for (int i = 0; i < 6; ++i) odom.twist.covariance[7 * i] = twist_cov[i];
  }
  return odom;
}

/// The wheel joints in their own sign: ω_seed = joint_to_seed·q̇_joint and joint_to_seed = ±1
/// is its own inverse.
sensor_msgs::JointState toJointStateMsg(const WheelStates& m, const DriveGeometry& drive) {
  sensor_msgs::JointState joints;
  joints.header.stamp = m.header.stamp;
  joints.name = {drive.right_joint, drive.left_joint};
  joints.position = {drive.right_joint_to_seed * m.right.position,
                     drive.left_joint_to_seed * m.left.position};
  joints.velocity = {drive.right_joint_to_seed * m.right.velocity,
                     drive.left_joint_to_seed * m.left.velocity};
  return joints;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "odometry");
  ros::NodeHandle nh, pnh("~");

  RobotParameters robot;  // for the gear ratios: encoder ticks → wheel angle
  DriveGeometry drive;
  double counts_per_rev = 0;
  bool ok = loadRobotModel(nh, robot);
  ok = loadEncoder(nh, counts_per_rev) && ok;
  ok = loadDriveGeometry(nh, drive) && ok;
  OdometryParameters params;
  params.geometry = drive.geometry;
  // velocity_window and slip_variance_rate are checked with the rest by params.validate().
  params.velocity_window = readParam(pnh, "velocity_window", params.velocity_window);
  params.slip_variance_rate = readParam(pnh, "slip_variance_rate", 1e-5);
  const std::string odom_frame =
      stripLeadingSlash(readParam<std::string>(pnh, "odom_frame_id", "odom"));
  const std::string base_frame =
      stripLeadingSlash(readParam<std::string>(pnh, "base_frame_id", "base_footprint"));
  const bool enable_tf = readParam(pnh, "enable_odom_tf", true);
  double path_period = 0;  // [s] between poses of the `odom_path` trail; 0: no trail
  ok = readPositive(pnh, "path_period", 0.1, path_period, true) && ok;
  const int path_length = readParam(pnh, "path_length", 3000);  // poses kept in the trail
  std::vector<double> pose_cov, twist_cov;
  ok = readDiagonal(pnh, "pose_covariance_diagonal", pose_cov) && ok;
  ok = readDiagonal(pnh, "twist_covariance_diagonal", twist_cov) && ok;
  ParameterCheck frames(keyPrefix(pnh));
  frames.require("odom_frame_id", "'" + odom_frame + "'", !odom_frame.empty(), "a frame id");
  frames.require("base_frame_id", "'" + base_frame + "'", !base_frame.empty(), "a frame id");
  if (frames.ok()) {
    frames.require("base_frame_id", "'" + base_frame + "'", odom_frame != base_frame,
                   "other than " + frames.key("odom_frame_id"));
  }
  ok = reportInvalid(frames.errors()) && ok;
  if (ok) {  // from robot_model/ and encoder/: when they were reported it stays 0, unchecked
    const TicksPerRadian tpr(robot, counts_per_rev);
    params.encoder_resolution = 0.5 * (1.0 / tpr.right + 1.0 / tpr.left);
  }
  // The geometry comes from drive/ (checked above); velocity_window and slip_variance_rate
  // are checked here, once.
  ok = reportInvalid(params.validate(keyPrefix(pnh))) && ok;
  if (!ok) return 1;
  ROS_INFO(
      "odometry: twist over a %.3f s window of each wheel's samples on its controller's "
      "counter clock, i.e. delayed by about %.3f s",
      params.velocity_window, params.velocity_window / 2);

  Odometry odometry(params);
  WheelAngleFeed feed;
  // The twist: V = ᵛT_W·W with each wheel's W timed by its controller's counter clock
  // (WheelSpeedEstimator, as the control loop measures it), not by the frames' receive stamps:
  // a window's Δφ/Δt_receive reads high under irregular delivery (E[1/Δt] > 1/E[Δt], and a
  // burst's equal stamps make it a ratio of noise). Over the same window; the pose is
  // unaffected (it integrates angles, not times).
  WheelSpeedEstimatorParameters speed_params;
  speed_params.window = params.velocity_window;
  speed_params.gap = readParam(nh, "can/feedback_timeout", MotorDriverConfig().feedback_timeout);
  std::array<WheelSpeedEstimator, 2> wheel_speed{WheelSpeedEstimator(speed_params),
                                                 WheelSpeedEstimator(speed_params)};
  std::array<int64_t, 2> last_sample_ns{{-1, -1}};  // a message repeats the other wheel's sample
  bool reset_requested = false;
  ros::Time last_tf_stamp;

  ros::Publisher odom_pub = nh.advertise<nav_msgs::Odometry>("odom", 50);
  ros::Publisher joints_pub = nh.advertise<sensor_msgs::JointState>("joint_states", 50);
  ros::Publisher path_pub;
  nav_msgs::Path path;
  path.header.frame_id = odom_frame;
  if (path_period > 0) path_pub = nh.advertise<nav_msgs::Path>("odom_path", 1, true);
  tf2_ros::TransformBroadcaster tf_broadcaster;
  ros::ServiceServer reset_srv =
      nh.advertiseService<std_srvs::Empty::Request, std_srvs::Empty::Response>(
          "reset_odometry", [&](std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
            reset_requested = true;
            return true;
          });

  ros::Subscriber sub = nh.subscribe<WheelStates>(
      "wheel_states", 100,
      [&](const WheelStates::ConstPtr& m) {
        const int64_t stamp_real_ns = static_cast<int64_t>(m->header.stamp.toNSec());
        const Eigen::Vector2d phi(m->right.position, m->left.position);
        const OdometryStatus st =
            feed.add(odometry, phi, stamp_real_ns, m->right.baseline || m->left.baseline,
                     m->right.online && m->left.online);
        if (st == OdometryStatus::kNonFiniteInput) {
          ROS_WARN_THROTTLE(1.0, "odometry: non-finite wheel positions skipped");
          return;
        }
        if (reset_requested) {
          odometry.resetPose(0.0, 0.0, 0.0);
          reset_requested = false;
          ROS_INFO("odometry: pose reset");
        }
        nav_msgs::Odometry odom =
            toOdometryMsg(odometry, m->header.stamp, odom_frame, base_frame, pose_cov, twist_cov);
        const WheelState* wheels[2] = {&m->right, &m->left};
        for (int i = 0; i < 2; ++i) {
          const int64_t t = static_cast<int64_t>(wheels[i]->stamp.toNSec());
          if (t == last_sample_ns[i]) continue;
          last_sample_ns[i] = t;
          wheel_speed[i].add(wheels[i]->position, wheels[i]->counter, t, wheels[i]->baseline);
        }
        if (st == OdometryStatus::kUpdated && wheel_speed[0].valid() && wheel_speed[1].valid()) {
          const Eigen::Vector2d V = bodyFromWheel(
              drive.geometry, Eigen::Vector2d(wheel_speed[0].speed(), wheel_speed[1].speed()));
          odom.twist.twist.linear.x = V(0);
          odom.twist.twist.angular.z = V(1);
        }
        if (st == OdometryStatus::kHeld) {
          // A wheel is missing: the pose is held, the twist is not known. The pose is the one
          // at the last integrated sample, so it keeps that sample's stamp: a held pose with a
          // new stamp would claim the robot stood still (tf gets nothing new meanwhile).
          odom.header.stamp.fromNSec(static_cast<uint64_t>(std::max<int64_t>(odometry.stamp(), 0)));
          for (int i : {0, 5}) odom.twist.covariance[7 * i] = 1e6;
          ROS_WARN_THROTTLE(1.0, "odometry: a wheel is missing (right %s, left %s): pose held",
                            m->right.online ? "online" : "OFFLINE",
                            m->left.online ? "online" : "OFFLINE");
        }
        odom_pub.publish(odom);
        if (path_period > 0 &&
            (path.poses.empty() ||
             (m->header.stamp - path.poses.back().header.stamp).toSec() >= path_period)) {
          geometry_msgs::PoseStamped p;
          p.header = odom.header;
          p.pose = odom.pose.pose;
          path.poses.push_back(p);
          if (static_cast<int>(path.poses.size()) > path_length)
            path.poses.erase(path.poses.begin());
          path.header.stamp = odom.header.stamp;
          path_pub.publish(path);
        }
        if (enable_tf && odom.header.stamp != last_tf_stamp) {
          last_tf_stamp = odom.header.stamp;
          geometry_msgs::TransformStamped t;
          t.header = odom.header;
          t.child_frame_id = base_frame;
          t.transform.translation.x = odometry.x();
          t.transform.translation.y = odometry.y();
          t.transform.rotation = odom.pose.pose.orientation;
          tf_broadcaster.sendTransform(t);
        }
        joints_pub.publish(toJointStateMsg(*m, drive));
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());

  ros::spin();
  return 0;
}
