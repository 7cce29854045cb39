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
  unchanged: joint_to_seed = +1 for both (include/diff_drive_can/config/urdf_geometry.h); a right axis
  of 0 −1 0 would give −1.

  Inertials match the seed's model J_V = diag(m, J_θ) with config/robot.yaml's numbers: total mass
  m = 5.0 kg with its centre of mass on the axle centre (x = y = 0), and J_θ = 0.10 kg·m² about the
  vertical through it, wheels included. Body 4.25 kg with its centre of mass 6 mm ahead of the axle
  (motors, gearboxes and battery sit on and in front of the axle; the box behind is mostly empty),
  wheels 2 x 0.3 kg on the axle, ball caster 0.15 kg at x = -0.17 m: 4.25·0.006 = 0.15·0.17.
  J_θ = body 0.0815545 + 4.25·0.006² + wheels 2·(0.00021 + 0.3·0.15²) + caster 0.0000375 + 0.15·0.17²
      = 0.0815545 + 0.000153 + 0.01392 + 0.0043725 = 0.1 kg·m².
  What the seed's model leaves out (the wheels' spin inertia, the caster's own dynamics, the centre
  of mass height) is listed in doc/model.md; test/unit/urdf_inertials_test.cpp checks the sums.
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

  <!-- Body box 0.30 x 0.22 x 0.10 m, bottom 0.06 m above the ground. Its mass sits 6 mm ahead of
       the axle and towards the rim: about that point Σm·x² = 0.053034, Σm·y² = 0.0285205 (split
       as the box's 0.15² : 0.11²), Σm·z² = 0.0035417 (uniform over the 0.10 m height), so
       izz = Σm(x² + y²) = 0.0815545, ixx = Σm(y² + z²), iyy = Σm(x² + z²). -->
  <link name="base_link">
    <inertial>
      <origin xyz="0.006 0 0.06" rpy="0 0 0"/>
      <mass value="4.25"/>
      <inertia ixx="0.0320622" ixy="0" ixz="0" iyy="0.0565757" iyz="0" izz="0.0815545"/>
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
    <!-- Solid sphere m = 0.15 kg (with its socket): I = 2 m r^2/5. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0000375" ixy="0" ixz="0" iyy="0.0000375" iyz="0" izz="0.0000375"/>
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
