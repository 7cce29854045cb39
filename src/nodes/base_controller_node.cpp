// base_controller: configuration, the socket loop and ROS I/O around BaseControlLoop (the
// policy: timeout, NaN, standstill, the reaction to a lost controller, the limiter and the PI;
// base_control_loop.h). ONE thread owns the CAN socket (MotorDriver): it polls the socket with
// the control period as deadline, feeds every new pair of encoder samples to the measurement
// (MeasuredWheelSpeeds) and wheel_states, and once per period runs the cmd_vel callbacks,
// steps the loop and sends the two command frames it returns. ROS carries only what enters
// and leaves the loop: cmd_vel in; wheel_states, controller_state, cmd_vel_out and diagnostics
// out. The live parameters (cfg/BaseController.cfg: limits, gains, timeouts) are served by
// dynamic_reconfigure in a thread and callback queue of their own: a set is validated there
// with the start-up's validate(), refused whole or published to a ParameterDoubleBuffer, and
// the socket thread takes it at the start of a period, never inside one. Clocks: the cmd_vel age
// and the schedule on the monotonic clock (*_mono_ns), the driver's stamps and ages on the realtime
// clock of the kernel receive stamps (*_real_ns).
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <diff_drive_can/BaseControllerConfig.h>
#include <diff_drive_can/ControllerState.h>
#include <diff_drive_can/WheelStates.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <poll.h>
#include <pthread.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sched.h>

#include <algorithm>
#include <boost/thread/recursive_mutex.hpp>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/measured_wheel_speeds.h"
#include "diff_drive_can/core/control/parameter_double_buffer.h"
#include "diff_drive_can/core/parameter_check.h"
#include "diff_drive_can/core/protocol/feedback_plausibility.h"
#include "diff_drive_can/ros/drive_geometry_config.h"
#include "diff_drive_can/ros/loop_reconfigure.h"
#include "diff_drive_can/ros/node_config.h"
#include "diff_drive_can/ros/wheel_state_conversion.h"

using namespace diff_drive_can;

namespace {

/// [ns] how often the loop asks the diagnostics updater whether its period (1 s) is due.
constexpr int64_t kDiagnosticsCheckNs = 100000000;

/// Reads one axis' limits (`axis`/has_velocity_limits, …) into p, logging each value; the
/// values are checked afterwards, by TwistLimiterParameters::validate().
void readAxisLimits(const ros::NodeHandle& pnh, const std::string& axis,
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
}

/// ~cmd_vel_timeout, ~standstill_speed, ~linear/x/*, ~angular/z/*, ~wheel_speed_controller/*,
/// each logged; false (one FATAL per key, named with the node's namespace) when invalid.
bool loadLoopParameters(const ros::NodeHandle& pnh, BaseControlLoopParameters& p) {
  p.cmd_vel_timeout = readParam(pnh, "cmd_vel_timeout", p.cmd_vel_timeout);
  p.standstill_speed = readParam(pnh, "standstill_speed", p.standstill_speed);
  p.stop_time = readParam(pnh, "stop_time", p.stop_time);
  readAxisLimits(pnh, "linear/x", p.limits.linear);
  readAxisLimits(pnh, "angular/z", p.limits.angular);
  p.limits.preserve_turning_radius = readParam(pnh, "preserve_turning_radius", false);
  p.controller.kp = readParam(pnh, "wheel_speed_controller/kp", p.controller.kp);
  p.controller.ki = readParam(pnh, "wheel_speed_controller/ki", p.controller.ki);
  p.controller.open_loop = readParam(pnh, "wheel_speed_controller/open_loop", false);
  ParameterCheck reaction(keyPrefix(pnh));
  const std::string loss = readParam<std::string>(pnh, "on_controller_loss", "brake");
  if (!parseLossReaction(loss, p.on_controller_loss)) {
    reaction.fail("on_controller_loss", "'" + loss + "'", "brake or coast");
  }
  if (!reportInvalid(reaction.errors()) | !reportInvalid(p.validate(keyPrefix(pnh)))) return false;
  if (p.cmd_vel_timeout == 0.0) ROS_WARN("base_controller: cmd_vel_timeout = 0: timeout disabled");
  return true;
}

/// Everything base_controller reads at start-up.
struct Config {
  RobotParameters robot;   ///< robot_model/*
  MotorDriverConfig link;  ///< can/*
  DriveGeometry drive;     ///< robot_description + drive/*
  BaseControlLoopParameters loop;
  double counts_per_rev = 0;  ///< encoder/counts_per_revolution
  double control_rate = 0;    ///< ~control_rate [Hz]
  /// ~measured_velocity_window [s], ~measured_velocity_min_samples; gap = can/feedback_timeout
  WheelSpeedEstimatorParameters measured;
  bool publish_cmd = false;   ///< ~publish_cmd
  int realtime_priority = 0;  ///< ~realtime_priority: SCHED_FIFO 1..99 of the socket thread; 0 off
  /// robot_model/identified (doc/identification.md): M_V, B_V that override robot_model's.
  bool identified = false;
  Eigen::Matrix2d M_identified = Eigen::Matrix2d::Zero(), B_identified = Eigen::Matrix2d::Zero();

