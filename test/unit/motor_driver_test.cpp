// MotorDriver on a real vcan0 (scripts/with-vcan provides one), against a peer raw socket
// playing the two motor controllers: feedback → wheel state (unwrapping, counter gaps,
// baselines), heartbeats → online, commands on the bus decoded on the peer side.
#include "diff_drive_can/can/motor_driver.h"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "../support/controller_frames.h"
#include "../support/vcan_peer.h"

using namespace diff_drive_can;
using protocol::HeartbeatState;

namespace {

constexpr const char* kIface = "vcan0";
using test::kDeliveryTimeoutMs;
using test::kNoVcan;
using test::kQuietMs;
constexpr int64_t kMs = 1000000;      ///< [ns]
constexpr double kCurrentTol = 1e-9;  ///< decoded current vs encoded [A] (LSB 1 mA)
constexpr double kVoltageTol = 1e-9;  ///< decoded voltage vs encoded [V] (LSB 1 mV)

/// The two motor controllers' end of the bus: writes their frames, reads the commands.
class ControllerPeer {
 public:
  ControllerPeer() : bus_(kIface) {}
  bool ok() const { return bus_.ok(); }
  bool write(const CanFrame& frame) { return bus_.write(frame); }
  bool writeRaw(uint32_t can_id, std::vector<uint8_t> data) { return bus_.write(can_id, data); }
  bool feedback(uint8_t node, int32_t ticks, uint8_t counter, double current = 0.0,
                uint8_t status = protocol::kStatusEnabled) {
    CanFrame f;
    return test::feedbackFrame(node, ticks, counter, f, current, status) && write(f);
  }
  bool heartbeat(uint8_t node, HeartbeatState state = HeartbeatState::enabled) {
    CanFrame f;
    return test::heartbeatFrame(node, f, state, 12.5) && write(f);
  }
  /// Frames that arrive until kQuietMs pass without one.
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> frames;
    for (const can_frame& g : bus_.drain()) frames.push_back(test::VcanPeer::toCanFrame(g));
    return frames;
  }

 private:
  test::VcanPeer bus_;
};

MotorDriverConfig vcanConfig() {
  MotorDriverConfig config;
  config.interface = kIface;
  return config;
}

/// Polls and processes until `done` holds or kDeliveryTimeoutMs pass.
bool pumpUntil(MotorDriver& driver, const std::function<bool()>& done) {
  const int64_t deadline = realtimeNs() + kDeliveryTimeoutMs * kMs;
  while (realtimeNs() < deadline) {
    pollfd p{driver.fd(), POLLIN, 0};
    poll(&p, 1, 10);
    driver.processIncoming(realtimeNs());
    if (done()) return true;
  }
  return false;
}

/// Processes until the right wheel has accepted `sequence` samples.
bool pumpRightSamples(MotorDriver& driver, uint64_t sequence) {
  return pumpUntil(driver, [&] { return driver.right().sequence >= sequence; });
}

bool hasMessageWith(const std::vector<std::string>& errors, const std::string& name) {
  for (const std::string& e : errors) {
    if (e.find(name) != std::string::npos) return true;
  }
  return false;
}

class MotorDriverOnVcan : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_NE(if_nametoindex(kIface), 0u) << kNoVcan;
    ASSERT_TRUE(peer_.ok());
  }
  /// Opens `driver_` with `config` and gives the right controller an `enabled` heartbeat.
  void openWithHeartbeat(const MotorDriverConfig& config) {
    driver_ = std::make_unique<MotorDriver>(config);
    ASSERT_TRUE(driver_->open()) << driver_->status().can.message;
    ASSERT_TRUE(peer_.heartbeat(config.right_node_id));
    ASSERT_TRUE(pumpUntil(*driver_, [&] { return driver_->right().has_heartbeat; }));
  }
  ControllerPeer peer_;
  std::unique_ptr<MotorDriver> driver_;
};

}  // namespace

TEST(MotorDriverConfig, DefaultsAreValid) {
  const MotorDriverConfig c;
  EXPECT_TRUE(c.validate().empty());
  EXPECT_EQ(c.interface, "can0");
  EXPECT_EQ(c.right_node_id, 1);
  EXPECT_EQ(c.left_node_id, 2);
  EXPECT_DOUBLE_EQ(c.heartbeat_timeout, 0.35);
  EXPECT_DOUBLE_EQ(c.feedback_timeout, 0.1);
}

