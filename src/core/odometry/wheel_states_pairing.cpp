// When the wheels' newest samples make a wheel-states message (wheel_states_pairing.h).
#include "diff_drive_can/core/odometry/wheel_states_pairing.h"

namespace diff_drive_can {

WheelPairing WheelStatesPairing::update(const WheelSampleMark& r, const WheelSampleMark& l) {
  WheelPairing out;
  const bool r_new = r.has_sample && r.sequence != right_sequence_;
  const bool l_new = l.has_sample && l.sequence != left_sequence_;
  out.due = (r_new && l_new) || (r_new && !l.online) || (l_new && !r.online);
  if (!out.due) return out;
  right_sequence_ = r.sequence;
  left_sequence_ = l.sequence;
  out.right_baseline = r.baselines != right_baselines_;
  out.left_baseline = l.baselines != left_baselines_;
  right_baselines_ = r.baselines;
  left_baselines_ = l.baselines;
  return out;
}

}  // namespace diff_drive_can
