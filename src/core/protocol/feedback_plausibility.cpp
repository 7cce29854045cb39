// Plausibility of encoder feedback against the last accepted sample: see
// feedback_plausibility.h.
#include "diff_drive_can/core/protocol/feedback_plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace diff_drive_can {

const char* toString(FeedbackVerdict verdict) {
  switch (verdict) {
    case FeedbackVerdict::plausible:
      return "plausible";
    case FeedbackVerdict::duplicate:
      return "duplicate";
    case FeedbackVerdict::stamp_not_advancing:
      return "receive stamp not advancing";
    case FeedbackVerdict::counter_repeated:
      return "counter repeated with other ticks";
    case FeedbackVerdict::counter_backwards:
      return "counter stepped back";
    case FeedbackVerdict::tick_rate:
      return "tick step above the physical wheel speed";
  }
  return "unknown";
}

double noLoadWheelSpeed(const MotorParameters& motor, double E) {
  const WheelMotor w = wheelSideMotor(motor);
  return w.rho * w.K * E / (w.rho * w.K * w.K + w.beta);
}

double maxEncoderTickRate(const RobotParameters& p, double counts_per_motor_rev, double factor) {
  double bound = 0.0;
  for (const MotorParameters* m : {&p.motor_right, &p.motor_left}) {
    const double ticks_per_rad = counts_per_motor_rev * m->gear_ratio / (2.0 * M_PI);
    bound = std::max(bound, factor * noLoadWheelSpeed(*m, p.supply_voltage) * ticks_per_rad);
  }
  return bound;
}

double maxPlausibleTickStep(const FeedbackPlausibilityLimits& limits, double dt_s) {
  if (!(limits.max_ticks_per_second > 0.0)) return std::numeric_limits<double>::infinity();
  return limits.max_ticks_per_second * (dt_s + limits.jitter_s);
}

FeedbackVerdict checkFeedback(const FeedbackReference& reference,
                              const protocol::EncoderFeedback& sample, int64_t stamp_real_ns,
                              const FeedbackPlausibilityLimits& limits) {
  const int64_t dt_ns = stamp_real_ns - reference.stamp_real_ns;
  const int32_t step = protocol::tickDelta(sample.ticks, reference.ticks);
  if (dt_ns <= limits.counter_window_ns) {
    const uint8_t advance = static_cast<uint8_t>(sample.counter - reference.counter);
    if (advance == 0) {
      return step == 0 ? FeedbackVerdict::duplicate : FeedbackVerdict::counter_repeated;
    }
    if (advance >= 128) return FeedbackVerdict::counter_backwards;
  }
  if (dt_ns <= 0) return FeedbackVerdict::stamp_not_advancing;
  const double dt_s = static_cast<double>(dt_ns) * 1e-9;
  if (std::abs(static_cast<double>(step)) > maxPlausibleTickStep(limits, dt_s)) {
    return FeedbackVerdict::tick_rate;
  }
  return FeedbackVerdict::plausible;
}

}  // namespace diff_drive_can
