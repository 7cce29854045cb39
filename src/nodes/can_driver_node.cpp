// can_driver: the motor-controller bus on its own, a thin ROS wrapper of MotorDriver.
// Data flow: `wheel_voltages` (WheelVoltages) → command frames; feedback frames →
// `wheel_states` (WheelStates, stamped with the kernel receive time). The base_controller
// embeds the same driver in its control loop; use this node to drive the motors directly
// (bring-up, identification runs) — never both on one bus.
// One thread: poll on the socket with a short timeout, then the ROS callbacks.
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <poll.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include "diff_drive_can/can/motor_driver.h"
#include "diff_drive_can/ros/node_config.h"
#include "diff_drive_can/ros/wheel_state_conversion.h"

using namespace diff_drive_can;

int main(int argc, char** argv) {
  ros::init(argc, argv, "can_driver");
  ros::NodeHandle nh;

  RobotParameters robot;
  MotorDriverConfig config;
  double counts_per_rev = 0;
  bool ok = loadRobotModel(nh, robot);
  ok = loadCanLink(nh, config, counts_per_rev) && ok;
  if (!ok) return 1;

  MotorDriver driver(config);
  if (!driver.open()) {
    for (const auto& e : driver.configErrors()) ROS_FATAL("can_driver: %s", e.c_str());
    ROS_FATAL("can_driver: cannot open '%s': %s", config.interface.c_str(),
              driver.status().can.message);
    return 1;
  }
  ROS_INFO("can_driver: controllers %d (right) and %d (left) on %s", config.right_node_id,
           config.left_node_id, config.interface.c_str());

  const TicksPerRadian tpr(robot, counts_per_rev);
  ros::Publisher states_pub = nh.advertise<WheelStates>("wheel_states", 50);
  ros::Subscriber voltages_sub =
      nh.subscribe<WheelVoltages>("wheel_voltages", 10, [&](const WheelVoltages::ConstPtr& msg) {
        const CommandSendResult r =
            driver.sendVoltages(msg->right, msg->left, msg->enable, realtimeNs());
        if (!r.encoded()) {
          ROS_WARN_THROTTLE(1.0, "can_driver: voltages (%g, %g) V not sendable (%s / %s)",
                            msg->right, msg->left, protocol::toString(r.right_codec),
                            protocol::toString(r.left_codec));
        } else if (!r.ok()) {
          ROS_WARN_THROTTLE(1.0, "can_driver: command frames not sent (%s / %s): %s",
                            toString(r.right), toString(r.left), driver.status().can.message);
        }
      });

  WheelStatesAssembler assembler;
  WheelStates states;
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  while (ros::ok()) {
    pollfd pfd{driver.fd(), POLLIN, 0};
    if (pfd.fd >= 0) {
      poll(&pfd, 1, 5);
    } else {
      ros::Duration(0.005).sleep();
    }
    const int64_t now = realtimeNs();
    if (!driver.status().can.sendable()) {
      ROS_WARN_THROTTLE(1.0, "can_driver: %s", driver.status().can.message);
      if (driver.checkLink() == LinkState::up) driver.recover();
    }
    driver.processIncoming(now);
    if (assembler.update(driver, tpr, now, states)) states_pub.publish(states);
    queue->callAvailable(ros::WallDuration(0));
  }
  return 0;
}
