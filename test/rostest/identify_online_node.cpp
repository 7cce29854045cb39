// Rostest on vcan, the online estimate: identify_online beside the closed loop of
// drive_sim.launch (base_controller + motor_sim) while this node drives an exciting cmd_vel.
// identify_online_matches.test gives identify_online the simulated robot's own model,
// identify_online_drifted.test one 50 % off (M_V·1.5, B_V·0.5). One scenario per test case.
// Inside user-mode-linux the feedback frames arrive late, in bursts, with gaps: the timing gate
// (online_identification.h) may then say "record too poor to judge" for the inertia terms; the
// cases accept that only when the node's own numbers back it.
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <array>
#include <atomic>
#include <cmath>
#include <sstream>
#include <string>
#include <thread>

#include "../support/guest_timeout.h"
#include "diff_drive_can/core/identification/excitation.h"
#include "rostest_helpers.h"

using diff_drive_can::Multisine;
using diff_drive_can::test::DiagnosticsWatch;
using diff_drive_can::test::Latest;
using diff_drive_can::test::waitFor;

namespace {

using diff_drive_can::test::kGuestTimeout;
// [s] for the verdict: min_updates rows at the 30 rows/s a stalling guest still delivers (of
// motor_sim's 100 Hz here), plus a window's start-up; deadlines, not physics.
constexpr double kVerdictSlack = 60.0;
constexpr double kGuestRowRate = 30.0;            // [rows/s] the worst rate sized for
constexpr std::size_t kStatusesAfterVerdict = 5;  // diagnostics period 1 s: 5 s of verdicts
constexpr char kStatus[] = "Identified dynamics";
constexpr uint8_t kWarn = diagnostic_msgs::DiagnosticStatus::WARN;
constexpr char kTooPoor[] = "record too poor to judge";
constexpr std::array<const char*, 6> kNames{{"M11", "M12", "M22", "B11", "B12", "B22"}};
// The command: multi-sines (1/f amplitudes, Schroeder phases) on disjoint lines k/T, v on odd
// and ω on even k, T = 5 s (0.2..2 Hz), inside base_controller's limits (0.6 m/s, 2 rad/s);
// its acceleration limits (0.8 m/s², 3 rad/s²) clip the fast lines into ramps, which still
// excite V' for M_V while the slow lines excite V for B_V.
constexpr double kPeriod = 5.0;            // [s]
constexpr double kLinearAmplitude = 0.4;   // [m/s]
constexpr double kAngularAmplitude = 1.2;  // [rad/s]

bool allFinite(const std_msgs::Float64MultiArray& m, std::size_t n) {
  if (m.data.size() != n) return false;
  for (double x : m.data) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

/// The value of `key` in status s as a number; NaN when absent or not a number.
double number(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key) {
  for (const auto& kv : s.values) {
    if (kv.key != key) continue;
    try {
      return std::stod(kv.value);
    } catch (const std::exception&) {
      return std::nan("");
    }
  }
  return std::nan("");
}

/// The value of `key` in status s as text; "" when absent.
std::string text(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key) {
  for (const auto& kv : s.values) {
    if (kv.key == key) return kv.value;
  }
  return "";
}

/// Whether `name` is one of the space-separated names in `names`.
bool named(const std::string& names, const std::string& name) {
  std::istringstream in(names);
  std::string n;
  while (in >> n) {
    if (n == name) return true;
  }
  return false;
}

/// |estimate − model|/s_j from the status's own keys, s = [M11, √(M11·M22), M22, B11,
/// √(B11·B22), B22] of the model (online_identification.h).
std::array<double, 6> relativeErrors(const diagnostic_msgs::DiagnosticStatus& s) {
  std::array<double, 6> model{}, error{};
  for (int j = 0; j < 6; ++j) model[j] = number(s, std::string(kNames[j]) + " (model)");
  const std::array<double, 6> scale{{model[0], std::sqrt(model[0] * model[2]), model[2], model[3],
                                     std::sqrt(model[3] * model[5]), model[5]}};
  for (int j = 0; j < 6; ++j) {
    error[j] = std::abs(number(s, std::string(kNames[j]) + " (estimate)") - model[j]) / scale[j];
  }
  return error;
}

class IdentifyOnlineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ros::param::get("/identify_online/min_updates", min_updates_));
    ros::param::get("/identify_online/drift_fraction", drift_fraction_);
    p_sub_ = parameters_.subscribe(nh_, "identify_online/parameters", 10);
    c_sub_ = covariance_.subscribe(nh_, "identify_online/covariance", 10);
    diag_sub_ = diagnostics_.subscribe(nh_);
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    spinner_.start();
    diagnostic_msgs::DiagnosticStatus s;
    ASSERT_TRUE(waitFor([&] { return parameters_.n() > 0 && diagnostics_.latest(kStatus, s); },
                        kGuestTimeout))
        << "identify_online publishes nothing";
    excite();
  }
  void TearDown() override {
    running_ = false;
    if (exciter_.joinable()) exciter_.join();
  }

  /// cmd_vel at 50 Hz: the multi-sines from now on.
  void excite() {
    running_ = true;
    start_ = ros::WallTime::now();
    exciter_ = std::thread([this] {
      const Multisine u_v({1, 3, 5, 7, 9}, kPeriod), u_w({2, 4, 6, 8, 10}, kPeriod);
      ros::WallRate rate(50);
      while (running_ && ros::ok()) {
        const double t = (ros::WallTime::now() - start_).toSec();
        geometry_msgs::Twist cmd;
        cmd.linear.x = kLinearAmplitude * u_v.value(t);
        cmd.angular.z = kAngularAmplitude * u_w.value(t);
        cmd_pub_.publish(cmd);
        rate.sleep();
      }
      cmd_pub_.publish(geometry_msgs::Twist());
    });
  }
  double verdictTimeout() const { return min_updates_ / kGuestRowRate + kVerdictSlack; }
  double sinceStart() const { return (ros::WallTime::now() - start_).toSec(); }

  /// The estimate and its covariance are 6 and 36 finite numbers; records the estimate.
  void expectFiniteEstimate() {
    const auto p = parameters_.get(), c = covariance_.get();
    EXPECT_TRUE(allFinite(p, 6)) << p;
    EXPECT_TRUE(allFinite(c, 36)) << c.data.size() << " values";
    std::string P;
    for (double x : p.data) P += std::to_string(x) + " ";
    RecordProperty("estimate", P);  // in the JUnit XML: the numbers a run measured
    RecordProperty("updates", diagnostics_.value(kStatus, "updates"));
    RecordProperty("seconds_of_excitation", std::to_string(sinceStart()));
    diagnostic_msgs::DiagnosticStatus s;
    if (!diagnostics_.latest(kStatus, s)) return;
    RecordProperty("message", s.message);
    RecordProperty("stamp_jitter_sigma_ms", text(s, "stamp jitter sigma [ms]"));
    std::string biases;
    for (const char* name : kNames)
      biases += text(s, std::string(name) + " predicted bias [%]") + " ";
    RecordProperty("predicted_bias_percent", biases);
  }

  /// The timing gate is honest in status s: every parameter it does not judge has a predicted
  /// bias beyond drift_fraction/2 (why it is not judged) and at least half its actual error
  /// from the model, which is the truth in this test: it explains the error it hides.
  void expectGateExplainsTheError(const diagnostic_msgs::DiagnosticStatus& s) {
    const std::string not_judged = text(s, "not judged");
    EXPECT_FALSE(not_judged.empty()) << s.message;
    EXPECT_GT(number(s, "stamp jitter sigma [ms]"), 0.0) << s.message;
    const std::array<double, 6> error = relativeErrors(s);
    for (int j = 0; j < 6; ++j) {
      if (!named(not_judged, kNames[j])) continue;
      const double bias = number(s, std::string(kNames[j]) + " predicted bias [%]") / 100.0;
      EXPECT_GT(bias, 0.5 * drift_fraction_) << kNames[j] << ": " << s.message;
      EXPECT_GE(bias, 0.5 * error[j])
          << kNames[j] << " is off by " << 100 * error[j]
          << " % of s, more than twice its predicted bias: " << s.message;
    }
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  int min_updates_ = 0;
  double drift_fraction_ = 0.1;  // identify_online's default
  Latest<std_msgs::Float64MultiArray> parameters_, covariance_;
  DiagnosticsWatch diagnostics_;
  ros::Subscriber p_sub_, c_sub_, diag_sub_;
  ros::Publisher cmd_pub_;
  std::thread exciter_;
  std::atomic<bool> running_{false};
  ros::WallTime start_;
};

}  // namespace

