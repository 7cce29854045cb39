// Raw SocketCAN socket: see include/diff_drive_can/can/socketcan.h for the state machine.
#include "diff_drive_can/can/socketcan.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

#include "diff_drive_can/core/parameter_check.h"

namespace diff_drive_can {

static_assert(can_error::kTxTimeout == CAN_ERR_TX_TIMEOUT, "CAN_ERR_TX_TIMEOUT");
static_assert(can_error::kLostArbitration == CAN_ERR_LOSTARB, "CAN_ERR_LOSTARB");
static_assert(can_error::kController == CAN_ERR_CRTL, "CAN_ERR_CRTL");
static_assert(can_error::kProtocol == CAN_ERR_PROT, "CAN_ERR_PROT");
static_assert(can_error::kTransceiver == CAN_ERR_TRX, "CAN_ERR_TRX");
static_assert(can_error::kNoAck == CAN_ERR_ACK, "CAN_ERR_ACK");
static_assert(can_error::kBusOff == CAN_ERR_BUSOFF, "CAN_ERR_BUSOFF");
static_assert(can_error::kBusError == CAN_ERR_BUSERROR, "CAN_ERR_BUSERROR");
static_assert(can_error::kRestarted == CAN_ERR_RESTARTED, "CAN_ERR_RESTARTED");
static_assert(can_error::kCounters == CAN_ERR_CNT, "CAN_ERR_CNT");
static_assert(can_error::kAll == CAN_ERR_MASK, "CAN_ERR_MASK");
static_assert(can_error::kCtrlRxPassive == CAN_ERR_CRTL_RX_PASSIVE, "CAN_ERR_CRTL_RX_PASSIVE");
static_assert(can_error::kCtrlTxPassive == CAN_ERR_CRTL_TX_PASSIVE, "CAN_ERR_CRTL_TX_PASSIVE");
static_assert(can_error::kCtrlRxWarning == CAN_ERR_CRTL_RX_WARNING, "CAN_ERR_CRTL_RX_WARNING");
static_assert(can_error::kCtrlTxWarning == CAN_ERR_CRTL_TX_WARNING, "CAN_ERR_CRTL_TX_WARNING");
static_assert(can_error::kCtrlActive == CAN_ERR_CRTL_ACTIVE, "CAN_ERR_CRTL_ACTIVE");
static_assert(kMaxInterfaceNameLength + 1 == IFNAMSIZ, "IFNAMSIZ");
static_assert(sizeof(ifreq::ifr_name) == IFNAMSIZ, "ifr_name");
static_assert(kMaxFilterIds <= CAN_RAW_FILTER_MAX, "CAN_RAW_FILTER_MAX");

namespace {

bool isLinkErrno(int e) { return e == ENETDOWN || e == ENODEV || e == ENXIO; }

std::string hex(uint32_t value) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%X", value);
  return buf;
}

}  // namespace

const char* toString(CanState state) {
  switch (state) {
    case CanState::closed:
      return "closed";
    case CanState::open:
      return "open";
    case CanState::ready:
      return "ready";
    case CanState::error_passive:
      return "error_passive";
    case CanState::bus_off:
      return "bus_off";
    case CanState::interface_down:
      return "interface_down";
  }
  return "unknown";
}

bool isSendable(CanState state) {
  return state == CanState::ready || state == CanState::error_passive;
}

const char* toString(ReceiveResult result) {
  switch (result) {
    case ReceiveResult::frame:
      return "frame";
    case ReceiveResult::error_frame:
      return "error_frame";
    case ReceiveResult::would_block:
      return "would_block";
    case ReceiveResult::failed:
      return "failed";
  }
  return "unknown";
}

const char* toString(SendResult result) {
  switch (result) {
    case SendResult::sent:
      return "sent";
    case SendResult::queue_full:
      return "queue_full";
    case SendResult::not_ready:
      return "not_ready";
    case SendResult::failed:
      return "failed";
  }
  return "unknown";
}

