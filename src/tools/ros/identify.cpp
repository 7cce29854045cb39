// identify: M_V and B_V of the robot from a recorded run, with the identification core
// (identification.h). From the bus (--candump, preferred): bus_recorder's `candump -L` log of
// every command and feedback frame with its kernel stamp, feedback timed by the controllers'
// counter clock (bus_record.h). From ROS topics (--bag): the wheel states
// (diff_drive_can/WheelStates) and the voltages (diff_drive_can/WheelVoltages from `excite`, or
// diff_drive_can/ControllerState), stamped two hand-offs before the bus. Prints the fit, writes
// the `identified:` YAML fragment and the validation segment (CSV, and a PNG through
// plot_identification.py).
#include <diff_drive_can/ControllerState.h>
#include <diff_drive_can/WheelStates.h>
#include <diff_drive_can/WheelVoltages.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <string>

#include "diff_drive_can/config/robot_parameters_yaml.h"
#include "diff_drive_can/core/identification/bus_record.h"
#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/model/ticks_per_radian.h"

using namespace diff_drive_can;

namespace {

constexpr double kMaxWheelSkew =
    0.002;  ///< [s] both wheels' samples closer than this are one sample

void usage() {
  std::fprintf(
      stderr,
      "Usage: identify (--candump RUN.candump | --bag RUN.bag) --model robot.yaml [options]\n"
      "  --candump FILE        bus_recorder's candump -L log (the bus times; preferred)\n"
      "  --right-node N, --left-node N   node ids in the log (default 1, 2: config/can.yaml)\n"
      "  --counts-per-rev N    encoder counts per motor revolution (default 2048)\n"
      "  --output FILE         write the identified: YAML fragment (default: print only)\n"
      "  --plot FILE.png       plot measured vs simulated V on the validation segment\n"
      "  --csv FILE.csv        write that segment as t,v_meas,w_meas,v_sim,w_sim\n"
      "  --delay auto|SECONDS  voltage latency: stamp to bridge (default auto: 0..20 ms,\n"
      "                        the one with the smallest residual)\n"
      "  --validation-fraction F   last part held out of the fit (default 0.25)\n"
      "  --max-condition C     refuse above this condition number (default 100)\n"
      "  --half-window S       Savitzky-Golay half window [s] (default 0.05)\n"
      "  --min-validation-r2 R refuse when the identified model predicts the held-out\n"
      "                        segment with R2 below R (default 0.9) or worse than\n"
      "                        robot.yaml's model\n"
      "Example:\n"
      "  identify --candump /tmp/ident.candump --model config/robot.yaml \\\n"
      "           --output identified.yaml --plot /tmp/ident.png\n"
      "  identify --bag /tmp/ident.bag --model config/robot.yaml --output identified.yaml \\\n"
      "           --plot /tmp/ident.png\n"
      "Exit: 0 identified, 1 usage or I/O error, 2 refused (ill-conditioned, no better than\n"
      "robot.yaml on the held-out segment, ...).\n");
}

struct Run {
  std::vector<EncoderSample> encoders;
  std::vector<VoltageSample> voltages;
  std::string voltage_source;
  std::size_t skewed = 0, offline = 0;
};

bool readBag(const std::string& path, Run& run) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "identify: cannot open bag %s: %s\n", path.c_str(), e.what());
    return false;
  }
  rosbag::View view(bag);
  bool has_wheel_voltages = false;
  for (const rosbag::ConnectionInfo* c : view.getConnections()) {
    if (c->datatype == "diff_drive_can/WheelVoltages") has_wheel_voltages = true;
  }
  ros::Time t0;
  auto seconds = [&](const ros::Time& t) {
    if (t0.isZero()) t0 = t;
    return (t - t0).toSec();
  };
  double last_t = -INFINITY;
  for (const rosbag::MessageInstance& m : view) {
    if (const auto s = m.instantiate<WheelStates>()) {
      if (!s->right.online || !s->left.online) {
        ++run.offline;
        continue;
      }
      if (std::abs((s->right.stamp - s->left.stamp).toSec()) > kMaxWheelSkew) ++run.skewed;
      // Both wheels' samples at the mean of their stamps (motor_sim and controllers sampled
      // together send them back to back).
      const ros::Time mid =
          s->left.stamp + ros::Duration(0.5 * (s->right.stamp - s->left.stamp).toSec());
      const double t = seconds(mid);
      if (t <= last_t) continue;  // the same sample again
      last_t = t;
      run.encoders.push_back({t, Eigen::Vector2d(s->right.position, s->left.position)});
    } else if (const auto v = m.instantiate<WheelVoltages>()) {
      const ros::Time stamp = v->header.stamp.isZero() ? m.getTime() : v->header.stamp;
      run.voltages.push_back({seconds(stamp), v->enable ? Eigen::Vector2d(v->right, v->left)
                                                        : Eigen::Vector2d::Zero()});
      run.voltage_source = m.getTopic() + " (WheelVoltages)";
    } else if (const auto c = m.instantiate<ControllerState>()) {
      if (has_wheel_voltages) continue;
      run.voltages.push_back(
          {seconds(c->header.stamp), c->enable ? Eigen::Vector2d(c->right_voltage, c->left_voltage)
                                               : Eigen::Vector2d::Zero()});
      run.voltage_source = m.getTopic() + " (ControllerState)";
    }
  }
  // Stamps of different topics interleave in the bag: order both by their own stamps.
  auto by_t = [](const auto& a, const auto& b) { return a.t < b.t; };
  std::stable_sort(run.encoders.begin(), run.encoders.end(), by_t);
  std::stable_sort(run.voltages.begin(), run.voltages.end(), by_t);
  return true;
}

