// ClosedLoopSimulation: its parameters' checks, exact simulated time, the command path through the
// frames (1 mV), standstill from rest, tracking of a constant twist, and determinism.
#include "diff_drive_can/core/simulation/closed_loop_simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

using namespace diff_drive_can;

namespace {

constexpr double kVoltageLsb = 1e-3;  ///< command frame resolution [V] (doc/can_protocol.md)
constexpr double kDecodeTol = 1e-12;  ///< raw·LSB against round(E/LSB)·LSB [V]
constexpr double kSettledTol = 0.02;  ///< |W_ref − W| after 3 s of a constant twist [rad/s]

}  // namespace

TEST(ClosedLoopSimulationParameters, ValidateNamesTheOffendingParameter) {
  ClosedLoopSimulationParameters s;
  EXPECT_TRUE(s.validate().empty());
  s.feedback_rate = 300.0;  // 1000/300 model steps per feedback period: not whole
  auto e = s.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "feedback_rate = 300 must be a divisor of inner_rate = 1000");
  s = ClosedLoopSimulationParameters();
  s.measured_velocity_window = 0.0;
  e = s.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0], "measured_velocity_window = 0 must be > 0");
}

TEST(ClosedLoopSimulation, TimeIsWholeControlPeriods) {
  // 1000 periods of 10 model steps of 1e6 ns: exactly 10 s, no accumulated rounding.
  ClosedLoopSimulation sim{RobotParameters(), RobotParameters(), BaseControlLoopParameters()};
  EXPECT_EQ(sim.controlPeriod(), 0.01);
  for (int k = 0; k < 1000; ++k) {
    const ClosedLoopSample s = sim.step(Eigen::Vector2d(0.2, 0.0));
    ASSERT_EQ(s.t, 1e-9 * (k * 10000000LL));
  }
  EXPECT_EQ(sim.time(), 10.0);
}

TEST(ClosedLoopSimulation, ZeroCommandFromRestIsStandstill) {
  // Offline (braked) until both wheels' estimators know the controllers' period (16 samples at
  // 200 Hz: 80 ms), then standstill.
  ClosedLoopSimulation sim{RobotParameters(), RobotParameters(), BaseControlLoopParameters()};
  int offline = 0;
  for (int k = 0; k < 50; ++k) {
    const ClosedLoopSample s = sim.step(Eigen::Vector2d::Zero());
    const bool measured = s.W_meas_valid[0] && s.W_meas_valid[1];
    EXPECT_EQ(s.state, measured ? BaseControlState::standstill : BaseControlState::offline) << k;
    offline += measured ? 0 : 1;
    EXPECT_EQ(s.E, Eigen::Vector2d::Zero());
  }
  // The loop adds each wheel's newest sample once per period: kClockSamples − 1 = 15 periods
  // without a known period.
  EXPECT_EQ(offline, static_cast<int>(WheelSpeedEstimator::kClockSamples) - 1);
  EXPECT_EQ(sim.base().twist(), Eigen::Vector2d::Zero());
}

TEST(ClosedLoopSimulation, TheVoltageSentIsTheFramesAndTracksAConstantTwist) {
  // The model receives E through encodeCommand: rounded to the frame's 1 mV. After 3 s of
  // (0.3 m/s, 0.5 rad/s), within the limits, the wheels run at W_ref = ᵂT_V·V_ref.
  const RobotParameters p;
  ClosedLoopSimulation sim(p, p, BaseControlLoopParameters());
  const Eigen::Vector2d V(0.3, 0.5);
  ClosedLoopSample s;
  for (int k = 0; k < 300; ++k) {
    s = sim.step(V);
    if (!(s.W_meas_valid[0] && s.W_meas_valid[1])) continue;  // the first 15 periods
    ASSERT_EQ(s.state, BaseControlState::driving);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(sim.base().appliedVoltage()(i), std::round(s.E(i) / kVoltageLsb) * kVoltageLsb,
                  kDecodeTol);
    }
  }
  EXPECT_TRUE(s.V_ref.isApprox(V, 1e-12));
  EXPECT_TRUE(s.W_ref.isApprox(wheelFromBody(p.geometry, V), 1e-12));
  EXPECT_LT((s.W_ref - s.W).cwiseAbs().maxCoeff(), kSettledTol);
  EXPECT_LT((s.W_meas - s.W).cwiseAbs().maxCoeff(), kSettledTol);
}

TEST(ClosedLoopSimulation, IsDeterministic) {
  const RobotParameters p;
  ClosedLoopSimulation a(p, p, BaseControlLoopParameters()), b(p, p, BaseControlLoopParameters());
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d V(0.5 * std::sin(0.05 * k), std::cos(0.03 * k));
    const ClosedLoopSample sa = a.step(V), sb = b.step(V);
    ASSERT_EQ(sa.E, sb.E);
    ASSERT_EQ(sa.W, sb.W);
  }
}