TEST(MotorDriverConfig, ValidateGivesOneMessagePerBadSettingNamingItsKey) {
  struct Case {
    std::function<void(MotorDriverConfig&)> change;
    const char* name;
    const char* message;  ///< with the prefix "/robot1/can/" the ROS layer passes
  };
  const std::vector<Case> cases = {
      {[](MotorDriverConfig& c) { c.right_node_id = 0; }, "right_node_id",
       "/robot1/can/right_node_id = 0 must be in 1..127"},
      {[](MotorDriverConfig& c) { c.left_node_id = 128; }, "left_node_id",
       "/robot1/can/left_node_id = 128 must be in 1..127"},
      // 257 would wrap to a valid 1 in a uint8_t: the id is checked before any narrowing.
      {[](MotorDriverConfig& c) { c.left_node_id = 257; }, "left_node_id",
       "/robot1/can/left_node_id = 257 must be in 1..127"},
      {[](MotorDriverConfig& c) { c.left_node_id = c.right_node_id; }, "left_node_id",
       "/robot1/can/left_node_id = 1 must be other than /robot1/can/right_node_id"},
      {[](MotorDriverConfig& c) { c.heartbeat_timeout = std::nan(""); }, "heartbeat_timeout",
       "/robot1/can/heartbeat_timeout = nan must be finite"},
      {[](MotorDriverConfig& c) { c.feedback_timeout = 0.0; }, "feedback_timeout",
       "/robot1/can/feedback_timeout = 0 must be > 0"},
      {[](MotorDriverConfig& c) { c.max_frames_per_call = 0; }, "max_frames_per_call",
       "/robot1/can/max_frames_per_call = 0 must be in 1..2147483647"},
      {[](MotorDriverConfig& c) { c.interface = ""; }, "interface",
       "/robot1/can/interface = '' must be a CAN interface name such as can0"},
      {[](MotorDriverConfig& c) { c.interface = "sixteen_chars_xx"; }, "interface",
       "/robot1/can/interface = 'sixteen_chars_xx' must be at most 15 characters (IFNAMSIZ - 1)"},
      {[](MotorDriverConfig& c) { c.send_buffer_bytes = -1; }, "send_buffer_bytes",
       "/robot1/can/send_buffer_bytes = -1 must be in 0..2147483647"},
  };
  for (const Case& k : cases) {
    MotorDriverConfig c;
    k.change(c);
    const std::vector<std::string> prefixed = c.validate("/robot1/can/");
    ASSERT_EQ(prefixed.size(), 1u) << k.name;
    EXPECT_EQ(prefixed[0], k.message);
    const std::vector<std::string> errors = c.validate();
    EXPECT_TRUE(hasMessageWith(errors, k.name)) << k.name;
    MotorDriver driver(c);
    EXPECT_FALSE(driver.open()) << k.name;
    EXPECT_TRUE(hasMessageWith(driver.configErrors(), k.name)) << k.name;
    EXPECT_EQ(driver.fd(), -1);
  }
}

TEST(MotorDriver, UnopenedDriverSendsNothing) {
  MotorDriver driver(vcanConfig());
  const CommandSendResult r = driver.sendVoltages(1.0, 1.0, true, realtimeNs());
  EXPECT_TRUE(r.encoded());
  EXPECT_EQ(r.right, SendResult::not_ready);
  EXPECT_EQ(r.left, SendResult::not_ready);
  EXPECT_EQ(driver.processIncoming(realtimeNs()), 0);
  EXPECT_FALSE(driver.online(realtimeNs()));
}

