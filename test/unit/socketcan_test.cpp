// SocketCan on a real vcan0 (scripts/with-vcan provides one): opening and its errors, kernel
// filters, receive stamps, error frames → states, recovery, the interface going down and
// coming back, non-blocking I/O. The peer is a plain raw socket on the same interface.
#include "diff_drive_can/can/socketcan.h"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "../support/vcan_peer.h"

using namespace diff_drive_can;

namespace {

constexpr const char* kIface = "vcan0";
using test::kDeliveryTimeoutMs;
using test::kNoVcan;
using test::kQuietMs;
constexpr int64_t kStampSlackNs = 1000000;  ///< kernel stamp vs clock_gettime granularity [ns]

/// The other end of the bus: a plain raw socket that also writes error-flagged frames.
using RawPeer = test::VcanPeer;

/// Waits up to timeout_ms for the socket to be readable, then receives once.
ReceiveResult receiveWithin(SocketCan& can, CanFrame& frame, int64_t& stamp_real_ns,
                            int timeout_ms = kDeliveryTimeoutMs) {
  pollfd p{can.fd(), POLLIN, 0};
  poll(&p, 1, timeout_ms);
  return can.receive(frame, stamp_real_ns);
}

SocketCanConfig vcanConfig(std::vector<uint32_t> rx_ids = {}) {
  SocketCanConfig config;
  config.interface = kIface;
  config.rx_ids = std::move(rx_ids);
  return config;
}

CanFrame dataFrame(uint32_t id, std::vector<uint8_t> data) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<uint8_t>(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
  return f;
}

/// Runs a shell command as root (through `sudo -n` when not root), its output discarded.
bool runAsRoot(const std::string& command) {
  const std::string full = (geteuid() == 0 ? "" : "sudo -n ") + command + " >/dev/null 2>&1";
  return std::system(full.c_str()) == 0;
}

bool setLink(const char* state) {
  return runAsRoot(std::string("ip link set ") + kIface + " " + state);
}

/// A `plug` qdisc on vcan0: holds every frame handed to the device until released, the
/// model of a stalled controller; more than limit_bytes queued → ENOBUFS. Removed at the end.
class PlugQdisc {
 public:
  // The kernel loads sch_plug itself when tc names the qdisc (the vcan guest preloads it).
  explicit PlugQdisc(int limit_bytes) {
    ok_ = runAsRoot("tc qdisc add dev " + std::string(kIface) + " root plug limit " +
                    std::to_string(limit_bytes)) &&
          runAsRoot("tc qdisc change dev " + std::string(kIface) + " root plug block");
  }
  ~PlugQdisc() { runAsRoot("tc qdisc del dev " + std::string(kIface) + " root"); }
  bool ok() const { return ok_; }
  bool release() {
    return runAsRoot("tc qdisc change dev " + std::string(kIface) +
                     " root plug release_indefinite");
  }
  /// `tc -s qdisc` counters: frames passed on to the device, frames held; −1 when unknown.
  static void counters(int& sent_packets, int& backlog_packets) {
    sent_packets = backlog_packets = -1;
    FILE* p = popen("tc -s qdisc show dev vcan0", "r");
    if (p == nullptr) return;
    char line[256];
    while (std::fgets(line, sizeof line, p) != nullptr) {
      const char* sent = std::strstr(line, "Sent ");
      const char* backlog = std::strstr(line, "backlog ");
      if (sent != nullptr) std::sscanf(sent, "Sent %*d bytes %d pkt", &sent_packets);
      if (backlog != nullptr) std::sscanf(backlog, "backlog %*s %dp", &backlog_packets);
    }
    pclose(p);
  }

 private:
  bool ok_ = false;
};
constexpr const char* kNoPlug =
    "missing kernel feature: cannot install a `plug` qdisc on vcan0 (needs the kernel module "
    "sch_plug, tc from iproute2, and root or sudo -n)";

/// Brings vcan0 back up however the test ends.
struct LinkUpGuard {
  ~LinkUpGuard() { setLink("up"); }
};

class SocketCanOnVcan : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_NE(if_nametoindex(kIface), 0u) << kNoVcan; }
};

}  // namespace

