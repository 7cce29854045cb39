// MotorDriver channels → WheelState / WheelStates messages (see wheel_state_conversion.h).
#include "diff_drive_can/ros/wheel_state_conversion.h"

#include <algorithm>
#include <cmath>

namespace diff_drive_can {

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

namespace {

WheelSampleMark markOf(const WheelChannelState& w, int64_t now_real_ns) {
  WheelSampleMark m;
  m.has_sample = w.has_sample;
  m.sequence = w.sequence;
  m.baselines = w.baselines;
  m.online = w.online(now_real_ns);
  return m;
}

}  // namespace

bool WheelStatesAssembler::update(const MotorDriver& driver, const TicksPerRadian& tpr,
                                  int64_t now_real_ns, WheelStates& out) {
  const WheelChannelState r = driver.right(), l = driver.left();
  const WheelPairing pair = pairing_.update(markOf(r, now_real_ns), markOf(l, now_real_ns));
  if (!pair.due) return false;
  toWheelStateMsg(r, tpr.right, now_real_ns, out.right);
  toWheelStateMsg(l, tpr.left, now_real_ns, out.left);
  out.right.baseline = pair.right_baseline;
  out.left.baseline = pair.left_baseline;
  out.header.stamp = std::max(out.right.stamp, out.left.stamp);
  return true;
}

}  // namespace diff_drive_can