TEST_F(MotorDriverOnVcan, FirstSampleIsABaselineThenTicksIntegrate) {
  openWithHeartbeat(vcanConfig());
  const int64_t before = realtimeNs();
  ASSERT_TRUE(peer_.feedback(1, 1000, 7, 1.25, protocol::kStatusEnabled));
  ASSERT_TRUE(pumpRightSamples(*driver_, 1));
  WheelChannelState r = driver_->right();
  EXPECT_TRUE(r.has_sample);
  EXPECT_TRUE(r.baseline);
  EXPECT_FALSE(r.has_previous);
  EXPECT_EQ(r.ticks, 1000);
  EXPECT_EQ(r.position_ticks, 1000);
  EXPECT_NEAR(r.current, 1.25, kCurrentTol);
  EXPECT_EQ(r.status, protocol::kStatusEnabled);
  EXPECT_EQ(r.counter, 7);
  EXPECT_GE(r.stamp_real_ns, before - kMs);
  EXPECT_LE(r.stamp_real_ns, realtimeNs() + kMs);
  const int64_t first_stamp = r.stamp_real_ns;

  ASSERT_TRUE(peer_.feedback(1, 1100, 8));
  ASSERT_TRUE(pumpRightSamples(*driver_, 2));
  r = driver_->right();
  EXPECT_FALSE(r.baseline);
  ASSERT_TRUE(r.has_previous);
  EXPECT_EQ(r.position_ticks, 1100);
  EXPECT_EQ(r.previous_position_ticks, 1000);
  EXPECT_EQ(r.previous_stamp_real_ns, first_stamp);
  EXPECT_GE(r.stamp_real_ns, first_stamp);
  EXPECT_EQ(r.lost_feedback_frames, 0u);
  EXPECT_EQ(r.baselines, 1u);
  EXPECT_FALSE(driver_->left().has_sample) << "node 1 frames do not touch the left wheel";
}

TEST_F(MotorDriverOnVcan, FeedbackWithoutHeartbeatStaysBaseline) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  ASSERT_TRUE(peer_.feedback(2, 10, 0));
  ASSERT_TRUE(peer_.feedback(2, 20, 1));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.left().sequence >= 2; }));
  EXPECT_TRUE(driver.left().baseline) << "no heartbeat yet: the controller is not online";
  EXPECT_EQ(driver.left().position_ticks, 10) << "a baseline does not move the position";
  // The first sample after the heartbeat is the first one online: still a baseline.
  ASSERT_TRUE(peer_.heartbeat(2));
  ASSERT_TRUE(peer_.feedback(2, 30, 2));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.left().sequence >= 3; }));
  EXPECT_TRUE(driver.left().baseline);
  ASSERT_TRUE(peer_.feedback(2, 40, 3));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.left().sequence >= 4; }));
  EXPECT_FALSE(driver.left().baseline);
  EXPECT_EQ(driver.left().position_ticks, 20);
  EXPECT_EQ(driver.left().baselines, 3u);
}

TEST_F(MotorDriverOnVcan, UnwrapsTheCountAcrossTheInt32Wrap) {
  openWithHeartbeat(vcanConfig());
  constexpr int32_t kMax = std::numeric_limits<int32_t>::max();
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  // Forward: (kMin + 4) − (kMax − 5) = 4 + 5 + 1 = 10 ticks modulo 2^32.
  ASSERT_TRUE(peer_.feedback(1, kMax - 5, 0));
  ASSERT_TRUE(peer_.feedback(1, kMin + 4, 1));
  ASSERT_TRUE(pumpRightSamples(*driver_, 2));
  EXPECT_EQ(driver_->right().position_ticks, static_cast<int64_t>(kMax) + 5);
  // Backwards over the wrap again: (kMax − 2) − (kMin + 4) = −7 ticks.
  ASSERT_TRUE(peer_.feedback(1, kMax - 2, 2));
  ASSERT_TRUE(pumpRightSamples(*driver_, 3));
  EXPECT_EQ(driver_->right().position_ticks, static_cast<int64_t>(kMax) - 2);
  EXPECT_EQ(driver_->right().ticks, kMax - 2);
}

TEST_F(MotorDriverOnVcan, CounterGapsCountLostFeedbackAndDuplicatesAreDropped) {
  openWithHeartbeat(vcanConfig());
  // Counters 250, 251, 254, 255, 2: gaps 0, 2 (252, 253), 0, 2 (0, 1) → 4 lost.
  const uint8_t counters[] = {250, 251, 254, 255, 2};
  int32_t ticks = 0;
  for (uint8_t c : counters) ASSERT_TRUE(peer_.feedback(1, ticks += 10, c));
  ASSERT_TRUE(pumpRightSamples(*driver_, 5));
  EXPECT_EQ(driver_->right().lost_feedback_frames, 4u);
  EXPECT_EQ(driver_->right().position_ticks, 50);
  ASSERT_TRUE(peer_.feedback(1, ticks, 2));  // the same frame again
  ASSERT_TRUE(pumpUntil(*driver_, [&] { return driver_->right().feedback_frames >= 6; }));
  EXPECT_EQ(driver_->right().duplicate_feedback_frames, 1u);
  EXPECT_EQ(driver_->right().sequence, 5u);
  EXPECT_EQ(driver_->right().lost_feedback_frames, 4u);
}

