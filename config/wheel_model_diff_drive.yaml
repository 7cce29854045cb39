# The seed's wheel model of the package's differential drive: config/robot.yaml's r = 0.05 m,
# b = 0.30 m, and the ball caster of urdf/diff_drive_can.urdf (names = its joints, so
#   wheel_model config/wheel_model_diff_drive.yaml
#   wheel_model --urdf urdf/diff_drive_can.urdf
# print the same model).
#
# A YAML list of wheels. Units: angles in degrees, lengths in metres.
#   name      label used in the output
#   type      fixed | steered | castor | swedish | spherical
#   l         [m]   distance from the robot origin to the vertical axis through the contact point
#   phi       [deg] φ, azimuth of the contact point in the robot frame (x forward, y left)
#   alpha     [deg] α, axle to the line of length l (current α(t) for steered and castor wheels)
#   r         [m]   wheel radius
#   beta      [deg] β, roller axis to wheel plane (swedish; 0 = "90° Swedish wheel")
#   r_rp      [m]   roller radius (swedish)
#   d         [m]   castor offset: contact point = steering axis + d·[sin(φ+α), −cos(φ+α)]
#   measured  true (default) when ω_r is a forward-kinematics input; false for passive wheels
# Seed, "Exemplo": φ_D = −90°, α_D = 180°, l_D = b/2; φ_E = 90°, α_E = 0°, l_E = b/2.
- name: right_wheel_joint
  type: fixed
  l: 0.15
  phi: -90
  alpha: 180
  r: 0.05
- name: left_wheel_joint
  type: fixed
  l: 0.15
  phi: 90
  alpha: 0
  r: 0.05
- name: caster_wheel_joint
  type: spherical
  l: 0.17
  phi: 180
  r: 0.025
  measured: false
