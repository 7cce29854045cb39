// Online estimate of the seed's τ_V = M_V·V' + B_V·V = Φ_V(V, V')·P, P = [M11 M12 M22 B11
// B12 B22]ᵀ, on the live encoder and voltage streams, and the verdict whether the robot still
// matches the model the controller uses (a payload, a soft tyre, a worn gearbox move it away).
// Data flow:
//   addVoltage(t, E), addEncoder(t, φ) → the last buffer_time of both (the voltage in force at
//   the oldest encoder sample kept) → every `batch` encoder samples: regressionSamples()
//   (identification.h: Savitzky–Golay V, V' and the filtered τ_V = (ᵂT_V)ᵀ·ρ·K_W·E; the newest
//   complete window is one half window, 50 ms, old) → one RecursiveLeastSquares::update per
//   row not seen before (recursive_least_squares.h, started at the model's P) → P, cov(P).
// Verdict (drift()): warming_up while updates < min_updates; else, with
//   e_j = |P_j − P_model,j|/s_j,   s = parameterScale(M_model, B_model)
// (s_j = M11, √(M11·M22), M22, B11, √(B11·B22), B22: the off-diagonals are judged against the
// largest coupling an SPD matrix with those diagonals can have) and the timing gate below:
//   drifted            some judgeable P_j has e_j > drift_fraction (only those are named);
//   too_poor_to_judge  none of the judgeable ones has, but some P_j are not judgeable;
//   matches            every P_j judgeable and none beyond drift_fraction.
//
// Timing gate. The encoder angle stamped t_j was sampled at τ_j = t_j − δ_j (δ_j: the
// delivery's lateness; the stamps are receive times), so φ_j ≈ φ(t_j) − W(t_j)·δ_j and the
// Savitzky–Golay estimates of row k (weights w_d,j of its window, d = 1: V, d = 2: V') carry,
// in channel i (v, ω), an error
//   u⁽ᵈ⁾_i,k ≈ −Σ_j w_d,j·V_i(t_j)·δ_j,   var ≈ ‖w_d‖²·σ_t²·V_i,k²   for independent δ_j
// (Σ_j w_d,j = 0: a lateness common to the whole window cancels): noise in the regressors,
// proportional to the speed. Noise u in a regressor x attenuates its coefficient (errors in
// variables): least squares on x̂ = x + u, u ⊥ x, gives β̂ = β·var(x)/(var(x) + var(u)), a
// relative bias var(u)/mean(x̂²) of the measured x̂. Φ_V's columns are nearly uncorrelated
// under the excitation (V ⊥ V' over a period, v ⊥ ω on disjoint lines), so per column, summed
// with the RLS's forgetting λ (the same memory):
//   a_i = Σ_k λⁿ⁻ᵏ·(u⁽²⁾_i,k)² / Σ_k λⁿ⁻ᵏ·V̂'_i,k²   inertia: M11 a_v, M22 a_ω, M12 max(a_v, a_ω)
//   b_i = Σ_k λⁿ⁻ᵏ·(u⁽¹⁾_i,k)² / Σ_k λⁿ⁻ᵏ·V̂_i,k²    damping: B11 b_v, B22 b_ω, B12 max(b_v, b_ω)
// For independent jitter a_i ≈ ‖w₂‖²·σ_t²·mean(V_i²)/mean(V̂'_i²) and b_i ≈ ‖w₁‖²·σ_t²
// (b ≪ a: ‖w₁‖² ~ 1/h², ‖w₂‖² ~ 1/h⁴). The gate takes u from the record itself instead: the
// controller samples on a regular clock, τ_j = τ₀ + n_j·T, and the stamps carry the delivery's
// irregularity. Per batch, T = median of the buffer's intervals d_j = t_j − t_{j−1},
// n_j − n_{j−1} = max(1, round(d_j/T)) (a longer interval is a lost sample), and
//   u_k = [V̂_k, V̂'_k from the stamps t_j] − [the same from the grid g_j = t₀ + n_j·T]:
// row k's estimates once more with its samples on the regular clock, the realized effect of
// the stamps' irregularity, of which ‖w_d‖²·σ_t²·V² is only the mean for independent errors.
// A loaded host's lateness is correlated from frame to frame (bursts, lost samples), and there
// the independent formula misstates it (identification.md, "Online estimate": in
// user-mode-linux it predicted a_v = 3.3, more than all of V̂', for an observed attenuation of
// 0.95; the realized u gives 0.81). The reported jitter is
//   σ_t² = mean((d_j − (n_j − n_{j−1})·T)²)/2   (an interval carries two errors)
// over the buffer's intervals no longer than the half window h (a longer one is a gap no
// window spans), RMS over the RLS's memory.
// P_j is judgeable when its predicted bias is at most drift_fraction/2: an unchanged parameter
// then reads at most half the tolerance off (no wrong WARN), and a drift beyond
// 1.5·drift_fraction still WARNs. No tuned constants. Assumptions: both wheels are sampled
// together (one stamp; when their frames come from different samples, as a burst can deliver
// them, the gate does not see it and understates); a lateness beyond T/2 reads as a lost
// sample (a step of T in the grid), and sampling that is itself irregular but stamped exactly
// reads as jitter: both overstate (they err towards "too poor to judge").
//
// Stamps are seconds on any clock shared by both streams; the encoder stamps must be the
// sampling times and the voltage stamps the times the bridge applies them (identification.md,
// "Checking the record"). ROS-free, no clocks; the batches allocate (regressionSamples), so it
// runs beside the control loop, never inside it.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/identification/recursive_least_squares.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