TEST(SocketCanConfig, ValidateNamesTheParameter) {
  EXPECT_TRUE(SocketCanConfig().validate().empty());
  SocketCanConfig c;
  c.interface = "";
  ASSERT_EQ(c.validate("/can/").size(), 1u);
  EXPECT_EQ(c.validate("/can/")[0],
            "/can/interface = '' must be a CAN interface name such as can0");
  c.interface = "a_name_of_16_chr";
  ASSERT_EQ(c.validate().size(), 1u);
  EXPECT_EQ(c.validate()[0],
            "interface = 'a_name_of_16_chr' must be at most 15 characters (IFNAMSIZ - 1)");
  c = SocketCanConfig();
  c.rx_ids = {0x181, 0x800};
  ASSERT_EQ(c.validate().size(), 1u);
  EXPECT_EQ(c.validate()[0], "rx_ids = 0x800 must be standard 11-bit identifiers");
  c = SocketCanConfig();
  c.error_mask = 0x20000000;
  ASSERT_EQ(c.validate().size(), 1u);
  EXPECT_EQ(c.validate()[0], "error_mask = 0x20000000 must be within CAN_ERR_MASK 0x1FFFFFFF");
  c = SocketCanConfig();
  c.send_buffer_bytes = -1;
  ASSERT_EQ(c.validate().size(), 1u);
  EXPECT_EQ(c.validate()[0], "send_buffer_bytes = -1 must be in 0..2147483647");
}

TEST(LoopClock, BothClocksFromOneReadAgreeWithTheSystemClocks) {
  LoopClock clock;
  int64_t previous_mono = 0;
  for (int i = 0; i < 1000; ++i) {
    const int64_t real_before = realtimeNs(), mono_before = monotonicNs();
    const LoopClock::Now n = clock.now();
    const int64_t real_after = realtimeNs(), mono_after = monotonicNs();
    ASSERT_GE(n.mono_ns, mono_before);
    ASSERT_LE(n.mono_ns, mono_after);
    ASSERT_GE(n.mono_ns, previous_mono);
    previous_mono = n.mono_ns;
    // Realtime from the offset: between the two reads around it, up to the offset's own
    // reading uncertainty (the two reads it averages) and NTP's slew over a second.
    constexpr int64_t kSlackNs = 1000000;  // [ns]
    EXPECT_GE(n.real_ns, real_before - kSlackNs);
    EXPECT_LE(n.real_ns, real_after + kSlackNs);
  }
}

TEST(SocketCan, ClosedSocketRefusesEverything) {
  SocketCan can;
  EXPECT_EQ(can.state(), CanState::closed);
  EXPECT_EQ(can.fd(), -1);
  EXPECT_EQ(can.send(dataFrame(0x123, {1})), SendResult::not_ready);
  CanFrame f;
  int64_t stamp = 0;
  EXPECT_EQ(can.receive(f, stamp), ReceiveResult::failed);
  EXPECT_EQ(can.status().tx_not_ready, 1u);
  const CanFrame two[2] = {dataFrame(0x201, {1}), dataFrame(0x202, {2})};
  SendResult results[2];
  EXPECT_EQ(can.sendBatch(two, 2, results), 0u);
  EXPECT_EQ(results[0], SendResult::not_ready);
  EXPECT_EQ(results[1], SendResult::not_ready);
  EXPECT_EQ(can.status().tx_not_ready, 3u);
}

