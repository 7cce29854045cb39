// The odometry estimators the benchmarks compare, behind one interface fed with absolute wheel
// angles: this package's Odometry, ros_controllers' diff_drive_controller Odometry (the anchor,
// built unmodified from ANCHOR_SRC when BENCH_HAVE_ANCHOR is defined), an Euler baseline, and a
// one-period finite difference for the twist.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "diff_drive_can/core/odometry/odometry.h"
#include "wheel_streams.h"

#ifdef BENCH_HAVE_ANCHOR
#include <diff_drive_controller/odometry.h>
#include <ros/time.h>
#endif

namespace diff_drive_can {
namespace bench {

/// Pose [m, m, rad] and twist [m/s, rad/s] an estimator reports after a sample.
struct Estimate {
  double x = 0, y = 0, theta = 0, v = 0, omega = 0;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual std::string name() const = 0;
  /// Feeds one sample of absolute wheel angles (the first one is the start).
  virtual void feed(const WheelSample& s) = 0;
  virtual Estimate estimate() const = 0;
};

/// This package: increments of the absolute angles into Odometry::update (as the odometry node
/// feeds it through WheelAngleFeed). The first sample sets the baseline.
class PackageEstimator : public Estimator {
 public:
  explicit PackageEstimator(const OdometryParameters& p) : odom_(p) {}
  std::string name() const override { return "this package"; }
  void feed(const WheelSample& s) override {
    odom_.update(started_ ? s.phi_D - last_.phi_D : 0.0, started_ ? s.phi_E - last_.phi_E : 0.0,
                 s.stamp_ns);
    started_ = true;
    last_ = s;
  }
  Estimate estimate() const override {
    return {odom_.x(), odom_.y(), odom_.heading(), odom_.linear(), odom_.angular()};
  }

 private:
  Odometry odom_;
  bool started_ = false;
  WheelSample last_{};
};

/// Euler baseline: x += Δs·cos θ, y += Δs·sin θ, θ += Δθ (heading before the step); twist is
/// the displacement of the last period over its duration (no averaging).
class EulerEstimator : public Estimator {
 public:
  explicit EulerEstimator(const DiffDriveGeometry& g) : g_(g) {}
  std::string name() const override { return "Euler, 1-period difference"; }
  void feed(const WheelSample& s) override {
    if (started_) {
      const double dD = g_.r_D * (s.phi_D - last_.phi_D), dE = g_.r_E * (s.phi_E - last_.phi_E);
      const double ds = 0.5 * (dD + dE), dtheta = (dD - dE) / g_.b;
      e_.x += ds * std::cos(e_.theta);
      e_.y += ds * std::sin(e_.theta);
      e_.theta += dtheta;
      const double dt = 1e-9 * static_cast<double>(s.stamp_ns - last_.stamp_ns);
      e_.v = ds / dt;
      e_.omega = dtheta / dt;
    }
    started_ = true;
    last_ = s;
  }
  Estimate estimate() const override { return e_; }

 private:
  DiffDriveGeometry g_;
  Estimate e_;
  bool started_ = false;
  WheelSample last_{};
};

#ifdef BENCH_HAVE_ANCHOR
/// ros_controllers' diff_drive_controller::Odometry as its controller drives it: init() at the
/// start, then update(left, right, time) with absolute wheel angles; rolling window of 10
/// samples (the controller's default velocity_rolling_window_size).
class AnchorEstimator : public Estimator {
 public:
  explicit AnchorEstimator(const DiffDriveGeometry& g, std::size_t window = 10) : odom_(window) {
    odom_.setWheelParams(g.b, g.r_E, g.r_D);
  }
  std::string name() const override { return "ros_controllers ddc"; }
  void feed(const WheelSample& s) override {
    ros::Time t;
    t.fromNSec(static_cast<uint64_t>(s.stamp_ns) + kEpochNs);
    if (!started_) odom_.init(t);
    started_ = true;
    odom_.update(s.phi_E, s.phi_D, t);
  }
  Estimate estimate() const override {
    return {odom_.getX(), odom_.getY(), odom_.getHeading(), odom_.getLinear(), odom_.getAngular()};
  }

 private:
  static constexpr uint64_t kEpochNs = 1000000000ULL;  ///< ros::Time 0 means "unset"
  diff_drive_controller::Odometry odom_;
  bool started_ = false;
};
#endif

/// Is the anchor compiled in, and from which commit (or why not).
inline bool haveAnchor() {
#ifdef BENCH_HAVE_ANCHOR
  return true;
#else
  return false;
#endif
}
inline std::string anchorDescription() {
#ifdef BENCH_HAVE_ANCHOR
  return BENCH_ANCHOR_COMMIT;
#else
  return "anchor unavailable";
#endif
}

/// The odometry node's parameters (OdometryParameters' defaults are the node's) for the bench
/// geometry: with the simulator's encoder quantisation (covariance on), or with neither noise
/// term (covariance off).
inline OdometryParameters nodeOdometryParameters(bool covariance) {
  OdometryParameters p;
  p.geometry = benchGeometry();
  if (covariance) {
    p.encoder_resolution = 2.0 * 3.14159265358979323846 / kSimulatorCountsPerWheelRev;
  } else {
    p.slip_variance_rate = 0.0;
  }
  return p;
}

}  // namespace bench
}  // namespace diff_drive_can
