<!-- The parameters base.launch gives base_controller, in the current namespace, without
     starting anything: the start-up failure tests (startup_*.test) put one bad value on top
     and run the node themselves (startup_failure_test.py) to see it refuse and exit. -->
<launch>
  <arg name="urdf" default="$(find diff_drive_can)/urdf/diff_drive_can.urdf"/>
  <param name="robot_description" textfile="$(arg urdf)"/>
  <rosparam command="load" file="$(find diff_drive_can)/config/robot.yaml" ns="robot_model"/>
  <rosparam command="load" file="$(find diff_drive_can)/config/can.yaml"/>
  <rosparam command="load" file="$(find diff_drive_can)/config/drive.yaml"/>
  <param name="can/interface" value="vcan0"/>
  <rosparam command="load" file="$(find diff_drive_can)/config/base_controller.yaml"
            ns="base_controller"/>
</launch>