  /// The loop's model: the drive geometry (URDF, calibrated), robot_model's masses and motors.
  RobotParameters controlModel() const {
    RobotParameters model = robot;
    model.geometry = drive.geometry;
    return model;
  }
};

/// Reads once and logs every value; false (after a FATAL per bad value) when any is refused.
bool loadConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, Config& c) {
  bool ok = loadRobotModel(nh, c.robot);
  ok = loadCanLink(nh, c.link, c.counts_per_rev) && ok;
  // Feedback plausibility (doc/faults.md): no wheel turns faster than max_speed_factor × its
  // motor's no-load speed at the supply voltage.
  double max_speed_factor = 1.5;
  ok = readPositive(nh, "can/max_speed_factor", 1.5, max_speed_factor) && ok;
  if (ok) {
    c.link.max_ticks_per_second = maxEncoderTickRate(c.robot, c.counts_per_rev, max_speed_factor);
    ROS_INFO("base_controller: feedback above %.0f tick/s (%.2f x no-load speed) is rejected",
             c.link.max_ticks_per_second, max_speed_factor);
  }
  ok = loadDriveGeometry(nh, c.drive) && ok;
  ok = loadIdentifiedDynamics(nh, c.identified, c.M_identified, c.B_identified) && ok;
  ok = readPositive(pnh, "control_rate", 100.0, c.control_rate) && ok;
  c.measured.window = readParam(pnh, "measured_velocity_window", c.measured.window);
  c.measured.min_samples = readParam(pnh, "measured_velocity_min_samples", c.measured.min_samples);
  c.measured.gap = c.link.feedback_timeout;  // a wheel silent this long is offline: a gap
  ParameterCheck measured(keyPrefix(pnh, ""));
  measured.positive("measured_velocity_window", c.measured.window);
  measured.inRange("measured_velocity_min_samples", c.measured.min_samples, 2,
                   static_cast<int64_t>(WheelSpeedEstimator::kCapacity));
  ok = reportInvalid(measured.errors()) && ok;
  c.publish_cmd = readParam(pnh, "publish_cmd", false);
  c.realtime_priority = readParam(pnh, "realtime_priority", 0);
  ok = loadLoopParameters(pnh, c.loop) && ok;
  ParameterCheck node(keyPrefix(pnh, ""));
  node.inRange("realtime_priority", c.realtime_priority, 0,
               sched_get_priority_max(SCHED_FIFO));  // 99 on Linux
  ok = reportInvalid(node.errors()) && ok;
  ParameterCheck supply(keyPrefix(nh, "robot_model"));
  if (std::isfinite(c.robot.supply_voltage)) {  // otherwise loadRobotModel reported it
    supply.atMost("supply_voltage", c.robot.supply_voltage, protocol::kMaxCommandVoltage,
                  "the CAN protocol's largest command voltage");
  }
  return reportInvalid(supply.errors()) && ok;
}

