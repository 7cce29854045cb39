// The encoder's scale on each wheel: ticks per wheel radian = counts_per_rev·gear_ratio/(2π)
// (counts per MOTOR revolution after quadrature, times the motor revolutions per wheel
// revolution). The one conversion the driver's consumers use between ticks and wheel angles.
// Pure.
#pragma once

#include <cmath>

#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Encoder ticks per wheel radian of each wheel [tick/rad].
struct TicksPerRadian {
  double right = 0.0, left = 0.0;
  TicksPerRadian(const RobotParameters& p, double counts_per_rev)
      : right(counts_per_rev * p.motor_right.gear_ratio / (2.0 * M_PI)),
        left(counts_per_rev * p.motor_left.gear_ratio / (2.0 * M_PI)) {}
};

}  // namespace diff_drive_can
