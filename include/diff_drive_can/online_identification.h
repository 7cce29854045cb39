// Online estimate of the seed's τ_V = M_V·V' + B_V·V = Φ_V(V, V')·P, P = [M11 M12 M22 B11
// B12 B22]ᵀ, on the live encoder and voltage streams, and the verdict whether the robot still
// matches the model the controller uses (a payload, a soft tyre, a worn gearbox move it away).
// Data flow:
//   addVoltage(t, E), addEncoder(t, φ) → the last buffer_time of both (the voltage in force at
//   the oldest encoder sample kept) → every `batch` encoder samples: regressionSamples()
//   (identification.h: Savitzky–Golay V, V' and the filtered τ_V = (ᵂT_V)ᵀ·ρ·K_W·E; the newest
//   complete window is one half window, 50 ms, old) → one RecursiveLeastSquares::update per
//   row not seen before (recursive_least_squares.h, started at the model's P) → P, cov(P).
// Verdict (drift()): warming_up while updates < min_updates; else drifted when some
//   |P_j − P_model,j| > drift_fraction·s_j,   s = parameterScale(M_model, B_model)
// (s_j = M11, √(M11·M22), M22, B11, √(B11·B22), B22: the off-diagonals are judged against the
// largest coupling an SPD matrix with those diagonals can have), matches otherwise.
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

#include "diff_drive_can/identification.h"
#include "diff_drive_can/recursive_least_squares.h"
#include "diff_drive_can/robot_parameters.h"

namespace diff_drive_can {

struct OnlineIdentificationParameters {
  RecursiveLeastSquaresParameters rls;  ///< forgetting_factor λ: memory 1/(1 − λ) updates
  IdentificationParameters regression;  ///< Savitzky–Golay window, max_voltage_age
  double drift_fraction = 0.1;          ///< WARN beyond this fraction of s_j [-], (0, 10]
  int64_t min_updates = 4000;           ///< RLS updates before a verdict [-] (20 s at 200 Hz)
  double buffer_time = 0.3;             ///< [s] history kept: > 2 half windows plus a batch
  int batch = 10;                       ///< encoder samples per regression batch (50 ms at 200 Hz)

  /// One message per invalid parameter, in parameter_check.h's format, naming prefix + key.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

enum class DriftStatus {
  warming_up,  ///< fewer than min_updates updates: no verdict yet
  matches,     ///< every |P_j − P_model,j| ≤ drift_fraction·s_j
  drifted,     ///< some parameter beyond drift_fraction·s_j: the model no longer fits
};
const char* toString(DriftStatus s);

struct DriftVerdict {
  DriftStatus status = DriftStatus::warming_up;
  std::array<bool, 6> drifted{};               ///< per P_j, also while warming up (informative)
  Vector6d relative_error = Vector6d::Zero();  ///< (P_j − P_model,j)/s_j [-]
  uint64_t updates = 0;

  /// The drifted parameters' names, space-separated ("M11 M22 B11 B22"); empty when none.
  std::string driftedNames() const;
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
};

}  // namespace diff_drive_can
