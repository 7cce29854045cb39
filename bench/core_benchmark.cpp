// Core costs side by side (Google Benchmark): ns per odometry update of ros_controllers'
// diff_drive_controller (the anchor, when built with it) and of this package with covariance
// off and on (as the odometry node runs it), the odometry node's per-sample covariance queries,
// one limiter + wheel-speed controller period as base_controller runs it, one disturbance-
// observer period, and the CAN frame
// encode + decode of the feedback and command frames. The odometry input is one 20 m mixed path
// (circle, square, figure eight) at 100 Hz from the simulator's quantised encoders.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>

#include "diff_drive_can/core/control/disturbance_observer.h"
#include "diff_drive_can/core/control/speed_limiter.h"
#include "diff_drive_can/core/control/wheel_speed_controller.h"
#include "diff_drive_can/core/model/robot_parameters.h"
#include "diff_drive_can/core/model/state_equation.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "estimators.h"
#include "wheel_streams.h"

using namespace diff_drive_can;
using namespace diff_drive_can::bench;

namespace {

constexpr double kMixedLength = 20.0;  ///< [m], a third each: circle, square, figure eight
constexpr double kMixedSpeed = 0.5;    ///< [m/s]
constexpr double kMixedRate = 100.0;   ///< [Hz]
constexpr double kTurnRate = 0.7853981633974483;  ///< π/4 [rad/s], the square's turns on the spot

/// The mixed path's samples: absolute angles (for the anchor) and increments (for Odometry).
struct MixedStream {
  std::vector<int64_t> stamp_ns;
  std::vector<double> phi_D, phi_E;    ///< absolute [rad]
  std::vector<double> dphi_D, dphi_E;  ///< increments since the previous sample [rad]
  std::size_t size() const { return stamp_ns.size(); }
};

const MixedStream& mixedStream() {
  static const MixedStream stream = [] {
    Path mixed{"mixed", {}};
    for (const Path& p : {circlePath(kMixedLength / 3, kMixedSpeed),
                          squarePath(kMixedLength / 3, kMixedSpeed, kTurnRate),
                          figureEightPath(kMixedLength / 3, kMixedSpeed)}) {
      mixed.segments.insert(mixed.segments.end(), p.segments.begin(), p.segments.end());
    }
    StreamOptions opt;
    opt.rate_hz = kMixedRate;
    opt.counts_per_rev = kSimulatorCountsPerWheelRev;
    opt.phase_counts = 0.37;
    MixedStream s;
    WheelSample last{0, 0.0, 0.0};
    for (const WheelSample& w : sampleWheels(mixed, benchGeometry(), opt)) {
      s.stamp_ns.push_back(w.stamp_ns);
      s.phi_D.push_back(w.phi_D);
      s.phi_E.push_back(w.phi_E);
      s.dphi_D.push_back(w.phi_D - last.phi_D);
      s.dphi_E.push_back(w.phi_E - last.phi_E);
      last = w;
    }
    return s;
  }();
  return stream;
}

#ifdef BENCH_HAVE_ANCHOR
void anchorOdometryUpdate(benchmark::State& state) {
  const MixedStream& s = mixedStream();
  std::vector<ros::Time> times(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) times[k].fromNSec(s.stamp_ns[k] + 1000000000LL);
  const DiffDriveGeometry g = benchGeometry();
  diff_drive_controller::Odometry odom(10);
  odom.setWheelParams(g.b, g.r_E, g.r_D);
  odom.init(times[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == s.size()) {  // once per lap: start again
      k = 0;
      odom.init(times[0]);
    }
    benchmark::DoNotOptimize(odom.update(s.phi_E[k], s.phi_D[k], times[k]));
    ++k;
  }
  benchmark::DoNotOptimize(odom.getX());
}
#endif

void packageOdometryUpdate(benchmark::State& state, bool covariance, bool queries) {
  const MixedStream& s = mixedStream();
  Odometry odom(nodeOdometryParameters(covariance));
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == s.size()) {  // once per lap: start again from a new baseline
      k = 0;
      odom.clearBaseline();
    }
    benchmark::DoNotOptimize(odom.update(s.dphi_D[k], s.dphi_E[k], s.stamp_ns[k]));
    if (queries) {  // what the odometry node reads for each nav_msgs/Odometry
      benchmark::DoNotOptimize(odom.poseCovariance());
      benchmark::DoNotOptimize(odom.twistCovariance());
    }
    ++k;
  }
  benchmark::DoNotOptimize(odom.x());
}

/// config/base_controller.yaml's limits: velocity and acceleration limits, no jerk limits.
TwistLimiterParameters baseControllerLimits() {
  TwistLimiterParameters p;
  p.preserve_turning_radius = true;
  p.linear.has_velocity_limits = p.angular.has_velocity_limits = true;
  p.linear.has_acceleration_limits = p.angular.has_acceleration_limits = true;
  p.linear.max_velocity = 0.6;
  p.linear.min_velocity = -0.6;
  p.linear.max_acceleration = 0.8;
  p.linear.min_acceleration = -0.8;
  p.angular.max_velocity = 2.0;
  p.angular.min_velocity = -2.0;
  p.angular.max_acceleration = 3.0;
  p.angular.min_acceleration = -3.0;
  return p;
}