namespace {

/// Mean true wheel speeds over the last `seconds` of `duration` s of a constant V_target, and
/// the reference they should equal.
struct Steady {
  Eigen::Vector2d W_mean = Eigen::Vector2d::Zero(), W_ref = Eigen::Vector2d::Zero();
};
Steady steadyRun(const ClosedLoopSimulationParameters& sp, const Eigen::Vector2d& V,
                 double duration, double seconds) {
  const RobotParameters p;
  ClosedLoopSimulation sim(p, p, BaseControlLoopParameters(), sp);
  Steady st;
  int n = 0;
  while (sim.time() < duration - 1e-9) {
    const ClosedLoopSample s = sim.step(V);
    if (s.t < duration - seconds - 1e-9) continue;
    st.W_mean += s.W;
    st.W_ref = s.W_ref;
    ++n;
  }
  st.W_mean /= n;
  return st;
}

}  // namespace

TEST(ClosedLoopSimulation, SteadyWheelSpeedsAreWithinOnePercentUnderSendJitterAndBursts) {
  // (0.3 m/s, 0.5 rad/s): W_ref = (7.5, 4.5) rad/s. Feedback at 50, 100, 200 Hz, each frame
  // sent after a delay with a 10 ms 99th percentile (and, at 200 Hz, also in bursts of 3): the
  // true wheel speeds averaged over a second of steady state (4..5 s) within 1 % of W_ref. The
  // receive stamps' own speed over 20 ms read 6-14 % high under such feedback.
  struct Case {
    double rate;
    int burst;
  };
  for (const Case c : {Case{50.0, 1}, Case{100.0, 1}, Case{200.0, 1}, Case{200.0, 3}}) {
    ClosedLoopSimulationParameters sp;
    sp.feedback_rate = c.rate;
    sp.send.jitter_p99 = 0.010;
    sp.send.burst_frames = c.burst;
    sp.send.seed = 11;
    const Steady st = steadyRun(sp, Eigen::Vector2d(0.3, 0.5), 5.0, 1.0);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(st.W_mean(i) / st.W_ref(i), 1.0, 0.01)
          << c.rate << " Hz, bursts of " << c.burst << ", wheel " << i;
    }
  }
}

TEST(ClosedLoopSimulation, ASilentTransmitterWithAPausedCounterNeverTakesTheReferenceOut) {
  // Straight at 0.3 m/s; the left controller's transmitter is silent for 0.6 s (it keeps
  // obeying, so it brakes with the right one on the base's loss reaction), its counter paused.
  // After it, 1 s more of the command, then cmd_vel 0. In every period |W_ref| ≤ 18 rad/s
  // ((0.6 + 2·0.15)/0.05); the robot is at rest 0.5 s + the braking time (0.3/0.8 = 0.375 s)
  // after the command ends. Repeated at 50, 100, 200 Hz feedback, with and without jitter.
  const RobotParameters p;
  const BaseControlLoopParameters lp = BaseControlLoopParameters();
  const double bound = (0.6 + 2.0 * p.geometry.b / 2) / std::min(p.geometry.r_D, p.geometry.r_E);
  for (double rate : {50.0, 100.0, 200.0}) {
    for (double jitter : {0.0, 0.010}) {
      ClosedLoopSimulationParameters sp;
      sp.feedback_rate = rate;
      sp.send.jitter_p99 = jitter;
      ClosedLoopSimulation sim(p, p, lp, sp);
      const Eigen::Vector2d V(0.3, 0.0);
      bool went_offline = false;
      while (sim.time() < 2.0 - 1e-9) sim.step(V);
      sim.silenceTransmitter(1, 0.6);
      double max_w_ref = 0.0;
      while (sim.time() < 3.6 - 1e-9) {
        const ClosedLoopSample s = sim.step(V);
        max_w_ref = std::max(max_w_ref, s.W_ref.cwiseAbs().maxCoeff());
        went_offline = went_offline || s.state == BaseControlState::offline;
      }
      while (sim.time() < 3.6 + 0.875 - 1e-9) {
        const ClosedLoopSample s = sim.step(Eigen::Vector2d::Zero());
        max_w_ref = std::max(max_w_ref, s.W_ref.cwiseAbs().maxCoeff());
      }
      const std::string what = std::to_string(rate) + " Hz, jitter " + std::to_string(jitter);
      EXPECT_TRUE(went_offline) << what;
      EXPECT_LE(max_w_ref, bound + 1e-9) << what;
      EXPECT_LT(std::abs(sim.base().twist()(0)), 0.01) << what;
      EXPECT_LT(std::abs(sim.base().twist()(1)), 0.05) << what;
      EXPECT_EQ(sim.loop().status().runaway_events, 0u) << what;
    }
  }
}
