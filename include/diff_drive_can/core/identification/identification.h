// Identification of M_V and B_V from a recorded run, with the seed's linear-in-parameters form
// ("Forma linear em parâmetros"):
//   τ_V = M_V·V' + B_V·V = Φ_V(V, V')·P,   P = [M11 M12 M22 B11 B12 B22]ᵀ
//   Φ_V = [[v', ω', 0, v, ω, 0], [0, v', ω', 0, v, ω]]
//   τ_V = (ᵂT_V)ᵀ·ρ·K_W·E                 (the motors' input matrix, from robot.yaml)
// Steps (identify()):
//  1. V and V' from the wheel angles φ: W = φ', W' = φ'' by Savitzky–Golay
//     (savitzky_golay.h), V = ᵛT_W·W, V' = ᵛT_W·W'. τ_V as the derivative, with the same
//     first-derivative weights, of its exact integral ∫τ_V dt under the held voltages, so that
//     both sides of τ_V = Φ_V·P pass through (nearly) the same filter.
//  2. The first (1 − validation_fraction) of the samples: weighted least squares on the
//     stacked rows. Each channel's rows are divided by its τ RMS (N and N·m are not comparable)
//     and each column j of Φ_V is multiplied by the prior magnitude s_j of P_j
//     (parameterScale: M11, √(M11·M22), M22, B11, √(B11·B22), B22 of the robot.yaml model), so
//     that a column measures the effort that parameter explains. The condition number of that
//     scaled matrix judges the excitation: above max_condition_number the fit is refused (a run
//     at constant speed has V' ≈ 0: the M columns carry only differentiation noise).
//     Scaling columns by their own norms instead would hide exactly that.
//  3. Fit quality per channel (R², residual RMS) on the fitted rows; the identified model
//     V' = M_V⁻¹·(τ_V − B_V·V) simulated on the held-out last part from its first measured V,
//     compared with the measured V (R², RMS).
// Pure: inputs in, outputs out, no clocks, no ROS; allocates (an offline tool, not the loop).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

#include "diff_drive_can/core/identification/savitzky_golay.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/model/robot_parameters.h"

namespace diff_drive_can {

/// Both wheels' unwrapped angles φ = [φ_D φ_E] [rad] sampled at time t [s].
struct EncoderSample {
  double t = 0.0;
  Eigen::Vector2d phi = Eigen::Vector2d::Zero();
};

/// Armature voltages E = [e_D e_E] [V] applied from t [s] until the next sample (zero-order
/// hold, as a PWM bridge holds them). A disabled or braking controller is E = 0.
struct VoltageSample {
  double t = 0.0;
  Eigen::Vector2d E = Eigen::Vector2d::Zero();
};

struct IdentificationParameters {
  SavitzkyGolayParameters differentiator;
  double validation_fraction = 0.25;  ///< last part of the run held out of the fit [-], 0..0.9
  double max_condition_number = 100;  ///< of the scaled regressor; above: refused [-]
  double max_voltage_age = 0.1;       ///< [s] an encoder sample whose voltage is older is dropped

