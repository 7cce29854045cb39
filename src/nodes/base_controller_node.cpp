// base_controller: cmd_vel → limited V_ref → W_ref = ᵂT_V·V_ref and voltages
// E = E_ff + PI(W_ref − W_meas) → command frames, in ONE thread that owns the CAN socket
// (MotorDriver): poll on the socket with the control period as deadline; every period it
// takes the latest feedback, steps the limiter and the controller and sends the frames.
// ROS carries only what enters and leaves the loop: cmd_vel in (its callbacks run in this
// thread between periods); wheel_states (for the odometry node), controller_state (setpoints
// and the voltages sent),
// cmd_vel_out and diagnostics out. cmd_vel age is measured on the monotonic clock at receipt.
#include <diagnostic_updater/diagnostic_updater.h>
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/ControllerState.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <poll.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <cmath>
#include <ctime>

#include "diff_drive_can/drive_geometry_config.h"
#include "diff_drive_can/motor_driver.h"
#include "diff_drive_can/node_config.h"
#include "diff_drive_can/odometry.h"
#include "diff_drive_can/parameter_check.h"
#include "diff_drive_can/speed_limiter.h"
#include "diff_drive_can/wheel_speed_controller.h"
#include "diff_drive_can/wheel_state_conversion.h"

using namespace diff_drive_can;

namespace {

bool readAxisLimits(const ros::NodeHandle& pnh, const std::string& axis,
                    SpeedLimiterParameters& p) {
  const ros::NodeHandle n(pnh, axis);
  // min_* default to −max_* as read; a max that is itself invalid (and reported) leaves the
  // struct's default, so that one bad setting gives one message.
  const auto negated = [](double max, bool ok, double fallback) { return ok ? -max : fallback; };
  p.has_velocity_limits = readParam(n, "has_velocity_limits", p.has_velocity_limits);
  p.max_velocity = readParam(n, "max_velocity", p.max_velocity);
  p.min_velocity =
      readParam(n, "min_velocity", negated(p.max_velocity, p.max_velocity >= 0.0, p.min_velocity));
  p.has_acceleration_limits = readParam(n, "has_acceleration_limits", p.has_acceleration_limits);
  p.max_acceleration = readParam(n, "max_acceleration", p.max_acceleration);
  p.min_acceleration =
      readParam(n, "min_acceleration",
                negated(p.max_acceleration, p.max_acceleration > 0.0, p.min_acceleration));
  p.has_jerk_limits = readParam(n, "has_jerk_limits", p.has_jerk_limits);
  p.max_jerk = readParam(n, "max_jerk", p.max_jerk);
  p.min_jerk = readParam(n, "min_jerk", negated(p.max_jerk, p.max_jerk > 0.0, p.min_jerk));
  return true;
}

/// What the loop knows about the latest cmd_vel.
struct CommandInput {
  Eigen::Vector2d V_target = Eigen::Vector2d::Zero();
  int64_t received_ns = 0;  ///< monotonic; 0: never
  uint64_t rejected = 0;    ///< NaN/Inf commands
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "base_controller");
  ros::NodeHandle nh, pnh("~");

