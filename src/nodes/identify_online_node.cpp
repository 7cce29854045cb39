// identify_online: recursive least squares (recursive_least_squares.h) of the seed's
// τ_V = Φ_V·P on the live wheel_states and the voltages sent (controller_state from
// base_controller, or wheel_voltages from excite), to notice the robot drifting away from the
// model the controller uses (a payload, a soft tyre, a worn gearbox).
// Data flow: the last ~0.3 s of encoder samples and voltages → regressionSamples()
// (identification.h: Savitzky–Golay V, V' and the filtered τ_V; the newest usable row is one
// half window, 50 ms, old) → one RLS update per new row → ~parameters (Float64MultiArray,
// P = [M11 M12 M22 B11 B12 B22]) and ~covariance (36, row-major) at ~publish_rate, and a
// diagnostics status that is WARN while some |P_j − P_model,j| > ~drift_fraction·s_j
// (s = parameterScale of the loaded model: robot_model, or its identified: block).
#include <diagnostic_updater/diagnostic_updater.h>
#include <diff_drive_can/ControllerState.h>
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <deque>
#include <sstream>

#include "diff_drive_can/identification.h"
#include "diff_drive_can/node_config.h"
#include "diff_drive_can/recursive_least_squares.h"

using namespace diff_drive_can;

namespace {
constexpr double kBufferTime = 0.3;  ///< [s] history kept: > 2 half windows plus a batch
constexpr int kBatch = 10;           ///< wheel states per regression batch (50 ms at 200 Hz)
const char* kNames[6] = {"M11", "M12", "M22", "B11", "B12", "B22"};
}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "identify_online");
  ros::NodeHandle nh, pnh("~");
  RobotParameters robot;
  bool ok = loadRobotModel(nh, robot);
  bool identified = false;
  Eigen::Matrix2d M_model = M_V(robot), B_model = B_V(robot);
  ok = loadIdentifiedDynamics(nh, identified, M_model, B_model) && ok;
  RecursiveLeastSquaresParameters rp;
  rp.forgetting_factor = readParam(pnh, "forgetting_factor", rp.forgetting_factor);
  double drift_fraction = 0, publish_rate = 0, min_updates = 0;
  ok = readPositive(pnh, "drift_fraction", 0.1, drift_fraction) && ok;
  ok = readPositive(pnh, "publish_rate", 2.0, publish_rate) && ok;
  ok = readPositive(pnh, "min_updates", 4000.0, min_updates) && ok;
  for (const std::string& e : rp.validate()) {
    ROS_FATAL_STREAM("invalid parameter " << pnh.resolveName("") << "/" << e);
    ok = false;
  }
  if (!ok) return 1;

  const Vector6d P_model = parameterVector(M_model, B_model);
  const Vector6d scale = parameterScale(M_model, B_model);
  // Row weights from the efforts at the base's usual speeds: B_V·[0.5 m/s, 1.5 rad/s].
  const Eigen::Vector2d tau_ref(B_model(0, 0) * 0.5, B_model(1, 1) * 1.5);
  RecursiveLeastSquares rls(P_model, scale, tau_ref, rp);
  const IdentificationParameters ip;

  std::deque<EncoderSample> encoders;
  std::deque<VoltageSample> voltages;
  double last_row_t = -1.0;
  int pending = 0;
  const ros::Time t0 = ros::Time::now();
  auto seconds = [&](const ros::Time& t) { return (t - t0).toSec(); };

  auto addVoltage = [&](const ros::Time& stamp, const Eigen::Vector2d& E) {
    voltages.push_back({seconds(stamp), E});
  };
  ros::Subscriber cs_sub = nh.subscribe<ControllerState>(
      "controller_state", 50, [&](const ControllerState::ConstPtr& m) {
        addVoltage(m->header.stamp, m->enable ? Eigen::Vector2d(m->right_voltage, m->left_voltage)
                                              : Eigen::Vector2d::Zero());
      });
  ros::Subscriber wv_sub =
      nh.subscribe<WheelVoltages>("wheel_voltages", 50, [&](const WheelVoltages::ConstPtr& m) {
        addVoltage(m->header.stamp,
                   m->enable ? Eigen::Vector2d(m->right, m->left) : Eigen::Vector2d::Zero());
      });
  ros::Subscriber ws_sub =
      nh.subscribe<WheelStates>("wheel_states", 100, [&](const WheelStates::ConstPtr& m) {
        if (!m->right.online || !m->left.online) return;
        const double t = seconds(m->left.stamp) + 0.5 * (m->right.stamp - m->left.stamp).toSec();
        if (!encoders.empty() && t <= encoders.back().t) return;
        encoders.push_back({t, Eigen::Vector2d(m->right.position, m->left.position)});
        while (!encoders.empty() && encoders.front().t < t - kBufferTime) encoders.pop_front();
        // Keep the voltage in force at the oldest sample.
        while (voltages.size() > 1 && voltages[1].t <= encoders.front().t) voltages.pop_front();
        if (++pending < kBatch) return;
        pending = 0;
        const std::vector<EncoderSample> e(encoders.begin(), encoders.end());
        const std::vector<VoltageSample> v(voltages.begin(), voltages.end());
        for (const RegressionSample& s : regressionSamples(e, v, robot, ip)) {
          if (s.t <= last_row_t) continue;
          last_row_t = s.t;
          rls.update(s.V, s.V_dot, s.tau_V);
        }
      });

  ros::Publisher p_pub = pnh.advertise<std_msgs::Float64MultiArray>("parameters", 10);
  ros::Publisher c_pub = pnh.advertise<std_msgs::Float64MultiArray>("covariance", 10);
  diagnostic_updater::Updater diagnostics(nh, pnh);
  diagnostics.setHardwareID("diff_drive_can identify_online");
  diagnostics.add("Identified dynamics", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    const Vector6d P = rls.parameters();
    std::ostringstream drifted;
    for (int j = 0; j < 6; ++j) {
      s.add(std::string(kNames[j]) + " (model)", P_model(j));
      s.add(std::string(kNames[j]) + " (estimate)", P(j));
      if (std::abs(P(j) - P_model(j)) > drift_fraction * scale(j)) drifted << " " << kNames[j];
    }
    s.add("updates", rls.updates());
    if (rls.updates() < min_updates) {
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, "warming up");
    } else if (!drifted.str().empty()) {
      s.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                "robot differs from the model:" + drifted.str() +
                    " (re-identify: doc/identification.md)");
    } else {
      s.summary(diagnostic_msgs::DiagnosticStatus::OK, "matches the model");
    }
  });
  ros::Timer timer = nh.createTimer(ros::Duration(1.0 / publish_rate), [&](const ros::TimerEvent&) {
    std_msgs::Float64MultiArray p, c;
    const Vector6d P = rls.parameters();
    p.data.assign(P.data(), P.data() + 6);
    const Matrix6d C = rls.covariance();
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) c.data.push_back(C(i, j));
    p_pub.publish(p);
    c_pub.publish(c);
    diagnostics.update();
  });
  ROS_INFO("identify_online: RLS (lambda = %g) from %s M_V, B_V; WARN beyond %.0f %% of scale",
           rp.forgetting_factor, identified ? "identified" : "robot_model", 100 * drift_fraction);
  ros::spin();
  return 0;
}
