# The CAN link to the two motor controllers, shared by can_driver, base_controller and
# motor_sim (loaded into the robot's namespace). doc/can_protocol.md explains each value.
can:
  interface: can0              # SocketCAN interface (launch arg can_interface overrides)
  right_node_id: 1             # node id of the right wheel's (D) controller, 1..127
  left_node_id: 2              # node id of the left wheel's (E) controller, 1..127
  heartbeat_timeout: 0.35      # [s] controller offline without a heartbeat this long
  feedback_timeout: 0.1        # [s] wheel offline without feedback this long
  max_speed_factor: 1.5        # feedback implying a wheel speed above this × the motor's no-load
                               # speed at supply voltage is rejected (doc/faults.md)
encoder:
  counts_per_revolution: 2048  # encoder counts per MOTOR revolution (after quadrature decoding)
