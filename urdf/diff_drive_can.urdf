<?xml version="1.0"?>
<!--
  diff_drive_can: the small differential-drive robot of config/robot.yaml, plain URDF (no xacro).

  Frames: base_footprint on the ground under the axle centre (the seed's robot frame: x forward,
  y left, z up); base_link 0.05 m above it on the axle. Wheels: r = 0.05 m (r_D, r_E), width
  0.03 m, centres at y = -0.15 m (right, D) and +0.15 m (left, E): b = 0.30 m contact to contact.
  A ball caster behind the axle (x = -0.17 m) makes the robot stand.

  Wheel joint axes: both 0 1 0 (+y). A positive joint velocity ω spins a wheel about +y; its
  contact point, at −r·ẑ from the centre, moves at ω·ŷ × (−r·ẑ) = −ω·r·x̂ relative to the centre,
  so without slip the centre (and the robot) moves at +ω·r·x̂: a positive joint velocity drives
  FORWARD, on both sides. The joint velocities are the seed's ω_D (right) and ω_E (left)
  unchanged: joint_to_seed = +1 for both (include/diff_drive_can/urdf_geometry.h); a right axis
  of 0 −1 0 would give −1.

  Inertials add up to config/robot.yaml: m = 5.0 kg and J_θ = 0.10 kg·m² about the vertical
  through the axle centre (body 4.3 kg at x = -0.05 m, wheels 2 x 0.3 kg, caster 0.1 kg; checked in
  test/unit/urdf_geometry_test.cpp).
-->
<robot name="diff_drive_can">
  <material name="body_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="caster_steel"><color rgba="0.80 0.80 0.82 1"/></material>

  <link name="base_footprint"/>

  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>

  <!-- Body box 0.30 x 0.22 x 0.10 m, bottom 0.06 m above the ground; mass towards its rim. -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.05 0 0.06" rpy="0 0 0"/>
      <mass value="4.3"/>
      <inertia ixx="0.029" ixy="0" ixz="0" iyy="0.0445" iyz="0" izz="0.072415"/>
    </inertial>
    <visual name="body">
      <origin xyz="-0.05 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.30 0.22 0.10"/></geometry>
      <material name="body_grey"/>
    </visual>
    <visual name="caster_mount">
      <origin xyz="-0.17 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.01"/></geometry>
      <material name="caster_steel"/>
    </visual>
    <collision name="body">
      <origin xyz="-0.05 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.30 0.22 0.10"/></geometry>
    </collision>
  </link>

  <!-- Right wheel (D). Cylinder axis z turned onto the joint axis by roll = pi/2. -->
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="right_wheel">
    <!-- Solid cylinder m = 0.3 kg: I_axis = m r^2/2, I_diameter = m (3 r^2 + h^2)/12. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.000375" iyz="0" izz="0.00021"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
    </collision>
  </link>

  <!-- Left wheel (E). -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.000375" iyz="0" izz="0.00021"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
    </collision>
  </link>

  <!-- Ball caster: sphere r = 0.025 m touching the ground (the seed's spherical wheel). -->
  <joint name="caster_wheel_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_wheel"/>
    <origin xyz="-0.17 0 -0.025" rpy="0 0 0"/>
  </joint>
  <link name="caster_wheel">
    <!-- Solid sphere m = 0.1 kg: I = 2 m r^2/5. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000025" ixy="0" ixz="0" iyy="0.000025" iyz="0" izz="0.000025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="caster_steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
</robot>
