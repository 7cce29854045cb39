<!-- The closed loop on vcan0 that the fault_*.test scenarios (fault_node.cpp) share:
     sim.launch with the package's own CAN timeouts (config/can.yaml: heartbeat 0.35 s, feedback
     0.1 s, so that a 0.6 s silence is an outage), diagnostics every 0.1 s (so that a fault of
     half a second is seen in /diagnostics), and motor_sim respawned when killed. The watchdog and
     the feedback rate are those of drive_sim.launch (user-mode-linux's stalls). -->
<launch>
  <arg name="feedback_rate" default="100"/>
  <include file="$(find diff_drive_can)/launch/sim.launch">
    <arg name="can_interface" value="vcan0"/>
    <arg name="robot_state_publisher" value="false"/>
    <arg name="feedback_rate" value="$(arg feedback_rate)"/>
    <arg name="watchdog_timeout" value="0.3"/>
    <arg name="motor_sim_respawn" value="true"/>
  </include>
  <param name="base_controller/diagnostic_period" value="0.1"/>
</launch>
