// The base controller's policy, one control period at a time, without a bus, a clock or ROS:
//   cmd_vel (target twist, its age) → timeout and NaN check → V_target
//   controllers online? ── no → the loss reaction (on_controller_loss): 0 V, Enable = 0 and
//                                Brake = 1 (brake, the default) or Brake = 0 (coast) to both
//                                controllers; integrators to 0; back online, the limiter
//                                restarts from the measured motion (bumpless)
//                     └── yes → TwistLimiter → V_ref, V'_ref
//                               → standstill? (V_target = V_ref = 0, |W_meas| < standstill_speed)
//                                   yes → 0 V, integrators zeroed, Enable = 1
//                                   no  → WheelSpeedController → E, Enable = 1
//                               → runaway? (V_ref = 0 for longer than stop_time and the
//                                   measured motion not decaying: the wheels do not obey)
//                                   yes → the brake reaction, state runaway, until at rest
// The measurement W_meas is a window mean that lags its latest sample by `lag` (≈ window/2,
// Odometry::twistDelay()); on a ramp that lag would read as a tracking error the integrator
// winds up on, and the robot would overshoot the acceleration limit. The loop predicts it to
// now with the acceleration of the limited reference, the acceleration the robot follows:
//   Ŵ_meas = W_meas + ᵂT_V·V'_ref·lag.
// The embedding node measures time (dt, the command's age on the monotonic clock), reads the
// bus and sends what step() returns. A wheel without a valid measurement (W_meas_valid: the
// first samples after a gap, WheelSpeedEstimator) counts as offline, so the loop never comes
// back online on the motion across a gap; and the reference it restarts from is clamped into
// the limits (TwistLimiter::reset), so |W_ref| ≤ ᵂT_V·V within the limits whatever the
// measurement says. "Offline" covers every reason the node cannot trust the
// controllers: a lapsed heartbeat or feedback, implausible feedback, another sender on the
// command ids (doc/faults.md); lossReaction() is the one place that decides what they get.
// Pure: no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/control/speed_limiter.h"
#include "diff_drive_can/core/control/wheel_speed_controller.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// What the controllers get while one of them is offline (parameter `on_controller_loss`).
enum class LossReaction : uint8_t {
  /// Brake = 1, 0 V to both: each bridge shorts its motor, which stops its wheel within
  /// ~0.1 s (the back-EMF brakes it). A controller that still hears the bus obeys; one that
  /// does not brakes by its own watchdog.
  brake,
  /// Enable = 0, Brake = 0: both bridges off, the wheels roll out freely (a robot pushed by
  /// hand, a downhill robot should not be left like this).
  coast,
};
const char* toString(LossReaction reaction);
/// "brake" / "coast" → reaction; false for any other text.
bool parseLossReaction(const std::string& text, LossReaction& reaction);

/// config/base_controller.yaml's limits: |v| ≤ 0.6 m/s, |a| ≤ 0.8 m/s², |ω| ≤ 2 rad/s,
/// |ω'| ≤ 3 rad/s², jerk limits off (5 m/s³, 20 rad/s³ when switched on), the turning radius
/// kept when a velocity limit cuts in.
TwistLimiterParameters baseControllerLimits();

struct BaseControlLoopParameters {
  // The defaults are config/base_controller.yaml's (shipped_configuration_test checks).
  TwistLimiterParameters limits = baseControllerLimits();  ///< linear/x/*, angular/z/*
  WheelSpeedControllerParameters controller;               ///< wheel_speed_controller/*
  double cmd_vel_timeout = 0.5;    ///< [s] older commands count as none, ≥ 0; 0: never times out
  double standstill_speed = 0.05;  ///< [rad/s] |W_meas| below this at a zero target is rest, > 0
  LossReaction on_controller_loss = LossReaction::brake;  ///< what an offline period sends
  /// [s] once V_ref has been 0 this long, the measured motion must decay (fall by 10 % per
  /// kDecayInterval) or fall below standstill_speed; else the loop brakes (runaway), > 0.
  double stop_time = 0.5;

