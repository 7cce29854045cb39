<!-- rviz with config/diff_drive_can.rviz: the robot model, tf, odometry arrows, the odometry
     trail and the ground truth (simulation). Start it beside sim.launch or base.launch:
       roslaunch diff_drive_can sim.launch &  roslaunch diff_drive_can display.launch -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="rviz_config" default="$(find diff_drive_can)/config/diff_drive_can.rviz"/>
  <group ns="$(arg ns)">
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)" required="true"/>
  </group>
</launch>
