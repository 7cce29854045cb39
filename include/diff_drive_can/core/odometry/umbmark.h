// UMBmark (Borenstein & Feng 1996): the bidirectional square and the calibration of the
// systematic odometry errors from its end errors (derivation and sign conventions in
// doc/calibration.md; x forward, y left, θ counter-clockwise, D = right, E = left).
//   E_d = r_D/r_E (wheel-radius ratio),  E_b = b_actual/b_used (effective wheel separation).
// The robot drives a square of side L by its own odometry, n times clockwise (cw) and n times
// counter-clockwise (ccw), each from the same start pose [0 0 0]; the end errors
// ε = p_true − p_odometry [m] of each direction's runs give the centres of gravity
// (x_cw, y_cw), (x_ccw, y_ccw). To first order (the paper's formulas, our signs):
//   x_ccw = −y_ccw = 2L(β − α),   x_cw = y_cw = −2L(β + α)
//   α = (x_cw + x_ccw)/(−4L),  β = (x_cw − x_ccw)/(−4L)          [rad]
//   E_b = 90°/(90° − α),  R = (L/2)/sin(β/2),  E_d = (R + b/2)/(R − b/2)
// where α is the type-A error (each 90° turn is really 90° − α) and β the type-B error (each
// leg, straight by odometry, is really an arc of radius R turning by β, to the left for
// E_d > 1). At the errors of a real base the first order is not enough (E_b = 1.03 with
// E_d = 1.012 on b = 0.3 m and L = 4 m gives β ≈ 9°, a heading error of 35° by the last leg):
// the calibration takes the first-order values as the start of a Gauss–Newton fit of the exact
// kinematic model squareEndError() to all four centre coordinates.
// Pure: plain C++ and Eigen, no clocks; start-up/offline use (it allocates).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/core/model/diff_drive_kinematics.h"

namespace diff_drive_can {

enum class SquareDirection : uint8_t {
  clockwise,          ///< right turns: +x, −y, −x, +y
  counter_clockwise,  ///< left turns: +x, +y, −x, −y
};

/// One segment of the square as the robot drives it by its odometry.
struct SquareSegment {
  enum class Kind : uint8_t { straight, turn };
  Kind kind = Kind::straight;
  double distance = 0.0;  ///< straight: L [m]; turn: 0
  double angle = 0.0;     ///< turn: ±π/2 (+ counter-clockwise) [rad]; straight: 0
  /// [x y θ] the odometry reads at the segment's end, in the start frame [m, m, rad].
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
};

/// The square of side L [m] from [0 0 0]: leg, in-place 90° turn, four times; the last turn
/// brings the heading back to 0 (it changes no position).
std::array<SquareSegment, 8> umbmarkSquare(double side_length, SquareDirection direction);

/// The exact kinematic model of one run: the robot drives the square exactly by an odometry
/// with geometry `odometry` while its wheels have geometry `truth`. Each segment's wheel angle
/// increments are ᵂT_V(odometry)·[Δs Δθ]ᵀ; the true motion is ᵛT_W(truth) of them, a circular
/// arc (the increments keep their ratio through a segment). Returns the end error
/// [ε_x ε_y ε_θ] = true end pose − [0 0 0] [m, m, rad], θ wrapped to [−π, π].
Eigen::Vector3d squareEndError(const DiffDriveGeometry& odometry, const DiffDriveGeometry& truth,
                               double side_length, SquareDirection direction);

struct UmbmarkParameters {
  double side_length = 4.0;  ///< L [m], > 0
  /// r_D, r_E, b the odometry used during the runs [m], > 0 (the drive geometry with the
  /// multipliers below applied).
  DiffDriveGeometry geometry;
  /// drive/*_multiplier in use during the runs [1], > 0: the new ones are these times the
  /// correction.
  double right_wheel_radius_multiplier = 1.0;
  double left_wheel_radius_multiplier = 1.0;
  double wheel_separation_multiplier = 1.0;

  /// One message per invalid parameter, named `prefix` + key (parameter_check.h).
  std::vector<std::string> validate(const std::string& prefix = "umbmark/") const;
};

/// The measured end errors ε = p_true − p_odometry [m] of each run, in the start frame.
struct UmbmarkRuns {
  std::vector<Eigen::Vector2d> clockwise;
  std::vector<Eigen::Vector2d> counter_clockwise;

  /// One message per invalid input: each direction needs a run, each error must be finite
  /// and shorter than the square's perimeter 4L ("counter_clockwise[1]/x = nan must be
  /// finite").
  std::vector<std::string> validate(double side_length, const std::string& prefix = "") const;
};

/// The paper's first-order formulas from the x coordinates of the centres of gravity.
struct UmbmarkFirstOrder {
  double alpha = 0.0;  ///< α = (x_cw + x_ccw)/(−4L) [rad]
  double beta = 0.0;   ///< β = (x_cw − x_ccw)/(−4L) [rad]
  double R = 0.0;      ///< (L/2)/sin(β/2) [m] (±inf at β = 0)
  double E_d = 1.0;    ///< (R + b/2)/(R − b/2), times the odometry's r_D/r_E [1]
  double E_b = 1.0;    ///< 90°/(90° − α) [1]
};

struct UmbmarkCalibration {
  Eigen::Vector2d cg_cw = Eigen::Vector2d::Zero();   ///< (x_cw, y_cw) [m]
  Eigen::Vector2d cg_ccw = Eigen::Vector2d::Zero();  ///< (x_ccw, y_ccw) [m]
  UmbmarkFirstOrder first_order;

  // The exact model fitted to the four centre coordinates (least squares).
  double E_d = 1.0;    ///< r_D/r_E of the robot [1]
  double E_b = 1.0;    ///< b_actual/b_used at the used mean radius [1]
  double alpha = 0.0;  ///< type-A error: a 90° turn of the odometry is 90° − α in truth [rad]
  double beta = 0.0;   ///< type-B error: a leg's true heading change [rad], > 0 to the left
  int iterations = 0;  ///< Gauss–Newton iterations taken
  bool converged = false;

  /// The corrected geometry: r_D/r_E = E_d with the mean radius kept, b·E_b [m].
  DiffDriveGeometry geometry;
  // The new drive/ multipliers: the ones in use times r_D'/r_D, r_E'/r_E, b'/b [1].
  double right_wheel_radius_multiplier = 1.0;
  double left_wheel_radius_multiplier = 1.0;
  double wheel_separation_multiplier = 1.0;

  /// The model's centres at the fit [m], and measured − model: the part of the errors the
  /// systematic model does not explain, i.e. the predicted centres after the correction.
  Eigen::Vector2d model_cw = Eigen::Vector2d::Zero(), model_ccw = Eigen::Vector2d::Zero();
  Eigen::Vector2d residual_cw = Eigen::Vector2d::Zero(), residual_ccw = Eigen::Vector2d::Zero();
  /// UMBmark's E_max,syst = max(|cg_cw|, |cg_ccw|) measured, and predicted after the
  /// correction (from the residuals) [m].
  double error_before = 0.0;
  double error_after = 0.0;
};

/// Calibrates from the runs. @pre params.validate() and runs.validate(L) are empty.
UmbmarkCalibration calibrateUmbmark(const UmbmarkParameters& params, const UmbmarkRuns& runs);

/// The new multipliers as a fragment of config/drive.yaml (`drive:` and its three keys, with
/// E_d, E_b and the predicted E_max,syst as comments).
std::string umbmarkYaml(const UmbmarkCalibration& calibration);

}  // namespace diff_drive_can
