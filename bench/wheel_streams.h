// Wheel streams for the odometry benchmarks: paths made of segments of constant twist or
// constant acceleration (circle, square with turns on the spot, figure eight, steps, ramps),
// their exact pose in closed form, and the wheel angles an ideal or a quantised encoder
// reports at the sample instants. The reference is long double, the estimators see double.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {
namespace bench {

/// One piece of a path: twist V = [v ω]ᵀ + [a α]ᵀ·τ for τ in [0, duration].
struct Segment {
  double duration;     ///< [s]
  double v;            ///< linear speed at the start [m/s]
  double omega;        ///< angular speed at the start [rad/s]
  double a = 0.0;      ///< linear acceleration [m/s²]
  double alpha = 0.0;  ///< angular acceleration [rad/s²]
};

struct Path {
  std::string name;
  std::vector<Segment> segments;  ///< driven one after the other; standstill after the last
  double duration() const;        ///< [s]
  double length() const;  ///< path length ∫|v|dt [m] (segments with a = 0 or no sign change)
};

struct ExactPose {
  long double x = 0, y = 0, theta = 0;  ///< [m], [m], [rad] (θ not wrapped)
};

/// Robot geometry of config/robot.yaml: r_D = r_E = 0.05 m, b = 0.30 m.
DiffDriveGeometry benchGeometry();
/// The simulator's encoders: 2048 counts per motor revolution × gear ratio 20 [counts/rev].
constexpr double kSimulatorCountsPerWheelRev = 2048.0 * 20.0;

Path circlePath(double length, double v);                    ///< one full circle
Path squarePath(double length, double v, double turn_rate);  ///< 4 sides, turns on the spot
Path figureEightPath(double length, double v);               ///< two circles, opposite turns

/// Twist [v ω] at time t [s] after the path's start (0 before it and after its end).
std::array<long double, 2> twistAt(const Path& path, long double t);
/// Pose at time t [s] after the start, in closed form: arcs of constant twist, straight lines
/// with constant acceleration (a segment with both ω ≠ 0 and a ≠ 0 or α ≠ 0 is not supported).
ExactPose poseAt(const Path& path, long double t);
/// Wheel angles [φ_D φ_E] [rad] at time t: ᵂT_V applied to the travelled [s θ].
std::array<long double, 2> wheelAnglesAt(const Path& path, const DiffDriveGeometry& g,
                                         long double t);

struct WheelSample {
  int64_t stamp_ns;  ///< sample instant [ns]
  double phi_D;      ///< right wheel angle [rad], absolute
  double phi_E;      ///< left wheel angle [rad], absolute
};

struct StreamOptions {
  double rate_hz = 100.0;       ///< samples per second (1e9/rate an integer number of ns)
  double start_delay = 0.0;     ///< the path starts this long after sample 0 [s]
  double tail = 0.5;            ///< standstill sampled after the path's end [s]
  double counts_per_rev = 0.0;  ///< encoder counts per wheel revolution; 0: exact angles
  double phase_counts = 0.0;    ///< initial encoder position [counts] (quantisation phase)
};

/// Samples k = 0, 1, ... at t_k = k/rate until start_delay + duration + tail; the path's time
/// is t_k − start_delay. Quantised: φ = floor(φ_true·cpr/2π + phase)·2π/cpr.
std::vector<WheelSample> sampleWheels(const Path& path, const DiffDriveGeometry& g,
                                      const StreamOptions& options);

/// Path time [s] of sample k of a stream made with these options.
long double pathTime(const StreamOptions& options, std::size_t k);

}  // namespace bench
}  // namespace diff_drive_can
