<!-- The simulated robot: motor_sim (two simulated motor controllers and the robot's dynamics)
     on `can_interface` (default vcan0) plus everything of base.launch, in namespace `ns`.
     Two robots under one roscore: ns:=robot1 can_interface:=vcan0 tf_prefix:=robot1/ and
     ns:=robot2 can_interface:=vcan1 tf_prefix:=robot2/. -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="can_interface" default="vcan0"/>
  <arg name="tf_prefix" default=""/>
  <arg name="identified" default=""/>  <!-- a YAML file with the identified: block of `identify` -->
  <arg name="ground_truth_tf" default="false"/>
  <arg name="robot_state_publisher" default="true"/>
  <arg name="online_identification" default="false"/>  <!-- base.launch: identify_online -->
  <arg name="feedback_rate" default="200"/>
  <arg name="watchdog_timeout" default="0.05"/>
  <!-- true: motor_sim is restarted 1 s after it dies (a controller power cycle, for the fault
       tests) instead of taking the launch down with it (required) -->
  <arg name="motor_sim_respawn" default="false"/>

  <include file="$(find diff_drive_can)/launch/base.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="can_interface" value="$(arg can_interface)"/>
    <arg name="tf_prefix" value="$(arg tf_prefix)"/>
    <arg name="identified" value="$(arg identified)"/>
    <arg name="robot_state_publisher" value="$(arg robot_state_publisher)"/>
    <arg name="online_identification" value="$(arg online_identification)"/>
  </include>
  <group ns="$(arg ns)">
    <node pkg="diff_drive_can" type="motor_sim" name="motor_sim" output="screen" required="true"
          unless="$(arg motor_sim_respawn)">
      <param name="publish_tf" value="$(arg ground_truth_tf)"/>
      <param name="feedback_rate" value="$(arg feedback_rate)"/>
      <param name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
      <param name="world_frame" value="$(arg tf_prefix)odom"/>
      <param name="ground_truth_frame" value="$(arg tf_prefix)ground_truth"/>
    </node>
    <node pkg="diff_drive_can" type="motor_sim" name="motor_sim" output="screen" respawn="true"
          respawn_delay="1" if="$(arg motor_sim_respawn)">
      <param name="publish_tf" value="$(arg ground_truth_tf)"/>
      <param name="feedback_rate" value="$(arg feedback_rate)"/>
      <param name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
      <param name="world_frame" value="$(arg tf_prefix)odom"/>
      <param name="ground_truth_frame" value="$(arg tf_prefix)ground_truth"/>
    </node>
  </group>
</launch>
