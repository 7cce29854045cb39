// base_controller: wiring around BaseControlLoop (the policy: timeout, NaN, standstill, the
// reaction to a lost controller, the limiter and the PI; base_control_loop.h). ONE thread owns
// the CAN socket (MotorDriver): it polls the socket with the control period as deadline
// (PeriodScheduler: the overrun rule), feeds every new encoder sample to the measurement
// (WheelFeedbackInput) and every new pair to wheel_states, and once per period runs the cmd_vel
// callbacks, steps the loop and sends the two command frames it returns. ROS carries only what
// enters and leaves the loop: cmd_vel in; wheel_states, controller_state, cmd_vel_out and
// diagnostics (BaseControllerDiagnostics) out. The settings are read once (node_config.h); the
// live parameters (cfg/BaseController.cfg) are served by LoopReconfigure in a thread of its own
// and taken from a ParameterDoubleBuffer at the start of a period, never inside one. Clocks: the
// cmd_vel age and the schedule on the monotonic clock (*_mono_ns), the driver's stamps and ages
// on the realtime clock of the kernel receive stamps (*_real_ns).
#include <diff_drive_can/ControllerState.h>
#include <diff_drive_can/WheelStates.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <poll.h>
#include <pthread.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sched.h>

#include <algorithm>
#include <cstring>
#include <ctime>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/link_outages.h"
#include "diff_drive_can/core/control/loop_input.h"
#include "diff_drive_can/core/control/parameter_double_buffer.h"
#include "diff_drive_can/core/control/period_scheduler.h"
#include "diff_drive_can/ros/base_controller_diagnostics.h"
#include "diff_drive_can/ros/loop_reconfigure.h"
#include "diff_drive_can/ros/node_config.h"
#include "diff_drive_can/ros/wheel_feedback_input.h"
#include "diff_drive_can/ros/wheel_state_conversion.h"

using namespace diff_drive_can;