const char* toString(LinkState link) {
  switch (link) {
    case LinkState::missing:
      return "missing";
    case LinkState::down:
      return "down";
    case LinkState::no_carrier:
      return "no_carrier";
    case LinkState::up:
      return "up";
  }
  return "unknown";
}

std::vector<std::string> SocketCanConfig::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  c.require("interface", "''", !interface.empty(), "a CAN interface name such as can0");
  c.require("interface", "'" + interface + "'", interface.size() <= kMaxInterfaceNameLength,
            "at most " + std::to_string(kMaxInterfaceNameLength) + " characters (IFNAMSIZ - 1)");
  c.require("rx_ids", std::to_string(rx_ids.size()) + " identifiers",
            rx_ids.size() <= kMaxFilterIds, "at most " + std::to_string(kMaxFilterIds));
  for (uint32_t id : rx_ids) {
    c.require("rx_ids", hex(id), id <= CAN_SFF_MASK, "standard 11-bit identifiers");
  }
  c.require("error_mask", hex(error_mask), (error_mask & ~can_error::kAll) == 0,
            "within CAN_ERR_MASK " + hex(can_error::kAll));
  c.inRange("send_buffer_bytes", send_buffer_bytes, 0, std::numeric_limits<int>::max());
  return c.errors();
}

int64_t toNs(const timespec& t) {
  return static_cast<int64_t>(t.tv_sec) * 1000000000LL + static_cast<int64_t>(t.tv_nsec);
}

int64_t realtimeNs() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return toNs(t);
}

int64_t monotonicNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return toNs(t);
}

LoopClock::Now LoopClock::now() {
  Now n;
  n.mono_ns = monotonicNs();
  if (!has_offset_ || n.mono_ns - offset_read_mono_ns_ >= kOffsetRefreshNs) {
    const int64_t real_ns = realtimeNs();
    offset_read_mono_ns_ = monotonicNs();
    offset_ns_ = real_ns - (n.mono_ns + offset_read_mono_ns_) / 2;  // the two reads' middle
    has_offset_ = true;
  }
  n.real_ns = n.mono_ns + offset_ns_;
  return n;
}

SocketCan::~SocketCan() {
  if (fd_ >= 0) ::close(fd_);
}

void SocketCan::setState(CanState state, int error_code, const char* what) {
  status_.state = state;
  status_.error_code = error_code;
  if (error_code != 0) {
    char reason[96];
    const char* text = strerror_r(error_code, reason, sizeof reason);  // GNU: may return static
    std::snprintf(status_.message, sizeof status_.message, "%s: %s (errno %d: %s)",
                  config_.interface.c_str(), what, error_code, text);
  } else {
    std::snprintf(status_.message, sizeof status_.message, "%s: %s", config_.interface.c_str(),
                  what);
  }
}

void SocketCan::fail(CanState state, int error_code, const char* what) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  setState(state, error_code, what);
}

bool SocketCan::open(const SocketCanConfig& config) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  config_ = config;
  name_valid_ = false;
  ifname_[0] = '\0';
  const std::vector<std::string> errors = config_.validate();
  if (!errors.empty()) {
    setState(CanState::closed, EINVAL, errors.front().c_str());
    return false;
  }
  std::strncpy(ifname_, config_.interface.c_str(), sizeof ifname_ - 1);
  ifname_[sizeof ifname_ - 1] = '\0';
  name_valid_ = true;
  return openSocket();
}

void SocketCan::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  setState(CanState::closed, 0, "closed");
}

bool SocketCan::recover() {
  if (!name_valid_) return false;  // open() failed on the configuration; status says why
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  return openSocket();
}

