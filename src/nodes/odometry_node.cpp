// odometry: wheel_states → Odometry (exact arc of q' = ᑫT_V·V over each encoder sample; the
// twist V = ᵛT_W·W from each wheel's WheelSpeedEstimator, on its controller's counter clock) →
// nav_msgs/Odometry on `odom`, tf odom→base_footprint (the URDF's root; switchable) and
// sensor_msgs/JointState of the two wheel joints (and a trail of poses on `odom_path` for rviz).
// Wiring only: the settings are read once (node_config.h), the samples go through
// WheelAngleFeed and WheelFeedbackInput, and what is published (stamp, twist, covariances)
// is odometry_report.h's. Everything is stamped with the encoder sample's kernel receive time,
// never this node's clock; a tf is never sent twice with one stamp. The first sample, and a
// sample flagged `baseline` (a controller restarted or its heartbeats lapsed), only set the
// baseline (WheelAngleFeed). `reset_odometry` (std_srvs/Empty) sets the pose to zero at the
// next sample, inside the callback thread that integrates (single-threaded spinner).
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

#include "diff_drive_can/core/odometry/odometry.h"
#include "diff_drive_can/core/odometry/odometry_report.h"
#include "diff_drive_can/core/odometry/wheel_angle_feed.h"
#include "diff_drive_can/ros/node_config.h"
#include "diff_drive_can/ros/wheel_feedback_input.h"

using namespace diff_drive_can;

namespace {

/// nav_msgs/Odometry of the current pose and the report's stamp, twist and covariances
/// (odometry_report.h).
nav_msgs::Odometry toOdometryMsg(const Odometry& odometry, const OdometryReport& report,
                                 const OdometrySettings& cfg) {
  const double th = odometry.heading();
  nav_msgs::Odometry odom;
  odom.header.stamp.fromNSec(static_cast<uint64_t>(report.stamp_ns));
  odom.header.frame_id = cfg.odom_frame;
  odom.child_frame_id = cfg.base_frame;
  odom.pose.pose.position.x = odometry.x();
  odom.pose.pose.position.y = odometry.y();
  odom.pose.pose.orientation.z = std::sin(th / 2);
  odom.pose.pose.orientation.w = std::cos(th / 2);
  odom.twist.twist.linear.x = report.V(0);
  odom.twist.twist.angular.z = report.V(1);
  const std::array<double, 36> P = reportedPoseCovariance(odometry.poseCovariance(), cfg.pose_cov);
  const std::array<double, 36> Q =
      reportedTwistCovariance(odometry.twistCovariance(), report.twist_known, cfg.twist_cov);
  std::copy(P.begin(), P.end(), odom.pose.covariance.begin());
  std::copy(Q.begin(), Q.end(), odom.twist.covariance.begin());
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

/// The node's state and its outputs; onWheelStates() runs in the spinner's one thread, as does
/// the reset service.
class OdometryNode {
 public:
  OdometryNode(ros::NodeHandle& nh, const OdometrySettings& cfg)
      : cfg_(cfg), odometry_(cfg.odometry), feedback_(cfg.speed) {
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 50);
    joints_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 50);
    path_.header.frame_id = cfg_.odom_frame;
    if (cfg_.path_period > 0) path_pub_ = nh.advertise<nav_msgs::Path>("odom_path", 1, true);
    reset_srv_ = nh.advertiseService("reset_odometry", &OdometryNode::onReset, this);
    sub_ = nh.subscribe<WheelStates>("wheel_states", 100, &OdometryNode::onWheelStates, this,
                                     ros::TransportHints().tcpNoDelay());
  }

 private:
  bool onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    reset_requested_ = true;
    return true;
  }

  void onWheelStates(const WheelStates::ConstPtr& m) {
    const int64_t stamp_real_ns = static_cast<int64_t>(m->header.stamp.toNSec());
    const Eigen::Vector2d phi(m->right.position, m->left.position);
    const OdometryStatus st =
        feed_.add(odometry_, phi, stamp_real_ns, m->right.baseline || m->left.baseline,
                  m->right.online && m->left.online);
    if (st == OdometryStatus::non_finite_input) {
      ROS_WARN_THROTTLE(1.0, "odometry: non-finite wheel positions skipped");
      return;
    }
    if (reset_requested_) {
      odometry_.resetPose(0.0, 0.0, 0.0);
      reset_requested_ = false;
      ROS_INFO("odometry: pose reset");
    }
    feedback_.add(*m);
    const std::array<bool, 2> valid = feedback_.measured().valid();
    const OdometryReport report = odometryReport(
        odometry_, st, stamp_real_ns, feedback_.measured().speeds(), valid[0] && valid[1]);
    if (st == OdometryStatus::held) {
      ROS_WARN_THROTTLE(1.0, "odometry: a wheel is missing (right %s, left %s): pose held",
                        m->right.online ? "online" : "OFFLINE",
                        m->left.online ? "online" : "OFFLINE");
    }
    const nav_msgs::Odometry odom = toOdometryMsg(odometry_, report, cfg_);
    odom_pub_.publish(odom);
    publishPath(odom, m->header.stamp);
    if (cfg_.enable_tf && odom.header.stamp != last_tf_stamp_) {
      last_tf_stamp_ = odom.header.stamp;
      geometry_msgs::TransformStamped t;
      t.header = odom.header;
      t.child_frame_id = cfg_.base_frame;
      t.transform.translation.x = odometry_.x();
      t.transform.translation.y = odometry_.y();
      t.transform.rotation = odom.pose.pose.orientation;
      tf_broadcaster_.sendTransform(t);
    }
    joints_pub_.publish(toJointStateMsg(*m, cfg_.drive));
  }

  /// The `odom_path` trail: a pose every path_period of sample time, at most path_length.
  void publishPath(const nav_msgs::Odometry& odom, const ros::Time& sample_stamp) {
    if (cfg_.path_period <= 0) return;
    if (!path_.poses.empty() &&
        (sample_stamp - path_.poses.back().header.stamp).toSec() < cfg_.path_period) {
      return;
    }
    geometry_msgs::PoseStamped p;
    p.header = odom.header;
    p.pose = odom.pose.pose;
    path_.poses.push_back(p);
    if (static_cast<int>(path_.poses.size()) > cfg_.path_length) {
      path_.poses.erase(path_.poses.begin());
    }
    path_.header.stamp = odom.header.stamp;
    path_pub_.publish(path_);
  }

  const OdometrySettings cfg_;
  Odometry odometry_;
  WheelAngleFeed feed_;
  WheelFeedbackInput feedback_;  ///< the twist's W, timed by each controller's counter clock
  bool reset_requested_ = false;
  ros::Time last_tf_stamp_;
  nav_msgs::Path path_;
  ros::Publisher odom_pub_, joints_pub_, path_pub_;
  ros::ServiceServer reset_srv_;
  ros::Subscriber sub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "odometry");
  ros::NodeHandle nh, pnh("~");
  OdometrySettings cfg;
  if (!loadOdometrySettings(nh, pnh, cfg)) return 1;
  OdometryNode node(nh, cfg);
  ros::spin();
  return 0;
}
