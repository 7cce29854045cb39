// base_controller's live parameters (cfg/BaseController.cfg, dynamic_reconfigure) and the
// loop's parameter set: the two conversions and the names. A reconfigure name is its start-up
// key without '/' (dynamic_reconfigure allows none):
//   linear/x/<key>  → linear_x_<key>      wheel_speed_controller/<key> → <key>
//   angular/z/<key> → angular_z_<key>     cmd_vel_timeout, standstill_speed,
//   preserve_turning_radius
// A set is checked by the start-up's BaseControlLoopParameters::validate(); its messages name
// the reconfigure key the user set, in parameter_check.h's one format
// ("linear_x_min_velocity = 0.5 must be <= 0 (the axis must be able to stop)").
// The server (LoopReconfigure) runs in a thread and callback queue of its own, never inside a
// control period; LoopReconfigureRequests decides on each request, without a server: a whole
// candidate set, refused whole or handed to the loop through a ParameterDoubleBuffer.
#pragma once

#include <diff_drive_can/BaseControllerConfig.h>
#include <dynamic_reconfigure/server.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <boost/thread/recursive_mutex.hpp>
#include <memory>
#include <string>
#include <vector>

#include "diff_drive_can/core/control/base_control_loop.h"
#include "diff_drive_can/core/control/parameter_double_buffer.h"

namespace diff_drive_can {

/// The loop's set as the reconfigure server shows it.
BaseControllerConfig toConfig(const BaseControlLoopParameters& p);

/// A reconfigure request as the loop's set (not validated: see validateReconfigured()).
BaseControlLoopParameters fromConfig(const BaseControllerConfig& c);

/// The reconfigure name of a start-up key of the loop ("linear/x/max_velocity" →
/// "linear_x_max_velocity", "wheel_speed_controller/kp" → "kp").
std::string reconfigureName(const std::string& startup_key);

/// validate()'s messages for a reconfigured set, each naming the reconfigure key; empty when
/// the set may go to the loop.
std::vector<std::string> validateReconfigured(const BaseControlLoopParameters& p);

/// One line with every live value, reconfigure names: "linear_x_max_velocity = 0.3, ...".
std::string describe(const BaseControlLoopParameters& p);

/// What became of one reconfigure request.
enum class ReconfigureOutcome : uint8_t {
  refused,       ///< validation failed: the values in effect are kept and shown
  first,         ///< the first set accepted (the server's initial callback): the live set
  reconfigured,  ///< a changed set accepted: the loop takes it at its next period
  unchanged,     ///< the values in effect again: nothing to hand over
};

/// The decision on each request (LoopReconfigure logs it). A request is a whole candidate
/// set: validated with the start-up's validate() (validateReconfigured()), refused whole or
/// published to `buffer` for the loop to take between two periods. on_controller_loss is a
/// start-up parameter: a request keeps the value in effect.
class LoopReconfigureRequests {
 public:
  LoopReconfigureRequests(const BaseControlLoopParameters& in_effect,
                          ParameterDoubleBuffer<BaseControlLoopParameters>& buffer)
      : in_effect_(in_effect), buffer_(buffer) {}

  /// Decides on `config` and rewrites it to what the server shows: the values in effect when
  /// refused, the candidate otherwise. `text`: refused, the messages joined by "; "; first
  /// and reconfigured, describe() of the new set; unchanged, empty.
  ReconfigureOutcome handle(BaseControllerConfig& config, std::string& text);

  /// The last accepted set (the loop's from its next period).
  const BaseControlLoopParameters& inEffect() const { return in_effect_; }

 private:
  BaseControlLoopParameters in_effect_;
  ParameterDoubleBuffer<BaseControlLoopParameters>& buffer_;
  bool started_ = false;  ///< a set was accepted
};

/// base_controller's dynamic_reconfigure server of the live parameters, in its own callback
/// queue and thread: each request goes through LoopReconfigureRequests, logged as
/// "base_controller: reconfiguration refused, ..." (one WARN naming the keys) or "...
/// reconfigured from the next control period: ..." (one INFO). The server starts showing the
/// loaded set. Start-up keys stay as loaded: a restart starts from them.
class LoopReconfigure {
 public:
  LoopReconfigure(const ros::NodeHandle& pnh, const BaseControlLoopParameters& in_effect,
                  ParameterDoubleBuffer<BaseControlLoopParameters>& buffer);
  ~LoopReconfigure();

 private:
  void onRequest(BaseControllerConfig& config);

  LoopReconfigureRequests requests_;
  boost::recursive_mutex mutex_;
  ros::CallbackQueue queue_;
  ros::AsyncSpinner spinner_;
  std::unique_ptr<dynamic_reconfigure::Server<BaseControllerConfig>> server_;
};

}  // namespace diff_drive_can
