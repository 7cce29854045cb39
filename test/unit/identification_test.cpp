// Identification of M_V and B_V (identification.h), its Savitzky–Golay differentiator, the
// excitation and the RLS, on runs of the package's own simulator recorded as motor_sim and
// the drivers deliver them: SimulatedBase (the seed's state equation) with encoder
// quantisation, voltages commanded at 100 Hz and applied 0.2 ms after their stamp, encoder
// samples at 200 Hz with 0–0.3 ms sampling jitter. Expected values are M_V(p), B_V(p) of the
// simulated robot's parameters p; the identifier gets a prior whose body and rotor values are
// deliberately wrong (they only scale the conditioning), so it cannot echo them.
#include "diff_drive_can/core/identification/identification.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <sstream>

#include "diff_drive_can/core/identification/excitation.h"
#include "diff_drive_can/core/identification/recursive_least_squares.h"
#include "diff_drive_can/core/identification/savitzky_golay.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/simulation/simulated_base.h"
#include "simulated_recording.h"

using namespace diff_drive_can;
using namespace diff_drive_can::test;

namespace {

constexpr double kParameterTol = 0.02;  ///< 2 % of P_j or of its scale s_j
constexpr double kRunTime = 30.0;       ///< [s] a 30 s excitation
/// A robot whose wheels and motors differ: r_D ≠ r_E, unequal R, K, J, β (M12, B12 ≠ 0).
RobotParameters asymmetricRobot() {
  RobotParameters p;
  p.geometry.r_D = 0.052;
  p.geometry.r_E = 0.046;
  p.motor_left.resistance = 2.6;
  p.motor_left.torque_constant = 0.017;
  p.motor_left.rotor_inertia = 2.5e-5;
  p.motor_left.viscous_friction = 3.0e-5;
  p.motor_left.gear_ratio = 24.0;
  return p;
}

/// Same geometry and motor electrics (τ_V from E is known), but mass, inertia, frictions and
/// rotor inertias wrong by 50 % and more: only the conditioning scale comes from them.
RobotParameters wrongPrior(RobotParameters p) {
  p.mass *= 1.5;
  p.inertia *= 0.5;
  p.linear_friction *= 2.0;
  p.angular_friction *= 0.5;
  p.motor_right.rotor_inertia *= 1.5;
  p.motor_left.rotor_inertia *= 0.6;
  p.motor_right.viscous_friction *= 2.0;
  return p;
}

/// |P_j − P_true,j| ≤ tol·P_true,j, or ≤ tol·s_j (s_j = √(M11·M22), √(B11·B22)) where the
/// true value is 0 or smaller than that bound.
void expectParameters(const Vector6d& P, const RobotParameters& truth) {
  const Vector6d P_true = parameterVector(M_V(truth), B_V(truth));
  const Vector6d s = parameterScale(M_V(truth), B_V(truth));
  for (int j = 0; j < 6; ++j) {
    const double bound = kParameterTol * (std::abs(P_true(j)) > 1e-12 ? std::abs(P_true(j)) : s(j));
    EXPECT_NEAR(P(j), P_true(j), bound) << parameterName(j) << ": true " << P_true(j);
  }
}

}  // namespace

TEST(SavitzkyGolay, ExactForPolynomialsUpToItsOrderOnUnevenStamps) {
  // y = 1 + 2t − 3t² + 0.5t³ (degree 3 = order): y' = 2 − 6t + 1.5t², y'' = −6 + 3t.
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> dt(0.003, 0.007);
  std::vector<double> t{0.0}, y;
  while (t.back() < 1.0) t.push_back(t.back() + dt(gen));
  for (double s : t) y.push_back(1 + 2 * s - 3 * s * s + 0.5 * s * s * s);
  SavitzkyGolayParameters p;
  p.half_window = 0.03;
  p.order = 3;
  SavitzkyGolayWeights w;
  int checked = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!savitzkyGolayWeights(t, k, p, w)) continue;
    const Eigen::Vector3d d = w.apply(y);
    const double s = t[k];
    EXPECT_NEAR(d(0), 1 + 2 * s - 3 * s * s + 0.5 * s * s * s, 1e-9);
    EXPECT_NEAR(d(1), 2 - 6 * s + 1.5 * s * s, 1e-7);
    EXPECT_NEAR(d(2), -6 + 3 * s, 1e-5);
    ++checked;
  }
  EXPECT_GT(checked, static_cast<int>(t.size()) - 20);  // all but about one window at each end
  EXPECT_FALSE(savitzkyGolayWeights(t, 0, p, w));       // no samples before the first
  EXPECT_FALSE(savitzkyGolayWeights(t, t.size() - 1, p, w));
}

