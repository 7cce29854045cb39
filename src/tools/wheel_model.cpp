// wheel_model: the seed's wheel model of a robot, from a YAML list of wheels or from a URDF.
// Prints J_q, C_q, J_ω (and the castor/Swedish terms), the degree of mobility δ_m, the allowed
// motions and the forward-kinematics matrices F and Z; for a URDF also the drive geometry, the
// joint sign factors and the differential-drive check.
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "diff_drive_can/config/urdf_geometry.h"
#include "diff_drive_can/core/model/robot_constraints.h"
#include "diff_drive_can/core/model/wheel_constraints.h"

using namespace diff_drive_can;

namespace {

constexpr double kPrintZero = 1e-12;  ///< |values| below this print as 0 (rounding of cos 90°)

void usage() {
  std::fprintf(
      stderr,
      "usage: wheel_model CONFIG.yaml [--tolerance TOL]\n"
      "       wheel_model --urdf FILE.urdf [--right-joint NAME] [--left-joint NAME]\n"
      "                   [--base-frame LINK] [--tolerance TOL]\n"
      "  Prints the seed's wheel constraints [J_q; C_q]*R_I(theta)*q' = [J_w*w_r; 0], the\n"
      "  degree of mobility delta_m = 3 - rank(C_1), the allowed motions (null space of C_1,\n"
      "  robot frame) and the forward kinematics R_q' = F*w_r (with the castor, roller and\n"
      "  passive-wheel rates z = Z*w_r they imply).\n"
      "  CONFIG.yaml: a list of wheels; angles in degrees, lengths in metres:\n"
      "    - {name: right, type: fixed, l: 0.15, phi: -90, alpha: 180, r: 0.05}\n"
      "    type: fixed | steered | castor | swedish | spherical; keys l, phi, alpha, r,\n"
      "    beta and r_rp (swedish), d (castor), measured (default true: w_r is an input of the\n"
      "    forward kinematics). See config/wheel_model_diff_drive.yaml.\n"
      "  --urdf: the two drive joints (default right_wheel_joint, left_wheel_joint) as fixed\n"
      "    wheels plus the URDF's supports, in the root link's frame or --base-frame.\n"
      "  --tolerance: relative rank tolerance of C_1 (default 1e-9 for YAML; for a URDF 1e-3,\n"
      "    also its alignment tolerance in m and rad). Loosen it for angles typed with few\n"
      "    digits (an Ackermann pair off by 1e-5 rad is otherwise delta_m = 0).\n"
      "examples:\n"
      "  wheel_model config/wheel_model_diff_drive.yaml\n"
      "  wheel_model --urdf urdf/diff_drive_can.urdf\n"
      "  wheel_model car.yaml --tolerance 1e-4\n"
      "  wheel_model --urdf robot.urdf --left-joint wheel_l --right-joint wheel_r "
      "--base-frame base_link\n");
}

double clean(double v) { return std::abs(v) < kPrintZero ? 0.0 : v; }

double degrees(double rad) { return clean(rad * 180.0 / M_PI); }

void printMatrix(const char* name, const Eigen::MatrixXd& A) {
  std::printf("%s =", name);
  if (A.size() == 0) {
    std::printf(" (%ldx%ld)\n", static_cast<long>(A.rows()), static_cast<long>(A.cols()));
    return;
  }
  std::printf("\n");
  for (int i = 0; i < A.rows(); ++i) {
    std::printf("  [");
    for (int j = 0; j < A.cols(); ++j) std::printf(" %10.6g", clean(A(i, j)));
    std::printf(" ]\n");
  }
}

std::string nameList(const std::vector<Wheel>& wheels, const std::vector<int>& index) {
  std::string s;
  for (int i : index) s += (s.empty() ? "" : " ") + wheels[i].name;
  return s;
}

void printModel(const std::vector<Wheel>& wheels, double tolerance) {
  std::printf("wheels (l [m], phi alpha beta [deg], r d r_rp [m]):\n");
  std::printf("  %-2s %-20s %-9s %8s %8s %8s %8s %8s %8s %8s  %s\n", "#", "name", "type", "l",
              "phi", "alpha", "beta", "r", "d", "r_rp", "omega_r");
  const auto field = [](bool applies, double v) {
    char text[32] = "-";
    if (applies) std::snprintf(text, sizeof(text), "%.4g", clean(v));
    return std::string(text);
  };
  for (size_t i = 0; i < wheels.size(); ++i) {
    const Wheel& w = wheels[i];
    const bool swedish = w.type == WheelType::swedish, castor = w.type == WheelType::castor;
    const bool spherical = w.type == WheelType::spherical;
    std::printf("  %-2zu %-20s %-9s %8s %8s %8s %8s %8s %8s %8s  %s\n", i, w.name.c_str(),
                toString(w.type), field(true, w.l).c_str(), field(true, degrees(w.phi)).c_str(),
                field(!spherical, degrees(w.alpha)).c_str(),
                field(swedish, degrees(w.beta)).c_str(), field(true, w.r).c_str(),
                field(castor, w.d).c_str(), field(swedish, w.r_rp).c_str(),
                spherical ? "-" : (w.omega_r_measured ? "measured" : "free"));
  }

  const RobotConstraints rc = robotConstraints(wheels);
  std::printf(
      "\nconstraints J_q*R_q' = J_w*w_r, C_q*R_q' = C_w*w_r + C_z*z, R_q' = R_I(theta)*q'\n");
  std::printf("  rows: %s (spherical wheels add none)\n", nameList(wheels, rc.wheel_index).c_str());
  printMatrix("J_q", rc.J_q);
  printMatrix("C_q", rc.C_q);
  printMatrix("J_w", rc.J_omega);
  if (rc.C_omega.size() > 0 && rc.C_omega.cwiseAbs().maxCoeff() > kPrintZero) {
    printMatrix("C_w", rc.C_omega);
  }
  if (rc.C_zeta.cols() > 0) {
    std::string names;
    for (const auto& n : rc.zeta_names) names += (names.empty() ? "" : " ") + n;
    std::printf("  z = [%s]\n", names.c_str());
    printMatrix("C_z", rc.C_zeta);
  }
  if (rc.N_f + rc.N_d == static_cast<int>(rc.wheel_index.size()) && !rc.wheel_index.empty()) {
    Eigen::MatrixXd merged_C = independentRows(rc.C_q, tolerance);
    Eigen::MatrixXd A(rc.J_q.rows() + merged_C.rows(), 3);
    A << rc.J_q, merged_C;
    printMatrix("[J_q; independent rows of C_q]", A);
  }

  const Mobility m = mobility(wheels, tolerance);
  std::printf("\nC_1: sliding rows that bind the chassis (%s)\n",
              m.C_1_wheel.empty() ? "none" : nameList(wheels, m.C_1_wheel).c_str());
  printMatrix("C_1", m.C_1);
  const Eigen::VectorXd sigma = singularValues(m.C_1);
  std::printf("singular values of C_1:");
  for (int i = 0; i < sigma.size(); ++i) std::printf(" %g", clean(sigma(i)));
  std::printf("  (rank counts those above %g x max(1, largest); --tolerance)\n", tolerance);
  std::printf("degree of mobility delta_m = 3 - rank(C_1) = 3 - %d = %d\n", m.rank_C_1, m.delta_m);
  std::printf("steerability delta_s = rank(C_1) - rank(C_1f) = %d, maneuverability delta_M = %d\n",
              m.delta_s, m.delta_M);
  std::printf("allowed motions (null space of C_1, each [x'_R y'_R theta'] in the robot frame):\n");
  if (m.allowed_motions.cols() == 0) std::printf("  none: the wheels block every motion\n");
  for (int j = 0; j < m.allowed_motions.cols(); ++j) {
    const Eigen::Vector3d v = m.allowed_motions.col(j);
    std::printf("  [%g %g %g]\n", clean(v(0)), clean(v(1)), clean(v(2)));
  }

  const ForwardKinematicsMap fk = forwardKinematicsMap(wheels);
  std::printf("\nforward kinematics R_q' = F*w_r, q' = I_R_R(theta)*R_q', w_r = [%s]\n",
              nameList(wheels, fk.measured_wheels).c_str());
  if (fk.status != KinematicsStatus::ok) {
    std::printf("  %s: %s\n", toString(fk.status), fk.message.c_str());
  }
  printMatrix("F", fk.F);
  if (fk.Z.rows() > 0) {
    std::string names;
    for (size_t k = 3; k < fk.unknowns.size(); ++k)
      names += (names.empty() ? "" : " ") + fk.unknowns[k];
    std::printf("free rates z = Z*w_r, z = [%s]\n", names.c_str());
    printMatrix("Z", fk.Z);
  }
}

bool readFile(const std::string& path, std::string* text) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "wheel_model: %s: %s\n", path.c_str(), std::strerror(errno));
    return false;
  }
  std::stringstream s;
  s << in.rdbuf();
  *text = s.str();
  return true;
}