/// The latest cmd_vel as received (the loop decides what a NaN or a stale one means).
struct CommandInput {
  Eigen::Vector2d V_target = Eigen::Vector2d::Zero();  ///< [m/s, rad/s]
  int64_t received_mono_ns = 0;                        ///< 0: never
  uint64_t rejected = 0;                               ///< NaN/Inf messages
};

/// What the node itself counts (scheduling and sending), for diagnostics.
struct NodeCounters {
  uint64_t overruns = 0, send_failures = 0;
};

/// Outages of the CAN link (bus-off, interface down, a failed socket): from the first period
/// the socket is not sendable to the period its reopen succeeds (or CAN_ERR_RESTARTED brings
/// it back), on the monotonic clock. Nothing is sent in between (SocketCan::send refuses).
struct LinkOutages {
  static constexpr double kRecoveredWarnTime = 10.0;  ///< [s] "recovered" stays a WARN this long
  int64_t down_since_mono_ns = 0;                     ///< 0: the link is sendable
  CanState down_state = CanState::ready;              ///< the state the outage began with
  int64_t recovered_mono_ns = 0;                      ///< end of the latest outage; 0: none yet
  double last_outage_ms = 0.0;
  CanState last_outage_state = CanState::ready;
  uint64_t outages = 0;

  /// Call once per period with the socket's status after any recover().
  void update(const SocketCanStatus& can, int64_t now_mono_ns) {
    if (!can.sendable() && down_since_mono_ns == 0) {
      down_since_mono_ns = now_mono_ns;
      down_state = can.state;
      ++outages;
      ROS_ERROR("base_controller: CAN link %s (%s): nothing is sent until it recovers",
                toString(can.state), can.message);
    } else if (can.sendable() && down_since_mono_ns != 0) {
      last_outage_ms = 1e-6 * static_cast<double>(now_mono_ns - down_since_mono_ns);
      last_outage_state = down_state;
      recovered_mono_ns = now_mono_ns;
      down_since_mono_ns = 0;
      ROS_WARN("base_controller: CAN link recovered after %.0f ms (%s)", last_outage_ms,
               toString(last_outage_state));
    }
  }
  /// The latest outage ended less than kRecoveredWarnTime before now.
  bool recentlyRecovered(int64_t now_mono_ns) const {
    return recovered_mono_ns != 0 && now_mono_ns - recovered_mono_ns <= kRecoveredWarnTime * 1e9;
  }
};

/// Rates seen by diagnostics (diagnostic_updater::FrequencyStatus): the control loop against
/// control_rate ±10 %, each controller's accepted feedback samples at least
/// 1/feedback_timeout (below that it counts as offline anyway).
struct Rates {
  Rates(double control_rate, double feedback_timeout)
      : loop_min(0.9 * control_rate),
        loop_max(1.1 * control_rate),
        feedback_min(1.0 / feedback_timeout),
        feedback_max(std::numeric_limits<double>::infinity()),
        loop(diagnostic_updater::FrequencyStatusParam(&loop_min, &loop_max, 0.0, 5),
             "Control loop rate"),
        right(diagnostic_updater::FrequencyStatusParam(&feedback_min, &feedback_max, 0.0, 5),
              "Right controller feedback rate"),
        left(diagnostic_updater::FrequencyStatusParam(&feedback_min, &feedback_max, 0.0, 5),
             "Left controller feedback rate") {}
  double loop_min, loop_max, feedback_min, feedback_max;
  diagnostic_updater::FrequencyStatus loop, right, left;
  uint64_t right_sequence = 0, left_sequence = 0;
  /// Ticks each controller's rate once per accepted sample since the last call.
  void tickFeedback(const MotorDriver& driver) {
    const uint64_t r = driver.right().sequence, l = driver.left().sequence;
    for (; right_sequence < r; ++right_sequence) right.tick();
    for (; left_sequence < l; ++left_sequence) left.tick();
  }
};