TEST_F(IdentifyOnlineTest, TheTrueModelMatches) {
  // "matches the model", or "record too poor to judge" backed by the node's own numbers; never
  // a WARN (the model is the simulated robot's).
  diagnostic_msgs::DiagnosticStatus s;
  ASSERT_TRUE(waitFor([&] { return diagnostics_.latest(kStatus, s) && s.message != "warming up"; },
                      verdictTimeout()))
      << "still warming up after " << sinceStart() << " s: " << s.message << ", "
      << diagnostics_.value(kStatus, "updates") << " updates";
  RecordProperty("seconds_to_verdict", std::to_string(sinceStart()));
  EXPECT_FALSE(diagnostics_.sawLevel(kStatus, kWarn)) << s.message;
  diagnostics_.clear();
  ASSERT_TRUE(
      waitFor([&] { return diagnostics_.count(kStatus) >= kStatusesAfterVerdict; }, kGuestTimeout));
  diagnostics_.latest(kStatus, s);
  EXPECT_FALSE(diagnostics_.sawLevel(kStatus, kWarn)) << s.message;
  EXPECT_NE(s.level, kWarn) << s.message;
  if (s.message.rfind(kTooPoor, 0) == 0) {
    expectGateExplainsTheError(s);
  } else {
    EXPECT_EQ(s.message, "matches the model");
    EXPECT_EQ(text(s, "not judged"), "") << s.message;
  }
  expectFiniteEstimate();
}

