<!-- The main job: the simulated robot on `can_interface` driven through cmd_vel by
     drive_path.py (a 1 m square, then a figure eight), which records odometry and ground truth
     and writes a CSV, a PNG plot and a table. scripts/run_demo runs it on a (v)can bus. -->
<launch>
  <arg name="can_interface" default="vcan0"/>
  <arg name="out_dir" default="/tmp"/>
  <!-- pattern: what drive_path.py drives, "square,figure8", "square" or "figure8" -->
  <arg name="pattern" default="square,figure8"/>
  <!-- inside user-mode-linux a ROS hand-off can stall tens of ms: a watchdog with margin -->
  <arg name="watchdog_timeout" default="0.15"/>
  <!-- bag: a path to record tf, odometry, its path, ground truth and joint states to; "" none -->
  <arg name="bag" default=""/>
  <include file="$(find diff_drive_can)/launch/sim.launch">
    <arg name="can_interface" value="$(arg can_interface)"/>
    <arg name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
    <arg name="feedback_rate" value="100"/>
  </include>
  <param name="can/heartbeat_timeout" value="1.0"/>
  <param name="can/feedback_timeout" value="0.5"/>
  <node pkg="diff_drive_can" type="drive_path.py" name="drive_path" required="true" output="screen">
    <param name="wait_timeout" value="240"/>
    <param name="pattern" value="$(arg pattern)"/>
    <param name="csv" value="$(arg out_dir)/diff_drive_can_run.csv"/>
    <param name="png" value="$(arg out_dir)/diff_drive_can_run.png"/>
  </node>
  <node if="$(eval arg('bag') != '')" pkg="rosbag" type="record" name="record"
        args="-O $(arg bag) /tf /tf_static /odom /odom_path /ground_truth /joint_states"/>
</launch>
