// OnlineIdentification (online_identification.h) on a live stream from the package's own
// simulator (simulated_recording.h: SimulatedBase with encoder quantisation, voltages at 100 Hz
// applied 0.2 ms after their stamp, encoder samples at 200 Hz up to 0.3 ms late) under the
// bounded multi-sine of excitation.h, fed sample by sample in stamp order as the node's
// callbacks receive them. The true P is parameterVector(M_V, B_V) of the simulated robot.
// The timing gate's cases give the same record late stamps (withLateStamps): each encoder stamp
// moved later by an independent, seeded random lateness, as a loaded host delivers them.
#include "diff_drive_can/core/identification/online_identification.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "simulated_recording.h"

using namespace diff_drive_can;
using namespace diff_drive_can::test;

namespace {

constexpr double kRunTime = 40.0;  ///< [s] four periods of the multi-sine (excite's 40 s run)

/// Convergence bound on |P_j − P_true,j|/s_j after kRunTime. The bias of the recorder's
/// 0.2 ms voltage latency d is δM ≈ d·B (identification.md): 0.2 ms·67.7 N·s/m = 0.014 kg,
/// 0.17 % of M11 = 8.2 kg, and 0.2 ms·1.56 N·m·s/rad = 3.1·10⁻⁴ kg·m², 0.18 % of M22 =
/// 0.172 kg·m²; none on B. The noise is the encoder's quantisation through the Savitzky–Golay
/// V'' (0.09 rad/s², savitzky_golay.h) averaged over the RLS memory 1/(1 − λ) = 2000 rows: the
/// RLS covariance gives σ_j ≤ 0.06 % of s_j (printed). Bias + 5σ = 0.48 %: 0.5 %, a twentieth
/// of the default drift_fraction, so a robot that matches is far from a WARN.
/// Measured: M11 +0.14 %, M22 +0.16 %, B11, B22 within 0.03 %, M12, B12 within 0.01 %.
constexpr double kConvergenceTol = 0.005;
constexpr double kModelOff = 0.5;  ///< the wrong model: M_V·(1 + 0.5), B_V·(1 − 0.5)
/// [s] the late stamps' lateness, uniform in [0, kMaxLateness]: σ = 0.58 ms. With the
/// recorder's own 0.3 ms every interval stays within half the 5 ms period of its nominal one
/// (5 ± 2.3 ms), so the gate's regular clock is the true one and the case tests the derivation.
constexpr double kMaxLateness = 2.0e-3;
/// The timing gate's predicted attenuation of M11, M22 against the observed 1 − M̂/M on the
/// late stamps: within this factor either way (the derivation, not a fit).
constexpr double kAttenuationFactor = 1.5;

struct StreamResult {
  DriftVerdict before_min_updates;  ///< the last verdict while updates < min_updates
  DriftVerdict final_verdict;
  Vector6d P = Vector6d::Zero();
  Matrix6d covariance = Matrix6d::Zero();
};

/// Feeds the recording in stamp order (a voltage before an encoder sample of the same stamp).
StreamResult stream(const Recording& rec, OnlineIdentification& online,
                    const OnlineIdentificationParameters& params) {
  StreamResult r;
  std::size_t iv = 0;
  for (const EncoderSample& e : rec.encoders) {
    while (iv < rec.voltages.size() && rec.voltages[iv].t <= e.t) {
      online.addVoltage(rec.voltages[iv].t, rec.voltages[iv].E);
      ++iv;
    }
    online.addEncoder(e.t, e.phi);
    if (online.updates() < static_cast<uint64_t>(params.min_updates)) {
      r.before_min_updates = online.drift();
    }
  }
  r.final_verdict = online.drift();
  r.P = online.parameters();
  r.covariance = online.covariance();
  return r;
}

/// |P_j − P_true,j| ≤ kConvergenceTol·s_j (s of the true model), with the numbers printed.
void expectConverged(const StreamResult& r, const RobotParameters& truth) {
  const Vector6d P_true = parameterVector(M_V(truth), B_V(truth));
  const Vector6d s = parameterScale(M_V(truth), B_V(truth));
  for (int j = 0; j < 6; ++j) {
    const double error = (r.P(j) - P_true(j)) / s(j);
    const double sigma = std::sqrt(r.covariance(j, j)) / s(j);
    std::cout << parameterName(j) << ": estimate " << r.P(j) << ", true " << P_true(j) << ", error "
              << 100 * error << " % of s, sigma " << 100 * sigma << " % of s\n";
    EXPECT_LE(std::abs(error), kConvergenceTol) << parameterName(j);
    EXPECT_TRUE(std::isfinite(sigma) && sigma > 0.0) << parameterName(j);
  }
}

/// The record with each encoder stamp moved later by an independent lateness drawn from `draw`
/// (seeded): the angles stay those of the true sampling times, as received frames' are.
template <typename Distribution>
Recording withLateStamps(const Recording& rec, Distribution draw, unsigned seed) {
  Recording late = rec;
  std::mt19937 gen(seed);
  for (EncoderSample& e : late.encoders) e.t += draw(gen);
  for (std::size_t k = 1; k < late.encoders.size(); ++k) {
    EXPECT_GT(late.encoders[k].t, late.encoders[k - 1].t) << "stamps out of order at " << k;
  }
  return late;
}

/// The gate's numbers, printed: σ_t, each parameter's predicted bias and relative error.
void printGate(const DriftVerdict& d) {
  std::cout << "verdict: " << toString(d.status) << "; drifted: '" << d.driftedNames()
            << "'; not judgeable: '" << d.unjudgeableNames() << "'; sigma_t " << 1e3 * d.stamp_sigma
            << " ms\n";
  for (int j = 0; j < 6; ++j) {
    std::cout << "  " << parameterName(j) << ": predicted bias " << 100 * d.predicted_bias(j)
              << " %, relative error " << 100 * d.relative_error(j) << " % of s, "
              << (d.judgeable[j] ? "judgeable" : "not judgeable") << "\n";
  }
}

/// The gate is honest: every parameter it does not judge has a predicted bias of at least half
/// its error from the true model (the model is the truth here): it explains what it hides.
void expectGateExplainsTheError(const DriftVerdict& d, const StreamResult& r,
                                const RobotParameters& truth) {
  const Vector6d P_true = parameterVector(M_V(truth), B_V(truth));
  const Vector6d s = parameterScale(M_V(truth), B_V(truth));
  for (int j = 0; j < 6; ++j) {
    if (d.judgeable[j]) continue;
    const double error = std::abs(r.P(j) - P_true(j)) / s(j);
    EXPECT_GE(d.predicted_bias(j), 0.5 * error) << parameterName(j);
  }
}

class OnlineIdentificationTest : public ::testing::Test {
 protected:
  const RobotParameters truth_;  // config/robot.yaml
  const OnlineIdentificationParameters params_;
  const Recording rec_ = excitedRun(truth_, kRunTime);
  /// rec_ with stamps late by U(0, kMaxLateness), independently per sample.
  Recording lateRecord() const {
    return withLateStamps(rec_, std::uniform_real_distribution<double>(0.0, kMaxLateness), 11);
  }
};

TEST_F(OnlineIdentificationTest, WithTheTrueModelItConvergesAndMatches) {
  OnlineIdentification online(truth_, M_V(truth_), B_V(truth_), params_);
  const StreamResult r = stream(rec_, online, params_);
  // 200 Hz for 40 s, less the first window and the last half window: ~7990 rows.
  EXPECT_GT(r.final_verdict.updates, 7900u);
  expectConverged(r, truth_);
  EXPECT_EQ(r.final_verdict.status, DriftStatus::matches) << r.final_verdict.driftedNames();
  EXPECT_EQ(r.final_verdict.driftedNames(), "");
  EXPECT_EQ(r.before_min_updates.status, DriftStatus::warming_up);
  EXPECT_EQ(r.before_min_updates.updates + 1, static_cast<uint64_t>(params_.min_updates));
  // Regular stamps (the recorder's up to 0.3 ms late sampling, stamped exactly, reads as
  // jitter: an upper bound): every predicted bias below 1 %, all judgeable.
  printGate(r.final_verdict);
  EXPECT_EQ(r.final_verdict.unjudgeableNames(), "");
  for (int j = 0; j < 6; ++j)
    EXPECT_LT(r.final_verdict.predicted_bias(j), 0.01) << parameterName(j);
  EXPECT_GT(r.final_verdict.stamp_sigma, 0.0);
  EXPECT_LT(r.final_verdict.stamp_sigma, 0.2e-3);
}

TEST_F(OnlineIdentificationTest, LateStampsAttenuateTheInertiaAsPredictedAndAreTooPoorToJudge) {
  // The true model, the stamps late by U(0, 2 ms): the errors-in-variables effect shrinks
  // M11 and M22 (damping much less); the gate predicts the attenuation 1 − M̂/M, says "too poor
  // to judge" for the M's, never drifted.
  const RobotParameters& truth = truth_;
  OnlineIdentification online(truth, M_V(truth), B_V(truth), params_);
  const StreamResult r = stream(lateRecord(), online, params_);
  const DriftVerdict& d = r.final_verdict;
  printGate(d);
  const Vector6d P_true = parameterVector(M_V(truth), B_V(truth));
  for (int j : {0, 2}) {  // M11 (a_v), M22 (a_ω)
    const double observed = 1.0 - r.P(j) / P_true(j);
    const double predicted = d.predicted_bias(j);
    std::cout << parameterName(j) << ": observed attenuation " << 100 * observed << " %, predicted "
              << 100 * predicted << " %, ratio " << predicted / observed << "\n";
    EXPECT_GT(observed, 0.5 * params_.drift_fraction) << parameterName(j) << ": must matter";
    EXPECT_LE(predicted, kAttenuationFactor * observed) << parameterName(j);
    EXPECT_GE(predicted, observed / kAttenuationFactor) << parameterName(j);
  }
  // σ_t: U(0, 2 ms) has σ = 2/√12 = 0.58 ms, plus the recorder's 0.11 ms.
  EXPECT_NEAR(d.stamp_sigma, std::hypot(kMaxLateness / std::sqrt(12.0), 0.11e-3), 0.05e-3);
  EXPECT_EQ(d.status, DriftStatus::too_poor_to_judge) << d.driftedNames();
  EXPECT_EQ(d.driftedNames(), "");
  EXPECT_EQ(d.unjudgeableNames(), "M11 M12 M22");
  for (int j = 3; j < 6; ++j) EXPECT_LT(d.predicted_bias(j), 0.01) << parameterName(j);
  expectGateExplainsTheError(d, r, truth);
}

TEST_F(OnlineIdentificationTest, LateExponentialStampsAreNeverDrifted) {
  // Exponential lateness (mean 1 ms, unbounded: sometimes beyond half the period, where the
  // gate's regular clock takes a late sample for a lost one, a step of T in its grid), stamps
  // kept in receive order (a frame is not received before the one sent ahead of it): the gate
  // overstates (measured: 129 % predicted for 43 % observed on M11), never a wrong WARN, and it
  // explains the error it hides.
  Recording late = rec_;
  std::mt19937 gen(5);
  std::exponential_distribution<double> lateness(1.0 / 1e-3);
  for (std::size_t k = 0; k < late.encoders.size(); ++k) {
    late.encoders[k].t += lateness(gen);
    if (k > 0) late.encoders[k].t = std::max(late.encoders[k].t, late.encoders[k - 1].t + 1e-5);
  }
  OnlineIdentification online(truth_, M_V(truth_), B_V(truth_), params_);
  const StreamResult r = stream(late, online, params_);
  const DriftVerdict& d = r.final_verdict;
  printGate(d);
  const Vector6d P_true = parameterVector(M_V(truth_), B_V(truth_));
  for (int j : {0, 2}) {
    std::cout << parameterName(j) << ": observed attenuation " << 100 * (1.0 - r.P(j) / P_true(j))
              << " %, predicted " << 100 * d.predicted_bias(j) << " %\n";
  }
  EXPECT_NE(d.status, DriftStatus::drifted) << d.driftedNames();
  expectGateExplainsTheError(d, r, truth_);
}

TEST_F(OnlineIdentificationTest, AModelFiftyPercentOffConvergesToTheRobotAndIsDrifted) {
  // Model M·1.5, B·0.5. Its scale s' = 1.5·s_M, 0.5·s_B, so the true robot is off by
  // 0.5/1.5 = 33 % of s' in M11, M22 and by 100 % of s' in B11, B22: beyond drift_fraction =
  // 10 %. M12 = B12 = 0 on the symmetric robot in both: not drifted.
  const Eigen::Matrix2d M_wrong = (1.0 + kModelOff) * M_V(truth_);
  const Eigen::Matrix2d B_wrong = (1.0 - kModelOff) * B_V(truth_);
  OnlineIdentification online(truth_, M_wrong, B_wrong, params_);
  const StreamResult r = stream(rec_, online, params_);
  expectConverged(r, truth_);
  EXPECT_EQ(r.final_verdict.status, DriftStatus::drifted);
  EXPECT_EQ(r.final_verdict.driftedNames(), "M11 M22 B11 B22");
  EXPECT_EQ(r.final_verdict.unjudgeableNames(), "");  // regular stamps: every P_j judged
  EXPECT_NEAR(r.final_verdict.relative_error(0), -kModelOff / (1.0 + kModelOff), kConvergenceTol);
  EXPECT_NEAR(r.final_verdict.relative_error(3), kModelOff / (1.0 - kModelOff), kConvergenceTol);
  // Before min_updates the same estimate is no verdict: warming up, drifted names informative.
  EXPECT_EQ(r.before_min_updates.status, DriftStatus::warming_up);
  EXPECT_LT(r.before_min_updates.updates, static_cast<uint64_t>(params_.min_updates));
}

TEST_F(OnlineIdentificationTest, AModelFiftyPercentOffWithLateStampsIsDriftedInTheDamping) {
  // The model 50 % off and the late stamps: B11, B22 are judged (their predicted bias is far
  // below drift_fraction/2) and drifted; the M's are not judged and not named, although their
  // estimates, attenuated, are beyond drift_fraction from the model too.
  const Eigen::Matrix2d M_wrong = (1.0 + kModelOff) * M_V(truth_);
  const Eigen::Matrix2d B_wrong = (1.0 - kModelOff) * B_V(truth_);
  OnlineIdentification online(truth_, M_wrong, B_wrong, params_);
  const StreamResult r = stream(lateRecord(), online, params_);
  const DriftVerdict& d = r.final_verdict;
  printGate(d);
  EXPECT_EQ(d.status, DriftStatus::drifted);
  EXPECT_EQ(d.driftedNames(), "B11 B22");
  EXPECT_EQ(d.unjudgeableNames(), "M11 M12 M22");
  EXPECT_GT(std::abs(d.relative_error(0)), params_.drift_fraction);  // gated, not named
  EXPECT_NEAR(d.relative_error(3), kModelOff / (1.0 - kModelOff), 0.05);
}

TEST(OnlineIdentification, WarmsUpUntilMinUpdatesEvenWhenFarOff) {
  // A model 50 % off, min_updates = 1000 (5 s): the verdict waits for the 1000th update.
  const RobotParameters truth;
  OnlineIdentificationParameters params;
  params.min_updates = 1000;
  OnlineIdentification online(truth, 1.5 * M_V(truth), 0.5 * B_V(truth), params);
  const StreamResult r = stream(excitedRun(truth, kRunTime), online, params);
  EXPECT_EQ(r.before_min_updates.status, DriftStatus::warming_up);
  EXPECT_EQ(r.before_min_updates.updates + 1, 1000u);
  EXPECT_EQ(r.final_verdict.status, DriftStatus::drifted);
}

TEST(OnlineIdentification, ValidateNamesEachBadParameter) {
  OnlineIdentificationParameters p;
  EXPECT_TRUE(p.validate("/identify_online/").empty());
  p.drift_fraction = 0.0;
  p.min_updates = 0;
  p.rls.forgetting_factor = 1.5;
  p.buffer_time = 0.05;  // shorter than a whole window (2·50 ms)
  const auto e = p.validate("/identify_online/");
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0], "/identify_online/forgetting_factor = 1.5 must be in (0, 1]");
  EXPECT_EQ(e[1].rfind("/identify_online/drift_fraction = 0 must be", 0), 0u) << e[1];
  EXPECT_EQ(e[2].rfind("/identify_online/min_updates = 0 must be", 0), 0u) << e[2];
  EXPECT_EQ(e[3].rfind("/identify_online/buffer_time = 0.05 must be", 0), 0u) << e[3];
}

TEST(OnlineIdentification, OutOfOrderStampsAreDropped) {
  const RobotParameters truth;
  OnlineIdentificationParameters params;
  params.batch = 1;
  OnlineIdentification online(truth, M_V(truth), B_V(truth), params);
  online.addVoltage(0.0, Eigen::Vector2d::Zero());
  for (int k = 0; k < 40; ++k) online.addEncoder(0.005 * k, Eigen::Vector2d::Zero());
  const uint64_t n = online.updates();
  EXPECT_GT(n, 0u);  // at rest, E = 0: rows τ_V = 0 = Φ_V·P
  EXPECT_EQ(online.addEncoder(0.1, Eigen::Vector2d::Ones()), 0);  // older than the newest
  EXPECT_EQ(online.updates(), n);
  EXPECT_TRUE(online.parameters().isApprox(online.modelParameters()));
}

}  // namespace