TEST_F(MotorDriverOnVcan, PauseLongerThanFeedbackTimeoutKeepsTheCountContinuous) {
  // The tick counter is absolute: a late sample (stalled bus or sender) with the heartbeats
  // still fresh continues it, so the motion across the gap is integrated, not lost.
  MotorDriverConfig config = vcanConfig();
  config.feedback_timeout = 0.03;
  config.heartbeat_timeout = 1.0;
  openWithHeartbeat(config);
  ASSERT_TRUE(peer_.feedback(1, 100, 0));
  ASSERT_TRUE(peer_.feedback(1, 110, 1));
  ASSERT_TRUE(pumpRightSamples(*driver_, 2));
  ASSERT_FALSE(driver_->right().baseline);
  // The gap between two kernel stamps is what is under test, so a sleep it is.
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  ASSERT_TRUE(peer_.feedback(1, 5000, 2));
  ASSERT_TRUE(pumpRightSamples(*driver_, 3));
  EXPECT_FALSE(driver_->right().baseline);
  EXPECT_TRUE(driver_->right().has_previous);
  EXPECT_EQ(driver_->right().position_ticks, 5000) << "motion across the gap is integrated";
  EXPECT_EQ(driver_->right().previous_position_ticks, 110);
}

TEST_F(MotorDriverOnVcan, BootHeartbeatMakesTheNextSampleABaseline) {
  openWithHeartbeat(vcanConfig());
  ASSERT_TRUE(peer_.feedback(1, 500, 0));
  ASSERT_TRUE(peer_.feedback(1, 510, 1));
  ASSERT_TRUE(pumpRightSamples(*driver_, 2));
  ASSERT_TRUE(peer_.heartbeat(1, HeartbeatState::boot));
  ASSERT_TRUE(peer_.feedback(1, 0, 0));  // the rebooted controller counts from 0
  ASSERT_TRUE(pumpRightSamples(*driver_, 3));
  EXPECT_TRUE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().heartbeat.state, HeartbeatState::boot);
  EXPECT_EQ(driver_->right().position_ticks, 510);
}

TEST_F(MotorDriverOnVcan, OnlineNeedsAFreshHeartbeatAndFreshFeedback) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  ASSERT_TRUE(peer_.heartbeat(1));
  ASSERT_TRUE(peer_.feedback(1, 0, 0));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.right().sequence >= 1; }));
  const WheelChannelState r = driver.right();
  ASSERT_TRUE(r.has_heartbeat);
  EXPECT_NEAR(r.heartbeat.supply_voltage, 12.5, 1e-9);
  const int64_t t = std::max(r.stamp_real_ns, r.heartbeat_stamp_real_ns);
  EXPECT_TRUE(r.online(t));
  // Ages: heartbeat_timeout 0.35 s, feedback_timeout 0.1 s (the defaults).
  EXPECT_FALSE(r.online(r.stamp_real_ns + 100 * kMs + kMs)) << "feedback older than 0.1 s";
  EXPECT_TRUE(r.heartbeatFresh(r.heartbeat_stamp_real_ns + 350 * kMs));
  EXPECT_FALSE(r.heartbeatFresh(r.heartbeat_stamp_real_ns + 350 * kMs + kMs));
  EXPECT_FALSE(driver.online(t)) << "the left controller has said nothing";
  ASSERT_TRUE(peer_.heartbeat(2));
  ASSERT_TRUE(peer_.feedback(2, 0, 0));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.left().sequence >= 1; }));
  EXPECT_TRUE(
      driver.online(std::max(driver.left().stamp_real_ns, driver.left().heartbeat_stamp_real_ns)));
}

