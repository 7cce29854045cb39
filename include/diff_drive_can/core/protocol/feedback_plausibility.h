// Plausibility of one motor controller's encoder feedback (doc/faults.md): a frame on the
// bus is a claim, checked against the last sample accepted from the same controller before
// odometry or the controller see it. Pure functions, no sockets, no clock.
//
//   stamp       the kernel receive stamp must advance
//   counter     within counter_window_ns of the last sample the rolling counter must move
//               forward by 1..127 (a repeat with other ticks, or a step back, is a second
//               sender or a replay); across longer gaps the counter may have wrapped and
//               is not judged
//   tick rate   |Δticks| ≤ max_ticks_per_second·(Δt + jitter_s), the physical bound: the
//               wheel cannot have turned faster than its motor's no-load speed allows
#pragma once

#include <cstdint>

#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {

struct FeedbackPlausibilityLimits {
  /// [tick/s] bound on the wheel's encoder rate; 0 leaves the rate unchecked.
  double max_ticks_per_second = 0.0;
  /// [s] receive-time jitter allowed on top of the stamps' Δt (frames that queued in the
  /// kernel or the adapter arrive closer together than they were sent).
  double jitter_s = 0.02;
  /// [ns] gaps up to this long have a meaningful counter (less than 128 feedback periods).
  int64_t counter_window_ns = 100000000;
};

enum class FeedbackVerdict : uint8_t {
  plausible,
  duplicate,            ///< same counter and ticks as the last sample: the same frame again
  stamp_not_advancing,  ///< receive stamp at or before the last sample's
  counter_repeated,     ///< same counter, other ticks: a second sender on this id?
  counter_backwards,    ///< the counter stepped back: a replay or a second sender
  tick_rate,            ///< the tick step implies a wheel speed above the physical bound
};
const char* toString(FeedbackVerdict verdict);

/// The sample a new one is judged against.
struct FeedbackReference {
  int32_t ticks = 0;
  uint8_t counter = 0;
  int64_t stamp_real_ns = 0;  ///< kernel receive stamp [ns, realtime]
};

/// Judges `sample`, received at stamp_real_ns [ns, realtime], against `reference`.
FeedbackVerdict checkFeedback(const FeedbackReference& reference,
                              const protocol::EncoderFeedback& sample, int64_t stamp_real_ns,
                              const FeedbackPlausibilityLimits& limits);

/// No-load speed of a wheel's motor at voltage E [V], wheel side [rad/s]: at rest of load
/// (τ = 0, W' = 0) E = ρ⁻¹·i + K_W·W and K_W·i = β_W·W give W₀ = ρ·K_W·E / (ρ·K_W² + β_W).
double noLoadWheelSpeed(const MotorParameters& motor, double E);

/// The physical bound on either wheel's encoder rate [tick/s]: factor × the faster wheel's
/// no-load speed at the supply voltage × its ticks per wheel radian (counts per motor
/// revolution × gear ratio / 2π).
double maxEncoderTickRate(const RobotParameters& p, double counts_per_motor_rev, double factor);

/// The largest |Δticks| that checkFeedback accepts over dt_s [s] (∞ when the rate is unchecked).
double maxPlausibleTickStep(const FeedbackPlausibilityLimits& limits, double dt_s);

}  // namespace diff_drive_can
