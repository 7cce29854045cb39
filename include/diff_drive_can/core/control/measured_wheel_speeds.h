// The control loop's measurement W_meas = [W_D W_E]ᵀ: one WheelSpeedEstimator per wheel, each
// fed with its own controller's samples (its own counter clock and receive stamps), so one
// wheel's silence never reads as the other's timing. The node (and ClosedLoopSimulation) add
// each wheel's newest accepted sample once per control period.
// Pure: stamps are passed in, no clocks, no allocation, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>

#include "diff_drive_can/core/control/wheel_speed_estimator.h"

namespace diff_drive_can {

class MeasuredWheelSpeeds {
 public:
  /// @pre params.validate() is empty (checked at start-up).
  explicit MeasuredWheelSpeeds(
      const WheelSpeedEstimatorParameters& params = WheelSpeedEstimatorParameters())
      : wheels_{{WheelSpeedEstimator(params), WheelSpeedEstimator(params)}} {}

  /// One sample of wheel `i` (0 = right D, 1 = left E): angle phi [rad], the frame's counter,
  /// its receive stamp [ns], baseline: the angle does not continue the previous ones.
  void addSample(int i, double phi, uint8_t counter, int64_t stamp_ns, bool baseline) {
    wheels_[i].add(phi, counter, stamp_ns, baseline);
  }

  /// W_meas [rad/s] (right, left); a wheel without a valid measurement reads 0.
  Eigen::Vector2d speeds() const { return {wheels_[0].speed(), wheels_[1].speed()}; }
  /// [s] how far each wheel's speed lags its newest sample.
  Eigen::Vector2d lags() const { return {wheels_[0].lag(), wheels_[1].lag()}; }
  /// Both wheels hold a measurement (WheelSpeedEstimator::valid()).
  std::array<bool, 2> valid() const { return {{wheels_[0].valid(), wheels_[1].valid()}}; }
  const WheelSpeedEstimator& wheel(int i) const { return wheels_[i]; }

 private:
  std::array<WheelSpeedEstimator, 2> wheels_;
};

}  // namespace diff_drive_can
