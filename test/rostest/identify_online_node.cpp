// Rostest on vcan, the online estimate: identify_online beside the closed loop of
// drive_sim.launch (base_controller + motor_sim) while this node drives an exciting cmd_vel.
// identify_online_matches.test gives identify_online the simulated robot's own model,
// identify_online_drifted.test one 50 % off (M_V·1.5, B_V·0.5). One scenario per test case.
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <atomic>
#include <cmath>
#include <string>
#include <thread>

#include "diff_drive_can/excitation.h"
#include "rostest_helpers.h"

using diff_drive_can::Multisine;
using diff_drive_can::test::DiagnosticsWatch;
using diff_drive_can::test::Latest;
using diff_drive_can::test::waitFor;

namespace {

constexpr double kUmlTimeout = 60.0;  // [s] deadlines for the nodes to come up (UML is slow)
// [s] for the verdict: min_updates rows at the 30 rows/s a stalling guest still delivers (of
// motor_sim's 100 Hz here), plus a window's start-up; deadlines, not physics.
constexpr double kVerdictSlack = 60.0;
constexpr double kGuestRowRate = 30.0;            // [rows/s] the worst rate sized for
constexpr std::size_t kStatusesAfterVerdict = 5;  // diagnostics period 1 s: 5 s of verdicts
constexpr char kStatus[] = "Identified dynamics";
constexpr uint8_t kWarn = diagnostic_msgs::DiagnosticStatus::WARN;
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

class IdentifyOnlineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ros::param::get("/identify_online/min_updates", min_updates_));
    p_sub_ = parameters_.subscribe(nh_, "identify_online/parameters", 10);
    c_sub_ = covariance_.subscribe(nh_, "identify_online/covariance", 10);
    diag_sub_ = diagnostics_.subscribe(nh_);
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    spinner_.start();
    diagnostic_msgs::DiagnosticStatus s;
    ASSERT_TRUE(waitFor([&] { return parameters_.n() > 0 && diagnostics_.latest(kStatus, s); },
                        kUmlTimeout))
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
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  int min_updates_ = 0;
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
  diagnostic_msgs::DiagnosticStatus s;
  ASSERT_TRUE(waitFor([&] { return diagnostics_.latest(kStatus, s) && s.message != "warming up"; },
                      verdictTimeout()))
      << "still warming up after " << sinceStart() << " s: " << s.message << ", "
      << diagnostics_.value(kStatus, "updates") << " updates";
  RecordProperty("seconds_to_verdict", std::to_string(sinceStart()));
  diagnostics_.clear();
  ASSERT_TRUE(
      waitFor([&] { return diagnostics_.count(kStatus) >= kStatusesAfterVerdict; }, kUmlTimeout));
  diagnostics_.latest(kStatus, s);
  EXPECT_FALSE(diagnostics_.sawLevel(kStatus, kWarn)) << s.message;
  EXPECT_EQ(s.message, "matches the model");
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
  for (const char* name : {"M11", "M22", "B11", "B22"}) {
    EXPECT_NE(s.message.find(name), std::string::npos) << name << " not in: " << s.message;
  }
  expectFiniteEstimate();
}

int main(int argc, char** argv) {
  return diff_drive_can::test::runSelectedTests(argc, argv, "identify_online_test");
}