TEST(SocketCan, MissingInterfaceIsInterfaceDownWithEnodevNamingIt) {
  SocketCan can;
  SocketCanConfig config;
  config.interface = "vcan_missing";
  EXPECT_FALSE(can.open(config));
  const SocketCanStatus s = can.status();
  EXPECT_EQ(s.state, CanState::interface_down);
  EXPECT_EQ(s.error_code, ENODEV);
  EXPECT_NE(std::string(s.message).find("vcan_missing"), std::string::npos) << s.message;
  EXPECT_NE(std::string(s.message).find("no such CAN interface"), std::string::npos) << s.message;
  EXPECT_EQ(can.fd(), -1);
  EXPECT_EQ(can.checkLink(), LinkState::missing);
  EXPECT_EQ(can.send(dataFrame(0x123, {1})), SendResult::not_ready);
  EXPECT_FALSE(can.recover());
  EXPECT_EQ(can.status().error_code, ENODEV);
}

TEST(SocketCan, TooLongOrEmptyNameIsRejectedBeforeAnySyscall) {
  SocketCan can;
  SocketCanConfig config;
  config.interface = "this_name_is_far_too_long_for_ifnamsiz";
  EXPECT_FALSE(can.open(config));
  EXPECT_EQ(can.status().state, CanState::closed);
  EXPECT_EQ(can.status().error_code, EINVAL);
  EXPECT_NE(std::string(can.status().message).find("at most 15 characters"), std::string::npos);
  EXPECT_NE(std::string(can.status().message).find("this_name_is_far"), std::string::npos);
  EXPECT_EQ(can.fd(), -1);
  EXPECT_FALSE(can.recover());
  EXPECT_EQ(can.checkLink(), LinkState::missing);

  config.interface = "";
  EXPECT_FALSE(can.open(config));
  EXPECT_EQ(can.status().error_code, EINVAL);
}

TEST_F(SocketCanOnVcan, OpensReadyAndNonBlockingReceiveWouldBlock) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_EQ(can.status().error_code, 0);
  EXPECT_GE(can.fd(), 0);
  EXPECT_EQ(can.checkLink(), LinkState::up);
  CanFrame f;
  int64_t stamp = 0;
  const int64_t t0 = realtimeNs();
  EXPECT_EQ(can.receive(f, stamp), ReceiveResult::would_block);
  EXPECT_LT(realtimeNs() - t0, 100000000) << "receive() must not block";
}

TEST_F(SocketCanOnVcan, KernelFilterDeliversOnlyListedStandardDataFrames) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x181, 0x701}))) << can.status().message;
  RawPeer peer(kIface);
  ASSERT_TRUE(peer.ok());
  ASSERT_TRUE(peer.write(0x123, {1, 2}));
  ASSERT_TRUE(peer.write(0x181, {0xAA, 0xBB, 0xCC}));
  ASSERT_TRUE(peer.write(0x182, {3}));
  ASSERT_TRUE(peer.write(0x181 | CAN_EFF_FLAG, {4}));  // extended id 0x00000181
  ASSERT_TRUE(peer.write(0x181 | CAN_RTR_FLAG, {}));   // remote request
  ASSERT_TRUE(peer.write(0x701, {5, 6, 7, 8}));

  CanFrame f;
  int64_t stamp = 0;
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
  EXPECT_EQ(f.id, 0x181u);
  ASSERT_EQ(f.dlc, 3);
  EXPECT_EQ(f.data[0], 0xAA);
  EXPECT_EQ(f.data[2], 0xCC);
  EXPECT_EQ(f.data[3], 0) << "bytes beyond the dlc are zero";
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
  EXPECT_EQ(f.id, 0x701u);
  EXPECT_EQ(f.dlc, 4);
  EXPECT_EQ(receiveWithin(can, f, stamp, kQuietMs), ReceiveResult::would_block);
  EXPECT_EQ(can.status().rx_frames, 2u);
  EXPECT_EQ(can.status().rx_ignored, 0u) << "the kernel filter, not this layer, drops them";
}

TEST_F(SocketCanOnVcan, EmptyIdListReceivesEveryStandardDataFrameOnly) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig())) << can.status().message;
  RawPeer peer(kIface);
  ASSERT_TRUE(peer.write(0x123 | CAN_EFF_FLAG, {1}));
  ASSERT_TRUE(peer.write(0x7FF, {}));
  ASSERT_TRUE(peer.write(0x001, {9}));
  CanFrame f;
  int64_t stamp = 0;
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
  EXPECT_EQ(f.id, 0x7FFu);
  EXPECT_EQ(f.dlc, 0);
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
  EXPECT_EQ(f.id, 0x001u);
  EXPECT_EQ(receiveWithin(can, f, stamp, kQuietMs), ReceiveResult::would_block);
}