namespace {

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

/// cmd_vel → cmd, in the socket thread (its callbacks run from the global queue there).
ros::Subscriber subscribeCommands(ros::NodeHandle& nh, CommandInput& cmd) {
  return nh.subscribe<geometry_msgs::Twist>(
      "cmd_vel", 10,
      [&cmd](const geometry_msgs::Twist::ConstPtr& m) {
        if (cmd.receive(Eigen::Vector2d(m->linear.x, m->angular.z), monotonicNs())) return;
        ROS_WARN_THROTTLE(1.0, "base_controller: cmd_vel (%g, %g) is not finite: stopping",
                          m->linear.x, m->angular.z);
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
}

/// Once per period: an outage of the CAN link begins (bus-off, link down) or ends; while it
/// lasts and the link is up again, the socket is reopened. Each change is logged.
void superviseLink(MotorDriver& driver, CanLinkOutages& outages, int64_t now_mono_ns) {
  const auto update = [&](int64_t t) {
    const SocketCanStatus can = driver.status().can;
    const LinkOutageEvent e = outages.update(can.sendable(), can.state, t);
    if (e == LinkOutageEvent::began) {
      ROS_ERROR("base_controller: CAN link %s (%s): nothing is sent until it recovers",
                toString(can.state), can.message);
    } else if (e == LinkOutageEvent::ended) {
      ROS_WARN("base_controller: CAN link recovered after %.0f ms (%s)", outages.lastOutageMs(),
               toString(outages.lastOutageState()));
    }
  };
  update(now_mono_ns);
  if (!driver.status().can.sendable() && driver.checkLink() == LinkState::up) {
    ROS_WARN("base_controller: CAN link up again, reopening the socket (queued frames dropped)");
    driver.recover();
    update(monotonicNs());  // ... and the outage ends when the reopen works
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
  BaseControllerSettings cfg;
  if (!loadBaseControllerSettings(nh, pnh, cfg)) return 1;
  BaseControlLoop loop(cfg.controlModel(), cfg.loop);
  if (cfg.identified) loop.setDynamics(cfg.M_identified, cfg.B_identified);
  const TicksPerRadian tpr(cfg.robot, cfg.counts_per_rev);
  WheelFeedbackInput feedback(cfg.measured);
  WheelStatesAssembler assembler;
  WheelStates states;
  MotorDriver driver(cfg.link);
  if (!driver.open()) {
    for (const auto& e : driver.configErrors()) ROS_FATAL("base_controller: %s", e.c_str());
    ROS_FATAL("base_controller: cannot open CAN interface '%s': %s", cfg.link.interface.c_str(),
              driver.status().can.message);
    return 1;
  }
  CommandInput cmd;
  ros::Subscriber cmd_sub = subscribeCommands(nh, cmd);
  ros::Publisher states_pub = nh.advertise<WheelStates>("wheel_states", 50);
  ros::Publisher state_pub = nh.advertise<ControllerState>("controller_state", 10);
  ros::Publisher cmd_out_pub;
  if (cfg.publish_cmd) cmd_out_pub = nh.advertise<geometry_msgs::TwistStamped>("cmd_vel_out", 10);
  const double dt = 1.0 / cfg.control_rate;
  PeriodScheduler schedule(PeriodScheduler::periodNs(cfg.control_rate), 0);
  BaseControlOutput out;
  CanLinkOutages outages(CanState::ready);
  uint64_t send_failures = 0;
  BaseControllerDiagnostics diagnostics(nh, pnh,
                                        {driver, loop, out, cmd, schedule, outages, send_failures},
                                        cfg.control_rate, cfg.link.feedback_timeout);
  ParameterDoubleBuffer<BaseControlLoopParameters> live_parameters;
  LoopReconfigure reconfigure(pnh, cfg.loop, live_parameters);
  BaseControlLoopParameters taken = cfg.loop;  // the loop's copy of the double buffer
  schedule.restart(monotonicNs());
  ROS_INFO("base_controller: running at %.1f Hz on %s", cfg.control_rate,
           cfg.link.interface.c_str());
  raiseLoopPriority(cfg.realtime_priority);
  // One clock read per wake (LoopClock: the realtime stamps' clock from the monotonic one), and
  // one more after a period's work, before the next wait.
  LoopClock clock;
  LoopClock::Now now = clock.now();
  while (ros::ok()) {
    waitForFrameOrDeadline(driver.fd(), now.mono_ns, schedule.deadline());
    now = clock.now();
    driver.processIncoming(now.real_ns);
    feedback.add(driver, tpr);
    if (assembler.update(driver, tpr, now.real_ns, states)) states_pub.publish(states);
    if (!schedule.start(now.mono_ns)) continue;
    // Between two periods: a reconfigured set takes effect before this period's step.
    if (live_parameters.take(taken)) loop.setParameters(taken);
    ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0));  // cmd_vel, this thread
    superviseLink(driver, outages, now.mono_ns);
    diagnostics.tick();
    const std::array<bool, 2> online{
        {driver.right().online(now.real_ns), driver.left().online(now.real_ns)}};
    out = loop.step(baseControlInput(cmd, online, driver.busConflict(now.real_ns),
                                     feedback.measured(), now.mono_ns, dt));
    logEvents(out, driver, feedback.measured(), now.real_ns, loop.parameters());
    const CommandSendResult sent =
        driver.sendCommands(out.E(0), out.E(1), out.enable, out.brake, now.real_ns);
    if (!sent.ok()) {
      ++send_failures;
      ROS_WARN_THROTTLE(1.0, "base_controller: command frames not sent (%s / %s): %s",
                        toString(sent.right), toString(sent.left), driver.status().can.message);
    }
    state_pub.publish(toControllerStateMsg(out, now.real_ns));
    publishLimitedCommand(cmd_out_pub, out, now.real_ns);  // the period's start
    diagnostics.update(now.mono_ns);
    now = clock.now();  // the period's work took time: the next wait starts from here
  }
  driver.sendVoltages(0.0, 0.0, false, realtimeNs());
  return 0;
}
