// Twist lag and noise side by side: speed steps and ramps with exact encoders (lag in sample
// periods) and a constant twist with the simulator's quantised 40960-count encoders (RMS twist
// noise), for ros_controllers' ddc rolling mean (10 samples), this package's window (0.05 s, as
// the odometry node configures it) and a one-period difference. Deterministic, no ROS master.
// Prints JSON on stdout, including the step responses for the plot.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "estimators.h"
#include "wheel_streams.h"

using namespace diff_drive_can;
using namespace diff_drive_can::bench;

namespace {

constexpr double kStepAt = 1.0;            ///< standstill before the step or ramp [s]
constexpr double kStepV = 0.5;             ///< step size, linear [m/s]
constexpr double kStepOmega = 0.5;         ///< step size, angular [rad/s]
constexpr double kRampA = 0.5;             ///< ramp, linear [m/s²]
constexpr double kRampAlpha = 0.5;         ///< ramp, angular [rad/s²]
constexpr double kRampDuration = 2.0;      ///< [s]
constexpr double kSettledFraction = 0.01;  ///< settled: within 1 % of the step from then on
constexpr double kNoiseDuration = 10.0;    ///< constant twist for the noise [s]
constexpr double kNoiseSkip = 1.0;         ///< transient left out of the RMS [s]

std::vector<std::unique_ptr<Estimator>> estimators(const DiffDriveGeometry& g) {
  std::vector<std::unique_ptr<Estimator>> e;
#ifdef BENCH_HAVE_ANCHOR
  e.push_back(std::make_unique<AnchorEstimator>(g));
#endif
  e.push_back(std::make_unique<PackageEstimator>(nodeOdometryParameters(true)));
  e.push_back(std::make_unique<EulerEstimator>(g));
  return e;
}

std::string twistName(const Estimator& e) {
  const std::string n = e.name();
  return n.rfind("Euler", 0) == 0 ? "1-period difference" : n;
}

/// Periods after the step until v and ω stay within kSettledFraction of their new values.
double stepLagPeriods(Estimator& est, double rate, std::vector<double>* v_series) {
  const Path path{"step", {Segment{kStepAt, 0, 0}, Segment{2.0, kStepV, kStepOmega}}};
  StreamOptions opt;
  opt.rate_hz = rate;
  opt.tail = 0.0;
  const std::vector<WheelSample> stream = sampleWheels(path, benchGeometry(), opt);
  long last_unsettled = -1, step_k = -1;
  for (std::size_t k = 0; k < stream.size(); ++k) {
    est.feed(stream[k]);
    const long double t = pathTime(opt, k);
    if (step_k < 0 && t >= kStepAt) step_k = static_cast<long>(k);
    const Estimate e = est.estimate();
    if (v_series) v_series->push_back(e.v);
    if (t >= path.duration()) break;
    const std::array<long double, 2> V = twistAt(path, t);
    if (std::fabs(e.v - static_cast<double>(V[0])) > kSettledFraction * kStepV ||
        std::fabs(e.omega - static_cast<double>(V[1])) > kSettledFraction * kStepOmega) {
      last_unsettled = static_cast<long>(k);
    }
  }
  return static_cast<double>(last_unsettled + 1 - step_k);
}

/// Mean lag over the second half of a ramp, [periods]: (V_true − V̂)/(dV/dt·T), linear and angular.
std::array<double, 2> rampLagPeriods(Estimator& est, double rate) {
  const Path path{"ramp",
                  {Segment{kStepAt, 0, 0}, Segment{kRampDuration, 0, 0, kRampA, kRampAlpha}}};
  StreamOptions opt;
  opt.rate_hz = rate;
  opt.tail = 0.0;
  const std::vector<WheelSample> stream = sampleWheels(path, benchGeometry(), opt);
  double sum_v = 0, sum_w = 0;
  int n = 0;
  for (std::size_t k = 0; k < stream.size(); ++k) {
    est.feed(stream[k]);
    const long double t = pathTime(opt, k);
    if (t < kStepAt + 0.5 * kRampDuration || t >= path.duration()) continue;
    const std::array<long double, 2> V = twistAt(path, t);
    const Estimate e = est.estimate();
    sum_v += static_cast<double>(V[0] - e.v) / kRampA * rate;
    sum_w += static_cast<double>(V[1] - e.omega) / kRampAlpha * rate;
    ++n;
  }
  return {sum_v / n, sum_w / n};
}

/// RMS of v̂ − v [m/s] and ω̂ − ω [rad/s] at constant twist with quantised encoders.
std::array<double, 2> quantisedNoise(Estimator& est, double rate) {
  const Path path{"constant", {Segment{kNoiseDuration, kStepV, kStepOmega}}};
  StreamOptions opt;
  opt.rate_hz = rate;
  opt.tail = 0.0;
  opt.counts_per_rev = kSimulatorCountsPerWheelRev;
  opt.phase_counts = 0.37;
  const std::vector<WheelSample> stream = sampleWheels(path, benchGeometry(), opt);
  double sv = 0, sw = 0;
  int n = 0;
  for (std::size_t k = 0; k < stream.size(); ++k) {
    est.feed(stream[k]);
    const long double t = pathTime(opt, k);
    if (t < kNoiseSkip || t >= path.duration()) continue;
    const Estimate e = est.estimate();
    sv += (e.v - kStepV) * (e.v - kStepV);
    sw += (e.omega - kStepOmega) * (e.omega - kStepOmega);
    ++n;
  }
  return {std::sqrt(sv / n), std::sqrt(sw / n)};
}

}  // namespace

int main() {
  const DiffDriveGeometry g = benchGeometry();
  std::printf(
      "{\n  \"anchor\": \"%s\",\n  \"step\": {\"at_s\": %g, \"v\": %g, \"omega\": %g, "
      "\"settled_fraction\": %g},\n",
      anchorDescription().c_str(), kStepAt, kStepV, kStepOmega, kSettledFraction);
  std::printf("  \"ramp\": {\"a\": %g, \"alpha\": %g},\n  \"counts_per_rev\": %g,\n  \"rows\": [\n",
              kRampA, kRampAlpha, kSimulatorCountsPerWheelRev);
  bool first = true;
  for (const double rate : {20.0, 50.0, 100.0}) {
    // A fresh estimator of each kind per scenario.
    const auto step = estimators(g), ramp = estimators(g), noise = estimators(g);
    for (std::size_t i = 0; i < step.size(); ++i) {
      std::vector<double> v_series;
      const double step_lag = stepLagPeriods(*step[i], rate, &v_series);
      const std::array<double, 2> ramp_lag = rampLagPeriods(*ramp[i], rate);
      const std::array<double, 2> rms = quantisedNoise(*noise[i], rate);
      std::printf(
          "%s    {\"rate_hz\": %g, \"estimator\": \"%s\", \"step_lag_periods\": %g, "
          "\"ramp_lag_periods_v\": %.4f, \"ramp_lag_periods_omega\": %.4f, "
          "\"rms_v_mps\": %.6e, \"rms_omega_radps\": %.6e, \"step_v\": [",
          first ? "" : ",\n", rate, twistName(*step[i]).c_str(), step_lag, ramp_lag[0], ramp_lag[1],
          rms[0], rms[1]);
      for (std::size_t k = 0; k < v_series.size(); ++k)
        std::printf("%s%.9g", k ? ", " : "", v_series[k]);
      std::printf("]}");
      first = false;
    }
  }
  std::printf("\n  ]\n}\n");
  return 0;
}