/// Measurement side: each wheel's newest sample → its WheelSpeedEstimator (on its own counter
/// and stamps); sample pairs → wheel_states.
struct FeedbackInput {
  FeedbackInput(const TicksPerRadian& ticks_per_rad, const WheelSpeedEstimatorParameters& params)
      : tpr(ticks_per_rad), measured(params) {}
  TicksPerRadian tpr;
  MeasuredWheelSpeeds measured;
  WheelStatesAssembler assembler;
  WheelStates states;
  std::array<uint64_t, 2> sequence{{0, 0}}, baselines{{0, 0}};
  /// True when a new wheel_states message is in `states`.
  bool update(const MotorDriver& driver, int64_t now_real_ns) {
    const std::array<WheelChannelState, 2> wheel{{driver.right(), driver.left()}};
    const std::array<double, 2> ticks_per_rad{{tpr.right, tpr.left}};
    for (int i = 0; i < 2; ++i) {
      const WheelChannelState& w = wheel[i];
      if (w.sequence == sequence[i]) continue;
      // A baseline among the samples since the last period restarts the estimate.
      measured.addSample(i, static_cast<double>(w.position_ticks) / ticks_per_rad[i], w.counter,
                         w.stamp_real_ns, w.baselines != baselines[i]);
      sequence[i] = w.sequence;
      baselines[i] = w.baselines;
    }
    return assembler.update(driver, tpr, now_real_ns, states);
  }
};

/// The loop's input at now (both clocks: the command's age is monotonic, the driver realtime).
BaseControlInput loopInput(const CommandInput& cmd, const MotorDriver& driver,
                           const MeasuredWheelSpeeds& measured, int64_t now_mono_ns,
                           int64_t now_real_ns, double dt) {
  BaseControlInput in;
  in.V_target = cmd.V_target;
  in.has_command = cmd.received_mono_ns != 0;
  in.command_age = 1e-9 * static_cast<double>(now_mono_ns - cmd.received_mono_ns);
  // Another sender on our command ids: the controllers may obey it, so neither counts as ours.
  const bool conflict = driver.busConflict(now_real_ns);
  in.controllers_online = {{driver.right().online(now_real_ns) && !conflict,
                            driver.left().online(now_real_ns) && !conflict}};
  in.W_meas = measured.speeds();
  in.W_meas_lag = measured.lags();
  in.W_meas_valid = measured.valid();
  in.dt = dt;
  return in;
}

/// cmd_vel_out: the limited command V_ref, while the controllers are online, stamped with the
/// start of the period that computed it (the limiter steps by the nominal period).
void publishLimitedCommand(ros::Publisher& pub, const BaseControlOutput& out,
                           int64_t period_real_ns) {
  if (!pub || out.state == BaseControlState::offline) return;
  geometry_msgs::TwistStamped c;
  c.header.stamp.fromNSec(static_cast<uint64_t>(std::max<int64_t>(period_real_ns, 0)));
  c.twist.linear.x = out.V_ref(0);
  c.twist.angular.z = out.V_ref(1);
  pub.publish(c);
}

/// What the controllers get while one is offline, for log lines and diagnostics.
const char* reactionText(LossReaction reaction) {
  return reaction == LossReaction::brake ? "0 V with Brake = 1 (the wheels are braked)"
                                         : "0 V with Enable = 0 (the wheels coast)";
}

/// The dynamic_reconfigure server of the live parameters, in its own callback queue and thread
/// (never inside a control period). Each request is a whole candidate set: validated with the
/// start-up's validate(), refused whole (one WARN naming the keys, the values in effect echoed
/// back) or published to `buffer` for the loop to take at its next period, logged once and
/// echoed as accepted. Start-up keys stay as loaded: a restart starts from them.
class LoopReconfigure {
 public:
  LoopReconfigure(const ros::NodeHandle& pnh, const BaseControlLoopParameters& in_effect,
                  ParameterDoubleBuffer<BaseControlLoopParameters>& buffer)
      : in_effect_(in_effect), buffer_(buffer), spinner_(1, &queue_) {
    ros::NodeHandle nh(pnh);
    nh.setCallbackQueue(&queue_);
    server_.reset(new dynamic_reconfigure::Server<BaseControllerConfig>(mutex_, nh));
    {
      // The server starts from the cfg's defaults (or stale ~linear_x_* keys of an earlier
      // run): show the loaded set before the first callback instead.
      boost::recursive_mutex::scoped_lock lock(mutex_);
      server_->updateConfig(toConfig(in_effect_));
    }
    server_->setCallback([this](BaseControllerConfig& c, uint32_t) { onRequest(c); });
    spinner_.start();
  }
  ~LoopReconfigure() { spinner_.stop(); }