TEST(SavitzkyGolay, RefusesAWindowAcrossAGap) {
  std::vector<double> t;
  for (int i = 0; i < 20; ++i) t.push_back(0.005 * i);
  for (int i = 0; i < 20; ++i) t.push_back(0.2 + 0.005 * i);  // 105 ms without a sample
  SavitzkyGolayParameters p;
  SavitzkyGolayWeights w;
  EXPECT_TRUE(savitzkyGolayWeights(t, 10, p, w));
  EXPECT_FALSE(savitzkyGolayWeights(t, 19, p, w));  // nothing after it within h/2
  EXPECT_FALSE(savitzkyGolayWeights(t, 20, p, w));
}

TEST(SavitzkyGolay, ValidateNamesTheParameter) {
  SavitzkyGolayParameters p;
  p.half_window = -1;
  p.order = 1;
  const auto e = p.validate("differentiator/");
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].find("differentiator/half_window"), std::string::npos);
  EXPECT_NE(e[1].find("differentiator/order"), std::string::npos);
}

TEST(Excitation, StaysWithinTheLimitsOnTheRobotItWasDesignedFor) {
  const RobotParameters p;  // config/robot.yaml's values
  const ExcitationParameters limits;
  const VoltageExcitation excitation(limits, p);
  // Independent of the excitation's own prediction: simulate SimulatedBase under it.
  SimulatedBase sim(p, kCountsPerRev);
  const std::array<BridgeMode, 2> drive{{BridgeMode::drive, BridgeMode::drive}};
  double v_max = 0, w_max = 0, E_max = 0, v_dot_max = 0, w_dot_max = 0;
  constexpr double dt = 1e-3;
  Eigen::Vector2d V_prev = Eigen::Vector2d::Zero();
  for (double t = 0; t < kRunTime; t += dt) {
    const Eigen::Vector2d E = excitation.voltage(t);
    sim.step(drive, E, dt);
    const Eigen::Vector2d V = sim.twist();
    v_max = std::max(v_max, std::abs(V(0)));
    w_max = std::max(w_max, std::abs(V(1)));
    v_dot_max = std::max(v_dot_max, std::abs(V(0) - V_prev(0)) / dt);
    w_dot_max = std::max(w_dot_max, std::abs(V(1) - V_prev(1)) / dt);
    E_max = std::max(E_max, E.cwiseAbs().maxCoeff());
    V_prev = V;
  }
  constexpr double kFiniteDifferenceTol = 1.01;  // backward differences at 1 ms
  EXPECT_LE(v_max, limits.max_linear_velocity);
  EXPECT_LE(w_max, limits.max_angular_velocity);
  EXPECT_LE(v_dot_max, limits.max_linear_acceleration * kFiniteDifferenceTol);
  EXPECT_LE(w_dot_max, limits.max_angular_acceleration * kFiniteDifferenceTol);
  EXPECT_LE(E_max, limits.max_voltage);
  // It uses the room it has: some limit is reached within 10 %.
  EXPECT_GT(std::max({v_max / limits.max_linear_velocity, w_max / limits.max_angular_velocity,
                      v_dot_max / limits.max_linear_acceleration,
                      w_dot_max / limits.max_angular_acceleration}),
            0.9);
  EXPECT_EQ(excitation.voltage(0.0), Eigen::Vector2d::Zero());  // the fade starts at 0 V
}