TEST_F(SocketCanOnVcan, KernelReceiveStampIsRealtimeBetweenWriteAndRead) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x181}))) << can.status().message;
  RawPeer peer(kIface);
  for (int i = 0; i < 5; ++i) {
    const int64_t before = realtimeNs();
    ASSERT_TRUE(peer.write(0x181, {static_cast<uint8_t>(i)}));
    CanFrame f;
    int64_t stamp = 0;
    ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
    const int64_t after = realtimeNs();
    EXPECT_GE(stamp, before - kStampSlackNs);
    EXPECT_LE(stamp, after + kStampSlackNs);
  }
  EXPECT_EQ(can.status().rx_unstamped, 0u) << "every frame carries SCM_TIMESTAMPNS";
}

TEST_F(SocketCanOnVcan, SentFrameReachesThePeerUnchanged) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  ASSERT_EQ(can.send(dataFrame(0x201, {0xDC, 0x05, 0x01, 0x00})), SendResult::sent);
  const std::vector<can_frame> got = peer.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].can_id, 0x201u);
  ASSERT_EQ(got[0].len, 4);
  EXPECT_EQ(got[0].data[0], 0xDC);
  EXPECT_EQ(got[0].data[3], 0x00);
  EXPECT_EQ(can.status().tx_frames, 1u);
  CanFrame bad;
  bad.id = 0x800;
  EXPECT_EQ(can.send(bad), SendResult::failed);
  EXPECT_EQ(can.state(), CanState::ready) << "an invalid frame does not touch the socket";
}

TEST_F(SocketCanOnVcan, BatchReachesThePeerInOrderUnchanged) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  const CanFrame frames[2] = {dataFrame(0x201, {0xDC, 0x05, 0x01, 0x00}),
                              dataFrame(0x202, {0x24, 0xFA, 0x01, 0x07})};
  SendResult results[2];
  ASSERT_EQ(can.sendBatch(frames, 2, results), 2u);
  EXPECT_EQ(results[0], SendResult::sent);
  EXPECT_EQ(results[1], SendResult::sent);
  const std::vector<can_frame> got = peer.drain();
  ASSERT_EQ(got.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(got[i].can_id, frames[i].id);
    ASSERT_EQ(got[i].len, 4);
    EXPECT_EQ(std::memcmp(got[i].data, frames[i].data.data(), 4), 0);
  }
  EXPECT_EQ(can.status().tx_frames, 2u);
  // An invalid frame is refused by itself, as send() refuses it; the valid one goes out.
  CanFrame mixed[2] = {frames[0], frames[1]};
  mixed[1].id = 0x800;
  ASSERT_EQ(can.sendBatch(mixed, 2, results), 1u);
  EXPECT_EQ(results[0], SendResult::sent);
  EXPECT_EQ(results[1], SendResult::failed);
  EXPECT_EQ(peer.drain().size(), 1u);
  EXPECT_EQ(can.state(), CanState::ready);
  // More than kMaxSendBatch: nothing written.
  CanFrame many[kMaxSendBatch + 1];
  SendResult many_results[kMaxSendBatch + 1];
  for (CanFrame& f : many) f = frames[0];
  EXPECT_EQ(can.sendBatch(many, kMaxSendBatch + 1, many_results), 0u);
  EXPECT_EQ(many_results[0], SendResult::failed);
  EXPECT_TRUE(peer.drain().empty());
}

