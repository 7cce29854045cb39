// identify_online: the online estimate of the seed's τ_V = Φ_V·P (online_identification.h) on
// the live wheel_states and the voltages sent (controller_state from base_controller, or
// wheel_voltages from excite), to notice the robot drifting away from the model the controller
// uses (a payload, a soft tyre, a worn gearbox). The node wires; OnlineIdentification decides.
// Publishes ~parameters (Float64MultiArray, P = [M11 M12 M22 B11 B12 B22]) and ~covariance
// (36, row-major) at ~publish_rate, and the diagnostics status "Identified dynamics": OK while
// warming up or matching, OK "record too poor to judge" naming the parameters whose bias from
// the encoder stamps' jitter alone exceeds half of ~drift_fraction (the timing gate,
// online_identification.h), WARN naming the judged parameters that drifted beyond
// ~drift_fraction of the loaded model's scale (robot_model, or its identified: block).
#include <diagnostic_updater/diagnostic_updater.h>
#include <diff_drive_can/ControllerState.h>
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <cstdio>
#include <string>

#include "diff_drive_can/core/identification/online_identification.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

namespace {

/// "record too poor to judge M11 M12 M22: encoder stamps jitter σ = 2.1 ms, which alone biases
/// them by up to 48 %".
std::string tooPoorToJudge(const DriftVerdict& d) {
  char numbers[128];
  std::snprintf(numbers, sizeof numbers,
                ": encoder stamps jitter σ = %.2g ms, which alone biases them by up to %.0f %%",
                1e3 * d.stamp_sigma, 100 * d.largestUnjudgeableBias());
  return "record too poor to judge " + d.unjudgeableNames() + numbers;
}

/// The diagnostics of one verdict: the model's and the estimate's P, the timing gate's numbers
/// (σ_t, each P_j's predicted bias, the parameters not judged), the update count, and OK
/// (warming up, matches, record too poor to judge) or WARN (drifted, naming the parameters).
void reportVerdict(const OnlineIdentification& online,
                   diagnostic_updater::DiagnosticStatusWrapper& s) {
  const Vector6d P = online.parameters();
  const DriftVerdict d = online.drift();
  for (int j = 0; j < 6; ++j) {
    s.add(std::string(parameterName(j)) + " (model)", online.modelParameters()(j));
    s.add(std::string(parameterName(j)) + " (estimate)", P(j));
  }
  s.add("stamp jitter sigma [ms]", 1e3 * d.stamp_sigma);
  for (int j = 0; j < 6; ++j) {
    s.add(std::string(parameterName(j)) + " predicted bias [%]", 100 * d.predicted_bias(j));
  }
  s.add("not judged", d.unjudgeableNames());
  s.add("drifted", d.status == DriftStatus::drifted ? d.driftedNames() : std::string());
  s.add("updates", d.updates);
  if (d.status == DriftStatus::drifted) {
    std::string message = "robot differs from the model: " + d.driftedNames() +
                          " (re-identify: doc/identification.md)";
    if (!d.unjudgeableNames().empty()) message += "; " + tooPoorToJudge(d);
    s.summary(diagnostic_msgs::DiagnosticStatus::WARN, message);
  } else if (d.status == DriftStatus::too_poor_to_judge) {
    s.summary(diagnostic_msgs::DiagnosticStatus::OK, tooPoorToJudge(d));
  } else {
    s.summary(diagnostic_msgs::DiagnosticStatus::OK, toString(d.status));
  }
}

std_msgs::Float64MultiArray toMsg(const double* data, int n) {
  std_msgs::Float64MultiArray m;
  m.data.assign(data, data + n);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "identify_online");
  ros::NodeHandle nh, pnh("~");
  RobotParameters robot;
  bool ok = loadRobotModel(nh, robot);
  bool identified = false;
  Eigen::Matrix2d M_model = M_V(robot), B_model = B_V(robot);
  ok = loadIdentifiedDynamics(nh, identified, M_model, B_model) && ok;
  OnlineIdentificationParameters op;
  op.rls.forgetting_factor = readParam(pnh, "forgetting_factor", op.rls.forgetting_factor);
  op.drift_fraction = readParam(pnh, "drift_fraction", op.drift_fraction);
  op.min_updates = readParam<int>(pnh, "min_updates", static_cast<int>(op.min_updates));
  double publish_rate = 0;
  ok = readPositive(pnh, "publish_rate", 2.0, publish_rate) && ok;
  ok = reportInvalid(op.validate(keyPrefix(pnh))) && ok;
  if (!ok) return 1;

  OnlineIdentification online(robot, M_model, B_model, op);
  const ros::Time t0 = ros::Time::now();
  auto seconds = [&](const ros::Time& t) { return (t - t0).toSec(); };
  ros::Subscriber cs_sub = nh.subscribe<ControllerState>(
      "controller_state", 50, [&](const ControllerState::ConstPtr& m) {
        online.addVoltage(seconds(m->header.stamp),
                          m->enable ? Eigen::Vector2d(m->right_voltage, m->left_voltage)
                                    : Eigen::Vector2d::Zero());
      });
  ros::Subscriber wv_sub =
      nh.subscribe<WheelVoltages>("wheel_voltages", 50, [&](const WheelVoltages::ConstPtr& m) {
        online.addVoltage(seconds(m->header.stamp),
                          m->enable ? Eigen::Vector2d(m->right, m->left) : Eigen::Vector2d::Zero());
      });
  ros::Subscriber ws_sub =
      nh.subscribe<WheelStates>("wheel_states", 100, [&](const WheelStates::ConstPtr& m) {
        if (!m->right.online || !m->left.online) return;
        // Two kernel stamps of one sampling: the mean (identification.md, "Checking the record").
        online.addEncoder(seconds(m->left.stamp) + 0.5 * (m->right.stamp - m->left.stamp).toSec(),
                          Eigen::Vector2d(m->right.position, m->left.position));
      });

  ros::Publisher p_pub = pnh.advertise<std_msgs::Float64MultiArray>("parameters", 10);
  ros::Publisher c_pub = pnh.advertise<std_msgs::Float64MultiArray>("covariance", 10);
  diagnostic_updater::Updater diagnostics(nh, pnh);
  diagnostics.setHardwareID("diff_drive_can identify_online");
  diagnostics.add("Identified dynamics", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    reportVerdict(online, s);
  });
  ros::Timer timer = nh.createTimer(ros::Duration(1.0 / publish_rate), [&](const ros::TimerEvent&) {
    const Vector6d P = online.parameters();
    const Matrix6d C = online.covariance();  // symmetric: column-major is row-major
    p_pub.publish(toMsg(P.data(), 6));
    c_pub.publish(toMsg(C.data(), 36));
    diagnostics.update();
  });
  ROS_INFO(
      "identify_online: RLS (lambda = %g) from %s M_V, B_V; WARN beyond %.0f %% of scale "
      "after %lld updates (parameters the stamps' jitter biases by more than half that: not "
      "judged)",
      op.rls.forgetting_factor, identified ? "identified" : "robot_model", 100 * op.drift_fraction,
      static_cast<long long>(op.min_updates));
  ros::spin();
  return 0;
}