TEST_F(MotorDriverOnVcan, HeartbeatSilenceBeyondTheTimeoutTakesTheControllerOffline) {
  MotorDriverConfig config = vcanConfig();
  config.heartbeat_timeout = 0.05;
  openWithHeartbeat(config);
  uint8_t counter = 0;
  ASSERT_TRUE(peer_.feedback(1, 0, counter++));
  ASSERT_TRUE(pumpRightSamples(*driver_, 1));
  EXPECT_TRUE(driver_->right().online(realtimeNs()));
  // Feedback keeps coming every 10 ms, heartbeats do not: offline 50 ms after the last one.
  // Until a sample stamped more than 60 ms after it has been processed:
  const int64_t silence_start = driver_->right().heartbeat_stamp_real_ns;
  const int64_t deadline = realtimeNs() + kDeliveryTimeoutMs * kMs;
  while (driver_->right().stamp_real_ns - silence_start <= 60 * kMs) {
    ASSERT_LT(realtimeNs(), deadline);
    ASSERT_TRUE(peer_.feedback(1, counter * 10, counter));
    ++counter;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    driver_->processIncoming(realtimeNs());
  }
  const int64_t now = realtimeNs();
  EXPECT_TRUE(driver_->right().feedbackFresh(now));
  EXPECT_FALSE(driver_->right().heartbeatFresh(now));
  EXPECT_FALSE(driver_->right().online(now));
  EXPECT_EQ(driver_->right().offline_events, 1u);
  EXPECT_TRUE(driver_->right().baseline) << "samples without a fresh heartbeat are baselines";
  // The heartbeat returns: the first sample back online is a baseline, the next integrates.
  ASSERT_TRUE(peer_.heartbeat(1));
  ASSERT_TRUE(pumpUntil(*driver_, [&] { return driver_->right().heartbeatFresh(realtimeNs()); }));
  const uint64_t seq = driver_->right().sequence;
  ASSERT_TRUE(peer_.feedback(1, 10000, counter++));
  ASSERT_TRUE(pumpRightSamples(*driver_, seq + 1));
  EXPECT_TRUE(driver_->right().baseline);
  ASSERT_TRUE(peer_.feedback(1, 10007, counter++));
  ASSERT_TRUE(pumpRightSamples(*driver_, seq + 2));
  EXPECT_FALSE(driver_->right().baseline);
  EXPECT_EQ(driver_->right().position_ticks - driver_->right().previous_position_ticks, 7);
  EXPECT_TRUE(driver_->right().online(realtimeNs()));
}

TEST_F(MotorDriverOnVcan, GoingOfflineBetweenCallsMakesTheNextSampleABaseline) {
  openWithHeartbeat(vcanConfig());
  ASSERT_TRUE(peer_.feedback(1, 0, 0));
  ASSERT_TRUE(pumpRightSamples(*driver_, 1));
  driver_->processIncoming(realtimeNs());  // online now
  // A call whose now is 1 s later sees the controller offline.
  driver_->processIncoming(driver_->right().stamp_real_ns + 1000 * kMs);
  EXPECT_EQ(driver_->right().offline_events, 1u);
  ASSERT_TRUE(peer_.heartbeat(1));
  ASSERT_TRUE(peer_.feedback(1, 5, 1));
  ASSERT_TRUE(pumpRightSamples(*driver_, 2));
  EXPECT_TRUE(driver_->right().baseline);
}

TEST_F(MotorDriverOnVcan, MalformedForeignAndOtherNodesFramesAreCountedOrFiltered) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  ASSERT_TRUE(peer_.writeRaw(0x181, {1, 2, 3, 4}));  // feedback of node 1 with DLC 4
  ASSERT_TRUE(peer_.writeRaw(0x702, {9, 0, 0, 0}));  // heartbeat of node 2, state 9
  ASSERT_TRUE(peer_.writeRaw(0x201, {0, 0, 1, 0}));  // someone else commanding node 1
  ASSERT_TRUE(peer_.feedback(3, 100, 0));            // node 3: filtered by the kernel
  ASSERT_TRUE(peer_.writeRaw(0x123, {1}));           // no protocol id: filtered
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.status().foreign_command_frames >= 1; }));
  EXPECT_TRUE(peer_.feedback(1, 1, 0));  // a marker that everything before is read
  ASSERT_TRUE(pumpRightSamples(driver, 1));
  const MotorDriverStatus s = driver.status();
  EXPECT_EQ(s.malformed_frames, 2u);
  EXPECT_EQ(driver.right().malformed_frames, 1u);
  EXPECT_EQ(driver.left().malformed_frames, 1u);
  EXPECT_FALSE(driver.left().has_heartbeat);
  EXPECT_EQ(s.foreign_command_frames, 1u);
  EXPECT_EQ(s.unknown_frames, 0u);
  EXPECT_EQ(s.can.rx_frames, 4u) << "node 3 and 0x123 never left the kernel";
}

