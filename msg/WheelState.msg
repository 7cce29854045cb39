# One wheel's encoder sample as decoded from its controller's feedback frame.
time stamp              # kernel receive time of the feedback frame (SO_TIMESTAMPNS)
int32 ticks             # encoder count, wraps modulo 2^32 (use wrap-safe deltas)
float64 position        # wheel angle since the driver started [rad] (unwrapped ticks)
float64 velocity        # wheel speed from the last two samples [rad/s]
float64 current         # armature current [A]
uint8 status            # controller status bits (doc/can_protocol.md)
uint8 counter           # feedback rolling counter
bool online             # heartbeat and feedback fresh
bool baseline           # a baseline sample came since the previous message: the first, or the
                        # first after the controller restarted (boot) or its heartbeats lapsed
                        # (doc/can_protocol.md); odometry only sets its baseline from it (no
                        # pose jump); late feedback alone is not one