TEST_F(SocketCanOnVcan, BatchIntoAFullDeviceQueueIsQueueFullForTheRestAndCounted) {
  PlugQdisc plug(3 * 16);  // three classic frames (skb->len 16 B each)
  ASSERT_TRUE(plug.ok()) << kNoPlug;
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  CanFrame frames[5];
  for (int i = 0; i < 5; ++i) frames[i] = dataFrame(0x201, {static_cast<uint8_t>(i)});
  SendResult results[5];
  EXPECT_EQ(can.sendBatch(frames, 5, results), 3u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(results[i], i < 3 ? SendResult::sent : SendResult::queue_full) << i;
  }
  EXPECT_EQ(can.status().tx_queue_full, 2u);
  EXPECT_EQ(can.status().tx_frames, 3u);
  EXPECT_EQ(can.state(), CanState::ready);
  ASSERT_TRUE(plug.release());
  EXPECT_EQ(can.sendBatch(frames, 1, results), 1u);
}

TEST_F(SocketCanOnVcan, BusOffErrorFrameRefusesSendsUntilRecover) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  ASSERT_TRUE(peer.writeError(CAN_ERR_BUSOFF));
  CanFrame f;
  int64_t stamp = 0;
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(f.id, static_cast<uint32_t>(CAN_ERR_BUSOFF));
  SocketCanStatus s = can.status();
  EXPECT_EQ(s.state, CanState::bus_off);
  EXPECT_EQ(s.bus_off_count, 1u);
  EXPECT_EQ(s.error_frames, 1u);
  EXPECT_NE(std::string(s.message).find("bus-off"), std::string::npos) << s.message;
  EXPECT_EQ(can.send(dataFrame(0x201, {1})), SendResult::not_ready);
  EXPECT_TRUE(peer.drain().empty());

  EXPECT_TRUE(can.recover()) << can.status().message;
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_EQ(can.status().bus_off_count, 1u) << "counters survive recover()";
  EXPECT_EQ(can.send(dataFrame(0x201, {1})), SendResult::sent);
}

TEST_F(SocketCanOnVcan, RestartedErrorFrameEndsBusOff) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  CanFrame f;
  int64_t stamp = 0;
  ASSERT_TRUE(peer.writeError(CAN_ERR_BUSOFF));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  ASSERT_EQ(can.state(), CanState::bus_off);
  ASSERT_TRUE(peer.writeError(CAN_ERR_RESTARTED));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_EQ(can.status().error_classes_seen,
            static_cast<uint32_t>(CAN_ERR_BUSOFF | CAN_ERR_RESTARTED));
}

TEST_F(SocketCanOnVcan, ControllerPassiveWarningAndActiveStates) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  CanFrame f;
  int64_t stamp = 0;
  // data[1] = CAN_ERR_CRTL_RX_PASSIVE; data[6], data[7] = TEC 40, REC 130 (CAN_ERR_CNT).
  ASSERT_TRUE(peer.writeError(CAN_ERR_CRTL | CAN_ERR_CNT,
                              {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 40, 130}));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  SocketCanStatus s = can.status();
  EXPECT_EQ(s.state, CanState::error_passive);
  EXPECT_EQ(s.last_controller_error, CAN_ERR_CRTL_RX_PASSIVE);
  EXPECT_EQ(s.tx_error_counter, 40);
  EXPECT_EQ(s.rx_error_counter, 130);
  EXPECT_TRUE(s.sendable());
  EXPECT_EQ(can.send(dataFrame(0x201, {1})), SendResult::sent) << "error-passive still sends";

  ASSERT_TRUE(peer.writeError(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_WARNING}));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_TRUE(can.status().error_warning);

  ASSERT_TRUE(peer.writeError(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_PASSIVE}));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(can.state(), CanState::error_passive);
  ASSERT_TRUE(peer.writeError(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_ACTIVE}));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_FALSE(can.status().error_warning);
  EXPECT_EQ(can.status().error_frames, 4u);
}