TEST(Excitation, ChannelsAreUncorrelatedOverAPeriod) {
  // Disjoint frequency lines: the τ_V channels' correlation over one period T vanishes.
  const RobotParameters p;
  ExcitationParameters params;
  params.fade_time = 0;
  const VoltageExcitation excitation(params, p);
  const Eigen::Matrix2d Gamma = voltageToTauV(p);
  double ff = 0, tt = 0, ft = 0;
  for (double t = 0; t < params.period; t += 1e-3) {
    const Eigen::Vector2d tau = Gamma * excitation.voltage(t);
    ff += tau(0) * tau(0);
    tt += tau(1) * tau(1);
    ft += tau(0) * tau(1);
  }
  EXPECT_LT(std::abs(ft) / std::sqrt(ff * tt), 1e-3);
}

TEST(Identification, SymmetricRobotThirtySecondsWithinTwoPercent) {
  // config/robot.yaml: P = [8.2 0 0.172 67.7 0 1.562] (doc/model.md, worked example);
  // M12 and B12 are 0 and must come out within 2 % of √(M11·M22) = 1.188 kg·m and
  // √(B11·B22) = 10.28 N·s.
  const RobotParameters truth;
  const Recording rec = excitedRun(truth, kRunTime);
  const IdentificationResult r =
      identify(rec.encoders, rec.voltages, wrongPrior(truth), IdentificationParameters());
  ASSERT_EQ(r.fit.status, IdentificationStatus::ok) << r.fit.message;
  expectParameters(r.fit.P, truth);
  EXPECT_LT(r.fit.condition_number, IdentificationParameters().max_condition_number);
  // The fit explains the effort and the identified model predicts the held-out V.
  EXPECT_GT(r.fit.tau_fit.r_squared.minCoeff(), 0.99);
  ASSERT_GT(r.validation.t.size(), 1000u);  // 7.5 s at 200 Hz, minus the window
  EXPECT_GT(r.validation.fit.r_squared.minCoeff(), 0.99);
  std::cout << "symmetric: P = " << r.fit.P.transpose() << ", cond " << r.fit.condition_number
            << ", tau R2 " << r.fit.tau_fit.r_squared.transpose() << ", validation R2 "
            << r.validation.fit.r_squared.transpose() << "\n";
}

TEST(Identification, AsymmetricRobotAllSixWithinTwoPercent) {
  const RobotParameters truth = asymmetricRobot();
  const Vector6d P_true = parameterVector(M_V(truth), B_V(truth));
  // The robot is asymmetric enough to matter: |M12|, |B12| ≥ 5 % of their scale.
  const Vector6d s = parameterScale(M_V(truth), B_V(truth));
  ASSERT_GT(std::abs(P_true(1)), 0.05 * s(1));
  ASSERT_GT(std::abs(P_true(4)), 0.05 * s(4));
  const Recording rec = excitedRun(truth, kRunTime);
  const IdentificationResult r =
      identify(rec.encoders, rec.voltages, wrongPrior(truth), IdentificationParameters());
  ASSERT_EQ(r.fit.status, IdentificationStatus::ok) << r.fit.message;
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(r.fit.P(j), P_true(j), kParameterTol * std::abs(P_true(j))) << "P(" << j << ")";
  }
  EXPECT_GT(r.validation.fit.r_squared.minCoeff(), 0.99);
  std::cout << "asymmetric: P_true = " << P_true.transpose()
            << "\n            P      = " << r.fit.P.transpose() << ", cond "
            << r.fit.condition_number << "\n";
}

