// Odometry accuracy side by side: identical wheel streams (circle, square with turns on the
// spot, figure eight; 20 m each; 20/50/100 Hz; speed changes on a sample or mid-period; exact
// or quantised 40960-count encoders) fed to this package's Odometry, ros_controllers' ddc
// Odometry and an Euler baseline; the error against the closed-form pose. Deterministic, no
// ROS master. Prints JSON on stdout (bench/make_report.py turns it into doc/BENCHMARKS.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "estimators.h"
#include "wheel_streams.h"

using namespace diff_drive_can;
using namespace diff_drive_can::bench;

namespace {

constexpr double kLength = 20.0;                  ///< path length [m]
constexpr double kSpeed = 0.5;                    ///< linear speed [m/s]
constexpr double kTurnRate = 0.7853981633974483;  ///< π/4 [rad/s]: a quarter turn takes 2 s

struct Errors {
  double final_position = 0;  ///< [m]
  double max_position = 0;    ///< [m], over all samples
  double final_heading = 0;   ///< [rad]
};

std::vector<std::unique_ptr<Estimator>> estimators(const DiffDriveGeometry& g) {
  std::vector<std::unique_ptr<Estimator>> e;
#ifdef BENCH_HAVE_ANCHOR
  e.push_back(std::make_unique<AnchorEstimator>(g));
#endif
  e.push_back(std::make_unique<PackageEstimator>(nodeOdometryParameters(true)));
  e.push_back(std::make_unique<EulerEstimator>(g));
  return e;
}

Errors run(Estimator& est, const Path& path, const std::vector<WheelSample>& stream,
           const StreamOptions& opt) {
  Errors err;
  for (std::size_t k = 0; k < stream.size(); ++k) {
    est.feed(stream[k]);
    const ExactPose ref = poseAt(path, pathTime(opt, k));
    const Estimate e = est.estimate();
    const double d = static_cast<double>(std::hypot(e.x - ref.x, e.y - ref.y));
    err.max_position = std::max(err.max_position, d);
    err.final_position = d;
    err.final_heading = std::fabs(
        std::remainder(static_cast<double>(e.theta - ref.theta), 2.0 * 3.14159265358979323846));
  }
  return err;
}

}  // namespace

int main() {
  const DiffDriveGeometry g = benchGeometry();
  const std::vector<Path> paths{circlePath(kLength, kSpeed), squarePath(kLength, kSpeed, kTurnRate),
                                figureEightPath(kLength, kSpeed)};
  std::printf("{\n  \"anchor\": \"%s\",\n  \"length_m\": %g,\n  \"speed_mps\": %g,\n",
              anchorDescription().c_str(), kLength, kSpeed);
  std::printf("  \"counts_per_rev\": %g,\n  \"rows\": [\n", kSimulatorCountsPerWheelRev);
  bool first = true;
  for (const double counts : {0.0, kSimulatorCountsPerWheelRev}) {
    for (const Path& path : paths) {
      for (const double rate : {20.0, 50.0, 100.0}) {
        for (const bool mid_period : {false, true}) {
          StreamOptions opt;
          opt.rate_hz = rate;
          opt.start_delay = mid_period ? 0.5 / rate : 0.0;
          opt.counts_per_rev = counts;
          opt.phase_counts = counts > 0.0 ? 0.37 : 0.0;
          const std::vector<WheelSample> stream = sampleWheels(path, g, opt);
          for (const auto& est : estimators(g)) {
            const Errors e = run(*est, path, stream, opt);
            std::printf(
                "%s    {\"path\": \"%s\", \"rate_hz\": %g, \"changes\": \"%s\", "
                "\"encoders\": \"%s\", \"estimator\": \"%s\", \"final_position_m\": %.6e, "
                "\"max_position_m\": %.6e, \"final_heading_rad\": %.6e}",
                first ? "" : ",\n", path.name.c_str(), rate,
                mid_period ? "mid-period" : "on a sample", counts > 0.0 ? "quantised" : "exact",
                est->name().c_str(), e.final_position, e.max_position, e.final_heading);
            first = false;
          }
        }
      }
    }
  }
  std::printf("\n  ]\n}\n");
  return 0;
}