TEST_F(SocketCanOnVcan, ReportedErrorClassesAreCountedWithoutStateChange) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  RawPeer peer(kIface);
  CanFrame f;
  int64_t stamp = 0;
  for (uint32_t error_class : {CAN_ERR_TX_TIMEOUT, CAN_ERR_LOSTARB, CAN_ERR_ACK, CAN_ERR_PROT,
                               CAN_ERR_BUSERROR, CAN_ERR_TRX}) {
    ASSERT_TRUE(peer.writeError(error_class));
    ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::error_frame);
    EXPECT_EQ(can.status().last_error_class, error_class);
    EXPECT_EQ(can.state(), CanState::ready);
  }
  EXPECT_EQ(can.status().error_frames, 6u);
  EXPECT_EQ(can.status().bus_off_count, 0u);
}

TEST_F(SocketCanOnVcan, ErrorMaskSelectsTheErrorFramesReceived) {
  SocketCan none, busoff_only;
  SocketCanConfig config = vcanConfig({0x7F0});
  config.error_mask = 0;
  ASSERT_TRUE(none.open(config));
  config.error_mask = CAN_ERR_BUSOFF;
  ASSERT_TRUE(busoff_only.open(config));
  RawPeer peer(kIface);
  ASSERT_TRUE(peer.writeError(CAN_ERR_ACK));
  ASSERT_TRUE(peer.writeError(CAN_ERR_BUSOFF));
  CanFrame f;
  int64_t stamp = 0;
  ASSERT_EQ(receiveWithin(busoff_only, f, stamp), ReceiveResult::error_frame);
  EXPECT_EQ(f.id, static_cast<uint32_t>(CAN_ERR_BUSOFF));
  EXPECT_EQ(receiveWithin(busoff_only, f, stamp, kQuietMs), ReceiveResult::would_block);
  EXPECT_EQ(receiveWithin(none, f, stamp, kQuietMs), ReceiveResult::would_block);
  EXPECT_EQ(none.state(), CanState::ready);
}

TEST_F(SocketCanOnVcan, RecoverDropsFramesQueuedInTheOldSocket) {
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x181}))) << can.status().message;
  RawPeer peer(kIface);
  for (uint8_t i = 0; i < 3; ++i) ASSERT_TRUE(peer.write(0x181, {i}));
  pollfd p{can.fd(), POLLIN, 0};
  ASSERT_EQ(poll(&p, 1, kDeliveryTimeoutMs), 1) << "the stale frames are queued";
  ASSERT_TRUE(can.recover());
  CanFrame f;
  int64_t stamp = 0;
  EXPECT_EQ(receiveWithin(can, f, stamp, kQuietMs), ReceiveResult::would_block);
  ASSERT_TRUE(peer.write(0x181, {42}));
  ASSERT_EQ(receiveWithin(can, f, stamp), ReceiveResult::frame);
  EXPECT_EQ(f.data[0], 42);
}