  std::vector<std::string> validate() const;
};

/// One row pair of τ_V = Φ_V·P at an encoder stamp.
struct RegressionSample {
  double t = 0.0;                                   ///< [s]
  Eigen::Vector2d V = Eigen::Vector2d::Zero();      ///< [m/s, rad/s]
  Eigen::Vector2d V_dot = Eigen::Vector2d::Zero();  ///< [m/s², rad/s²]
  Eigen::Vector2d tau_V = Eigen::Vector2d::Zero();  ///< filtered (ᵂT_V)ᵀ·ρ·K_W·E [N, N·m]
};

/// Step 1: V, V' and τ_V at every encoder stamp where the Savitzky–Golay window is complete
/// and a voltage younger than max_voltage_age holds. `model` gives ᵛT_W (geometry) and the
/// motors' input matrix voltageToTauV; its M_V and B_V are not used. Voltages above the
/// supply are clipped, as the bridge clips them.
std::vector<RegressionSample> regressionSamples(const std::vector<EncoderSample>& encoders,
                                                const std::vector<VoltageSample>& voltages,
                                                const RobotParameters& model,
                                                const IdentificationParameters& params);

/// Column scale s = [M11, √(M11·M22), M22, B11, √(B11·B22), B22] of a prior model: the largest
/// off-diagonal an SPD matrix with those diagonals can have.
Vector6d parameterScale(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V);

enum class IdentificationStatus {
  ok,
  too_few_samples,  ///< fewer usable rows than parameters (or than a validation segment needs)
  ill_conditioned,  ///< the scaled regressor's condition number exceeds the limit
  not_positive_definite,  ///< the estimate's M_V or B_V is not SPD: not a physical robot
};
const char* toString(IdentificationStatus s);

/// Fit quality of one two-channel signal (index 0: v or f_L, 1: ω or τ_θ).
struct ChannelFit {
  Eigen::Vector2d r_squared = Eigen::Vector2d::Zero();  ///< 1 − SS_res/SS_tot [-]
  Eigen::Vector2d rms = Eigen::Vector2d::Zero();        ///< residual RMS, in the signal's units
};

struct LeastSquaresResult {
  IdentificationStatus status = IdentificationStatus::too_few_samples;
  std::string message;                ///< why not ok, for the user
  std::size_t samples = 0;            ///< row pairs used
  double condition_number = 0.0;      ///< of the row- and column-scaled regressor [-]
  Vector6d P = Vector6d::Zero();      ///< [M11 M12 M22 B11 B12 B22], only meaningful when ok
  Vector6d P_std = Vector6d::Zero();  ///< standard deviations from the residuals (white-noise
                                      ///< assumption: a lower bound on the real uncertainty)
  Eigen::Matrix2d M_V = Eigen::Matrix2d::Zero();  ///< [kg, kg·m, kg·m²]
  Eigen::Matrix2d B_V = Eigen::Matrix2d::Zero();  ///< [N·s/m, N·s, N·m·s/rad]
  ChannelFit tau_fit;                             ///< of τ_V on the fitted rows [N, N·m]
};

/// Step 2: least squares of τ_V = Φ_V·P over samples [begin, end), judged with `scale`
/// (parameterScale of the prior model).
LeastSquaresResult leastSquaresFit(const std::vector<RegressionSample>& samples, std::size_t begin,
                                   std::size_t end, const Vector6d& scale,
                                   double max_condition_number);

/// M_V, B_V from P = [M11 M12 M22 B11 B12 B22].
void matricesFromParameters(const Vector6d& P, Eigen::Matrix2d& M_V, Eigen::Matrix2d& B_V);

/// The measured and the simulated twist on the validation segment.
struct ValidationResult {
  std::vector<double> t;                     ///< [s]
  std::vector<Eigen::Vector2d> V_measured;   ///< from the encoders [m/s, rad/s]
  std::vector<Eigen::Vector2d> V_simulated;  ///< V' = M_V⁻¹·(τ_V − B_V·V) from V_measured[0]
  ChannelFit fit;                            ///< of V_simulated against V_measured
};

/// Step 3: simulates V' = M_V⁻¹·((ᵂT_V)ᵀ·ρ·K_W·E − B_V·V) (RK4, E held, steps ≤ max_step) over
/// the stamps of samples [begin, end) from the measured V at `begin`.
ValidationResult simulateValidation(const Eigen::Matrix2d& M_V, const Eigen::Matrix2d& B_V,
                                    const Eigen::Matrix2d& voltage_to_tau_V,
                                    const std::vector<RegressionSample>& samples, std::size_t begin,
                                    std::size_t end, const std::vector<VoltageSample>& voltages,
                                    double max_step = 1e-3);

struct IdentificationResult {
  LeastSquaresResult fit;
  ValidationResult validation;  ///< empty unless fit.status == ok
  std::size_t fit_samples = 0, validation_samples = 0;
  double fit_begin = 0, fit_end = 0, validation_end = 0;  ///< segment bounds [s]
};

/// Steps 1–3 on a recorded run. `prior` gives the geometry, the motors (τ_V from E) and the
/// scale judging the conditioning; the result does not depend on its M_V, B_V otherwise.
IdentificationResult identify(const std::vector<EncoderSample>& encoders,
                              const std::vector<VoltageSample>& voltages,
                              const RobotParameters& prior, const IdentificationParameters& params);

/// The voltages' latency d (stamp → bridge): the d in [0, max_delay] (steps of `step`) whose
/// fit, with every voltage stamp moved by +d, leaves the smallest Σ(1 − R²) of τ_V. A latency
/// reads as δM ≈ d·B. Returns 0 when no candidate fits (the caller's identify() then says why).
double estimateVoltageDelay(const std::vector<EncoderSample>& encoders,
                            const std::vector<VoltageSample>& voltages,
                            const RobotParameters& prior, const IdentificationParameters& params,
                            double max_delay = 0.02, double step = 5e-4);

/// The voltages with every stamp moved by +delay [s].
std::vector<VoltageSample> delayedVoltages(std::vector<VoltageSample> voltages, double delay);

/// The YAML fragment base_controller loads (robot_model/identified), with where it came from
/// and how well it fits in comments:
///   # identified by `identify` on <date> from <bag> ...
///   identified:
///     M_V: [M11, M12, M12, M22]   # row-major [kg, kg·m; kg·m, kg·m²]
///     B_V: [B11, B12, B12, B22]   # row-major [N·s/m, N·s; N·s, N·m·s/rad]
std::string identifiedYaml(const IdentificationResult& r, const std::string& date,
                           const std::string& source);

/// robot_model/identified/M_V and B_V (4 numbers each, row-major) → M_V, B_V; one message per
/// problem (count, not finite, not symmetric, not positive definite) naming the key.
std::vector<std::string> identifiedDynamics(const std::vector<double>& M_list,
                                            const std::vector<double>& B_list, Eigen::Matrix2d& M_V,
                                            Eigen::Matrix2d& B_V,
                                            const std::string& prefix = "identified/");

}  // namespace diff_drive_can
