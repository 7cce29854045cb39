# The seed's model parameters for the package's small differential-drive robot.
# Key paths are the same on the ROS parameter server, under robot_model/ in the robot's
# namespace (e.g. robot_model/motors/right/resistance).
geometry:
  wheel_radius_right: 0.05     # r_D [m]
  wheel_radius_left: 0.05      # r_E [m]
  wheel_separation: 0.30       # b [m], contact point to contact point
body:
  mass: 5.0                    # m [kg], the whole robot, wheels included
  inertia: 0.10                # J_θ [kg·m²], the whole robot (wheels included, not their spin)
                               # about the vertical axis through the axle centre, where the
                               # seed's model puts the centre of mass (doc/model.md)
  linear_friction: 0.5         # β_L [N·s/m]
  angular_friction: 0.05       # β_θ [N·m·s/rad]
motors:                        # motor-shaft (datasheet) values; the gear ratio refers them to the wheel
  right:
    resistance: 2.0            # 1/ρ_D [Ω]
    torque_constant: 0.02      # K_D [N·m/A] = [V·s/rad]
    rotor_inertia: 1.0e-5      # J_D [kg·m²]
    viscous_friction: 1.0e-5   # β_D [N·m·s/rad]
    gear_ratio: 20.0           # motor revolutions per wheel revolution
  left:
    resistance: 2.0
    torque_constant: 0.02
    rotor_inertia: 1.0e-5
    viscous_friction: 1.0e-5
    gear_ratio: 20.0
supply_voltage: 12.0           # battery voltage, |E| limit [V]