TEST_F(SocketCanOnVcan, InterfaceDownRefusesSendsAndRecoveryDeliversNothingStale) {
  LinkUpGuard guard;
  SocketCan can, idle;
  ASSERT_TRUE(can.open(vcanConfig({0x181}))) << can.status().message;
  ASSERT_TRUE(idle.open(vcanConfig({0x181}))) << idle.status().message;
  RawPeer peer(kIface);
  ASSERT_EQ(can.send(dataFrame(0x201, {1})), SendResult::sent);
  ASSERT_EQ(peer.drain().size(), 1u);
  ASSERT_TRUE(peer.write(0x181, {0xEE}));  // queued in `can`, never read before recovery

  ASSERT_TRUE(setLink("down"));
  EXPECT_EQ(can.send(dataFrame(0x201, {2})), SendResult::not_ready);
  SocketCanStatus s = can.status();
  EXPECT_EQ(s.state, CanState::interface_down);
  EXPECT_EQ(s.error_code, ENETDOWN);
  EXPECT_NE(std::string(s.message).find(kIface), std::string::npos) << s.message;
  EXPECT_EQ(can.fd(), -1) << "a failed syscall closes the socket";
  EXPECT_EQ(can.send(dataFrame(0x201, {3})), SendResult::not_ready);
  EXPECT_EQ(can.checkLink(), LinkState::down);
  EXPECT_FALSE(can.recover());
  EXPECT_EQ(can.status().error_code, ENETDOWN) << "open() checks IFF_UP (bind() does not)";

  // The idle socket learns it from recvmsg() (the kernel reports ENETDOWN once).
  CanFrame f;
  int64_t stamp = 0;
  EXPECT_EQ(idle.receive(f, stamp), ReceiveResult::failed);
  EXPECT_EQ(idle.state(), CanState::interface_down);
  // ... and a periodic checkLink() notices it without any traffic.
  SocketCan watcher;
  ASSERT_TRUE(setLink("up"));
  ASSERT_TRUE(watcher.open(vcanConfig({0x181})));
  ASSERT_TRUE(setLink("down"));
  EXPECT_EQ(watcher.checkLink(), LinkState::down);
  EXPECT_EQ(watcher.state(), CanState::interface_down);
  EXPECT_EQ(watcher.fd(), -1);

  ASSERT_TRUE(setLink("up"));
  EXPECT_EQ(can.checkLink(), LinkState::up);
  ASSERT_TRUE(can.recover()) << can.status().message;
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_EQ(receiveWithin(can, f, stamp, kQuietMs), ReceiveResult::would_block)
      << "the frame queued before the outage is gone with the old socket";
  for (const can_frame& g : peer.drain()) {
    ADD_FAILURE() << "stale frame 0x" << std::hex << g.can_id << " delivered after recovery";
  }
  ASSERT_EQ(can.send(dataFrame(0x201, {4})), SendResult::sent);
  const std::vector<can_frame> got = peer.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].data[0], 4);
  EXPECT_EQ(can.status().tx_frames, 2u);
  EXPECT_EQ(can.status().tx_not_ready, 2u);
}

// A device that holds frames (a plug qdisc) fills the socket's small send buffer: EAGAIN.
TEST_F(SocketCanOnVcan, FullSendBufferIsQueueFullTransientAndCounted) {
  PlugQdisc plug(1 << 20);
  ASSERT_TRUE(plug.ok()) << kNoPlug;
  SocketCan can;
  SocketCanConfig config = vcanConfig({0x7F0});
  config.send_buffer_bytes = kSmallestSendBuffer;
  ASSERT_TRUE(can.open(config)) << can.status().message;
  constexpr int kFrames = 20;
  int sent = 0, queue_full = 0;
  for (int i = 0; i < kFrames; ++i) {
    const SendResult r = can.send(dataFrame(0x201, {static_cast<uint8_t>(i)}));
    ASSERT_TRUE(r == SendResult::sent || r == SendResult::queue_full) << toString(r);
    (r == SendResult::sent ? sent : queue_full)++;
  }
  std::cout << "[ observation ] SO_SNDBUF minimum, device stalled: " << sent
            << " frames in flight, then EAGAIN" << std::endl;
  EXPECT_GE(sent, 1);
  EXPECT_GE(queue_full, 1);
  EXPECT_EQ(can.state(), CanState::ready) << "queue full is transient, never a state change";
  EXPECT_EQ(can.status().tx_queue_full, static_cast<uint64_t>(queue_full));
  ASSERT_TRUE(plug.release());
  EXPECT_EQ(can.send(dataFrame(0x201, {0xFF})), SendResult::sent);
}

// A device queue that overflows drops the frame: ENOBUFS (ros_canopen#102), equally transient.
TEST_F(SocketCanOnVcan, DeviceQueueOverflowIsQueueFullTransientAndCounted) {
  PlugQdisc plug(3 * 16);  // three classic frames (skb->len 16 B each)
  ASSERT_TRUE(plug.ok()) << kNoPlug;
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  int sent = 0, queue_full = 0;
  for (int i = 0; i < 10; ++i) {
    const SendResult r = can.send(dataFrame(0x201, {static_cast<uint8_t>(i)}));
    ASSERT_TRUE(r == SendResult::sent || r == SendResult::queue_full) << toString(r);
    (r == SendResult::sent ? sent : queue_full)++;
  }
  EXPECT_EQ(sent, 3);
  EXPECT_EQ(queue_full, 7);
  EXPECT_EQ(can.state(), CanState::ready);
  ASSERT_TRUE(plug.release());
  EXPECT_EQ(can.send(dataFrame(0x201, {0xFF})), SendResult::sent);
}