TEST_F(IdentifyOnlineTest, AModelFiftyPercentOffWarnsNamingTheParameters) {
  // Model M_V·1.5, B_V·0.5 on a symmetric robot: M11, M22 off by 33 % of the model's scale,
  // B11, B22 by 100 %, beyond drift_fraction = 10 % (online_identification_test.cpp).
  ASSERT_TRUE(waitFor([&] { return diagnostics_.sawLevel(kStatus, kWarn); }, verdictTimeout()))
      << "no WARN after " << sinceStart() << " s";
  RecordProperty("seconds_to_warn", std::to_string(sinceStart()));
  diagnostic_msgs::DiagnosticStatus s;
  ASSERT_TRUE(diagnostics_.latest(kStatus, s));
  EXPECT_EQ(s.level, kWarn) << s.message;
  // Each of the four named as drifted unless the timing gate reports it as not judged, and
  // then never named as drifted (the damping's predicted bias is small, so B11 and B22 are
  // judged unless the guest's timing is very poor: measured 0.3-0.8 % alone, up to 98 % for
  // the inertia on a guest beside another); the WARN above needs at least one judged.
  const std::string drifted = text(s, "drifted"), not_judged = text(s, "not judged");
  EXPECT_FALSE(drifted.empty()) << s.message;
  for (const char* name : {"M11", "M22", "B11", "B22"}) {
    EXPECT_NE(named(drifted, name), named(not_judged, name))
        << name << ": drifted '" << drifted << "', not judged '" << not_judged
        << "': " << s.message;
  }
  EXPECT_NE(s.message.find("robot differs from the model: " + drifted + " "), std::string::npos)
      << s.message;
  expectFiniteEstimate();
}

int main(int argc, char** argv) {
  return diff_drive_can::test::runSelectedTests(argc, argv, "identify_online_test");
}
