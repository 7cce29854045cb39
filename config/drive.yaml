# Drive geometry and its calibration, shared by base_controller and odometry (robot namespace,
# `drive/`). Geometry comes from robot_description (as diff_drive_controller does); a value
# > 0 here overrides the URDF's, and the multipliers calibrate what is used.
drive:
  right_wheel: right_wheel_joint     # URDF joint of the right (D) wheel
  left_wheel: left_wheel_joint       # URDF joint of the left (E) wheel
  base_frame_id: base_link           # URDF link the geometry is expressed in (x forward, z up)
  wheel_separation: 0.0              # [m] b override; 0: from the URDF
  wheel_radius: 0.0                  # [m] r_D = r_E override; 0: from the URDF
  wheel_separation_multiplier: 1.0   # b used = b · this
  wheel_radius_multiplier: 1.0       # both radii · this
  right_wheel_radius_multiplier: 1.0 # r_D · this (after wheel_radius_multiplier)
  left_wheel_radius_multiplier: 1.0  # r_E · this
