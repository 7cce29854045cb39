<!-- UMBmark odometry calibration (doc/calibration.md): calibrate_odometry drives `runs` squares
     of `side_length` clockwise and as many counter-clockwise through cmd_vel, by the odometry,
     takes each run's end error from ground_truth (motor_sim's; on a real robot a tracker's),
     and writes the corrected drive/ multipliers to `output`. Beside a running base.launch or
     sim.launch in the same `ns` (it reads their robot_description and drive/); sim:=true starts
     sim.launch itself. It refuses to move without i_am_free_to_move:=true.
     Simulated:  roslaunch diff_drive_can calibrate_odometry.launch sim:=true runs:=1 i_am_free_to_move:=true
     Typed in (end errors measured on the floor, [x0, y0, x1, y1, ...] in m; nothing moves;
     urdf:= loads robot_description and config/drive.yaml when no base is running):
       roslaunch diff_drive_can calibrate_odometry.launch errors_cw:="[-0.97, -2.23]"
                 errors_ccw:="[1.03, -0.62]" urdf:=$(rospack find diff_drive_can)/urdf/diff_drive_can.urdf -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="sim" default="false"/>
  <arg name="can_interface" default="vcan0"/>  <!-- sim:=true -->
  <arg name="i_am_free_to_move" default="false"/>
  <arg name="side_length" default="4.0"/>
  <arg name="runs" default="5"/>
  <arg name="output" default="/tmp/drive_calibration.yaml"/>
  <arg name="errors_cw" default=""/>
  <arg name="errors_ccw" default=""/>
  <arg name="urdf" default=""/>

  <include if="$(arg sim)" file="$(find diff_drive_can)/launch/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="can_interface" value="$(arg can_interface)"/>
  </include>
  <group ns="$(arg ns)">
    <group if="$(eval urdf != '')">
      <param name="robot_description" textfile="$(arg urdf)"/>
      <rosparam command="load" file="$(find diff_drive_can)/config/drive.yaml"/>
    </group>
    <node pkg="diff_drive_can" type="calibrate_odometry" name="calibrate_odometry"
          output="screen" required="true">
      <param name="i_am_free_to_move" value="$(arg i_am_free_to_move)"/>
      <param name="side_length" value="$(arg side_length)"/>
      <param name="runs" value="$(arg runs)"/>
      <param name="output" value="$(arg output)"/>
      <rosparam if="$(eval errors_cw != '')" param="errors/clockwise"
                subst_value="true">$(arg errors_cw)</rosparam>
      <rosparam if="$(eval errors_ccw != '')" param="errors/counter_clockwise"
                subst_value="true">$(arg errors_ccw)</rosparam>
    </node>
  </group>
</launch>
