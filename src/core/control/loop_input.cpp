// base_controller's loop input and the bus-conflict rule (loop_input.h).
#include "diff_drive_can/core/control/loop_input.h"

namespace diff_drive_can {

bool CommandInput::receive(const Eigen::Vector2d& V, int64_t now_mono_ns) {
  V_target = V;
  received_mono_ns = now_mono_ns;
  if (V_target.allFinite()) return true;
  ++rejected;
  return false;
}

std::array<bool, 2> controllersOnline(const std::array<bool, 2>& online, bool bus_conflict) {
  return {{online[0] && !bus_conflict, online[1] && !bus_conflict}};
}

BaseControlInput baseControlInput(const CommandInput& cmd, const std::array<bool, 2>& online,
                                  bool bus_conflict, const MeasuredWheelSpeeds& measured,
                                  int64_t now_mono_ns, double dt) {
  BaseControlInput in;
  in.V_target = cmd.V_target;
  in.has_command = cmd.received_mono_ns != 0;
  in.command_age = 1e-9 * static_cast<double>(now_mono_ns - cmd.received_mono_ns);
  in.controllers_online = controllersOnline(online, bus_conflict);
  in.W_meas = measured.speeds();
  in.W_meas_lag = measured.lags();
  in.W_meas_valid = measured.valid();
  in.dt = dt;
  return in;
}

}  // namespace diff_drive_can
