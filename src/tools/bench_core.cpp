// Benchmark of the core's per-period work: ns per call of the odometry update, the limiter +
// wheel-speed controller period, the simulator's RK4 step and the CAN codec. Prints numbers;
// nothing is asserted (speed targets belong here, not in unit tests).
#include <chrono>
#include <cstdio>

#include "diff_drive_can/can_protocol.h"
#include "diff_drive_can/odometry.h"
#include "diff_drive_can/simulated_base.h"
#include "diff_drive_can/speed_limiter.h"
#include "diff_drive_can/wheel_speed_controller.h"

using namespace diff_drive_can;

namespace {
template <typename F>
double nsPerCall(F f, int n = 2000000) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) f(i);
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
}
volatile double sink = 0;
}  // namespace

int main() {
  RobotParameters p;
  Odometry odom;
  std::printf("%-40s %8.1f ns\n", "Odometry::update", nsPerCall([&](int i) {
                odom.update(0.01, 0.011, 1000000LL * (i + 1));
                sink = odom.x();
              }));
  TwistLimiterParameters lp;
  lp.linear.has_acceleration_limits = lp.angular.has_acceleration_limits = true;
  TwistLimiter limiter(lp);
  WheelSpeedController ctl(p, WheelSpeedControllerParameters());
  std::printf("%-40s %8.1f ns\n", "TwistLimiter + WheelSpeedController", nsPerCall([&](int i) {
                const Eigen::Vector2d V = limiter.limit(Eigen::Vector2d(0.5 * (i & 1), 0.3), 0.01);
                sink = ctl.update(V, limiter.acceleration(), Eigen::Vector2d(5, 5), 0.01).E(0);
              }));
  SimulatedBase sim(p, 2048);
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  std::printf("%-40s %8.1f ns\n", "SimulatedBase::step (RK4)", nsPerCall([&](int) {
                sim.step(drive, Eigen::Vector2d(6, 5), 1e-3);
                sink = sim.state()(2);
              }));
  CanFrame f;
  protocol::EncoderFeedback fb;
  std::printf("%-40s %8.1f ns\n", "encodeFeedback + decodeFeedback", nsPerCall([&](int i) {
                fb.ticks = i;
                protocol::encodeFeedback(1, fb, f);
                protocol::decodeFeedback(f, 1, fb);
                sink = fb.ticks;
              }));
  return 0;
}