  // ---- configuration: read once, log every value, refuse bad values before the loop ----
  RobotParameters robot;
  MotorDriverConfig link;
  DriveGeometry drive;
  double counts_per_rev = 0;
  bool ok = loadRobotModel(nh, robot);
  ok = loadCanLink(nh, link, counts_per_rev) && ok;
  ok = loadDriveGeometry(nh, drive) && ok;
  double control_rate = 0, cmd_vel_timeout = 0, window = 0, standstill_speed = 0;
  ok = readPositive(pnh, "control_rate", 100.0, control_rate) && ok;
  ok = readPositive(pnh, "cmd_vel_timeout", 0.5, cmd_vel_timeout, true) && ok;
  ok = readPositive(pnh, "measured_velocity_window", 0.02, window) && ok;
  ok = readPositive(pnh, "standstill_speed", 0.05, standstill_speed) && ok;
  const bool publish_cmd = readParam(pnh, "publish_cmd", false);
  TwistLimiterParameters limits;
  readAxisLimits(pnh, "linear/x", limits.linear);
  readAxisLimits(pnh, "angular/z", limits.angular);
  limits.preserve_turning_radius = readParam(pnh, "preserve_turning_radius", false);
  WheelSpeedControllerParameters pi;
  pi.kp = readParam(pnh, "wheel_speed_controller/kp", pi.kp);
  pi.ki = readParam(pnh, "wheel_speed_controller/ki", pi.ki);
  pi.open_loop = readParam(pnh, "wheel_speed_controller/open_loop", pi.open_loop);
  ok = reportInvalid(limits.validate(keyPrefix(pnh))) && ok;
  ok = reportInvalid(pi.validate(keyPrefix(pnh, "wheel_speed_controller"))) && ok;
  ParameterCheck supply(keyPrefix(nh, "robot_model"));
  if (std::isfinite(robot.supply_voltage)) {  // otherwise loadRobotModel reported it
    supply.atMost("supply_voltage", robot.supply_voltage, protocol::kMaxCommandVoltage,
                  "the CAN protocol's largest command voltage");
  }
  ok = reportInvalid(supply.errors()) && ok;
  if (!ok) return 1;
  if (cmd_vel_timeout == 0.0) ROS_WARN("base_controller: cmd_vel_timeout = 0: timeout disabled");
  // The controller's model uses the drive geometry (URDF, calibrated); the rest of the
  // robot model (mass, motors) comes from robot_model.
  RobotParameters control_model = robot;
  control_model.geometry = drive.geometry;

  OdometryParameters measured_params;
  measured_params.geometry = drive.geometry;
  measured_params.velocity_window = window;
  Odometry measured(measured_params);  // W_meas over `window`, from kernel-stamped samples
  TwistLimiter limiter(limits);
  WheelSpeedController controller(control_model, pi);
  MotorDriver driver(link);
  if (!driver.open()) {
    for (const auto& e : driver.configErrors()) ROS_FATAL("base_controller: %s", e.c_str());
    ROS_FATAL("base_controller: cannot open CAN interface '%s': %s", link.interface.c_str(),
              driver.status().can.message);
    return 1;
  }

