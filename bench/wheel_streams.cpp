// Wheel streams for the odometry benchmarks: closed-form poses and wheel angles of paths made
// of constant-twist and constant-acceleration segments, sampled exactly or quantised.
#include "wheel_streams.h"

#include <cmath>

namespace diff_drive_can {
namespace bench {

namespace {

constexpr long double kPiL = 3.141592653589793238462643383279502884L;

/// Travelled path length s and heading change θ over τ [s] of one segment.
void travelled(const Segment& seg, long double tau, long double& s, long double& theta) {
  s = seg.v * tau + 0.5L * seg.a * tau * tau;
  theta = seg.omega * tau + 0.5L * seg.alpha * tau * tau;
}

/// Pose after τ [s] of one segment started at `start`.
ExactPose advance(const ExactPose& start, const Segment& seg, long double tau) {
  ExactPose p = start;
  long double s, dtheta;
  travelled(seg, tau, s, dtheta);
  if (seg.omega == 0.0 && seg.alpha == 0.0) {  // straight line (any acceleration)
    p.x += s * std::cos(start.theta);
    p.y += s * std::sin(start.theta);
  } else if (seg.a == 0.0 && seg.alpha == 0.0) {  // arc of constant twist, R = v/ω
    const long double R = static_cast<long double>(seg.v) / seg.omega;
    p.x += R * (std::sin(start.theta + dtheta) - std::sin(start.theta));
    p.y -= R * (std::cos(start.theta + dtheta) - std::cos(start.theta));
  }  // else: not supported (see poseAt); the pose stays at the segment's start
  p.theta += dtheta;
  return p;
}

}  // namespace

double Path::duration() const {
  double t = 0.0;
  for (const Segment& s : segments) t += s.duration;
  return t;
}

double Path::length() const {
  long double l = 0.0L;
  for (const Segment& seg : segments) {
    long double s, theta;
    travelled(seg, seg.duration, s, theta);
    l += std::fabs(s);
  }
  return static_cast<double>(l);
}

DiffDriveGeometry benchGeometry() {
  DiffDriveGeometry g;
  g.r_D = 0.05;
  g.r_E = 0.05;
  g.b = 0.30;
  return g;
}

Path circlePath(double length, double v) {
  return Path{"circle", {Segment{length / v, v, static_cast<double>(2.0L * kPiL * v / length)}}};
}

Path squarePath(double length, double v, double turn_rate) {
  Path p{"square", {}};
  const double side = length / 4.0;
  for (int i = 0; i < 4; ++i) {
    p.segments.push_back(Segment{side / v, v, 0.0});
    p.segments.push_back(Segment{static_cast<double>(kPiL / 2.0L / turn_rate), 0.0, turn_rate});
  }
  return p;
}

Path figureEightPath(double length, double v) {
  const double loop = length / 2.0;
  const double omega = static_cast<double>(2.0L * kPiL * v / loop);
  return Path{"figure eight", {Segment{loop / v, v, omega}, Segment{loop / v, v, -omega}}};
}

std::array<long double, 2> twistAt(const Path& path, long double t) {
  if (t < 0.0L) return {0.0L, 0.0L};
  for (const Segment& seg : path.segments) {
    if (t < seg.duration) return {seg.v + seg.a * t, seg.omega + seg.alpha * t};
    t -= seg.duration;
  }
  return {0.0L, 0.0L};
}

ExactPose poseAt(const Path& path, long double t) {
  ExactPose p;
  if (t <= 0.0L) return p;
  for (const Segment& seg : path.segments) {
    if (t < seg.duration) return advance(p, seg, t);
    p = advance(p, seg, seg.duration);
    t -= seg.duration;
  }
  return p;
}

std::array<long double, 2> wheelAnglesAt(const Path& path, const DiffDriveGeometry& g,
                                         long double t) {
  long double s_total = 0.0L, theta_total = 0.0L;
  for (const Segment& seg : path.segments) {
    if (t <= 0.0L) break;
    const long double tau = t < seg.duration ? t : static_cast<long double>(seg.duration);
    long double s, theta;
    travelled(seg, tau, s, theta);
    s_total += s;
    theta_total += theta;
    t -= seg.duration;
  }
  return {(s_total + 0.5L * g.b * theta_total) / g.r_D,
          (s_total - 0.5L * g.b * theta_total) / g.r_E};
}

long double pathTime(const StreamOptions& options, std::size_t k) {
  const int64_t period_ns = std::llround(1e9 / options.rate_hz);
  return static_cast<long double>(k) * period_ns * 1e-9L - options.start_delay;
}

std::vector<WheelSample> sampleWheels(const Path& path, const DiffDriveGeometry& g,
                                      const StreamOptions& options) {
  const int64_t period_ns = std::llround(1e9 / options.rate_hz);
  const long double end = options.start_delay + path.duration() + options.tail;
  const long double counts_per_rad = options.counts_per_rev / (2.0L * kPiL);
  std::vector<WheelSample> out;
  for (std::size_t k = 0; static_cast<long double>(k) * period_ns * 1e-9L <= end; ++k) {
    std::array<long double, 2> phi = wheelAnglesAt(path, g, pathTime(options, k));
    if (options.counts_per_rev > 0.0) {
      for (long double& p : phi)
        p = std::floor(p * counts_per_rad + options.phase_counts) / counts_per_rad;
    }
    out.push_back(WheelSample{static_cast<int64_t>(k) * period_ns, static_cast<double>(phi[0]),
                              static_cast<double>(phi[1])});
  }
  return out;
}

}  // namespace bench
}  // namespace diff_drive_can