 private:
  void onRequest(BaseControllerConfig& config) {
    BaseControlLoopParameters candidate = fromConfig(config);
    candidate.on_controller_loss = in_effect_.on_controller_loss;  // a start-up parameter
    const std::vector<std::string> errors = validateReconfigured(candidate);
    if (!errors.empty()) {
      std::string text;
      for (const std::string& e : errors) text += (text.empty() ? "" : "; ") + e;
      ROS_WARN("base_controller: reconfiguration refused, the values in effect are kept: %s",
               text.c_str());
      config = toConfig(in_effect_);
      return;
    }
    config = toConfig(candidate);
    const std::string values = describe(candidate);
    if (started_ && values == describe(in_effect_)) return;  // nothing changed: nothing to log
    in_effect_ = candidate;
    buffer_.publish(candidate);
    ROS_INFO("base_controller: %s from the next control period: %s",
             started_ ? "reconfigured" : "live parameters", values.c_str());
    started_ = true;
  }

  BaseControlLoopParameters in_effect_;  ///< the last accepted set (the loop's from next period)
  ParameterDoubleBuffer<BaseControlLoopParameters>& buffer_;
  bool started_ = false;
  boost::recursive_mutex mutex_;
  ros::CallbackQueue queue_;
  ros::AsyncSpinner spinner_;
  std::unique_ptr<dynamic_reconfigure::Server<BaseControllerConfig>> server_;
};

