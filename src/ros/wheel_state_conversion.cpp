// MotorDriver channels → WheelState / WheelStates messages (see wheel_state_conversion.h).
#include "diff_drive_can/ros/wheel_state_conversion.h"

#include <algorithm>
#include <cmath>

namespace diff_drive_can {

TicksPerRadian::TicksPerRadian(const RobotParameters& p, double counts_per_rev)
    : right(counts_per_rev * p.motor_right.gear_ratio / (2.0 * M_PI)),
      left(counts_per_rev * p.motor_left.gear_ratio / (2.0 * M_PI)) {}

void toWheelStateMsg(const WheelChannelState& w, double ticks_per_rad, int64_t now_real_ns,
                     WheelState& msg) {
  msg.stamp.fromNSec(static_cast<uint64_t>(std::max<int64_t>(w.stamp_real_ns, 0)));
  msg.ticks = w.ticks;
  msg.position = static_cast<double>(w.position_ticks) / ticks_per_rad;
  msg.velocity = 0.0;
  if (w.has_previous && w.stamp_real_ns > w.previous_stamp_real_ns) {
    msg.velocity = static_cast<double>(w.position_ticks - w.previous_position_ticks) /
                   ticks_per_rad /
                   (1e-9 * static_cast<double>(w.stamp_real_ns - w.previous_stamp_real_ns));
  }
  msg.current = w.current;
  msg.status = w.status;
  msg.counter = w.counter;
  msg.online = w.online(now_real_ns);
  msg.baseline = w.baseline;
}

bool WheelStatesAssembler::update(const MotorDriver& driver, const TicksPerRadian& tpr,
                                  int64_t now_real_ns, WheelStates& out) {
  const WheelChannelState r = driver.right(), l = driver.left();
  const bool r_new = r.has_sample && r.sequence != right_sequence_;
  const bool l_new = l.has_sample && l.sequence != left_sequence_;
  const bool due =
      (r_new && l_new) || (r_new && !l.online(now_real_ns)) || (l_new && !r.online(now_real_ns));
  if (!due) return false;
  right_sequence_ = r.sequence;
  left_sequence_ = l.sequence;
  toWheelStateMsg(r, tpr.right, now_real_ns, out.right);
  toWheelStateMsg(l, tpr.left, now_real_ns, out.left);
  out.right.baseline = r.baselines != right_baselines_;
  out.left.baseline = l.baselines != left_baselines_;
  right_baselines_ = r.baselines;
  left_baselines_ = l.baselines;
  out.header.stamp = std::max(out.right.stamp, out.left.stamp);
  return true;
}

}  // namespace diff_drive_can
