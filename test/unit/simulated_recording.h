// The recorder of the identification tests: SimulatedBase (the seed's state equation, the
// simulator motor_sim runs) with encoder quantisation, driven by voltages commanded at 100 Hz
// (base_controller's rate) and applied 0.2 ms after their stamp, its encoder sampled at 200 Hz
// (motor_sim's feedback) up to 0.3 ms late: what a bag of wheel_states and voltages holds;
// excitedRun: that record under the bounded multi-sine of excitation.h.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/simulation/simulated_base.h"

namespace diff_drive_can {
namespace test {

constexpr double kCountsPerRev = 2048;  ///< config/can.yaml, per motor revolution
constexpr double kGrid = 1e-4;          ///< [s] simulation grid of the recorder
constexpr int kCommandSteps = 100;      ///< 10 ms: base_controller's 100 Hz
constexpr int kLatencySteps = 2;        ///< 0.2 ms from the command's stamp to the bridge
constexpr int kFeedbackSteps = 50;      ///< 5 ms: motor_sim's 200 Hz feedback
constexpr int kMaxJitterSteps = 3;      ///< sampling up to 0.3 ms late

struct Recording {
  std::vector<EncoderSample> encoders;
  std::vector<VoltageSample> voltages;
};

/// Runs the simulated robot for `duration` under E(t) and records what the bag would hold;
/// the first `settle` seconds are driven but not recorded.
inline Recording record(const RobotParameters& truth,
                        const std::function<Eigen::Vector2d(double)>& E_of_t, double duration,
                        double settle = 0.0, int latency_steps = kLatencySteps) {
  SimulatedBase sim(truth, kCountsPerRev);
  std::mt19937 gen(7);
  std::uniform_int_distribution<int> jitter(0, kMaxJitterSteps);
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  Recording rec;
  Eigen::Vector2d E_applied = Eigen::Vector2d::Zero(), E_pending = Eigen::Vector2d::Zero();
  const long steps = std::lround((settle + duration) / kGrid);
  long next_feedback = jitter(gen);
  for (long i = 0; i <= steps; ++i) {
    const double t = i * kGrid;
    if (i % kCommandSteps == 0) {
      E_pending = E_of_t(t);
      if (t >= settle) rec.voltages.push_back({t - settle, E_pending});
    }
    if (i % kCommandSteps == latency_steps) E_applied = E_pending;
    if (i == next_feedback) {
      const auto ticks = sim.encoderTicks();
      if (t >= settle) {
        rec.encoders.push_back({t - settle, Eigen::Vector2d(ticks[0] / sim.ticksPerRadian(0),
                                                            ticks[1] / sim.ticksPerRadian(1))});
      }
      next_feedback = (i / kFeedbackSteps + 1) * kFeedbackSteps + jitter(gen);
    }
    sim.step(drive, E_applied, kGrid);
  }
  return rec;
}

/// `duration` of the bounded multi-sine (excitation.h, default parameters) designed on `truth`.
inline Recording excitedRun(const RobotParameters& truth, double duration) {
  const VoltageExcitation excitation(ExcitationParameters(), truth);
  return record(
      truth, [&](double t) { return excitation.voltage(t); }, duration);
}

}  // namespace test
}  // namespace diff_drive_can