void addDiagnostics(diagnostic_updater::Updater& d, const MotorDriver& driver,
                    const BaseControlLoop& loop, const BaseControlOutput& last,
                    const CommandInput& cmd, const NodeCounters& counters,
                    const LinkOutages& outages, Rates& rates) {
  using diagnostic_msgs::DiagnosticStatus;
  d.add("CAN link", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    const MotorDriverStatus st = driver.status();
    const bool conflict = driver.busConflict(realtimeNs());
    const int64_t now_mono_ns = monotonicNs();
    if (conflict) {
      s.summaryf(DiagnosticStatus::ERROR,
                 "bus conflict: another sender on command id 0x%03X; controllers offline",
                 st.last_foreign_command_id);
    } else if (!st.can.sendable()) {
      s.summaryf(DiagnosticStatus::ERROR, "%s for %.0f ms: not sending", toString(st.can.state),
                 1e-6 * static_cast<double>(now_mono_ns - outages.down_since_mono_ns));
    } else if (st.can.state == CanState::error_passive || st.can.error_warning) {
      s.summaryf(DiagnosticStatus::WARN, "%s: the bus has errors",
                 st.can.state == CanState::error_passive ? "error-passive" : "error warning");
    } else if (outages.recentlyRecovered(now_mono_ns)) {
      s.summaryf(DiagnosticStatus::WARN, "recovered after %.0f ms (%s), %.1f s ago",
                 outages.last_outage_ms, toString(outages.last_outage_state),
                 1e-9 * static_cast<double>(now_mono_ns - outages.recovered_mono_ns));
    } else {
      s.summary(DiagnosticStatus::OK, toString(st.can.state));
    }
    s.add("message", st.can.message);
    s.add("outages", outages.outages);
    s.add("last outage [ms]", outages.last_outage_ms);
    s.add("foreign command frames", st.foreign_command_frames);
    s.add("malformed frames", st.malformed_frames);
    s.add("tx frames", st.can.tx_frames);
    s.add("tx queue full (dropped)", st.can.tx_queue_full);
    s.add("error frames", st.can.error_frames);
    s.add("bus-off count", st.can.bus_off_count);
    s.add("unknown frames", st.unknown_frames);
    s.add("ignored frames (extended, remote, short)", st.can.rx_ignored);
    s.add("rx frames", st.can.rx_frames);
    s.add("tx not ready (refused)", st.can.tx_not_ready);
    s.add("send failures", counters.send_failures);
  });
  d.add(rates.loop);
  d.add(rates.right);
  d.add(rates.left);
  d.add("Motor controllers", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    const int64_t now_real_ns = realtimeNs();
    const char* reaction = reactionText(loop.parameters().on_controller_loss);
    const WheelChannelState r = driver.right(), l = driver.left();
    const bool online = r.online(now_real_ns) && l.online(now_real_ns);
    if (r.implausible || l.implausible) {
      const WheelChannelState& w = r.implausible ? r : l;
      s.summaryf(DiagnosticStatus::ERROR,
                 "%s controller's feedback implausible (%s): both controllers get %s",
                 r.implausible ? "right" : "left", toString(w.last_rejection), reaction);
    } else {
      if (online) {
        s.summary(DiagnosticStatus::OK, "both online");
      } else {
        s.summaryf(DiagnosticStatus::ERROR, "%s controller offline: both controllers get %s",
                   !r.online(now_real_ns) ? "right" : "left", reaction);
      }
    }
    for (const WheelChannelState* w : {&r, &l}) {
      const std::string p = w == &r ? "right " : "left ";
      s.add(p + "online", w->online(now_real_ns));
      s.add(p + "rejected samples", w->rejected_samples);
      s.add(p + "rejected: tick rate", w->rejected_tick_rate);
      s.add(p + "rejected: counter", w->rejected_counter);
      s.add(p + "rejected: stamp", w->rejected_stamp);
      s.add(p + "implausible events", w->implausible_events);
      s.add(p + "baselines", w->baselines);
      s.add(p + "malformed frames", w->malformed_frames);
      s.add(p + "heartbeat age [s]",
            w->has_heartbeat ? 1e-9 * (now_real_ns - w->heartbeat_stamp_real_ns) : -1.0);
      s.add(p + "lost feedback frames", w->lost_feedback_frames);
      s.add(p + "status bits", static_cast<int>(w->status));
    }
  });
  d.add("Control loop", [&](diagnostic_updater::DiagnosticStatusWrapper& s) {
    if (last.state == BaseControlState::runaway) {
      s.summary(DiagnosticStatus::ERROR,
                "runaway: the wheels kept turning after the stop; both braked until at rest");
    } else {
      s.summary(DiagnosticStatus::OK, last.timed_out ? "cmd_vel timed out" : "running");
    }
    s.add("state", toString(last.state));
    s.add("periods", loop.status().steps);
    s.add("overruns", counters.overruns);
    s.add("offline events", loop.status().offline_events);
    s.add("runaway events", loop.status().runaway_events);
    s.add("rejected cmd_vel", cmd.rejected);
    s.add("saturated right", last.saturated[0]);
    s.add("saturated left", last.saturated[1]);
  });
}

ControllerState toControllerStateMsg(const BaseControlOutput& out, int64_t stamp_real_ns) {
  ControllerState cs;
  cs.header.stamp.fromNSec(static_cast<uint64_t>(stamp_real_ns));
  cs.linear_ref = out.V_ref(0);
  cs.angular_ref = out.V_ref(1);
  cs.right_speed_ref = out.controller.W_ref(0);
  cs.left_speed_ref = out.controller.W_ref(1);
  cs.right_speed = out.W_meas(0);
  cs.left_speed = out.W_meas(1);
  cs.right_feedforward = out.controller.E_ff(0);
  cs.left_feedforward = out.controller.E_ff(1);
  cs.right_voltage = out.E(0);
  cs.left_voltage = out.E(1);
  cs.enable = out.enable;
  cs.right_saturated = out.saturated[0];
  cs.left_saturated = out.saturated[1];
  cs.cmd_vel_timed_out = out.timed_out;
  cs.right_brake = out.brake[0];
  cs.left_brake = out.brake[1];
  return cs;
}

