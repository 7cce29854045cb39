<!-- Identification run: can_driver (the bus, wheel_voltages in, wheel_states out), excite
     (the bounded multi-sine, recording its topics into `bag`) and bus_recorder (every frame on
     the bus with its kernel stamp into `candump`, what identify fits), with motor_sim behind
     the bus when sim:=true (simulating `truth_model` when given, else robot_model). Never
     together with base.launch: one node commands the bus.
     Real robot: roslaunch diff_drive_can identify.launch can_interface:=can0
                 robot_model:=/path/robot.yaml candump:=/tmp/ident.candump i_am_free_to_move:=true
     then run the identify tool on the candump log (doc/identification.md). -->
<launch>
  <arg name="bag" default="/tmp/identification.bag"/>
  <arg name="candump" default="/tmp/identification.candump"/>
  <arg name="truth_model" default=""/>  <!-- sim:=true: the robot motor_sim simulates -->
  <arg name="can_interface" default="can0"/>
  <arg name="robot_model" default="$(find diff_drive_can)/config/robot.yaml"/>
  <arg name="limits" default="$(find diff_drive_can)/config/base_controller.yaml"/>
  <arg name="duration" default="40"/>
  <arg name="limit_fraction" default="0.8"/>
  <arg name="i_am_free_to_move" default="false"/>
  <arg name="sim" default="false"/>
  <!-- Inside user-mode-linux (scripts/with-vcan) a single slow CPU stalls the nodes for tens
       of ms: sim:=true raises the watchdog and the offline timeouts as the rostests do. -->
  <arg name="watchdog_timeout" default="0.3"/>

  <rosparam command="load" file="$(arg robot_model)" ns="robot_model"/>
  <rosparam command="load" file="$(find diff_drive_can)/config/can.yaml"/>
  <param name="can/interface" value="$(arg can_interface)"/>
  <group if="$(arg sim)">
    <param name="can/heartbeat_timeout" value="1.0"/>
    <param name="can/feedback_timeout" value="0.5"/>
    <node pkg="diff_drive_can" type="motor_sim" name="motor_sim" required="true" output="screen">
      <param name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
      <rosparam if="$(eval truth_model != '')" command="load" file="$(arg truth_model)"
                ns="robot_model"/>
    </node>
  </group>
  <node pkg="diff_drive_can" type="bus_recorder" name="bus_recorder" output="screen">
    <param name="file" value="$(arg candump)"/>
  </node>
  <node pkg="diff_drive_can" type="can_driver" name="can_driver" required="true" output="screen"/>
  <node pkg="diff_drive_can" type="excite" name="excite" required="true" output="screen">
    <rosparam command="load" file="$(arg limits)" ns="limits"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="limit_fraction" value="$(arg limit_fraction)"/>
    <param name="i_am_free_to_move" value="$(arg i_am_free_to_move)"/>
    <param if="$(arg sim)" name="state_timeout" value="2.0"/>
  </node>
</launch>
