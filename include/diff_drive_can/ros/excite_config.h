// excite's start-up configuration (excite_node.cpp): its ROS parameters read once, each value
// logged (node_config.h), checked before the robot moves; the refusal to move without
// --i-am-free-to-move. The rules the values feed are the core's: VoltageExcitation
// (excitation.h) and ExcitationGuard (excitation_guard.h).
#pragma once

#include <ros/ros.h>

#include <string>

#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/identification/excitation_guard.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

struct ExciteConfig {
  RobotParameters robot;            ///< robot_model: the prior the excitation is planned on
  ExcitationParameters excitation;  ///< ~period, ~*_frequency, ~fade_time, the limits × fraction
  ExcitationGuardParameters guard;  ///< ~duration, ~abort_fraction, ~state_timeout, the limits
  double rate = 100.0;              ///< [Hz] ~rate, voltages sent
  double start_timeout = 30.0;      ///< [s] ~start_timeout, waiting for the wheel states
  std::string bag_path;             ///< ~bag
  bool confirmed = false;           ///< --i-am-free-to-move or ~i_am_free_to_move
};

/// Reads robot_model and excite's ~parameters into cfg. False (after a ROS_FATAL per problem)
/// when a value is invalid, ~bag is unset, or the run is not confirmed (the message says what
/// the robot will do and how to confirm).
bool loadExciteConfig(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, int argc, char** argv,
                      ExciteConfig& cfg);

}  // namespace diff_drive_can
