// A raw SocketCAN socket bound to one interface (Linux only, no ROS). Kernel-side identifier
// filters, error frames decoded into states, kernel receive stamps, non-blocking I/O for the
// caller's poll/epoll. Errors are states, never exceptions: every state change goes through
// one setter that records the errno and a message naming the interface; every failed
// syscall except the transient "queue full" (EAGAIN / ENOBUFS) closes the socket.
//
//   closed ──open()──► open ──(bound, link up)──► ready ◄──► error_passive
//                                                   │  ▲         │
//                                      CAN_ERR_BUSOFF  │ CAN_ERR_RESTARTED / recover()
//                                                   ▼  │         ▼
//                                                  bus_off ◄─────┘
//   any state ──ENETDOWN / ENODEV / link check──► interface_down ──recover()──► ready
//
// Clock: receive stamps are the kernel's CLOCK_REALTIME stamps (SO_TIMESTAMPNS) in ns since
// the Unix epoch; compare them with realtimeNs(), never with CLOCK_MONOTONIC.
//
// Stale frames: this layer keeps no queue of its own, and frames send() could not hand to
// the kernel (not_ready / queue_full) are never retried. recover() closes the socket and
// opens a new one, which discards every frame still waiting in the old socket's receive
// queue. Frames already handed to the device's queue (qdisc) are NOT dropped by closing
// the socket; the kernel drops them when the link goes down (ifdown resets the qdisc, as
// tested on vcan; carrier loss on bus-off deactivates it the same way). A small
// send_buffer_bytes (kSmallestSendBuffer) bounds how many a stalled device can hold from
// this socket: send() returns queue_full beyond it.
#pragma once

#include <cstdint>
#include <ctime>
#include <string>
#include <vector>

#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {

/// Error classes of an error frame (the CAN_ERR_* bits of <linux/can/error.h>).
namespace can_error {
constexpr uint32_t kTxTimeout = 0x001;        ///< TX timeout (by netdevice driver)
constexpr uint32_t kLostArbitration = 0x002;  ///< lost arbitration, bit number in data[0]
constexpr uint32_t kController = 0x004;       ///< controller problems, details in data[1]
constexpr uint32_t kProtocol = 0x008;         ///< protocol violation, data[2..3]
constexpr uint32_t kTransceiver = 0x010;      ///< transceiver status, data[4]
constexpr uint32_t kNoAck = 0x020;            ///< no acknowledge on transmission
constexpr uint32_t kBusOff = 0x040;           ///< bus-off
constexpr uint32_t kBusError = 0x080;         ///< bus error (may flood)
constexpr uint32_t kRestarted = 0x100;        ///< controller restarted after bus-off
constexpr uint32_t kCounters = 0x200;         ///< TX/RX error counters in data[6] / data[7]
constexpr uint32_t kAll = 0x1FFFFFFF;         ///< every class (CAN_ERR_MASK)

/// data[1] of a kController frame (CAN_ERR_CRTL_*).
constexpr uint8_t kCtrlRxOverflow = 0x01;
constexpr uint8_t kCtrlTxOverflow = 0x02;
constexpr uint8_t kCtrlRxWarning = 0x04;  ///< error counter reached the warning level (96)
constexpr uint8_t kCtrlTxWarning = 0x08;
constexpr uint8_t kCtrlRxPassive = 0x10;  ///< error counter reached error-passive (128)
constexpr uint8_t kCtrlTxPassive = 0x20;
constexpr uint8_t kCtrlActive = 0x40;  ///< back to error-active
}  // namespace can_error

enum class CanState : uint8_t {
  closed,          ///< no socket (initial, after close(), after a failed syscall)
  open,            ///< socket created, being configured and bound (inside open())
  ready,           ///< bound, link up, error-active: send() writes
  error_passive,   ///< controller error-passive: still sends, but the bus is in trouble
  bus_off,         ///< controller bus-off (error frame, or no carrier at open): send() refuses
  interface_down,  ///< interface missing (ENODEV) or down (ENETDOWN): socket closed
};
const char* toString(CanState state);
/// The states in which send() writes to the bus: ready and error_passive.
bool isSendable(CanState state);