// Frames the device holds survive recover() (the socket is not their owner) but not the
// link going down: the kernel resets the queue, and they never reach the bus.
TEST_F(SocketCanOnVcan, LinkDownDropsFramesTheDeviceHeldRecoverAloneDoesNot) {
  LinkUpGuard guard;
  PlugQdisc plug(1 << 20);
  ASSERT_TRUE(plug.ok()) << kNoPlug;
  SocketCan can;
  ASSERT_TRUE(can.open(vcanConfig({0x7F0}))) << can.status().message;
  for (uint8_t i = 0; i < 3; ++i) ASSERT_EQ(can.send(dataFrame(0x201, {i})), SendResult::sent);
  int sent = 0, backlog = 0;
  PlugQdisc::counters(sent, backlog);
  EXPECT_EQ(sent, 0);
  EXPECT_EQ(backlog, 3) << "the stalled device holds the three frames";
  ASSERT_TRUE(can.recover());
  PlugQdisc::counters(sent, backlog);
  EXPECT_EQ(backlog, 3) << "closing the socket does not take them back";

  ASSERT_TRUE(setLink("down"));
  ASSERT_TRUE(setLink("up"));
  PlugQdisc::counters(sent, backlog);
  EXPECT_EQ(backlog, 0) << "the link going down dropped them";
  ASSERT_TRUE(can.recover()) << can.status().message;
  ASSERT_TRUE(plug.release());
  PlugQdisc::counters(sent, backlog);
  EXPECT_EQ(sent, 0) << "no stale frame reached the device after the outage";
  ASSERT_EQ(can.send(dataFrame(0x201, {9})), SendResult::sent);
  PlugQdisc::counters(sent, backlog);
  EXPECT_EQ(sent, 1);
}

// Observation: vcan transmits synchronously (no qdisc, the loopback is done in the send
// call), so ENOBUFS / EAGAIN are not expected even with the smallest SO_SNDBUF and nobody
// reading. Whatever happens, send() never blocks and never leaves the ready state.
TEST_F(SocketCanOnVcan, BlastWithTinySendBufferNeverBlocksNorFails) {
  SocketCan can;
  SocketCanConfig config = vcanConfig({0x7F0});
  config.send_buffer_bytes = 1;  // the kernel raises it to its minimum (≈ 4.6 kB)
  ASSERT_TRUE(can.open(config)) << can.status().message;
  SocketCan unread_receiver;
  ASSERT_TRUE(unread_receiver.open(vcanConfig({0x123})));
  constexpr int kFrames = 10000;
  const CanFrame frame = dataFrame(0x123, {1, 2, 3, 4, 5, 6, 7, 8});
  int sent = 0, queue_full = 0, other = 0;
  const int64_t t0 = realtimeNs();
  for (int i = 0; i < kFrames; ++i) {
    switch (can.send(frame)) {
      case SendResult::sent:
        ++sent;
        break;
      case SendResult::queue_full:
        ++queue_full;
        break;
      default:
        ++other;
        break;
    }
  }
  const double elapsed_s = static_cast<double>(realtimeNs() - t0) * 1e-9;
  std::cout << "[ observation ] " << kFrames
            << " frames, SO_SNDBUF minimum, unread receiver: " << sent << " sent, " << queue_full
            << " queue_full (ENOBUFS/EAGAIN) in " << elapsed_s << " s" << std::endl;
  RecordProperty("sent", sent);
  RecordProperty("queue_full", queue_full);
  EXPECT_EQ(other, 0);
  EXPECT_EQ(can.state(), CanState::ready);
  EXPECT_EQ(can.status().tx_frames + can.status().tx_queue_full, static_cast<uint64_t>(kFrames));
}
