<!-- The whole simulated stack for bench/guest_timing.py: roscore, motor_sim, base_controller and
     odometry on vcan0 (sim.launch, without robot_state_publisher), at `control_rate`.
     latency:=true puts base_controller in open loop (feed-forward only) without acceleration
     limits, so that a command frame's voltage changes exactly in the period that takes a new
     cmd_vel: bench_bus_timing latency finds that frame on the bus. -->
<launch>
  <arg name="control_rate" default="1000"/>
  <arg name="realtime_priority" default="0"/>
  <arg name="latency" default="false"/>
  <include file="$(find diff_drive_can)/launch/sim.launch">
    <arg name="can_interface" value="vcan0"/>
    <arg name="robot_state_publisher" value="false"/>
  </include>
  <param name="base_controller/control_rate" value="$(arg control_rate)"/>
  <param name="base_controller/realtime_priority" value="$(arg realtime_priority)"/>
  <group if="$(arg latency)">
    <param name="base_controller/wheel_speed_controller/open_loop" value="true"/>
    <param name="base_controller/linear/x/has_acceleration_limits" value="false"/>
    <param name="base_controller/angular/z/has_acceleration_limits" value="false"/>
  </group>
</launch>
