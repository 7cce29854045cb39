<!-- identify_online beside the closed loop of drive_sim.launch (motor_sim + base_controller on
     vcan0), for identify_online_*.test. drifted:=true gives identify_online (and only it) a model
     50 % off the simulated robot: config/robot.yaml under /drifted_model with an identified:
     block M_V·1.5, B_V·0.5 (robot.yaml's M_V = diag(8.2 kg, 0.172 kg·m²), B_V = diag(67.7 N·s/m,
     1.562 N·m·s/rad), doc/model.md), read through a remap of robot_model. min_updates: 1000
     rows, 10 s of motor_sim's 100 Hz feedback here. -->
<launch>
  <arg name="drifted" default="false"/>
  <include file="$(find diff_drive_can)/test/rostest/drive_sim.launch"/>
  <group if="$(arg drifted)">
    <rosparam command="load" file="$(find diff_drive_can)/config/robot.yaml" ns="drifted_model"/>
    <rosparam ns="drifted_model/identified">
      M_V: [12.3, 0.0, 0.0, 0.258]
      B_V: [33.85, 0.0, 0.0, 0.781]
    </rosparam>
  </group>
  <node pkg="diff_drive_can" type="identify_online" name="identify_online" required="true"
        output="screen">
    <param name="min_updates" value="1000"/>
    <remap if="$(arg drifted)" from="robot_model" to="drifted_model"/>
  </node>
</launch>