bool SocketCan::openSocket() {
  const unsigned int index = if_nametoindex(ifname_);
  if (index == 0) {
    const int e = errno != 0 ? errno : ENODEV;
    setState(CanState::interface_down, e, "no such CAN interface");
    return false;
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    fail(CanState::closed, errno, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed (can-raw missing?)");
    return false;
  }
  setState(CanState::open, 0, "socket open");

  // Kernel-side filters; the EFF and RTR bits in every mask keep extended and remote frames out.
  can_filter filters[kMaxFilterIds];
  std::size_t n = 0;
  if (config_.rx_ids.empty()) {
    filters[n++] = can_filter{0, CAN_EFF_FLAG | CAN_RTR_FLAG};
  } else {
    for (uint32_t id : config_.rx_ids) {
      filters[n++] = can_filter{id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
    }
  }
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters,
                 static_cast<socklen_t>(n * sizeof(can_filter))) != 0) {
    fail(CanState::closed, errno, "setsockopt(CAN_RAW_FILTER) failed");
    return false;
  }
  const can_err_mask_t error_mask = config_.error_mask & CAN_ERR_MASK;
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask) != 0) {
    fail(CanState::closed, errno, "setsockopt(CAN_RAW_ERR_FILTER) failed");
    return false;
  }
  const int on = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    fail(CanState::closed, errno, "setsockopt(SO_TIMESTAMPNS) failed");
    return false;
  }
  if (config_.send_buffer_bytes > 0 &&
      setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &config_.send_buffer_bytes,
                 sizeof config_.send_buffer_bytes) != 0) {
    fail(CanState::closed, errno, "setsockopt(SO_SNDBUF) failed");
    return false;
  }

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const int e = errno;
    fail(isLinkErrno(e) ? CanState::interface_down : CanState::closed, e, "bind() failed");
    return false;
  }
  // bind() succeeds on a down interface: ask for the flags after binding, so that no frame
  // arriving once the link is up is missed.
  ifreq request{};
  std::memcpy(request.ifr_name, ifname_, sizeof ifname_);  // NUL-terminated, IFNAMSIZ bytes
  if (ioctl(fd_, SIOCGIFFLAGS, &request) != 0) {
    const int e = errno;
    fail(isLinkErrno(e) ? CanState::interface_down : CanState::closed, e,
         "ioctl(SIOCGIFFLAGS) failed");
    return false;
  }
  if ((request.ifr_flags & IFF_UP) == 0) {
    fail(CanState::interface_down, ENETDOWN, "interface is down (ip link set ... up)");
    return false;
  }
  status_.error_warning = false;
  if ((request.ifr_flags & IFF_RUNNING) == 0) {
    // A CAN controller without carrier is bus-off (or stopped); keep the socket so that the
    // CAN_ERR_RESTARTED frame of the restart reaches us.
    setState(CanState::bus_off, 0, "no carrier (controller bus-off or stopped)");
    return false;
  }
  setState(CanState::ready, 0, "ready");
  return true;
}

LinkState SocketCan::checkLink() {
  if (!name_valid_) return LinkState::missing;
  int s = fd_;
  if (s < 0) s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) return LinkState::missing;
  ifreq request{};
  std::memcpy(request.ifr_name, ifname_, sizeof ifname_);  // NUL-terminated, IFNAMSIZ bytes
  const int r = ioctl(s, SIOCGIFFLAGS, &request);
  const int e = errno;
  if (s != fd_) ::close(s);
  LinkState link = LinkState::up;
  if (r != 0) {
    link = LinkState::missing;
  } else if ((request.ifr_flags & IFF_UP) == 0) {
    link = LinkState::down;
  } else if ((request.ifr_flags & IFF_RUNNING) == 0) {
    link = LinkState::no_carrier;
  }
  if (fd_ >= 0 && link == LinkState::missing) {
    fail(CanState::interface_down, e != 0 ? e : ENODEV, "interface disappeared");
  } else if (fd_ >= 0 && link == LinkState::down) {
    fail(CanState::interface_down, ENETDOWN, "interface went down");
  }
  return link;
}

