// SimulatedBase: the seed's state equation plus path length, encoders and motor currents.
#include "diff_drive_can/core/simulation/simulated_base.h"

#include <algorithm>
#include <cmath>

#include "diff_drive_can/core/model/dc_motor.h"
#include "diff_drive_can/core/model/diff_drive_kinematics.h"
#include "diff_drive_can/core/model/robot_dynamics.h"

namespace diff_drive_can {

SimulatedBase::SimulatedBase(const RobotParameters& p, double encoder_counts_per_rev)
    : p_(p), model_(makeStateModel(p)), T_WV_(T_WV(p.geometry)), M_V_inv_(M_V(p).inverse()) {
  const WheelMotorMatrices m = wheelMotorMatrices(p);
  rho_ = m.rho;
  K_W_ = m.K_W;
  ticks_per_rad_[0] = encoder_counts_per_rev * p.motor_right.gear_ratio / (2.0 * M_PI);
  ticks_per_rad_[1] = encoder_counts_per_rev * p.motor_left.gear_ratio / (2.0 * M_PI);
}

void SimulatedBase::step(const std::array<BridgeMode, 2>& mode, const Eigen::Vector2d& E_command,
                         double dt) {
  const Eigen::Vector2d W = wheelSpeeds();
  for (int i = 0; i < 2; ++i) {
    double E = 0.0;
    saturated_[i] = false;
    switch (mode[i]) {
      case BridgeMode::drive:
        E = E_command(i);
        if (std::abs(E) > p_.supply_voltage) {
          E = std::copysign(p_.supply_voltage, E);
          saturated_[i] = true;
        }
        break;
      case BridgeMode::brake:
        E = 0.0;
        break;
      case BridgeMode::coast:
        E = K_W_(i, i) * W(i);  // i = ρ(E − K_W·ω) = 0
        break;
    }
    E_applied_(i) = E;
  }
  // RK4 over [V; q; s] with s' = v; E and F_ext are held over the step (zero-order hold, as a
  // PWM bridge); the wall's force follows the state in every stage.
  auto f = [&](const StateVector& x) {
    StateVector x_dot = stateDerivative(model_, x, E_applied_);
    x_dot.head<2>() += M_V_inv_ * (F_ext_ + wallForceAt(x));  // M_V·V' + B_V·V = τ_V + F_ext
    return x_dot;
  };
  const StateVector k1 = f(x_);
  const StateVector x2 = x_ + 0.5 * dt * k1;
  const StateVector k2 = f(x2);
  const StateVector x3 = x_ + 0.5 * dt * k2;
  const StateVector k3 = f(x3);
  const StateVector x4 = x_ + dt * k3;
  const StateVector k4 = f(x4);
  s_ += dt / 6.0 * (x_(0) + 2.0 * x2(0) + 2.0 * x3(0) + x4(0));
  x_ += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

void SimulatedBase::setWall(const SimulatedWall& wall) {
  wall_ = wall;
  has_wall_ = true;
}

Eigen::Vector2d SimulatedBase::wallForceAt(const StateVector& x) const {
  if (!has_wall_) return Eigen::Vector2d::Zero();
  const double penetration = x(2) - wall_.x;  // [m], > 0 inside the wall
  if (penetration <= 0.0) return Eigen::Vector2d::Zero();
  const double cos_theta = std::cos(x(4));
  const double x_rate = cos_theta * x(0);  // x' = cosθ·v
  const double push = std::max(0.0, wall_.stiffness * penetration + wall_.damping * x_rate);
  return Eigen::Vector2d(-push * cos_theta, 0.0);  // (ᑫT_V)ᵀ·[−push 0 0]ᵀ
}

Eigen::Vector2d SimulatedBase::wheelSpeeds() const { return T_WV_ * x_.head<2>(); }

Eigen::Vector2d SimulatedBase::wheelAngles() const { return T_WV_ * Eigen::Vector2d(s_, x_(4)); }

std::array<int32_t, 2> SimulatedBase::encoderTicks() const {
  const Eigen::Vector2d phi = wheelAngles();
  std::array<int32_t, 2> ticks;
  for (int i = 0; i < 2; ++i) {
    const auto count = static_cast<int64_t>(std::floor(phi(i) * ticks_per_rad_[i]));
    ticks[i] = static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(count)));
  }
  return ticks;
}

Eigen::Vector2d SimulatedBase::currents() const {
  return rho_ * (E_applied_ - K_W_ * wheelSpeeds());
}

}  // namespace diff_drive_can