  /// One message per invalid parameter, in parameter_check.h's format with its full key
  /// (prefix + "cmd_vel_timeout = -1 must be >= 0 (0: never times out)"); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// What the loop does this period (one of three; the flags in BaseControlOutput add to it).
enum class BaseControlState : uint8_t {
  driving,     ///< both controllers online, the PI follows V_ref
  standstill,  ///< commanded to rest and at rest: 0 V, integrators zero, still enabled
  offline,     ///< a controller is offline: the loss reaction (brake or coast), loop at rest
  /// V_ref = 0 for longer than stop_time and the wheels keep turning (not decaying): Brake = 1
  /// and 0 V to both until the measured motion is below standstill_speed or a new command
  /// arrives. The last line of defence against a measurement or a controller gone wrong.
  runaway,
};
const char* toString(BaseControlState state);

/// Everything step() needs; index 0 = right wheel (D), 1 = left wheel (E).
struct BaseControlInput {
  Eigen::Vector2d V_target = Eigen::Vector2d::Zero();  ///< latest cmd_vel [m/s, rad/s], raw
  bool has_command = false;  ///< a cmd_vel arrived since start-up (V_target is meaningful)
  double command_age = 0.0;  ///< [s] since that cmd_vel arrived
  std::array<bool, 2> controllers_online{{false, false}};  ///< heartbeat and feedback fresh
  Eigen::Vector2d W_meas = Eigen::Vector2d::Zero();        ///< measured wheel speeds [rad/s]
  /// [s] how far each W_meas lags now (MeasuredWheelSpeeds::lags())
  Eigen::Vector2d W_meas_lag = Eigen::Vector2d::Zero();
  /// Each wheel holds a measurement (MeasuredWheelSpeeds::valid()); a wheel without one
  /// counts as offline. The nodes always set it; true by default for tests of other parts.
  std::array<bool, 2> W_meas_valid{{true, true}};
  double dt = 0.0;  ///< [s] control period
};

/// Transitions in this period, for the node's log lines (each true in one period only).
struct BaseControlEvents {
  bool came_online = false;   ///< both controllers online, not so in the previous period
  bool went_offline = false;  ///< a controller offline, both were online in the previous period
  bool timed_out = false;     ///< the command just passed cmd_vel_timeout
  bool runaway = false;       ///< the runaway brake started this period
};

/// What to send and why; index 0 = right wheel (D), 1 = left wheel (E).
struct BaseControlOutput {
  Eigen::Vector2d E = Eigen::Vector2d::Zero();  ///< voltages to send [V]
  bool enable = false;  ///< the command frames' Enable flag (0: bridge off, the wheel coasts)
  /// The Brake flag per wheel: set by the loss reaction `brake` (Brake overrides Enable in the
  /// controllers: the bridge shorts the motor).
  std::array<bool, 2> brake{{false, false}};
  BaseControlState state = BaseControlState::offline;
  bool timed_out = true;            ///< no command, or older than cmd_vel_timeout: target 0
  bool command_not_finite = false;  ///< the command had a NaN/Inf component: target 0
  std::array<bool, 2> saturated{{false, false}};     ///< |E| clipped to the supply voltage
  Eigen::Vector2d V_ref = Eigen::Vector2d::Zero();   ///< limited reference [m/s, rad/s]
  Eigen::Vector2d W_meas = Eigen::Vector2d::Zero();  ///< Ŵ_meas, predicted to now [rad/s]
  WheelSpeedControllerOutput controller;  ///< W_ref, E_ff, error, ... (zero unless driving)
  BaseControlEvents events;
};

/// Counters since construction, for diagnostics.
struct BaseControlStatus {
  uint64_t steps = 0;
  uint64_t offline_steps = 0;
  uint64_t offline_events = 0;    ///< online → offline transitions
  uint64_t timeouts = 0;          ///< fresh → timed-out transitions
  uint64_t non_finite_steps = 0;  ///< steps whose command was not finite
  uint64_t runaway_events = 0;    ///< times the runaway brake started
  std::array<uint64_t, 2> saturated_steps{{0, 0}};
};

class BaseControlLoop {
 public:
  /// [s] the runaway check compares the measured speed over this interval.
  static constexpr double kDecayInterval = 0.1;
  /// Decaying: max|Ŵ_meas| below this fraction of its value kDecayInterval earlier.
  static constexpr double kDecayRatio = 0.9;

  /// control_model: the robot model the feed-forward uses (the calibrated drive geometry
  /// with robot_model's masses and motors).
  /// @pre control_model.validate() and params.validate() are empty (checked at start-up).
  BaseControlLoop(const RobotParameters& control_model, const BaseControlLoopParameters& params);

  /// One control period. Never throws; a non-finite or stale command becomes a zero target.
  BaseControlOutput step(const BaseControlInput& in);

  /// Takes a new parameter set between two periods (live reconfiguration): the limiter keeps
  /// its state (V_ref, V'_ref) and moves from there within the new limits, the integrators
  /// keep their voltage, the timeout and standstill checks use the new values from the next
  /// step() on. Nothing is reset that the new set does not require (open_loop zeroes the
  /// integrators). No allocation. @pre params.validate() is empty (the caller checks).
  void setParameters(const BaseControlLoopParameters& params);

  /// Replaces the feed-forward's M_V, B_V (identified ones, doc/identification.md).
  void setDynamics(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V) {
    controller_.setDynamics(M_V, B_V);
  }

  const BaseControlStatus& status() const { return status_; }
  const BaseControlLoopParameters& parameters() const { return params_; }

 private:
  /// The reaction to a lost controller: fills E, enable, brake and resets the loop to rest.
  void lossReaction(BaseControlOutput& out);
  /// Tracks how long V_ref has been 0 and whether the measured motion decays; true while the
  /// runaway brake holds.
  bool runawayCheck(const Eigen::Vector2d& V_target, const Eigen::Vector2d& V_ref,
                    const Eigen::Vector2d& W_meas, double dt, BaseControlOutput& out);

  BaseControlLoopParameters params_;
  DiffDriveGeometry geometry_;
  TwistLimiter limiter_;
  WheelSpeedController controller_;
  bool was_online_ = false;
  bool was_timed_out_ = true;
  double zero_reference_time_ = 0.0;  ///< [s] V_target = V_ref = 0 since
  double decay_timer_ = 0.0;          ///< [s] since the last decay comparison
  double speed_at_check_ = 0.0;       ///< [rad/s] max|Ŵ_meas| at the last comparison
  bool runaway_ = false;
  BaseControlStatus status_;
};

}  // namespace diff_drive_can