enum class ReceiveResult : uint8_t {
  frame,        ///< a data frame and its kernel stamp
  error_frame,  ///< an error frame: state and counters updated; frame.id = its error class
  would_block,  ///< nothing queued
  failed,       ///< no socket, or recvmsg() failed (socket closed, see status())
};
const char* toString(ReceiveResult result);

enum class SendResult : uint8_t {
  sent,        ///< handed to the kernel
  queue_full,  ///< EAGAIN / ENOBUFS: dropped and counted; transient, the state is unchanged
  not_ready,   ///< state is not sendable (or the link just went down): nothing written
  failed,      ///< invalid frame (socket untouched) or write() failed (socket closed)
};
const char* toString(SendResult result);

/// What checkLink() found (SIOCGIFFLAGS).
enum class LinkState : uint8_t {
  missing,     ///< no such interface (or the name is invalid)
  down,        ///< exists, not IFF_UP
  no_carrier,  ///< IFF_UP, not IFF_RUNNING (a CAN controller in bus-off or stopped)
  up,          ///< IFF_UP and IFF_RUNNING
};
const char* toString(LinkState link);

/// Longest interface name the kernel accepts (IFNAMSIZ − 1).
constexpr std::size_t kMaxInterfaceNameLength = 15;
/// Most frames one SocketCan::sendBatch() call writes (the base sends two per period).
constexpr std::size_t kMaxSendBatch = 8;
/// Most identifiers one socket filters for (the kernel allows 512; this bounds the stack copy).
constexpr std::size_t kMaxFilterIds = 64;
/// A send_buffer_bytes that asks for the kernel's smallest SO_SNDBUF (SOCK_MIN_SNDBUF,
/// 4608 B on 64-bit): about 6 classic frames in flight per socket before EAGAIN.
constexpr int kSmallestSendBuffer = 1;

struct SocketCanConfig {
  std::string interface = "can0";  ///< e.g. "can0", "vcan0"; 1..15 characters
  /// Standard 11-bit identifiers the kernel delivers; empty: every standard data frame.
  /// Extended and remote frames are never delivered.
  std::vector<uint32_t> rx_ids;
  uint32_t error_mask = can_error::kAll;  ///< CAN_RAW_ERR_FILTER; 0: no error frames
  /// SO_SNDBUF request [bytes] (the kernel doubles it, at least SOCK_MIN_SNDBUF); 0: kernel
  /// default (~200 kB, hundreds of frames). It bounds the frames a stalled device can hold.
  int send_buffer_bytes = 0;

  /// One message per invalid parameter, named `prefix` + key ("interface = '' must be a CAN
  /// interface name such as can0", parameter_check.h); empty when valid.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// Copyable snapshot of a socket's state and counters (counters survive recover()).
struct SocketCanStatus {
  CanState state = CanState::closed;
  int error_code = 0;          ///< errno of the last failure; 0 when the last change was not one
  char message[192] = "";      ///< the last state change, naming the interface
  uint64_t rx_frames = 0;      ///< data frames received
  uint64_t rx_ignored = 0;     ///< frames read and dropped (extended, remote, short read)
  uint64_t rx_unstamped = 0;   ///< frames without a kernel stamp (stamped with realtimeNs())
  uint64_t tx_frames = 0;      ///< frames handed to the kernel
  uint64_t tx_queue_full = 0;  ///< frames dropped on EAGAIN / ENOBUFS
  uint64_t tx_not_ready = 0;   ///< send() calls refused because the state was not sendable
  uint64_t error_frames = 0;   ///< error frames received
  uint64_t bus_off_count = 0;  ///< bus-off error frames received
  uint32_t error_classes_seen = 0;       ///< OR of the classes of every error frame (can_error::k*)
  uint32_t last_error_class = 0;         ///< classes of the latest error frame
  uint8_t last_controller_error = 0;     ///< data[1] of the latest kController error frame
  bool error_warning = false;            ///< controller at the warning level (still error-active)
  uint8_t tx_error_counter = 0;          ///< TEC from the latest kCounters error frame
  uint8_t rx_error_counter = 0;          ///< REC from the latest kCounters error frame
  int64_t last_error_frame_real_ns = 0;  ///< kernel stamp of the latest error frame [ns, realtime]