TEST_F(MotorDriverOnVcan, SendVoltagesPutsEncodedFramesWithConsecutiveCounters) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  const double voltages[3][2] = {{1.5, -2.25}, {12.0, 11.999}, {-32.767, 32.767}};
  for (const auto& v : voltages) {
    const CommandSendResult r = driver.sendVoltages(v[0], v[1], true, realtimeNs());
    EXPECT_TRUE(r.ok()) << toString(r.right) << " " << toString(r.left);
  }
  ASSERT_TRUE(driver.sendVoltages(0.0, 0.0, false, realtimeNs()).ok());
  const std::vector<CanFrame> frames = peer_.drain();
  ASSERT_EQ(frames.size(), 8u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const bool right = k % 2 == 0;  // right (node 1, id 0x201) is sent first
    const std::size_t call = k / 2;
    EXPECT_EQ(frames[k].id, right ? 0x201u : 0x202u);
    protocol::VoltageCommand c;
    ASSERT_EQ(protocol::decodeCommand(frames[k], right ? 1 : 2, c), protocol::CodecStatus::ok);
    EXPECT_EQ(c.counter, static_cast<int>(call)) << "counter of call " << call;
    EXPECT_EQ(c.enable, call < 3);
    EXPECT_FALSE(c.brake);
    const double expected = call < 3 ? voltages[call][right ? 0 : 1] : 0.0;
    EXPECT_NEAR(c.voltage, expected, kVoltageTol);
  }
  EXPECT_EQ(driver.status().commands_sent, 8u);
}

TEST_F(MotorDriverOnVcan, CommandThatDoesNotEncodeSendsNeitherFrame) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  CommandSendResult r = driver.sendVoltages(std::nan(""), 1.0, true, realtimeNs());
  EXPECT_EQ(r.right_codec, protocol::CodecStatus::not_finite);
  EXPECT_EQ(r.left_codec, protocol::CodecStatus::ok);
  EXPECT_EQ(r.right, SendResult::failed);
  EXPECT_EQ(r.left, SendResult::failed);
  r = driver.sendVoltages(1.0, 40.0, true, realtimeNs());
  EXPECT_EQ(r.left_codec, protocol::CodecStatus::out_of_range);
  EXPECT_TRUE(peer_.drain().empty());
  EXPECT_EQ(driver.status().command_encode_errors, 2u);
  ASSERT_TRUE(driver.sendVoltages(1.0, 1.0, true, realtimeNs()).ok());
  const std::vector<CanFrame> frames = peer_.drain();
  ASSERT_EQ(frames.size(), 2u);
  protocol::VoltageCommand c;
  ASSERT_EQ(protocol::decodeCommand(frames[0], 1, c), protocol::CodecStatus::ok);
  EXPECT_EQ(c.counter, 0) << "refused commands do not advance the counter";
}

TEST_F(MotorDriverOnVcan, ProcessIncomingReadsAtMostTheCapPerCall) {
  MotorDriverConfig config = vcanConfig();
  config.max_frames_per_call = 3;
  MotorDriver driver(config);
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  for (uint8_t c = 0; c < 7; ++c) ASSERT_TRUE(peer_.feedback(1, c, c));
  pollfd p{driver.fd(), POLLIN, 0};
  ASSERT_EQ(poll(&p, 1, kDeliveryTimeoutMs), 1);
  // 7 frames, cap 3: 3 + 3 + 1, then nothing.
  EXPECT_EQ(driver.processIncoming(realtimeNs()), 3);
  EXPECT_EQ(driver.processIncoming(realtimeNs()), 3);
  EXPECT_EQ(driver.processIncoming(realtimeNs()), 1);
  EXPECT_EQ(driver.processIncoming(realtimeNs()), 0);
  EXPECT_EQ(driver.right().feedback_frames, 7u);
  EXPECT_EQ(driver.status().read_cap_hits, 2u);
}

TEST_F(MotorDriverOnVcan, ConfiguredNodeIdsSelectTheFramesAndCommandIds) {
  MotorDriverConfig config = vcanConfig();
  config.right_node_id = 5;
  config.left_node_id = 9;
  MotorDriver driver(config);
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  ASSERT_TRUE(peer_.feedback(5, 55, 0));
  ASSERT_TRUE(peer_.feedback(9, 99, 0));
  ASSERT_TRUE(peer_.feedback(1, 11, 0));  // the default right node: not ours now
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.left().has_sample; }));
  EXPECT_EQ(driver.right().node_id, 5);
  EXPECT_EQ(driver.right().ticks, 55);
  EXPECT_EQ(driver.left().ticks, 99);
  ASSERT_TRUE(driver.sendVoltages(1.0, 2.0, true, realtimeNs()).ok());
  const std::vector<CanFrame> frames = peer_.drain();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].id, 0x205u);
  EXPECT_EQ(frames[1].id, 0x209u);
}

