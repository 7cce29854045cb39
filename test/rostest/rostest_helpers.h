// Helpers of the rostest nodes: waiting on conditions with deadlines (sized for
// user-mode-linux, where each roscpp hand-off costs milliseconds), never fixed sleeps; planar
// poses from nav_msgs/Odometry; the latest message of a topic, with an optional history; the
// /diagnostics statuses seen.
#pragma once

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace diff_drive_can {
namespace test {

/// Spins (the test's AsyncSpinner does the callbacks) until pred() or the wall-clock timeout.
inline bool waitFor(const std::function<bool()>& pred, double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < deadline) {
    if (pred()) return true;
    ros::WallDuration(0.005).sleep();
  }
  return pred();
}

struct Pose2 {
  double x = 0, y = 0, th = 0;
};
inline Pose2 poseOf(const nav_msgs::Odometry& o) {
  const auto& q = o.pose.pose.orientation;
  return {o.pose.pose.position.x, o.pose.pose.position.y,
          std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))};
}
/// a⁻¹·b in SE(2): the pose b seen from a.
inline Pose2 relative(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.th), s = std::sin(a.th), dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, std::remainder(b.th - a.th, 2 * M_PI)};
}

template <typename M>
struct Latest {
  std::mutex mutex;
  M msg;
  uint64_t count = 0;
  std::vector<M> history;
  bool keep_history = false;
  /// Subscribes `topic` into this; keep the subscriber.
  ros::Subscriber subscribe(ros::NodeHandle& nh, const std::string& topic, uint32_t queue) {
    return nh.subscribe<M>(topic, queue, [this](const typename M::ConstPtr& m) { set(*m); });
  }
  void set(const M& m) {
    std::lock_guard<std::mutex> l(mutex);
    msg = m;
    ++count;
    if (keep_history) history.push_back(m);
  }
  M get() {
    std::lock_guard<std::mutex> l(mutex);
    return msg;
  }
  uint64_t n() {
    std::lock_guard<std::mutex> l(mutex);
    return count;
  }
  void record(bool on) {
    std::lock_guard<std::mutex> l(mutex);
    keep_history = on;
    history.clear();
  }
  std::vector<M> recorded() {
    std::lock_guard<std::mutex> l(mutex);
    return history;
  }
};

/// The level and message of a /diagnostics status whose name ends with `name`.
struct DiagnosticsWatch {
  std::mutex mutex;
  std::vector<diagnostic_msgs::DiagnosticStatus> seen;
  /// Subscribes /diagnostics into this watch; keep the subscriber.
  ros::Subscriber subscribe(ros::NodeHandle& nh) {
    return nh.subscribe<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 100,
        [this](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) { add(*m); });
  }
  void add(const diagnostic_msgs::DiagnosticArray& a) {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& s : a.status) seen.push_back(s);
  }
  /// A status named *name with level ≥ level and `text` in its message, seen since clear().
  bool sawLevel(const std::string& name, int level, const std::string& text = "") {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& s : seen) {
      if (endsWith(s.name, name) && s.level >= level && s.message.find(text) != std::string::npos) {
        return true;
      }
    }
    return false;
  }
  /// How many statuses named *name were seen since clear().
  std::size_t count(const std::string& name) {
    std::lock_guard<std::mutex> l(mutex);
    std::size_t n = 0;
    for (const auto& s : seen) n += endsWith(s.name, name) ? 1 : 0;
    return n;
  }
  /// The latest status named *name, false when none.
  bool latest(const std::string& name, diagnostic_msgs::DiagnosticStatus& out) {
    std::lock_guard<std::mutex> l(mutex);
    for (auto it = seen.rbegin(); it != seen.rend(); ++it) {
      if (endsWith(it->name, name)) {
        out = *it;
        return true;
      }
    }
    return false;
  }
  /// The latest value of key in the latest status named *name; "" when none.
  std::string value(const std::string& name, const std::string& key) {
    diagnostic_msgs::DiagnosticStatus s;
    if (!latest(name, s)) return "";
    for (const auto& kv : s.values) {
      if (kv.key == key) return kv.value;
    }
    return "";
  }
  void clear() {
    std::lock_guard<std::mutex> l(mutex);
    seen.clear();
  }
  static bool endsWith(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
  }
};

/// main() of a rostest node whose .test files each pick one case with --gtest_filter: a
/// filter that selects nothing is a failure (exit 1), not a silent pass.
inline int runSelectedTests(int argc, char** argv, const char* node_name) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, node_name);
  const int rc = RUN_ALL_TESTS();
  if (testing::UnitTest::GetInstance()->test_to_run_count() == 0) {
    std::fprintf(stderr, "%s: --gtest_filter selects no test case\n", node_name);
    return 1;
  }
  return rc;
}

}  // namespace test
}  // namespace diff_drive_can
