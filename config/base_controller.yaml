# base_controller parameters (private namespace). Limits in diff_drive_controller's style.
control_rate: 100.0            # [Hz] control loop (works at 1000 natively)
cmd_vel_timeout: 0.5           # [s] no cmd_vel this long → ramp to 0; 0 disables the timeout
publish_cmd: true              # publish the limited command on cmd_vel_out (TwistStamped)
preserve_turning_radius: true  # scale v and ω together when a velocity limit cuts in
measured_velocity_window: 0.02 # [s] window of the measured wheel speeds for the PI loop
standstill_speed: 0.05         # [rad/s] |W| below this with V_ref = 0 counts as standstill
on_controller_loss: brake      # brake | coast: what both controllers get while one is offline
                               # (lapsed heartbeat/feedback, implausible feedback, bus conflict)
linear:
  x:
    has_velocity_limits: true
    max_velocity: 0.6          # [m/s]
    min_velocity: -0.6
    has_acceleration_limits: true
    max_acceleration: 0.8      # [m/s²]
    min_acceleration: -0.8
    has_jerk_limits: false
    max_jerk: 5.0              # [m/s³]
    min_jerk: -5.0
angular:
  z:
    has_velocity_limits: true
    max_velocity: 2.0          # [rad/s]
    min_velocity: -2.0
    has_acceleration_limits: true
    max_acceleration: 3.0      # [rad/s²]
    min_acceleration: -3.0
    has_jerk_limits: false
    max_jerk: 20.0             # [rad/s³]
    min_jerk: -20.0
wheel_speed_controller:
  kp: 0.5                      # [V·s/rad]
  ki: 5.0                      # [V/rad]
  open_loop: false             # feed-forward only
