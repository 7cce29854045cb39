<!-- The closed loop on vcan0 that the drive_*.test scenarios (drive_node.cpp) and
     timeout_disabled.test share: sim.launch (motor_sim + base_controller + odometry), sized for
     user-mode-linux's single slow CPU: fewer frames and no robot_state_publisher (nothing here
     needs the wheel tf), a watchdog and an offline detection that survive its stalls of
     hundreds of ms. The physical tolerances in drive_node.cpp stay as they are. -->
<launch>
  <include file="$(find diff_drive_can)/launch/sim.launch">
    <arg name="can_interface" value="vcan0"/>
    <arg name="robot_state_publisher" value="false"/>
    <arg name="feedback_rate" value="100"/>
    <arg name="watchdog_timeout" value="0.3"/>
  </include>
  <!-- scripts/bench runs the drive scenarios at 1 kHz with DIFF_DRIVE_CAN_TEST_CONTROL_RATE=1000 -->
  <param name="base_controller/control_rate" value="$(optenv DIFF_DRIVE_CAN_TEST_CONTROL_RATE 100)"/>
  <param name="can/heartbeat_timeout" value="1.0"/>
  <param name="can/feedback_timeout" value="0.5"/>
</launch>