void logEvents(const BaseControlOutput& out, const MotorDriver& driver,
               const MeasuredWheelSpeeds& measured, int64_t now_real_ns,
               const BaseControlLoopParameters& params) {
  if (out.events.came_online) ROS_INFO("base_controller: both motor controllers online");
  if (out.events.went_offline) {
    // A wheel without a speed (after a gap, or feedback too late to time) counts as offline.
    const std::array<bool, 2> timed = measured.valid();
    ROS_ERROR("base_controller: motor controller offline (right %s, left %s%s): %s to both",
              !driver.right().online(now_real_ns) ? "OFFLINE"
              : timed[0]                          ? "online"
                                                  : "online, no speed yet",
              !driver.left().online(now_real_ns) ? "OFFLINE"
              : timed[1]                         ? "online"
                                                 : "online, no speed yet",
              driver.busConflict(now_real_ns) ? ", bus conflict" : "",
              reactionText(params.on_controller_loss));
  }
  if (out.events.runaway) {
    ROS_ERROR(
        "base_controller: runaway: V_ref has been 0 for %.2f s and the wheels still turn "
        "(right %.2f, left %.2f rad/s, not decaying): braking both until at rest",
        params.stop_time, out.W_meas(0), out.W_meas(1));
  }
  if (out.events.timed_out) {
    ROS_WARN("base_controller: no cmd_vel for %.3f s: stopping", params.cmd_vel_timeout);
  }
}

/// The calling thread (the socket loop) under SCHED_FIFO at `priority` (1..99), after every other
/// thread of the node exists, so that none inherits it. Where the process may not (no
/// CAP_SYS_NICE, no rtprio limit), a WARN says so and the loop runs with normal scheduling.
void raiseLoopPriority(int priority) {
  if (priority == 0) return;
  sched_param sp{};
  sp.sched_priority = priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (err == 0) {
    ROS_INFO("base_controller: socket loop runs under SCHED_FIFO, priority %d", priority);
  } else {
    ROS_WARN(
        "base_controller: cannot run the socket loop under SCHED_FIFO %d (%s): normal "
        "scheduling. Allow it with CAP_SYS_NICE or an rtprio limit (doc/parameters.md)",
        priority, std::strerror(err));
  }
}