TEST(Identification, ConstantSpeedIsReportedIllConditioned) {
  // At constant E, after 2 s (> 15 time constants of 0.12 s) the robot runs at constant V:
  // V' is only differentiation noise, the M columns are empty. Straight and on an arc.
  const RobotParameters truth;
  for (const Eigen::Vector2d& E : {Eigen::Vector2d(6, 6), Eigen::Vector2d(7, 4)}) {
    const Recording rec = record(
        truth, [&](double) { return E; }, kRunTime, 2.0);
    const IdentificationResult r =
        identify(rec.encoders, rec.voltages, truth, IdentificationParameters());
    EXPECT_EQ(r.fit.status, IdentificationStatus::ill_conditioned) << "E = " << E.transpose();
    EXPECT_GT(r.fit.condition_number, IdentificationParameters().max_condition_number);
    EXPECT_NE(r.fit.message.find("ill-conditioned"), std::string::npos);
    EXPECT_TRUE(r.validation.t.empty());
    std::cout << "constant E = " << E.transpose() << ": cond " << r.fit.condition_number << "\n";
  }
}

TEST(Identification, EstimatesAVoltageLatencyThatWouldBiasM) {
  // Voltages applied 3 ms after their stamp: δM11 ≈ d·B11 = 0.003·67.7 = 0.20 kg (2.5 %) when
  // ignored. estimateVoltageDelay finds d to its 0.5 ms step; with it all six are within 2 %.
  const RobotParameters truth;
  constexpr int kLatency = 30;  // 3 ms in kGrid steps
  constexpr double kDelayStep = 5e-4;
  const VoltageExcitation excitation(ExcitationParameters(), truth);
  const Recording rec = record(
      truth, [&](double t) { return excitation.voltage(t); }, kRunTime, 0.0, kLatency);
  const IdentificationParameters params;
  const IdentificationResult ignored = identify(rec.encoders, rec.voltages, truth, params);
  ASSERT_EQ(ignored.fit.status, IdentificationStatus::ok);
  EXPECT_GT(ignored.fit.P(0) - M_V(truth)(0, 0), 0.015 * M_V(truth)(0, 0));
  const double d =
      estimateVoltageDelay(rec.encoders, rec.voltages, truth, params, 0.01, kDelayStep);
  EXPECT_NEAR(d, kLatency * kGrid, kDelayStep);
  const IdentificationResult r =
      identify(rec.encoders, delayedVoltages(rec.voltages, d), truth, params);
  ASSERT_EQ(r.fit.status, IdentificationStatus::ok);
  expectParameters(r.fit.P, truth);
  std::cout << "latency 3 ms: M11 " << ignored.fit.P(0) << " ignored, estimated d = " << d
            << " s, M11 " << r.fit.P(0) << "\n";
}

TEST(Identification, TrueModelReproducesTheMeasuredTwist) {
  // simulateValidation with the true M_V, B_V from the first measured V follows the encoder
  // twist (differences: quantisation, sampling jitter and the 0.2 ms command latency).
  const RobotParameters truth = asymmetricRobot();
  const Recording rec = excitedRun(truth, kRunTime);
  const auto samples =
      regressionSamples(rec.encoders, rec.voltages, truth, IdentificationParameters());
  const ValidationResult v = simulateValidation(M_V(truth), B_V(truth), voltageToTauV(truth),
                                                samples, 0, samples.size(), rec.voltages);
  ASSERT_EQ(v.t.size(), samples.size());
  EXPECT_GT(v.fit.r_squared.minCoeff(), 0.999);
  EXPECT_LT(v.fit.rms(0), 0.005);  // [m/s]
  EXPECT_LT(v.fit.rms(1), 0.02);   // [rad/s]
}

TEST(Identification, TooFewSamplesAndBadParametersAreNamed) {
  const RobotParameters truth;
  const IdentificationResult r = identify({}, {}, truth, IdentificationParameters());
  EXPECT_EQ(r.fit.status, IdentificationStatus::too_few_samples);
  IdentificationParameters p;
  p.validation_fraction = 1.5;
  p.max_condition_number = 0.5;
  const auto e = p.validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].find("validation_fraction"), std::string::npos);
  EXPECT_NE(e[1].find("max_condition_number"), std::string::npos);
}