void controllerStep(benchmark::State& state) {
  TwistLimiter limiter(baseControllerLimits());
  WheelSpeedController controller{RobotParameters(), WheelSpeedControllerParameters()};
  // A square-wave command (the limiter ramps) and measured wheel speeds near the reference.
  const Eigen::Vector2d targets[2] = {Eigen::Vector2d(0.5, 1.0), Eigen::Vector2d(-0.3, -0.5)};
  Eigen::Vector2d W_meas(0.0, 0.0);
  constexpr double kDt = 0.01;  ///< [s], 100 Hz
  std::size_t k = 0;
  for (auto _ : state) {
    const Eigen::Vector2d V_ref = limiter.limit(targets[(k++ >> 8) & 1], kDt);
    const WheelSpeedControllerOutput out =
        controller.update(V_ref, limiter.acceleration(), W_meas, kDt);
    W_meas = 0.9 * out.W_ref;
    benchmark::DoNotOptimize(out.E);
  }
}

/// One DisturbanceObserver period at 100 Hz on a recorded drive: the feed-forward voltages of a
/// limited square-wave command and the twist the simulator answers with, replayed in a loop.
void observerUpdate(benchmark::State& state) {
  constexpr double kDt = 0.01;      ///< [s], 100 Hz
  constexpr std::size_t kN = 1024;  ///< samples per lap
  const RobotParameters robot;
  std::vector<Eigen::Vector2d> V(kN), E(kN);
  {
    TwistLimiter limiter(baseControllerLimits());
    WheelSpeedController controller{robot, WheelSpeedControllerParameters()};
    const Eigen::Vector2d targets[2] = {Eigen::Vector2d(0.5, 1.0), Eigen::Vector2d(-0.3, -0.5)};
    const StateModel model = makeStateModel(robot);
    StateVector x = StateVector::Zero();
    for (std::size_t k = 0; k < kN; ++k) {
      const Eigen::Vector2d V_ref = limiter.limit(targets[(k >> 8) & 1], kDt);
      E[k] = controller.feedForward(V_ref, limiter.acceleration());
      x = rk4Step(model, x, E[k], kDt);
      V[k] = x.head<2>();
    }
  }
  DisturbanceObserver observer(robot, DisturbanceObserverParameters());
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(observer.update(V[k], E[k], kDt));
    k = (k + 1) & (kN - 1);
  }
  benchmark::DoNotOptimize(observer.estimate());
}

void feedbackFrameCodec(benchmark::State& state) {
  CanFrame frame;
  protocol::EncoderFeedback in, out;
  in.current = 1.25;
  in.status = protocol::kStatusEnabled;
  for (auto _ : state) {
    ++in.ticks;
    ++in.counter;
    benchmark::DoNotOptimize(protocol::encodeFeedback(1, in, frame));
    benchmark::DoNotOptimize(protocol::decodeFeedback(frame, 1, out));
    benchmark::DoNotOptimize(out);
  }
}

void commandFrameCodec(benchmark::State& state) {
  CanFrame frame;
  protocol::VoltageCommand in, out;
  in.enable = true;
  for (auto _ : state) {
    in.voltage = in.voltage > 10.0 ? -10.0 : in.voltage + 0.125;
    ++in.counter;
    benchmark::DoNotOptimize(protocol::encodeCommand(1, in, frame));
    benchmark::DoNotOptimize(protocol::decodeCommand(frame, 1, out));
    benchmark::DoNotOptimize(out);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("build", BENCH_BUILD);
  benchmark::AddCustomContext("anchor", anchorDescription());
  char input[200];
  std::snprintf(input, sizeof input,
                "a %g m mixed path (a third each: circle, square with turns on the spot, figure "
                "eight) at %g m/s, %zu samples at %g Hz from the simulator's %g-count encoders",
                kMixedLength, kMixedSpeed, mixedStream().size(), kMixedRate,
                kSimulatorCountsPerWheelRev);
  benchmark::AddCustomContext("odometry_input", input);
#ifdef BENCH_HAVE_ANCHOR
  benchmark::RegisterBenchmark("odometry/ddc", anchorOdometryUpdate);
#endif
  benchmark::RegisterBenchmark("odometry/package_covariance_off", packageOdometryUpdate, false,
                               false);
  benchmark::RegisterBenchmark("odometry/package_covariance_on", packageOdometryUpdate, true,
                               false);
  benchmark::RegisterBenchmark("odometry/package_covariance_on_with_queries", packageOdometryUpdate,
                               true, true);
  benchmark::RegisterBenchmark("controller/limiter_and_wheel_speed_controller", controllerStep);
  benchmark::RegisterBenchmark("observer/update", observerUpdate);
  benchmark::RegisterBenchmark("frame/feedback_encode_decode", feedbackFrameCodec);
  benchmark::RegisterBenchmark("frame/command_encode_decode", commandFrameCodec);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