/// Sleeps until a frame is readable on fd (−1: none) or deadline_mono_ns has passed, to the
/// nanosecond: ppoll takes a timespec, where poll's millisecond timeout, rounded up, quantised
/// every wait at 1 kHz to the period itself. The wait counts from now_mono_ns, the caller's
/// latest clock read (no clock read of its own).
void waitForFrameOrDeadline(int fd, int64_t now_mono_ns, int64_t deadline_mono_ns) {
  const int64_t wait_ns = std::max<int64_t>(0, deadline_mono_ns - now_mono_ns);
  const timespec ts{wait_ns / 1000000000, wait_ns % 1000000000};
  if (fd >= 0) {
    pollfd pfd{fd, POLLIN, 0};
    ppoll(&pfd, 1, &ts, nullptr);
  } else if (wait_ns > 0) {
    nanosleep(&ts, nullptr);
  }
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "base_controller");
  ros::NodeHandle nh, pnh("~");

  Config cfg;
  if (!loadConfig(nh, pnh, cfg)) return 1;
  BaseControlLoop loop(cfg.controlModel(), cfg.loop);
  if (cfg.identified)
    loop.setDynamics(cfg.M_identified, cfg.B_identified);  // robot_model/identified
  FeedbackInput feedback(TicksPerRadian(cfg.robot, cfg.counts_per_rev), cfg.measured);
  const MotorDriverConfig& link = cfg.link;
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
      "cmd_vel", 10,
      [&](const geometry_msgs::Twist::ConstPtr& m) {
        cmd.V_target = Eigen::Vector2d(m->linear.x, m->angular.z);
        cmd.received_mono_ns = monotonicNs();
        if (cmd.V_target.allFinite()) return;
        ++cmd.rejected;
        ROS_WARN_THROTTLE(1.0, "base_controller: cmd_vel (%g, %g) is not finite: stopping",
                          m->linear.x, m->angular.z);
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Publisher states_pub = nh.advertise<WheelStates>("wheel_states", 50);
  ros::Publisher state_pub = nh.advertise<ControllerState>("controller_state", 10);
  ros::Publisher cmd_out_pub;
  if (cfg.publish_cmd) cmd_out_pub = nh.advertise<geometry_msgs::TwistStamped>("cmd_vel_out", 10);
  NodeCounters counters;
  BaseControlOutput out;
  diagnostic_updater::Updater diagnostics(nh, pnh);
  diagnostics.setHardwareID("diff_drive_can " + link.interface);
  LinkOutages outages;
  Rates rates(cfg.control_rate, link.feedback_timeout);
  addDiagnostics(diagnostics, driver, loop, out, cmd, counters, outages, rates);
  ParameterDoubleBuffer<BaseControlLoopParameters> live_parameters;
  LoopReconfigure reconfigure(pnh, cfg.loop, live_parameters);
  BaseControlLoopParameters taken = cfg.loop;  // the loop's copy of the double buffer

  // ---- the socket loop ----
  const double dt = 1.0 / cfg.control_rate;
  const int64_t period_ns = static_cast<int64_t>(1e9 * dt);
  int64_t next_period_mono_ns = monotonicNs() + period_ns;
  ROS_INFO("base_controller: running at %.1f Hz on %s", cfg.control_rate, link.interface.c_str());
  raiseLoopPriority(cfg.realtime_priority);
  // One clock read per wake (LoopClock: the realtime stamps' clock from the monotonic one), and
  // one more after a period's work, before the next wait; the diagnostics at their own rate.
  LoopClock clock;
  LoopClock::Now now = clock.now();
  int64_t next_diagnostics_mono_ns = now.mono_ns;
  while (ros::ok()) {
    waitForFrameOrDeadline(driver.fd(), now.mono_ns, next_period_mono_ns);
    now = clock.now();
    const int64_t now_real_ns = now.real_ns, now_mono_ns = now.mono_ns;
    driver.processIncoming(now_real_ns);
    if (feedback.update(driver, now_real_ns)) states_pub.publish(feedback.states);
    if (now_mono_ns < next_period_mono_ns) continue;
    const int64_t period_real_ns = now_real_ns;  // this period's start, on the stamps' clock
    next_period_mono_ns += period_ns;
    if (next_period_mono_ns <= now_mono_ns) {  // a whole period late: no burst, restart
      ++counters.overruns;
      next_period_mono_ns = now_mono_ns + period_ns;
    }
    // Between two periods: a reconfigured set takes effect before this period's step.
    if (live_parameters.take(taken)) loop.setParameters(taken);
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0));  // cmd_vel, this thread
    outages.update(driver.status().can, now_mono_ns);  // an outage begins (bus-off, link down)
    if (!driver.status().can.sendable() && driver.checkLink() == LinkState::up) {
      ROS_WARN("base_controller: CAN link up again, reopening the socket (queued frames dropped)");
      driver.recover();
      outages.update(driver.status().can, monotonicNs());  // ... and ends when the reopen works
    }
    rates.loop.tick();
    rates.tickFeedback(driver);

    out = loop.step(loopInput(cmd, driver, feedback.measured, now_mono_ns, now_real_ns, dt));
    logEvents(out, driver, feedback.measured, now_real_ns, loop.parameters());

    const CommandSendResult sent =
        driver.sendCommands(out.E(0), out.E(1), out.enable, out.brake, now_real_ns);
    if (!sent.ok()) {
      ++counters.send_failures;
      ROS_WARN_THROTTLE(1.0, "base_controller: command frames not sent (%s / %s): %s",
                        toString(sent.right), toString(sent.left), driver.status().can.message);
    }
    state_pub.publish(toControllerStateMsg(out, now_real_ns));
    publishLimitedCommand(cmd_out_pub, out, period_real_ns);
    if (now_mono_ns >= next_diagnostics_mono_ns) {  // the updater's own period decides further
      diagnostics.update();
      next_diagnostics_mono_ns = now_mono_ns + kDiagnosticsCheckNs;
    }
    now = clock.now();  // the period's work took time: the next wait starts from here
  }
  driver.sendVoltages(0.0, 0.0, false, realtimeNs());
  return 0;
}