ReceiveResult SocketCan::receive(CanFrame& frame, int64_t& stamp_real_ns) {
  if (fd_ < 0) return ReceiveResult::failed;
  can_frame raw{};
  iovec iov{&raw, sizeof raw};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + 64];
  msghdr message{};
  message.msg_iov = &iov;
  message.msg_iovlen = 1;
  // Loops only over frames that are dropped (never delivered with the installed filters).
  for (;;) {
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    message.msg_flags = 0;
    const ssize_t n = recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n < 0) {
      const int e = errno;
      if (e == EINTR) continue;
      if (e == EAGAIN || e == EWOULDBLOCK) return ReceiveResult::would_block;
      fail(isLinkErrno(e) ? CanState::interface_down : CanState::closed, e, "recvmsg() failed");
      return ReceiveResult::failed;
    }
    if (n != static_cast<ssize_t>(sizeof raw) || (message.msg_flags & MSG_TRUNC) != 0) {
      ++status_.rx_ignored;
      continue;
    }
    int64_t stamp = 0;
    bool stamped = false;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof t);
        stamp = toNs(t);
        stamped = true;
      }
    }
    if (!stamped) {
      stamp = realtimeNs();
      ++status_.rx_unstamped;
    }
    const uint8_t len = raw.len <= 8 ? raw.len : 8;
    if ((raw.can_id & CAN_ERR_FLAG) != 0) {
      decodeErrorFrame(raw.can_id & CAN_ERR_MASK, raw.data, stamp);
      frame.id = raw.can_id & CAN_ERR_MASK;
      frame.dlc = len;
      frame.data.fill(0);
      std::memcpy(frame.data.data(), raw.data, len);
      stamp_real_ns = stamp;
      return ReceiveResult::error_frame;
    }
    if ((raw.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0 || raw.len > 8) {
      ++status_.rx_ignored;
      continue;
    }
    frame.id = raw.can_id & CAN_SFF_MASK;
    frame.dlc = len;
    frame.data.fill(0);
    std::memcpy(frame.data.data(), raw.data, len);
    stamp_real_ns = stamp;
    ++status_.rx_frames;
    return ReceiveResult::frame;
  }
}

SendResult SocketCan::send(const CanFrame& frame) {
  if (!isSendable(status_.state)) {
    ++status_.tx_not_ready;
    return SendResult::not_ready;
  }
  if (frame.id > CAN_SFF_MASK || frame.dlc > 8) return SendResult::failed;
  can_frame raw{};
  raw.can_id = frame.id;
  raw.len = frame.dlc;
  std::memcpy(raw.data, frame.data.data(), frame.dlc);
  for (;;) {
    const ssize_t n = ::write(fd_, &raw, sizeof raw);
    if (n == static_cast<ssize_t>(sizeof raw)) {
      ++status_.tx_frames;
      return SendResult::sent;
    }
    if (n >= 0) {
      fail(CanState::closed, EIO, "short write()");
      return SendResult::failed;
    }
    const int e = errno;
    if (e == EINTR) continue;
    return writeFailed(e);
  }
}

SendResult SocketCan::writeFailed(int e) {
  if (e == EAGAIN || e == EWOULDBLOCK || e == ENOBUFS) {
    ++status_.tx_queue_full;
    return SendResult::queue_full;
  }
  if (isLinkErrno(e)) {
    fail(CanState::interface_down, e, "send: interface went down");
    ++status_.tx_not_ready;
    return SendResult::not_ready;
  }
  fail(CanState::closed, e, "write() failed");
  return SendResult::failed;
}