  // ---- ROS in and out ----
  CommandInput cmd;
  ros::Subscriber cmd_sub = nh.subscribe<geometry_msgs::Twist>(
      "cmd_vel", 10, [&](const geometry_msgs::Twist::ConstPtr& m) {
        if (!std::isfinite(m->linear.x) || !std::isfinite(m->angular.z)) {
          ++cmd.rejected;
          ROS_WARN_THROTTLE(1.0, "base_controller: cmd_vel (%g, %g) is not finite: stopping",
                            m->linear.x, m->angular.z);
          cmd.V_target.setZero();
        } else {
          cmd.V_target = Eigen::Vector2d(m->linear.x, m->angular.z);
        }
        cmd.received_ns = monotonicNs();
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Publisher states_pub = nh.advertise<WheelStates>("wheel_states", 50);
  ros::Publisher state_pub = nh.advertise<ControllerState>("controller_state", 10);
  ros::Publisher cmd_out_pub;
  if (publish_cmd) cmd_out_pub = nh.advertise<geometry_msgs::TwistStamped>("cmd_vel_out", 10);

  // ---- loop state and diagnostics ----
  const TicksPerRadian tpr(robot, counts_per_rev);
  WheelStatesAssembler assembler;
  WheelStates states;
  WheelSpeedControllerOutput out;
  Eigen::Vector2d W_meas = Eigen::Vector2d::Zero();
  int64_t last_position[2] = {0, 0};
  bool was_online = false, timed_out = true;
  uint64_t overruns = 0, periods = 0, send_failures = 0;

  diagnostic_updater::Updater diagnostics(nh, pnh);
  diagnostics.setHardwareID("diff_drive_can " + link.interface);
  diagnostics.add("CAN link", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    const MotorDriverStatus st = driver.status();
    s.summary(st.can.sendable() ? diagnostic_msgs::DiagnosticStatus::OK
                                : diagnostic_msgs::DiagnosticStatus::ERROR,
              toString(st.can.state));
    s.add("message", st.can.message);
    s.add("tx frames", st.can.tx_frames);
    s.add("tx queue full (dropped)", st.can.tx_queue_full);
    s.add("error frames", st.can.error_frames);
    s.add("bus-off count", st.can.bus_off_count);
    s.add("unknown frames", st.unknown_frames);
    s.add("send failures", send_failures);
  });
  diagnostics.add("Motor controllers", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    const int64_t now = realtimeNs();
    const WheelChannelState r = driver.right(), l = driver.left();
    const bool online = r.online(now) && l.online(now);
    s.summary(online ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR,
              online ? "both online" : "controller offline");
    for (const WheelChannelState* w : {&r, &l}) {
      const std::string p = w == &r ? "right " : "left ";
      s.add(p + "online", w->online(now));
      s.add(p + "heartbeat age [s]", w->has_heartbeat ? 1e-9 * (now - w->heartbeat_stamp_ns) : -1.0);
      s.add(p + "lost feedback frames", w->lost_feedback_frames);
      s.add(p + "status bits", static_cast<int>(w->status));
    }
  });
  diagnostics.add("Control loop", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    s.summary(diagnostic_msgs::DiagnosticStatus::OK, timed_out ? "cmd_vel timed out" : "running");
    s.add("periods", periods);
    s.add("overruns", overruns);
    s.add("rejected cmd_vel", cmd.rejected);
    s.add("saturated right", out.saturated[0]);
    s.add("saturated left", out.saturated[1]);
  });

  const double dt = 1.0 / control_rate;
  const int64_t period_ns = static_cast<int64_t>(1e9 * dt);
  const int64_t timeout_ns = static_cast<int64_t>(1e9 * cmd_vel_timeout);
  int64_t next_period = monotonicNs() + period_ns;
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  ROS_INFO("base_controller: running at %.1f Hz on %s", control_rate, link.interface.c_str());

  while (ros::ok()) {
    // Wait for a frame or the next period, whichever comes first.
    const int64_t wait_ns = next_period - monotonicNs();
    pollfd pfd{driver.fd(), POLLIN, 0};
    const int wait_ms = wait_ns > 0 ? static_cast<int>((wait_ns + 999999) / 1000000) : 0;
    if (pfd.fd >= 0) {
      poll(&pfd, 1, wait_ms);
    } else if (wait_ns > 0) {
      const timespec ts{wait_ns / 1000000000, wait_ns % 1000000000};
      nanosleep(&ts, nullptr);
    }
    const int64_t now_rt = realtimeNs();
    driver.processIncoming(now_rt);
    if (assembler.update(driver, tpr, now_rt, states)) {
      states_pub.publish(states);
      // Measured twist from the kernel-stamped encoder samples (baseline on restarts).
      const WheelChannelState r = driver.right(), l = driver.left();
      const int64_t stamp = std::max(r.stamp_ns, l.stamp_ns);
      if (r.baseline || l.baseline || !measured.hasBaseline()) {
        measured.setBaseline(stamp);
      } else {
        measured.update((r.position_ticks - last_position[0]) / tpr.right,
                        (l.position_ticks - last_position[1]) / tpr.left, stamp);
      }
      last_position[0] = r.position_ticks;
      last_position[1] = l.position_ticks;
      // The window mean lags the samples by twistDelay() (≈ window/2); on a ramp that lag
      // would read as a tracking error the integrator winds up on, and the robot would then
      // overshoot the acceleration limit. Predict the measurement to now with the limited
      // reference's acceleration (the acceleration the robot is following).
      const Eigen::Vector2d V_meas(measured.linear(), measured.angular());
      W_meas = wheelFromBody(drive.geometry, V_meas + limiter.acceleration() * measured.twistDelay());
    }

    const int64_t now = monotonicNs();
    if (now < next_period) continue;
    next_period += period_ns;
    if (next_period <= now) {  // a whole period late: do not burst, restart the schedule
      ++overruns;
      next_period = now + period_ns;
    }
    ++periods;
    queue->callAvailable(ros::WallDuration(0));  // cmd_vel callbacks, in this thread

    // ---- one control period ----
    if (!driver.status().can.sendable() && driver.checkLink() == LinkState::up) {
      ROS_WARN("base_controller: CAN link up again, reopening the socket (queued frames dropped)");
      driver.recover();
    }
    const bool online = driver.online(now_rt);
    if (online != was_online) {
      if (online) {
        ROS_INFO("base_controller: both motor controllers online");
      } else {
        ROS_ERROR("base_controller: motor controller offline (right %s, left %s): commands "
                  "disabled, the controllers' watchdog brakes",
                  driver.right().online(now_rt) ? "online" : "OFFLINE",
                  driver.left().online(now_rt) ? "online" : "OFFLINE");
      }
      was_online = online;
    }
    const bool fresh = cmd.received_ns != 0 && (timeout_ns == 0 || now - cmd.received_ns <= timeout_ns);
    if (!fresh && !timed_out && cmd.received_ns != 0) {
      ROS_WARN("base_controller: no cmd_vel for %.3f s: stopping", cmd_vel_timeout);
    }
    timed_out = !fresh;
    const Eigen::Vector2d V_target = fresh ? cmd.V_target : Eigen::Vector2d::Zero();

    Eigen::Vector2d E = Eigen::Vector2d::Zero();
    bool enable = false;
    if (!online) {
      // No feedback to close the loop on: send disabled commands (0 V; the controllers'
      // watchdog brakes on silence) and restart from rest when it returns.
      limiter.reset(Eigen::Vector2d::Zero());
      controller.reset();
      out = WheelSpeedControllerOutput();
    } else {
      const Eigen::Vector2d V_ref = limiter.limit(V_target, dt);
      const bool standstill = V_target.isZero() && V_ref.isZero() &&
                              W_meas.cwiseAbs().maxCoeff() < standstill_speed;
      if (standstill) {
        // Commanded to rest and at rest (timed out or a zero command): every setpoint and
        // integrator at zero and 0 V, so a residual integrator cannot make the robot creep
        // below the encoders' speed resolution.
        controller.reset();
        out = WheelSpeedControllerOutput();
      } else {
        out = controller.update(V_ref, limiter.acceleration(), W_meas, dt);
        E = out.E;
      }
      enable = true;
      if (publish_cmd) {
        geometry_msgs::TwistStamped c;
        c.header.stamp = ros::Time::now();
        c.twist.linear.x = V_ref(0);
        c.twist.angular.z = V_ref(1);
        cmd_out_pub.publish(c);
      }
    }
    const CommandSendResult sent = driver.sendVoltages(E(0), E(1), enable, now_rt);
    if (!sent.ok()) {
      ++send_failures;
      ROS_WARN_THROTTLE(1.0, "base_controller: command frames not sent (%s / %s): %s",
                        toString(sent.right), toString(sent.left), driver.status().can.message);
    }
    ControllerState cs;
    cs.header.stamp.fromNSec(static_cast<uint64_t>(now_rt));
    cs.linear_ref = limiter.velocity()(0);
    cs.angular_ref = limiter.velocity()(1);
    cs.right_speed_ref = out.W_ref(0);
    cs.left_speed_ref = out.W_ref(1);
    cs.right_speed = W_meas(0);
    cs.left_speed = W_meas(1);
    cs.right_feedforward = out.E_ff(0);
    cs.left_feedforward = out.E_ff(1);
    cs.right_voltage = E(0);
    cs.left_voltage = E(1);
    cs.enable = enable;
    cs.right_saturated = out.saturated[0];
    cs.left_saturated = out.saturated[1];
    cs.cmd_vel_timed_out = timed_out;
    state_pub.publish(cs);
    diagnostics.update();
  }
  driver.sendVoltages(0.0, 0.0, false, realtimeNs());
  return 0;
}
