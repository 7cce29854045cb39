// base_controller's diagnostics (diagnostic_updater on /diagnostics, doc/faults.md): what the
// socket loop knows, assembled into the statuses "CAN link" (state, outages, bus conflict,
// counters), "Control loop rate" and each controller's feedback rate (FrequencyStatus), "Motor
// controllers" (online, plausibility, heartbeats) and "Control loop" (state, counters). The
// status functions are pure (the time passed in); BaseControllerDiagnostics wires them to an
// Updater that the loop updates between two periods.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <ros/ros.h>

#include <cstdint>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/link_outages.h"
#include "diff_drive_can/core/control/loop_input.h"
#include "diff_drive_can/core/control/period_scheduler.h"

namespace diff_drive_can {

using CanLinkOutages = LinkOutages<CanState>;

/// What the controllers get while one is offline, for log lines and diagnostics.
const char* reactionText(LossReaction reaction);

/// "CAN link" at now_mono_ns [ns, monotonic]: ERROR on a bus conflict or while not sendable,
/// WARN while the bus has errors or an outage ended recently, else OK; the counters.
void canLinkStatus(diagnostic_updater::DiagnosticStatusWrapper& s, const MotorDriverStatus& st,
                   bool bus_conflict, const CanLinkOutages& outages, uint64_t send_failures,
                   int64_t now_mono_ns);

/// "Motor controllers" at now_real_ns [ns, realtime]: ERROR when a controller's feedback is
/// implausible or one is offline (naming it and what both get), else OK; per wheel counters.
void motorControllersStatus(diagnostic_updater::DiagnosticStatusWrapper& s,
                            const WheelChannelState& right, const WheelChannelState& left,
                            LossReaction reaction, int64_t now_real_ns);

/// "Control loop": ERROR in runaway, else OK ("cmd_vel timed out" or "running"); counters.
void controlLoopStatus(diagnostic_updater::DiagnosticStatusWrapper& s,
                       const BaseControlOutput& last, const BaseControlStatus& status,
                       uint64_t overruns, uint64_t rejected_commands);

class BaseControllerDiagnostics {
 public:
  /// [ns] how often update() asks the updater whether its period (1 s) is due.
  static constexpr int64_t kCheckNs = 100000000;

  /// What the statuses read, owned by the node and alive as long as this.
  struct Sources {
    const MotorDriver& driver;
    const BaseControlLoop& loop;
    const BaseControlOutput& last;  ///< the latest period's output
    const CommandInput& cmd;
    const PeriodScheduler& schedule;
    const CanLinkOutages& outages;
    const uint64_t& send_failures;  ///< periods whose command frames were not both sent
  };

  /// The loop's rate against control_rate ±10 % [Hz], each controller's accepted samples at
  /// least 1/feedback_timeout [s] (below that it counts as offline anyway).
  BaseControllerDiagnostics(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                            const Sources& sources, double control_rate, double feedback_timeout);

  /// Once per period: ticks the loop's rate, and each controller's once per accepted sample
  /// since the last call.
  void tick();
  /// Between two periods: the updater, at most every kCheckNs of now_mono_ns [ns, monotonic]
  /// (the updater's own period decides further).
  void update(int64_t now_mono_ns);

 private:
  Sources sources_;
  diagnostic_updater::Updater updater_;
  double loop_min_, loop_max_, feedback_min_, feedback_max_;  ///< [Hz] FrequencyStatus bounds
  diagnostic_updater::FrequencyStatus loop_rate_, right_rate_, left_rate_;
  uint64_t right_sequence_ = 0, left_sequence_ = 0;  ///< samples ticked so far
  int64_t next_check_mono_ns_ = 0;                   ///< [ns, monotonic]
};

}  // namespace diff_drive_can
