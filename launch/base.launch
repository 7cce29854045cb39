<!-- The real robot: base_controller (owns the CAN socket), odometry and robot_state_publisher
     in namespace `ns`, talking to the motor controllers on `can_interface`.
     Bring the bus up first: ip link set can0 type can bitrate 1000000 restart-ms 100 && ip link set up can0 -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="can_interface" default="can0"/>
  <arg name="robot_model" default="$(find diff_drive_can)/config/robot.yaml"/>
  <arg name="urdf" default="$(find diff_drive_can)/urdf/diff_drive_can.urdf"/>
  <arg name="enable_odom_tf" default="true"/>
  <arg name="tf_prefix" default=""/>
  <arg name="identified" default=""/>  <!-- a YAML file with the identified: block of `identify` -->
  <arg name="robot_state_publisher" default="true"/>
  <!-- true: identify_online estimates M_V, B_V on the live wheel_states and controller_state and
       WARNs on /diagnostics when they drift from the model in use (doc/identification.md,
       "Online estimate") -->
  <arg name="online_identification" default="false"/>

  <group ns="$(arg ns)">
    <param name="robot_description" textfile="$(arg urdf)"/>
    <rosparam command="load" file="$(arg robot_model)" ns="robot_model"/>
    <rosparam if="$(eval identified != '')" command="load" file="$(arg identified)" ns="robot_model"/>
    <rosparam command="load" file="$(find diff_drive_can)/config/can.yaml"/>
    <rosparam command="load" file="$(find diff_drive_can)/config/drive.yaml"/>
    <param name="can/interface" value="$(arg can_interface)"/>

    <node pkg="diff_drive_can" type="base_controller" name="base_controller" required="true" output="screen">
      <rosparam command="load" file="$(find diff_drive_can)/config/base_controller.yaml"/>
    </node>
    <node pkg="diff_drive_can" type="odometry" name="odometry" required="true" output="screen">
      <param name="odom_frame_id" value="$(arg tf_prefix)odom"/>
      <param name="base_frame_id" value="$(arg tf_prefix)base_footprint"/>
      <param name="enable_odom_tf" value="$(arg enable_odom_tf)"/>
    </node>
    <node if="$(arg online_identification)" pkg="diff_drive_can" type="identify_online"
          name="identify_online" output="screen"/>
    <node if="$(arg robot_state_publisher)" pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
      <param name="tf_prefix" value="$(arg tf_prefix)"/>
    </node>
  </group>
</launch>
