// bench_bus_timing: timing of the running stack measured from the bus, with the kernel's
// receive stamps of a raw SocketCAN socket of its own (the CAN floor and the stamp path). Modes:
//   loop     the control loop's period: the stamps of one command identifier (0x200 + right
//            node id), over --seconds while it drives the robot in a circle through cmd_vel;
//            period p50/p99/max, the share within ±10 % of --period, and the bus load
//            (every frame on the interface, per second).
//   latency  (a) cmd_vel publish → the first command frame computed from it: publishes cmd_vel,
//            alternating between two speeds, one at a time, and takes the first command frame
//            after each publish whose voltage differs from the frame before it. This needs
//            base_controller with open_loop and no acceleration/jerk limits (the voltage
//            then changes exactly in the period that takes a new command; bench/timing.launch).
//            (b) feedback frame on the bus → /odom received here: /odom's stamp is the later
//            kernel receive stamp of the two feedback frames of the sample (odometry_node).
//   can_floor  a raw send → receive between two sockets on the same interface.
//   ros_floor  a roscpp publish → receive on loopback, --samples messages from a second process
//            started as `ros_floor_pub` (std_msgs/Header stamped just before publish; tcpNoDelay).
// Prints one JSON object per measurement on stdout: {"name", "unit", "n", "p50", "p99", "max",
// ...}. Usage: bench_bus_timing MODE [--interface vcan0] [--id 0x201] [--seconds 60] [--period
// 0.001]
//                              [--samples 10000] [--rate 500 (ros_floor_pub)]
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <poll.h>
#include <ros/ros.h>
#include <std_msgs/Header.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/protocol/can_protocol.h"

using namespace diff_drive_can;

namespace {

struct Options {
  std::string mode;
  std::string interface = "vcan0";
  uint32_t command_id = 0x201;
  double seconds = 60.0;
  double period = 0.001;  ///< [s] the loop's nominal period
  int samples = 10000;
  double rate = 500.0;  ///< [Hz] ros_floor_pub publish rate
};

bool parse(int argc, char** argv, Options& o) {
  if (argc < 2) return false;
  o.mode = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--interface") {
      o.interface = value;
    } else if (key == "--id") {
      o.command_id = static_cast<uint32_t>(std::strtoul(value.c_str(), nullptr, 0));
    } else if (key == "--seconds") {
      o.seconds = std::atof(value.c_str());
    } else if (key == "--period") {
      o.period = std::atof(value.c_str());
    } else if (key == "--samples") {
      o.samples = std::atoi(value.c_str());
    } else if (key == "--rate") {
      o.rate = std::atof(value.c_str());
    } else {
      std::fprintf(stderr, "bench_bus_timing: unknown option %s\n", key.c_str());
      return false;
    }
  }
  return o.seconds > 0 && o.period > 0 && o.samples > 0 && o.rate > 0;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

/// One JSON line: the distribution of `v` [ms] and extra fields (already formatted "k": v pairs).
void printStats(const char* name, const std::vector<double>& v_ms, const std::string& extra = "") {
  const double max = v_ms.empty() ? 0.0 : *std::max_element(v_ms.begin(), v_ms.end());
  std::printf(
      "{\"name\": \"%s\", \"unit\": \"ms\", \"n\": %zu, \"p50\": %.4f, \"p99\": %.4f, "
      "\"max\": %.4f%s%s}\n",
      name, v_ms.size(), percentile(v_ms, 0.5), percentile(v_ms, 0.99), max,
      extra.empty() ? "" : ", ", extra.c_str());
  std::fflush(stdout);
}

bool openSocket(SocketCan& can, const std::string& interface, std::vector<uint32_t> ids) {
  SocketCanConfig cfg;
  cfg.interface = interface;
  cfg.rx_ids = std::move(ids);
  cfg.error_mask = 0;
  if (can.open(cfg)) return true;
  std::fprintf(stderr, "bench_bus_timing: cannot open %s: %s\n", interface.c_str(),
               can.status().message);
  return false;
}

/// Waits up to timeout_ns for a frame and returns it with its kernel stamp.
bool receiveWithin(SocketCan& can, int64_t timeout_ns, CanFrame& frame, int64_t& stamp_real_ns) {
  const int64_t deadline = monotonicNs() + timeout_ns;
  while (true) {
    const ReceiveResult r = can.receive(frame, stamp_real_ns);
    if (r == ReceiveResult::frame) return true;
    if (r == ReceiveResult::failed) return false;
    const int64_t left = deadline - monotonicNs();
    if (left <= 0) return false;
    const timespec ts{left / 1000000000, left % 1000000000};
    pollfd pfd{can.fd(), POLLIN, 0};
    ppoll(&pfd, 1, &ts, nullptr);
  }
}