/// The run from bus_recorder's candump -L log: voltages at their bus times, encoder samples
/// on the controllers' counter clocks.
bool readCandump(const std::string& path, const RobotParameters& prior, BusRecordParameters bp,
                 double counts_per_rev, Run& run) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "identify: cannot open %s\n", path.c_str());
    return false;
  }
  std::vector<CandumpRecord> frames;
  std::string line;
  std::size_t bad = 0;
  while (std::getline(in, line)) {
    CandumpRecord rec;
    if (parseCandumpLine(line, rec)) {
      frames.push_back(rec);
    } else if (!line.empty()) {
      ++bad;
    }
  }
  const TicksPerRadian tpr(prior, counts_per_rev);  // as the base's driver converts them
  bp.ticks_per_rad = {{tpr.right, tpr.left}};
  const BusRecord r = busRecord(frames, bp);
  run.encoders = r.encoders;
  run.voltages = r.voltages;
  run.voltage_source = path + " (command frames at their bus times)";
  const BusRecordStats& s = r.stats;
  std::printf(
      "identify: %s: %zu frames (%zu commands, %zu feedback, %zu other, %zu unreadable "
      "lines)\n",
      path.c_str(), frames.size(), s.command_frames, s.feedback_frames, s.other_frames, bad);
  for (int i = 0; i < 2; ++i) {
    std::printf(
        "  %s feedback: %zu segment(s), controller period %.4f ms, %zu counter pause(s) "
        "re-indexed, receive stamp after sampling p99 %.1f ms\n",
        i == 0 ? "right" : "left", s.segments[i], 1e3 * s.period[i], s.pauses[i],
        1e3 * s.delay_p99[i]);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag_path, candump_path, model_path, output, plot, csv, delay_arg = "auto";
  BusRecordParameters bus;
  double counts_per_rev = 2048;
  double min_validation_r2 = 0.9;
  IdentificationParameters params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    }
    if (a == "--bag")
      bag_path = value();
    else if (a == "--candump")
      candump_path = value();
    else if (a == "--right-node")
      bus.right_node_id = static_cast<uint8_t>(std::atoi(value().c_str()));
    else if (a == "--left-node")
      bus.left_node_id = static_cast<uint8_t>(std::atoi(value().c_str()));
    else if (a == "--counts-per-rev")
      counts_per_rev = std::atof(value().c_str());
    else if (a == "--model")
      model_path = value();
    else if (a == "--output")
      output = value();
    else if (a == "--plot")
      plot = value();
    else if (a == "--csv")
      csv = value();
    else if (a == "--delay")
      delay_arg = value();
    else if (a == "--validation-fraction")
      params.validation_fraction = std::atof(value().c_str());
    else if (a == "--max-condition")
      params.max_condition_number = std::atof(value().c_str());
    else if (a == "--half-window")
      params.differentiator.half_window = std::atof(value().c_str());
    else if (a == "--min-validation-r2")
      min_validation_r2 = std::atof(value().c_str());
    else {
      usage();
      return 1;
    }
  }
  if (bag_path.empty() == candump_path.empty() || model_path.empty()) {
    usage();
    return 1;
  }
  if (bus.right_node_id < 1 || bus.right_node_id > 127 || bus.left_node_id < 1 ||
      bus.left_node_id > 127 || bus.right_node_id == bus.left_node_id || !(counts_per_rev > 0) ||
      !std::isfinite(counts_per_rev)) {
    std::fprintf(stderr,
                 "identify: node ids must be two different numbers in 1..127 and "
                 "--counts-per-rev a positive number\n");
    return 1;
  }
  for (const std::string& e : params.validate()) {
    std::fprintf(stderr, "identify: %s\n", e.c_str());
    return 1;
  }
  RobotParameters prior;
  try {
    prior = loadRobotParametersFromYaml(model_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "identify: %s\n", e.what());
    return 1;
  }
  for (const std::string& e : prior.validate()) {
    std::fprintf(stderr, "identify: %s: %s\n", model_path.c_str(), e.c_str());
    return 1;
  }
  Run run;
  if (!candump_path.empty()) {
    if (!readCandump(candump_path, prior, bus, counts_per_rev, run)) return 1;
  } else if (!readBag(bag_path, run)) {
    return 1;
  }
  const std::string source = candump_path.empty() ? bag_path : candump_path;
  std::printf("identify: %s: %zu wheel-state samples, %zu voltages from %s\n", source.c_str(),
              run.encoders.size(), run.voltages.size(), run.voltage_source.c_str());
  if (run.offline > 0) std::printf("  %zu samples skipped: a controller offline\n", run.offline);
  if (run.skewed > 0) {
    std::printf("  %zu samples with the wheels' stamps > %.0f ms apart (taken at their mean)\n",
                run.skewed, 1e3 * kMaxWheelSkew);
  }
  if (run.encoders.empty() || run.voltages.empty()) {
    std::fprintf(stderr,
                 "identify: the record needs feedback and voltages (a bag: "
                 "diff_drive_can/WheelStates and WheelVoltages or ControllerState messages; a "
                 "candump log: feedback and command frames of the two node ids)\n");
    return 1;
  }

  {
    // Data quality: sample rate and gaps (a gap breaks every Savitzky-Golay window across it).
    std::size_t gaps = 0;
    for (std::size_t k = 1; k < run.encoders.size(); ++k) {
      gaps += run.encoders[k].t - run.encoders[k - 1].t > params.differentiator.half_window;
    }
    const double span = run.encoders.back().t - run.encoders.front().t;
    std::printf("  %.1f s of wheel states at %.0f Hz on average, %zu gaps > %.0f ms\n", span,
                span > 0 ? (run.encoders.size() - 1) / span : 0.0, gaps,
                1e3 * params.differentiator.half_window);
  }

  // Voltage latency: the stamp is taken before the frame leaves; the bridge applies it later.
  double delay = 0.0;
  if (delay_arg == "auto") {
    delay = estimateVoltageDelay(run.encoders, run.voltages, prior, params);
    std::printf("  voltage latency (auto, smallest residual in 0..20 ms): %.1f ms\n", 1e3 * delay);
  } else {
    delay = std::atof(delay_arg.c_str());
    std::printf("  voltage latency (given): %.1f ms\n", 1e3 * delay);
  }
  const std::vector<VoltageSample> voltages = delayedVoltages(run.voltages, delay);
  const IdentificationResult r = identify(run.encoders, voltages, prior, params);
  const LeastSquaresResult& f = r.fit;
  std::printf("  fit: %zu samples (%.2f .. %.2f s), validation: %zu samples (.. %.2f s)\n",
              r.fit_samples, r.fit_begin, r.fit_end, r.validation_samples, r.validation_end);
  std::printf("  condition number of the scaled regressor: %.1f (limit %.0f)\n", f.condition_number,
              params.max_condition_number);
  if (f.status != IdentificationStatus::ok) {
    std::fflush(stdout);
    std::fprintf(stderr, "identify: refused (%s): %s\n", toString(f.status), f.message.c_str());
    return 2;
  }
  const Vector6d P_prior = parameterVector(M_V(prior), B_V(prior));
  const char* names[6] = {"M11 [kg]",    "M12 [kg*m]", "M22 [kg*m^2]",
                          "B11 [N*s/m]", "B12 [N*s]",  "B22 [N*m*s/rad]"};
  std::printf("\n  %-16s %12s %12s %12s\n", "parameter", "identified", "+- 1 sigma", "robot.yaml");
  for (int j = 0; j < 6; ++j) {
    std::printf("  %-16s %12.5g %12.2g %12.5g\n", names[j], f.P(j), f.P_std(j), P_prior(j));
  }
  std::printf("\n  tau_V fit:   R2 = %.5f (f_L), %.5f (tau_theta); RMS = %.4g N, %.4g N*m\n",
              f.tau_fit.r_squared(0), f.tau_fit.r_squared(1), f.tau_fit.rms(0), f.tau_fit.rms(1));
  bool refuse = false;
  if (!r.validation.t.empty()) {
    const ChannelFit& v = r.validation.fit;
    std::printf("  validation:  R2 = %.5f (v), %.5f (omega); RMS = %.4g m/s, %.4g rad/s\n",
                v.r_squared(0), v.r_squared(1), v.rms(0), v.rms(1));
    // The prior model on the same segment, for comparison.
    const ValidationResult p =
        simulateValidation(M_V(prior), B_V(prior), voltageToTauV(prior),
                           regressionSamples(run.encoders, voltages, prior, params), r.fit_samples,
                           r.fit_samples + r.validation_samples, voltages);
    std::printf("  robot.yaml:  R2 = %.5f (v), %.5f (omega); RMS = %.4g m/s, %.4g rad/s\n",
                p.fit.r_squared(0), p.fit.r_squared(1), p.fit.rms(0), p.fit.rms(1));
    refuse = v.r_squared.minCoeff() < min_validation_r2 ||
             v.r_squared.minCoeff() < p.fit.r_squared.minCoeff();
  }

  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const std::string yaml = identifiedYaml(r, date, source);
  if (refuse) {
    std::fflush(stdout);
    std::fprintf(stderr,
                 "identify: refused: the identified model predicts the held-out segment worse "
                 "than R2 = %.2f or than robot.yaml's model; no YAML written (timing of the "
                 "record? see doc/identification.md, Checking the record)\n",
                 min_validation_r2);
  } else if (output.empty()) {
    std::printf("\n%s", yaml.c_str());
  } else {
    std::ofstream out(output);
    out << yaml;
    if (!out) {
      std::perror(("identify: " + output).c_str());
      return 1;
    }
    std::printf("  wrote %s\n", output.c_str());
  }
  if (csv.empty() && !plot.empty()) csv = plot + ".csv";
  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "t,v_meas,w_meas,v_sim,w_sim\n";
    for (std::size_t k = 0; k < r.validation.t.size(); ++k) {
      out << r.validation.t[k] << "," << r.validation.V_measured[k](0) << ","
          << r.validation.V_measured[k](1) << "," << r.validation.V_simulated[k](0) << ","
          << r.validation.V_simulated[k](1) << "\n";
    }
    if (!out) {
      std::perror(("identify: " + csv).c_str());
      return 1;
    }
  }
  if (!plot.empty()) {
    // plot_identification.py sits next to this executable (devel and install space).
    char self[4096] = {0};
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    std::string dir = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : std::string();
    dir = dir.substr(0, dir.find_last_of('/') + 1);
    const std::string cmd =
        "/usr/bin/python3 '" + dir + "plot_identification.py' '" + csv + "' '" + plot + "'";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "identify: plotting failed: %s\n", cmd.c_str());
      return 1;
    }
    std::printf("  wrote %s\n", plot.c_str());
  }
  return refuse ? 2 : 0;
}