struct OnlineIdentificationParameters {
  RecursiveLeastSquaresParameters rls;  ///< forgetting_factor λ: memory 1/(1 − λ) updates
  IdentificationParameters regression;  ///< Savitzky–Golay window, max_voltage_age
  /// WARN beyond this fraction of s_j [-], (0, 10]; a P_j whose predicted bias from the stamps
  /// exceeds half of it is not judged.
  double drift_fraction = 0.1;
  int64_t min_updates = 4000;  ///< RLS updates before a verdict [-] (20 s at 200 Hz)
  double buffer_time = 0.3;    ///< [s] history kept: > 2 half windows plus a batch
  int batch = 10;              ///< encoder samples per regression batch (50 ms at 200 Hz)

  /// One message per invalid parameter, in parameter_check.h's format, naming prefix + key.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

enum class DriftStatus {
  warming_up,         ///< fewer than min_updates updates: no verdict yet
  matches,            ///< every P_j judgeable and |P_j − P_model,j| ≤ drift_fraction·s_j
  drifted,            ///< some judgeable P_j beyond drift_fraction·s_j: the model no longer fits
  too_poor_to_judge,  ///< none of the judgeable beyond, but some P_j not judgeable (stamps)
};
const char* toString(DriftStatus s);

struct DriftVerdict {
  DriftStatus status = DriftStatus::warming_up;
  /// Per P_j: judgeable and beyond drift_fraction·s_j; also while warming up (informative).
  std::array<bool, 6> drifted{};
  std::array<bool, 6> judgeable{};             ///< predicted_bias_j ≤ drift_fraction/2
  Vector6d relative_error = Vector6d::Zero();  ///< (P_j − P_model,j)/s_j [-]
  /// The relative bias the encoder stamps' irregularity alone puts on P_j [-] (a_v,
  /// max(a_v, a_ω), a_ω, b_v, max(b_v, b_ω), b_ω; the header comment): P̂_j ≈ (1 − bias_j)·P_j.
  Vector6d predicted_bias = Vector6d::Zero();
  double stamp_sigma = 0.0;  ///< σ_t [s], the stamps' jitter, RMS over the RLS's memory
  uint64_t updates = 0;

  /// The drifted parameters' names, space-separated ("M11 M22 B11 B22"); empty when none.
  std::string driftedNames() const;
  /// The parameters that could not be judged ("M11 M12 M22"); empty when none.
  std::string unjudgeableNames() const;
  /// The largest predicted bias of the parameters not judgeable [-]; 0 when none.
  double largestUnjudgeableBias() const;
};

class OnlineIdentification {
 public:
  /// @param robot geometry and motors (ᵛT_W, the input matrix of τ_V); its M_V, B_V unused.
  /// @param M_model, B_model the model the controller uses (robot_model or its identified:
  ///        block): the RLS starts there and the verdict compares against it.
  /// @pre params.validate() and robot.validate() are empty; M_model, B_model SPD.
  OnlineIdentification(const RobotParameters& robot, const Eigen::Matrix2d& M_model,
                       const Eigen::Matrix2d& B_model,
                       const OnlineIdentificationParameters& params);

  /// Voltages E = [e_D e_E] [V] applied from t [s] on (zero-order hold); E = 0 while the
  /// controllers are disabled. Stamps out of order are dropped.
  void addVoltage(double t, const Eigen::Vector2d& E);
  /// Both wheels' unwrapped angles φ = [φ_D φ_E] [rad] sampled at t [s]. Every `batch`-th
  /// sample runs a regression batch; returns the RLS updates it made (0 between batches).
  /// A stamp not after the previous one is dropped.
  int addEncoder(double t, const Eigen::Vector2d& phi);

  Vector6d parameters() const { return rls_.parameters(); }  ///< P
  Matrix6d covariance() const { return rls_.covariance(); }  ///< cov(P), units of P_i·P_j
  uint64_t updates() const { return rls_.updates(); }
  const Vector6d& modelParameters() const { return P_model_; }  ///< P of M_model, B_model
  const Vector6d& scale() const { return scale_; }              ///< s

  DriftVerdict drift() const;

 private:
  RobotParameters robot_;
  OnlineIdentificationParameters params_;
  Vector6d P_model_, scale_;
  RecursiveLeastSquares rls_;
  std::deque<EncoderSample> encoders_;
  std::deque<VoltageSample> voltages_;
  double last_row_t_;  ///< [s] stamp of the newest row fed to the RLS
  int pending_ = 0;    ///< encoder samples since the last batch
  // The timing gate's sums, forgetting-weighted as the RLS's rows (per channel v, ω):
  Eigen::Vector2d noise_V_dot_ = Eigen::Vector2d::Zero();  ///< Σ λⁿ⁻ᵏ·(u⁽²⁾)²
  Eigen::Vector2d power_V_dot_ = Eigen::Vector2d::Zero();  ///< Σ λⁿ⁻ᵏ·V̂'²
  Eigen::Vector2d noise_V_ = Eigen::Vector2d::Zero();      ///< Σ λⁿ⁻ᵏ·(u⁽¹⁾)²
  Eigen::Vector2d power_V_ = Eigen::Vector2d::Zero();      ///< Σ λⁿ⁻ᵏ·V̂²
  double sigma2_sum_ = 0.0, row_weight_sum_ = 0.0;  ///< Σ λⁿ⁻ᵏ·σ_t², Σ λⁿ⁻ᵏ
};

}  // namespace diff_drive_can