int loopMode(const Options& o) {
  SocketCan can;
  if (!openSocket(can, o.interface, {})) return 1;
  // The robot drives a circle meanwhile (0.3 m/s, 0.5 rad/s at 20 Hz): every node has work.
  ros::NodeHandle nh;
  ros::Publisher cmd_pub = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  ros::WallTimer drive =
      nh.createWallTimer(ros::WallDuration(0.05), [&](const ros::WallTimerEvent&) {
        geometry_msgs::Twist t;
        t.linear.x = 0.3;
        t.angular.z = 0.5;
        cmd_pub.publish(t);
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::vector<double> periods_ms;
  uint64_t frames = 0;
  int64_t last = 0, first_any = 0, last_any = 0;
  const int64_t end = monotonicNs() + static_cast<int64_t>(o.seconds * 1e9);
  CanFrame f;
  int64_t stamp = 0;
  while (monotonicNs() < end) {
    if (!receiveWithin(can, end - monotonicNs(), f, stamp)) continue;
    ++frames;
    if (first_any == 0) first_any = stamp;
    last_any = stamp;
    if (f.id != o.command_id) continue;
    if (last != 0) periods_ms.push_back(1e-6 * static_cast<double>(stamp - last));
    last = stamp;
  }
  const double nominal_ms = 1e3 * o.period;
  size_t within = 0;
  for (double p : periods_ms) within += std::abs(p - nominal_ms) <= 0.1 * nominal_ms ? 1 : 0;
  const double span_s = 1e-9 * static_cast<double>(last_any - first_any);
  char extra[256];
  std::snprintf(extra, sizeof(extra),
                "\"nominal_ms\": %.4f, \"within_10_percent\": %.5f, \"rate_hz\": %.2f, "
                "\"bus_frames_per_s\": %.1f",
                nominal_ms,
                periods_ms.empty() ? 0.0 : static_cast<double>(within) / periods_ms.size(),
                periods_ms.empty() ? 0.0 : periods_ms.size() / span_s,
                span_s > 0 ? static_cast<double>(frames) / span_s : 0.0);
  printStats("loop_period", periods_ms, extra);
  return periods_ms.empty() ? 1 : 0;
}

int latencyMode(const Options& o) {
  ros::NodeHandle nh;
  SocketCan can;
  if (!openSocket(can, o.interface, {o.command_id})) return 1;
  ros::Publisher cmd_pub = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  std::mutex odom_mutex;
  std::vector<double> odom_ms;
  ros::Subscriber odom_sub = nh.subscribe<nav_msgs::Odometry>(
      "odom", 100,
      [&](const nav_msgs::Odometry::ConstPtr& m) {
        const int64_t now = realtimeNs();
        std::lock_guard<std::mutex> lock(odom_mutex);
        odom_ms.push_back(
            1e-6 * static_cast<double>(now - static_cast<int64_t>(m->header.stamp.toNSec())));
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::AsyncSpinner spinner(1);
  spinner.start();
  while (cmd_pub.getNumSubscribers() == 0 && ros::ok()) ros::WallDuration(0.05).sleep();
  ros::WallDuration(0.5).sleep();

  // One command at a time: publish, wait for its frame (up to kWaitNs), then a pause of 2 to
  // 2.8 ms, so that publishes fall at every phase of the control period.
  constexpr int64_t kWaitNs = 200000000;
  std::vector<double> cmd_ms;
  double previous_voltage = 0.0;
  bool have_previous = false;
  CanFrame f;
  int64_t stamp = 0;
  int missed = 0;
  // Until --samples latencies are found (the first 20 commands warm up; at most 3·samples).
  for (int k = 0;
       static_cast<int>(cmd_ms.size()) < o.samples && k < 3 * o.samples + 20 && ros::ok(); ++k) {
    // Drain, so that "the frame before" is the newest one before this publish.
    while (can.receive(f, stamp) == ReceiveResult::frame) {
      protocol::VoltageCommand c;
      if (protocol::decodeCommand(f, static_cast<uint8_t>(o.command_id & 0x7F), c) ==
          protocol::CodecStatus::ok) {
        previous_voltage = c.voltage;
        have_previous = true;
      }
    }
    geometry_msgs::Twist t;
    t.linear.x = (k % 2 == 0) ? 0.10 : 0.15;
    const int64_t published = realtimeNs();
    cmd_pub.publish(t);
    const int64_t deadline = monotonicNs() + kWaitNs;
    bool found = false;
    while (!found && monotonicNs() < deadline) {
      if (!receiveWithin(can, deadline - monotonicNs(), f, stamp)) break;
      protocol::VoltageCommand c;
      if (protocol::decodeCommand(f, static_cast<uint8_t>(o.command_id & 0x7F), c) !=
          protocol::CodecStatus::ok) {
        continue;
      }
      found = have_previous && c.voltage != previous_voltage && stamp >= published;
      previous_voltage = c.voltage;
      have_previous = true;
      if (found && k >= 20) cmd_ms.push_back(1e-6 * static_cast<double>(stamp - published));
    }
    if (!found && k >= 20) ++missed;
    ros::WallDuration(0.002 + 0.0002 * (k % 5)).sleep();
  }
  spinner.stop();
  char extra[64];
  std::snprintf(extra, sizeof(extra), "\"missed\": %d", missed);
  printStats("cmd_vel_to_command_frame", cmd_ms, extra);
  std::lock_guard<std::mutex> lock(odom_mutex);
  printStats("feedback_frame_to_odom", odom_ms);
  return cmd_ms.empty() || odom_ms.empty() ? 1 : 0;
}

int canFloorMode(const Options& o) {
  SocketCan tx, rx;
  constexpr uint32_t kFloorId = 0x7F0;  // outside the package's protocol
  if (!openSocket(tx, o.interface, {}) || !openSocket(rx, o.interface, {kFloorId})) return 1;
  std::vector<double> ms;
  CanFrame f;
  f.id = kFloorId;
  f.dlc = 8;
  CanFrame in;
  int64_t stamp = 0;
  for (int k = 0; k < o.samples; ++k) {
    const int64_t sent = realtimeNs();
    if (tx.send(f) != SendResult::sent) continue;
    if (!receiveWithin(rx, 100000000, in, stamp)) continue;
    ms.push_back(1e-6 * static_cast<double>(realtimeNs() - sent));
    ros::WallDuration(0.0005).sleep();  // not back to back: each frame meets an idle path
  }
  printStats("can_send_to_receive", ms);
  return ms.empty() ? 1 : 0;
}

int rosFloorPublisher(const Options& o) {
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<std_msgs::Header>("bench_ros_floor", 10);
  ros::WallRate rate(o.rate);
  uint32_t seq = 0;
  while (ros::ok()) {
    std_msgs::Header h;
    h.seq = seq++;
    h.stamp.fromNSec(static_cast<uint64_t>(realtimeNs()));
    pub.publish(h);
    rate.sleep();
  }
  return 0;
}

int rosFloorMode(const Options& o) {
  ros::NodeHandle nh;
  std::vector<double> ms;
  std::atomic<bool> done{false};
  ros::Subscriber sub = nh.subscribe<std_msgs::Header>(
      "bench_ros_floor", 100,
      [&](const std_msgs::Header::ConstPtr& h) {
        if (done) return;
        ms.push_back(1e-6 *
                     static_cast<double>(realtimeNs() - static_cast<int64_t>(h->stamp.toNSec())));
        if (static_cast<int>(ms.size()) >= o.samples) done = true;
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  const ros::WallTime give_up =
      ros::WallTime::now() + ros::WallDuration(o.samples / o.rate * 3 + 30);
  while (!done && ros::ok() && ros::WallTime::now() < give_up)
    ros::spinOnce(), ros::WallDuration(0.0002).sleep();
  printStats("ros_publish_to_receive", ms);
  return done ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: bench_bus_timing loop|latency|can_floor|ros_floor|ros_floor_pub "
                 "[--interface vcan0] [--id 0x201] [--seconds 60] [--period 0.001] "
                 "[--samples 10000] [--rate 500]\n");
    return 2;
  }
  if (o.mode == "can_floor") return canFloorMode(o);
  ros::init(argc, argv, "bench_bus_timing_" + o.mode, ros::init_options::AnonymousName);
  if (o.mode == "loop") return loopMode(o);
  if (o.mode == "latency") return latencyMode(o);
  if (o.mode == "ros_floor") return rosFloorMode(o);
  if (o.mode == "ros_floor_pub") return rosFloorPublisher(o);
  std::fprintf(stderr, "bench_bus_timing: unknown mode %s\n", o.mode.c_str());
  return 2;
}