std::size_t SocketCan::sendBatch(const CanFrame* frames, std::size_t n, SendResult* results) {
  if (n > kMaxSendBatch) {
    for (std::size_t i = 0; i < n; ++i) results[i] = SendResult::failed;
    return 0;
  }
  // Frames send() would refuse before any system call are refused the same way, one by one.
  for (std::size_t i = 0; i < n; ++i) {
    if (!isSendable(status_.state) || frames[i].id > CAN_SFF_MASK || frames[i].dlc > 8) {
      std::size_t sent = 0;
      for (std::size_t j = 0; j < n; ++j) {
        results[j] = send(frames[j]);
        if (results[j] == SendResult::sent) ++sent;
      }
      return sent;
    }
  }
  can_frame raw[kMaxSendBatch]{};
  iovec iov[kMaxSendBatch];
  mmsghdr msgs[kMaxSendBatch]{};
  for (std::size_t i = 0; i < n; ++i) {
    raw[i].can_id = frames[i].id;
    raw[i].len = frames[i].dlc;
    std::memcpy(raw[i].data, frames[i].data.data(), frames[i].dlc);
    iov[i] = {&raw[i], sizeof raw[i]};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
  }
  std::size_t done = 0;
  while (done < n) {
    const int k = ::sendmmsg(fd_, msgs + done, static_cast<unsigned>(n - done), 0);
    if (k > 0) {
      for (int i = 0; i < k; ++i, ++done) {
        if (msgs[done].msg_len != sizeof raw[done]) {
          fail(CanState::closed, EIO, "short sendmmsg()");
          for (std::size_t j = done; j < n; ++j) results[j] = SendResult::failed;
          return done;
        }
        ++status_.tx_frames;
        results[done] = SendResult::sent;
      }
      continue;
    }
    const int e = k < 0 ? errno : EIO;
    if (e == EINTR) continue;
    const SendResult r = writeFailed(e);  // frame `done` refused; the rest are not attempted
    for (std::size_t j = done; j < n; ++j) results[j] = r;
    if (r == SendResult::queue_full) status_.tx_queue_full += n - done - 1;
    if (r == SendResult::not_ready) status_.tx_not_ready += n - done - 1;
    return done;
  }
  return done;
}

void SocketCan::decodeErrorFrame(uint32_t error_class, const uint8_t* data, int64_t stamp_real_ns) {
  ++status_.error_frames;
  status_.last_error_class = error_class;
  status_.error_classes_seen |= error_class;
  status_.last_error_frame_real_ns = stamp_real_ns;
  if ((error_class & can_error::kCounters) != 0) {
    status_.tx_error_counter = data[6];
    status_.rx_error_counter = data[7];
  }
  if ((error_class & can_error::kBusOff) != 0) {
    ++status_.bus_off_count;
    status_.error_warning = false;
    if (status_.state != CanState::bus_off) {
      setState(CanState::bus_off, 0, "controller bus-off: sending refused until restart");
    }
    return;
  }
  if ((error_class & can_error::kRestarted) != 0) {
    status_.error_warning = false;
    if (status_.state == CanState::bus_off || status_.state == CanState::error_passive) {
      setState(CanState::ready, 0, "controller restarted after bus-off");
    }
  }
  if ((error_class & can_error::kController) == 0) return;
  const uint8_t c = data[1];
  status_.last_controller_error = c;
  if (status_.state == CanState::bus_off) return;
  if ((c & (can_error::kCtrlRxPassive | can_error::kCtrlTxPassive)) != 0) {
    if (status_.state == CanState::ready) {
      setState(CanState::error_passive, 0, "controller error-passive");
    }
  } else if ((c & (can_error::kCtrlRxWarning | can_error::kCtrlTxWarning)) != 0) {
    status_.error_warning = true;
    if (status_.state == CanState::error_passive) {
      setState(CanState::ready, 0, "controller back to error-active (warning level)");
    }
  } else if ((c & can_error::kCtrlActive) != 0) {
    status_.error_warning = false;
    if (status_.state == CanState::error_passive) {
      setState(CanState::ready, 0, "controller back to error-active");
    }
  }
}

}  // namespace diff_drive_can