TEST_F(MotorDriverOnVcan, RecoverDropsFeedbackQueuedBeforeIt) {
  openWithHeartbeat(vcanConfig());
  ASSERT_TRUE(peer_.feedback(1, 777, 0));
  pollfd p{driver_->fd(), POLLIN, 0};
  ASSERT_EQ(poll(&p, 1, kDeliveryTimeoutMs), 1);
  ASSERT_TRUE(driver_->recover());
  EXPECT_EQ(driver_->processIncoming(realtimeNs()), 0);
  EXPECT_FALSE(driver_->right().has_sample);
}

// A stalled bus (frames held by the device: a plug qdisc) keeps no backlog of commands:
// the driver's small send buffer fills after a few frames, later commands are dropped as
// queue_full, and the counters of the frames that did go out stay consecutive.
TEST_F(MotorDriverOnVcan, StalledBusHoldsNoBacklogOfCommands) {
  const std::string sudo = geteuid() == 0 ? "" : "sudo -n ";
  // The kernel loads sch_plug itself when tc names the qdisc (the vcan guest preloads it).
  ASSERT_EQ(std::system((sudo + "tc qdisc add dev vcan0 root plug limit 1048576 && " + sudo +
                         "tc qdisc change dev vcan0 root plug block")
                            .c_str()),
            0)
      << "missing kernel feature: cannot install a `plug` qdisc on vcan0 (needs the kernel "
         "module sch_plug, tc from iproute2, and root or sudo -n)";
  struct RemoveQdisc {
    std::string sudo;
    ~RemoveQdisc() { std::system((sudo + "tc qdisc del dev vcan0 root").c_str()); }
  } remove{sudo};
  MotorDriver driver(vcanConfig());  // send_buffer_bytes = kSmallestSendBuffer
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  int ok_calls = 0, queue_full_frames = 0;
  for (int i = 0; i < 10; ++i) {
    const CommandSendResult r = driver.sendVoltages(1.0, 1.0, true, realtimeNs());
    ok_calls += r.ok() ? 1 : 0;
    queue_full_frames += (r.right == SendResult::queue_full) + (r.left == SendResult::queue_full);
    EXPECT_NE(r.right, SendResult::failed);
    EXPECT_NE(r.left, SendResult::failed);
  }
  EXPECT_GE(ok_calls, 1);
  EXPECT_LE(ok_calls, 5) << "more than a few commands in flight means a backlog";
  EXPECT_GE(queue_full_frames, 10);
  EXPECT_EQ(driver.status().can.state, CanState::ready);
  const std::vector<CanFrame> frames = peer_.drain();  // the local copies of the frames sent
  uint8_t expected[2] = {0, 0};
  for (const CanFrame& f : frames) {
    const int k = f.id == 0x201 ? 0 : 1;
    protocol::VoltageCommand c;
    ASSERT_EQ(protocol::decodeCommand(f, k == 0 ? 1 : 2, c), protocol::CodecStatus::ok);
    EXPECT_EQ(c.counter, expected[k]++);
  }
  EXPECT_EQ(frames.size(), driver.status().commands_sent);
}

TEST_F(MotorDriverOnVcan, BusOffRefusesCommandsUntilRecover) {
  MotorDriver driver(vcanConfig());
  ASSERT_TRUE(driver.open()) << driver.status().can.message;
  ASSERT_TRUE(peer_.writeRaw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(pumpUntil(driver, [&] { return driver.status().can.state == CanState::bus_off; }));
  EXPECT_EQ(driver.sendVoltages(1.0, 1.0, true, realtimeNs()).right, SendResult::not_ready);
  EXPECT_TRUE(peer_.drain().empty());
  ASSERT_TRUE(driver.recover());
  EXPECT_TRUE(driver.sendVoltages(1.0, 1.0, true, realtimeNs()).ok());
  EXPECT_EQ(peer_.drain().size(), 2u);
}
