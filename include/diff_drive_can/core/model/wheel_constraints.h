// The seed's kinematic constraints of one wheel ("Restrições Cinemáticas nas Rodas",
// "Parâmetros e Restrições da Roda Padrão Fixa / Padrão Direcional / Castor / Suíça /
// Esférica"). A wheel sits in the robot frame at polar coordinates (l, φ) of the vertical
// axis through its contact point; α is the angle between its axle and the line of length l.
// Each wheel gives two scalar constraints, linear in q' and in the wheel's own rates:
//   rolling (ii)  [sin(φ+α)  −cos(φ+α)  −l·cos(α)]·(ᴵR_R(θ))ᵀ·q' − ω_r·r = 0
//   sliding (i)   [cos(φ+α)   sin(φ+α)   l·sin(α)]·(ᴵR_R(θ))ᵀ·q' = 0
// plus the castor's d·α' and the Swedish wheel's β, ω_rp terms.
//
// Geometry behind the seed's signs (checked in wheel_constraints_test): with ψ = φ+α, the
// sliding row projects the contact point's velocity on e_ax = [cosψ sinψ], the rolling row on
// e_roll = [sinψ −cosψ] (e_ax turned by −90°). A wheel spinning at ω_r > 0 about +e_ax (right
// hand) moves its centre along e_roll, so e_ax is the direction of the spin axis for ω_r > 0.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace diff_drive_can {

enum class WheelType {
  fixed_standard,    ///< "roda padrão fixa": α constant
  steered_standard,  ///< "roda padrão direcional": α = α(t), steering axis through the contact
  castor,            ///< "roda castor": α = α(t), steering axis offset by d from the contact
  swedish,           ///< "roda suíça": α constant, rollers at β, roller speed ω_rp free
  spherical,         ///< "roda esférica": α free, no constraint on the chassis
};

/// "fixed", "steered", "castor", "swedish", "spherical" (the tool's YAML type names).
const char* toString(WheelType type);

/// One wheel with the seed's parameters. (l, φ) locate the vertical axis through the contact
/// point, as the seed defines l, for every type (for a castor that is the contact point, not
/// its steering axis; placeCastor() converts).
struct Wheel {
  std::string name;
  WheelType type = WheelType::fixed_standard;
  double l = 0.0;      ///< l, robot origin to the contact point's vertical axis [m], ≥ 0
  double phi = 0.0;    ///< φ, azimuth of the contact point in the robot frame [rad]
  double alpha = 0.0;  ///< α, axle to the line of length l [rad]: constant for fixed and
                       ///< Swedish, the current α(t) for steered and castor, free (any value)
                       ///< for spherical
  double beta = 0.0;   ///< β, roller axis to wheel plane (Swedish) [rad], the roller axis
                       ///< being e_roll turned by +β about ẑ; 0 = "90° Swedish"
  double r = 0.05;     ///< r (r_r), wheel radius [m], > 0 (Swedish: centre to the contact
                       ///< point, over the roller)
  double d = 0.0;      ///< d, castor offset [m]: contact = steering axis + d·e_roll (signed)
  double r_rp = 0.0;   ///< r_rp, roller radius (Swedish) [m], > 0 for a Swedish wheel
  /// ω_r is an input of forwardKinematics() (a driven or encoder wheel); false for passive
  /// wheels, whose ω_r is then solved for like the castor's α' and the Swedish ω_rp.
  bool omega_r_measured = true;

