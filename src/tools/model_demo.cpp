// The seed's state equation [V'; q'] = f([V; q], E) integrated with RK4 under a voltage
// profile, printed as a table of E, V and q; the physics demo of the package with no ROS.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/model/robot_dynamics.h"
#include "diff_drive_can/core/model/state_equation.h"

using namespace diff_drive_can;

namespace {

// Voltage profile [V]: straight, then a left arc, then a spin in place, then coasting.
Eigen::Vector2d voltageProfile(double t) {
  if (t < 1.5) return {6.0, 6.0};
  if (t < 3.0) return {8.0, 4.0};
  if (t < 4.0) return {-3.0, 3.0};
  return {0.0, 0.0};
}

void usage() {
  std::fprintf(stderr,
               "usage: model_demo ROBOT_YAML [DURATION_S]\n"
               "  Integrates the seed's 5th-order state equation under a voltage profile and\n"
               "  prints E, V and q every 0.25 s.\n"
               "example: model_demo config/robot.yaml 5\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0) {
    usage();
    return argc < 2 ? 1 : 0;
  }
  const double duration = argc > 2 ? std::atof(argv[2]) : 5.0;
  RobotParameters p;
  try {
    p = loadRobotParametersFromYaml(argv[1]);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "model_demo: %s\n", e.what());
    return 1;
  }
  const auto errors = p.validate(std::string(argv[1]) + ": ");
  for (const auto& e : errors) std::fprintf(stderr, "model_demo: %s\n", e.c_str());
  if (!(duration > 0)) std::fprintf(stderr, "model_demo: DURATION_S must be > 0\n");
  if (!errors.empty() || !(duration > 0)) return 1;

  const Eigen::Matrix2d M = M_V(p), B = B_V(p);
  std::printf("M_V = [[%.4f, %.4f], [%.4f, %.4f]]   B_V = [[%.4f, %.4f], [%.4f, %.4f]]\n", M(0, 0),
              M(0, 1), M(1, 0), M(1, 1), B(0, 0), B(0, 1), B(1, 0), B(1, 1));
  const Eigen::Vector2d V_ss = steadyStateTwist(p, Eigen::Vector2d(6.0, 6.0));
  std::printf("steady state at E = [6 6] V: v = %.4f m/s, w = %.4f rad/s\n\n", V_ss(0), V_ss(1));

  const StateModel model = makeStateModel(p);
  constexpr double kDt = 0.001;  // [s] integration step
  std::printf("%6s %7s %7s %8s %8s %8s %8s %8s\n", "t[s]", "e_D[V]", "e_E[V]", "v[m/s]", "w[rad/s]",
              "x[m]", "y[m]", "th[rad]");
  StateVector x = StateVector::Zero();
  const int steps = static_cast<int>(duration / kDt + 0.5);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * kDt;
    const Eigen::Vector2d E = voltageProfile(t);
    if (k % 250 == 0) {
      std::printf("%6.2f %7.2f %7.2f %8.4f %8.4f %8.4f %8.4f %8.4f\n", t, E(0), E(1), x(0), x(1),
                  x(2), x(3), x(4));
    }
    x = rk4Step(model, x, E, kDt);
  }
  return 0;
}