TEST(RecursiveLeastSquares, ConvergesAndTracksAPayloadChange) {
  // Run A: config/robot.yaml. Run B: 3 kg of payload (m = 8 kg, M11 = 11.2 kg). RLS from the
  // wrong prior over A then B; λ = 0.9995 forgets with a memory of 2000 samples (10 s).
  const RobotParameters a;
  RobotParameters b = a;
  b.mass += 3.0;
  const IdentificationParameters ip;
  const auto samples_a =
      regressionSamples(excitedRun(a, kRunTime).encoders, excitedRun(a, kRunTime).voltages, a, ip);
  const Recording rec_b = excitedRun(b, kRunTime);
  const auto samples_b = regressionSamples(rec_b.encoders, rec_b.voltages, b, ip);
  const RobotParameters prior = wrongPrior(a);
  const Vector6d scale = parameterScale(M_V(prior), B_V(prior));
  const Eigen::Vector2d tau_ref(B_V(prior)(0, 0) * 0.6, B_V(prior)(1, 1) * 2.0);  // B·V_max
  RecursiveLeastSquares rls(parameterVector(M_V(prior), B_V(prior)), scale, tau_ref,
                            RecursiveLeastSquaresParameters());
  for (const auto& s : samples_a) rls.update(s.V, s.V_dot, s.tau_V);
  expectParameters(rls.parameters(), a);
  for (const auto& s : samples_b) rls.update(s.V, s.V_dot, s.tau_V);
  expectParameters(rls.parameters(), b);
  // The covariance is a covariance: symmetric, positive diagonal.
  const Matrix6d C = rls.covariance();
  EXPECT_TRUE(C.isApprox(C.transpose()));
  EXPECT_GT(C.diagonal().minCoeff(), 0.0);
  std::cout << "RLS after B: " << rls.parameters().transpose() << ", true M11 " << M_V(b)(0, 0)
            << "\n";
}

TEST(Identification, YamlFragmentRoundTripsThroughTheLoader) {
  // identifiedYaml's numbers, read back by identifiedDynamics, are the fit's M_V and B_V.
  const RobotParameters truth = asymmetricRobot();
  const Recording rec = excitedRun(truth, kRunTime);
  const IdentificationResult r =
      identify(rec.encoders, rec.voltages, truth, IdentificationParameters());
  ASSERT_EQ(r.fit.status, IdentificationStatus::ok);
  const std::string yaml = identifiedYaml(r, "2026-12-15", "run.bag");
  EXPECT_NE(yaml.find("identified:\n  M_V: ["), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("# from run.bag"), std::string::npos) << yaml;
  auto list = [&](const std::string& key) {
    std::vector<double> values;
    std::istringstream in(yaml.substr(yaml.find(key + ": [") + key.size() + 3));
    for (int i = 0; i < 4; ++i) {
      double x;
      char sep;
      in >> x >> sep;
      values.push_back(x);
    }
    return values;
  };
  Eigen::Matrix2d M, B;
  EXPECT_TRUE(identifiedDynamics(list("M_V"), list("B_V"), M, B).empty());
  EXPECT_TRUE(M.isApprox(r.fit.M_V, 1e-5));
  EXPECT_TRUE(B.isApprox(r.fit.B_V, 1e-5));
}

TEST(Identification, LoaderRefusesWhatIsNotAPhysicalModel) {
  Eigen::Matrix2d M, B;
  const auto e = identifiedDynamics({8.2, 0, 0.172}, {67.7, 1, 0, 1.5}, M, B);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].find("identified/M_V has 3 numbers"), std::string::npos);
  EXPECT_NE(e[1].find("identified/B_V is not symmetric"), std::string::npos);
  const auto f = identifiedDynamics({8.2, 0, 0, -0.1}, {67.7, 0, 0, NAN}, M, B);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_NE(f[0].find("M_V is not positive definite"), std::string::npos);
  EXPECT_NE(f[1].find("B_V is not finite"), std::string::npos);
}