  /// One message per invalid parameter, named `prefix` + key (parameter_check.h; default
  /// prefix "wheel '<name>': "); empty when valid. Angles are checked in radians.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// The wheel's own rates that enter its constraints.
struct WheelRates {
  double omega_r = 0.0;    ///< ω_r, spin about the axle [rad/s]
  double alpha_dot = 0.0;  ///< α', steering rate (castor) [rad/s]
  double omega_rp = 0.0;   ///< ω_rp, roller speed (Swedish) about n_rp = ẑ × u (swedishRows)
                           ///< [rad/s]
};

/// One scalar constraint a·q' + c_omega_r·ω_r + c_alpha_dot·α' + c_omega_rp·ω_rp = 0 [m/s],
/// with a = [seed row]·(ᴵR_R(θ))ᵀ; at θ = 0, a is the seed's row acting on ᴿq'.
struct ConstraintRow {
  Eigen::RowVector3d a = Eigen::RowVector3d::Zero();  ///< [-, -, m]
  double c_omega_r = 0.0;                             ///< [m]
  double c_alpha_dot = 0.0;                           ///< [m]
  double c_omega_rp = 0.0;                            ///< [m]
};

struct WheelConstraintRows {
  ConstraintRow rolling;  ///< ii. "restrição de rolamento"
  ConstraintRow sliding;  ///< i. "restrição de derrapagem lateral"
};

/// Fixed standard wheel:
///   [cos(φ+α)  sin(φ+α)  l·sin(α)]·(ᴵR_R(θ))ᵀ·q' = 0
///   [sin(φ+α) −cos(φ+α) −l·cos(α)]·(ᴵR_R(θ))ᵀ·q' − ω_r·r = 0
/// @param l [m]  @param phi φ [rad]  @param alpha α [rad]  @param r [m]  @param theta θ [rad]
WheelConstraintRows fixedStandardRows(double l, double phi, double alpha, double r, double theta);

/// Steered standard wheel: the fixed wheel's rows with α = α(t).
/// @param alpha_t α(t), the current steering angle [rad]
WheelConstraintRows steeredStandardRows(double l, double phi, double alpha_t, double r,
                                        double theta);

/// Castor wheel, (l, φ) of the contact point:
///   [cos(φ+α)  sin(φ+α)  l·sin(α)]·(ᴵR_R(θ))ᵀ·q' + d·α' = 0
///   [sin(φ+α) −cos(φ+α) −l·cos(α)]·(ᴵR_R(θ))ᵀ·q' − ω_r·r = 0
/// Exact when (l, φ, α) describe the contact point (the seed's l): the steering rate α' swings
/// the contact point about the steering axis at speed d·α' along e_ax. (Measured from the
/// steering axis instead, the θ' entry of the sliding row would gain +d — Siegwart's form.)
/// @param d castor offset [m], contact = steering axis + d·e_roll
WheelConstraintRows castorRows(double l, double phi, double alpha_t, double r, double d,
                               double theta);

/// Swedish wheel:
///   [cos(φ+α+β)  sin(φ+α+β)  l·sin(α+β)]·(ᴵR_R(θ))ᵀ·q' + ω_r·r·sin(β) − r_rp·ω_rp = 0
///   [sin(φ+α+β) −cos(φ+α+β) −l·cos(α+β)]·(ᴵR_R(θ))ᵀ·q' − ω_r·r·cos(β) = 0
/// The seed prints "1." for l, and −ω_r·r·sin(β) in the first row: both are misprints.
/// Derivation (doc/wheel_model.md): with ψ = φ+α, the roller in contact has its axis along
/// e_rp = [sin(ψ+β) −cos(ψ+β)] (e_roll turned by β) and rolls along u = [cos(ψ+β) sin(ψ+β)].
/// Its contact point moves at v_c = v_P − ω_r·r·e_roll − ω_rp·r_rp·u, with v_P the chassis
/// velocity at the contact's vertical axis and ω_rp about n_rp = ẑ × u (so ω_rp > 0 moves the
/// wheel along +u, as ω_r > 0 moves it along +e_roll). The rows are e_rp·v_c = 0 and
/// u·v_c = 0; e_rp·e_roll = cos(β) and u·e_roll = −sin(β) give −ω_r·r·cos(β) and
/// +ω_r·r·sin(β). At β = 90° the wheel rolls like a fixed wheel at +ω_r (rollers at rest).
/// @param beta β [rad]  @param r_rp roller radius [m]
WheelConstraintRows swedishRows(double l, double phi, double alpha, double beta, double r,
                                double r_rp, double theta);

/// Spherical wheel: the fixed wheel's rows with a free α(t), which the motion itself chooses
/// (the seed: "o parâmetro α é livre"), so neither row constrains the chassis.
WheelConstraintRows sphericalRows(double l, double phi, double alpha_t, double r, double theta);

/// The rows of `wheel` by its type (its α is the current α(t) for the steered types).
WheelConstraintRows wheelConstraintRows(const Wheel& wheel, double theta);

/// a·q' + c_omega_r·ω_r + c_alpha_dot·α' + c_omega_rp·ω_rp [m/s]; zero when satisfied.
double constraintResidual(const ConstraintRow& row, const Eigen::Vector3d& q_dot,
                          const WheelRates& rates);

/// Sets l, φ, α of `wheel` from its contact point (x, y) in the robot frame [m] and the
/// direction ψ = φ+α of its spin axis e_ax [rad]: l = |(x, y)|, φ = atan2(y, x) (0 when
/// l = 0), α = ψ − φ wrapped to (−π, π].
Wheel placeWheel(Wheel wheel, const Eigen::Vector2d& contact, double psi);

/// A castor from its steering axis position A [m] in the robot frame, current spin-axis
/// direction ψ [rad] and offset d [m]: contact P = A + d·e_roll, e_roll = [sinψ −cosψ].
Wheel placeCastor(Wheel wheel, const Eigen::Vector2d& steering_axis, double psi, double d);

/// Angle wrapped to (−π, π] [rad].
double wrapAngle(double angle);

}  // namespace diff_drive_can