bool parseType(const std::string& s, WheelType* type) {
  for (WheelType t : {WheelType::fixed_standard, WheelType::steered_standard, WheelType::castor,
                      WheelType::swedish, WheelType::spherical}) {
    if (s == toString(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

/// Reads the YAML wheel list; each error goes to stderr naming the file, wheel and key.
bool loadWheels(const std::string& path, std::vector<Wheel>* wheels) {
  std::string text;
  if (!readFile(path, &text)) return false;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::fprintf(stderr, "wheel_model: %s: %s\n", path.c_str(), e.what());
    return false;
  }
  if (!root.IsSequence() || root.size() == 0) {
    std::fprintf(stderr, "wheel_model: %s: expected a non-empty YAML list of wheels\n",
                 path.c_str());
    return false;
  }
  const std::set<std::string> keys = {"name", "type", "l", "phi",  "alpha",
                                      "beta", "r",    "d", "r_rp", "measured"};
  bool ok = true;
  for (size_t i = 0; i < root.size(); ++i) {
    const YAML::Node n = root[i];
    Wheel w;
    w.name = "wheel" + std::to_string(i);
    const auto error = [&](const std::string& what) {
      std::fprintf(stderr, "wheel_model: %s: wheel %zu ('%s'): %s\n", path.c_str(), i,
                   w.name.c_str(), what.c_str());
      ok = false;
    };
    if (!n.IsMap()) {
      error("expected a map of wheel parameters");
      continue;
    }
    try {
      if (n["name"]) w.name = n["name"].as<std::string>();
      for (const auto& kv : n) {
        const std::string key = kv.first.as<std::string>();
        if (!keys.count(key)) error("unknown key '" + key + "'");
      }
      if (!n["type"] || !parseType(n["type"].as<std::string>(), &w.type)) {
        error("type must be one of fixed, steered, castor, swedish, spherical");
        continue;
      }
      if (!n["r"]) error("r (wheel radius [m]) is required");
      const auto number = [&](const char* key, double scale, double* value) {
        if (n[key]) *value = n[key].as<double>() * scale;
      };
      number("l", 1.0, &w.l);
      number("phi", M_PI / 180.0, &w.phi);
      number("alpha", M_PI / 180.0, &w.alpha);
      number("beta", M_PI / 180.0, &w.beta);
      number("r", 1.0, &w.r);
      number("d", 1.0, &w.d);
      number("r_rp", 1.0, &w.r_rp);
      if (n["measured"]) w.omega_r_measured = n["measured"].as<bool>();
    } catch (const YAML::Exception& e) {
      error(e.what());
      continue;
    }
    for (const std::string& e : w.validate()) {
      std::fprintf(stderr, "wheel_model: %s: %s\n", path.c_str(), e.c_str());
      ok = false;
    }
    wheels->push_back(w);
  }
  return ok;
}

int runYaml(const std::string& path, double tolerance) {
  std::vector<Wheel> wheels;
  if (!loadWheels(path, &wheels)) return 1;
  std::printf("robot: %s (%zu wheels)\n", path.c_str(), wheels.size());
  printModel(wheels, tolerance);
  return 0;
}

int runUrdf(const std::string& path, const std::string& right, const std::string& left,
            const std::string& base_frame, double tolerance) {
  std::string xml;
  if (!readFile(path, &xml)) return 1;
  UrdfOptions options;
  options.base_frame = base_frame;
  options.tolerance = tolerance;
  const UrdfDiffDriveCheck check = checkDifferentialDrive(xml, right, left, options);
  const UrdfWheelModel& model = check.model;
  if (!model.ok()) {
    std::fprintf(stderr, "wheel_model: %s: %s: %s\n", path.c_str(), toString(model.status),
                 model.message.c_str());
    return 1;
  }
  const UrdfDiffDriveGeometry& g = model.drive;
  std::printf("robot: %s, base frame '%s'\n", path.c_str(), g.base_frame.c_str());
  std::printf("drive: %s r_D = %g m, %s r_E = %g m, b = %g m, axle centre (%g, %g) m\n",
              g.right.joint.c_str(), g.geometry.r_D, g.left.joint.c_str(), g.geometry.r_E,
              g.geometry.b, clean(g.axle_centre.x()), clean(g.axle_centre.y()));
  std::printf("joint_to_seed (w_seed = joint_to_seed * joint velocity): %s %+g, %s %+g\n",
              g.right.joint.c_str(), g.right.joint_to_seed, g.left.joint.c_str(),
              g.left.joint_to_seed);
  printModel(model.wheels, tolerance);
  if (!check.ok()) {
    std::fprintf(stderr, "wheel_model: %s: %s: %s\n", path.c_str(), toString(check.status),
                 check.message.c_str());
    return 1;
  }
  std::printf("\ndifferential drive: ok (two coaxial fixed wheels, delta_m = 2)\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0) {
    usage();
    return argc < 2 ? 1 : 0;
  }
  std::string config, urdf_path, right = "right_wheel_joint", left = "left_wheel_joint";
  std::string base_frame, tolerance_text;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    std::string* target = nullptr;
    if (arg == "--urdf") target = &urdf_path;
    if (arg == "--right-joint") target = &right;
    if (arg == "--left-joint") target = &left;
    if (arg == "--base-frame") target = &base_frame;
    if (arg == "--tolerance") target = &tolerance_text;
    if (!target && arg[0] != '-' && config.empty()) {
      config = arg;
      continue;
    }
    if (!target || i + 1 >= argc) {
      std::fprintf(stderr, "wheel_model: %s '%s'\n",
                   target ? "missing value after" : "unexpected argument", arg.c_str());
      usage();
      return 1;
    }
    *target = argv[++i];
  }
  if (config.empty() == urdf_path.empty()) {
    std::fprintf(stderr, "wheel_model: give either CONFIG.yaml or --urdf FILE.urdf\n");
    usage();
    return 1;
  }
  double tolerance = urdf_path.empty() ? kRankTolerance : UrdfOptions().tolerance;
  if (!tolerance_text.empty()) {
    char* end = nullptr;
    tolerance = std::strtod(tolerance_text.c_str(), &end);
    if (*end != '\0' || !(tolerance > 0.0) || !std::isfinite(tolerance)) {
      std::fprintf(stderr, "wheel_model: --tolerance '%s' must be a number > 0\n",
                   tolerance_text.c_str());
      return 1;
    }
  }
  return urdf_path.empty() ? runYaml(config, tolerance)
                           : runUrdf(urdf_path, right, left, base_frame, tolerance);
}