  bool sendable() const { return isSendable(state); }
};

/// CLOCK_REALTIME now [ns since the Unix epoch], the clock of the kernel receive stamps.
int64_t realtimeNs();
/// CLOCK_MONOTONIC now [ns]: for ages and periods measured on the receiving side.
int64_t monotonicNs();

/// Both clocks for a loop from one clock read: CLOCK_MONOTONIC, and CLOCK_REALTIME as
/// monotonic + an offset that is read again once per second. The offset follows NTP's slew
/// (at most 500 ppm: ≤ 0.5 ms over the second, typically microseconds) and shows a step of the
/// realtime clock within a second. A loop that reads both clocks at every wake pays a system
/// call for each where the clocks have no vDSO (user-mode-linux: each costs tens of µs).
class LoopClock {
 public:
  struct Now {
    int64_t mono_ns = 0;  ///< [ns] CLOCK_MONOTONIC
    int64_t real_ns = 0;  ///< [ns since the Unix epoch] CLOCK_REALTIME, from the offset
  };
  Now now();

 private:
  static constexpr int64_t kOffsetRefreshNs = 1000000000;  ///< [ns] the offset's age at most
  int64_t offset_ns_ = 0;                                  ///< realtime − monotonic, as last read
  int64_t offset_read_mono_ns_ = 0;
  bool has_offset_ = false;
};
/// timespec → ns since the epoch.
int64_t toNs(const timespec& t);

class SocketCan {
 public:
  SocketCan() = default;
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Opens a raw socket on config.interface (closing any previous one): filters, error
  /// mask, SO_TIMESTAMPNS, O_NONBLOCK, bind, then checks IFF_UP / IFF_RUNNING. Returns
  /// status().sendable(). An invalid config is refused before any system call: state closed,
  /// EINVAL, status().message naming its first validate() message. Start-up only (copies the
  /// config); see recover() for the loop.
  bool open(const SocketCanConfig& config);
  /// Closes the socket (state closed); counters are kept.
  void close();
  /// close() + open() with the stored config; drops every frame queued in the old socket.
  /// No allocation; safe to call from the control loop. Returns status().sendable().
  bool recover();
  /// Queries the interface flags. When the link is missing or down while the socket is open,
  /// moves to interface_down (and closes the socket). Never reopens: call recover() once it
  /// reports LinkState::up. Poll it periodically (e.g. 1 Hz) while not sendable.
  LinkState checkLink();

  /// The socket for poll/epoll (POLLIN), −1 when closed. Changes on open()/recover().
  int fd() const { return fd_; }

  /// Reads one frame without blocking. stamp_real_ns is its kernel receive time [ns, realtime].
  ReceiveResult receive(CanFrame& frame, int64_t& stamp_real_ns);
  /// Writes one frame without blocking; refuses unless sendable (ready / error_passive).
  SendResult send(const CanFrame& frame);
  /// Writes frames[0..n) in order with one sendmmsg() system call (n ≤ kMaxSendBatch): what
  /// send() does for each, in a fraction of the calls, and the receivers (the controllers)
  /// are woken once for the batch. results[i] is frame i's SendResult, as send() gives it;
  /// after a frame the kernel refused, the rest are not attempted and get the same result.
  /// Returns how many were sent. No allocation.
  std::size_t sendBatch(const CanFrame* frames, std::size_t n, SendResult* results);

  SocketCanStatus status() const { return status_; }
  CanState state() const { return status_.state; }
  const SocketCanConfig& config() const { return config_; }

 private:
  void setState(CanState state, int error_code, const char* what);
  void fail(CanState state, int error_code, const char* what);  ///< closes the fd, then setState
  bool openSocket();
  SendResult writeFailed(int error_code);  ///< the SendResult (and state) of a write's errno
  void decodeErrorFrame(uint32_t error_class, const uint8_t* data, int64_t stamp_real_ns);

  SocketCanConfig config_;
  char ifname_[kMaxInterfaceNameLength + 1] = "";
  bool name_valid_ = false;
  int fd_ = -1;
  SocketCanStatus status_;
};

}  // namespace diff_drive_can
