# One period of base_controller: the limited reference, the wheel-speed setpoints, the
# measurement and the voltages sent. header.stamp: the period's time (CLOCK_REALTIME, the
# clock of the kernel receive stamps).
Header header
float64 linear_ref      # v_ref after the limiter [m/s]
float64 angular_ref     # ω_ref after the limiter [rad/s]
float64 right_speed_ref # ω_D setpoint, ᵂT_V·V_ref [rad/s]
float64 left_speed_ref  # ω_E setpoint [rad/s]
float64 right_speed     # measured ω_D [rad/s]
float64 left_speed      # measured ω_E [rad/s]
float64 right_feedforward  # E_ff,D [V]
float64 left_feedforward   # E_ff,E [V]
float64 right_voltage   # e_D sent [V]
float64 left_voltage    # e_E sent [V]
bool enable             # the Enable flag sent; false: a controller offline, 0 V with Enable = 0
                        # and the loss reaction's Brake flags below
bool right_brake        # the Brake flag sent (on_controller_loss: brake while offline)
bool left_brake
bool right_saturated    # |E_D| hit the supply voltage
bool left_saturated
bool cmd_vel_timed_out
