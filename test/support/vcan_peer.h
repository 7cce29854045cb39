// The other end of a (virtual) CAN bus for the tests: one raw SocketCAN socket that writes any
// frame (error frames too) and reads what the package sends. No mock: the frames go through
// the kernel's vcan driver as they would through a real adapter.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <vector>

#include "diff_drive_can/can/socketcan.h"

namespace diff_drive_can {
namespace test {

/// What a test prints when vcan0 is missing.
constexpr const char* kNoVcan =
    "vcan0 does not exist. These tests need a virtual CAN bus: run them through "
    "scripts/with-vcan -- <test binary> (boots user-mode Linux where the kernel has no CAN), "
    "or as root: ip link add dev vcan0 type vcan && ip link set up vcan0";
constexpr int kDeliveryTimeoutMs = 1000;  ///< a frame on vcan arrives within this, or never
constexpr int kQuietMs = 50;              ///< silence after which "nothing more arrives"

class VcanPeer {
 public:
  explicit VcanPeer(const char* ifname) {
    fd_ = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(if_nametoindex(ifname));
    if (fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~VcanPeer() {
    if (fd_ >= 0) ::close(fd_);
  }
  VcanPeer(const VcanPeer&) = delete;
  VcanPeer& operator=(const VcanPeer&) = delete;

  bool ok() const { return fd_ >= 0; }
  int fd() const { return fd_; }

  /// Writes one frame; a full transmit queue (ENOBUFS) is retried for up to ~20 ms.
  bool write(uint32_t can_id, const uint8_t* data, uint8_t len) {
    can_frame f{};
    f.can_id = can_id;
    f.len = len;
    std::memcpy(f.data, data, len);
    for (int attempt = 0; attempt < 100; ++attempt) {
      if (::write(fd_, &f, sizeof f) == static_cast<ssize_t>(sizeof f)) return true;
      if (errno != ENOBUFS && errno != EAGAIN) return false;
      ::usleep(200);
    }
    return false;
  }
  bool write(uint32_t can_id, const std::vector<uint8_t>& data) {
    return write(can_id, data.data(), static_cast<uint8_t>(data.size()));
  }
  bool write(const CanFrame& f) { return write(f.id, f.data.data(), f.dlc); }
  /// An error frame of this class (linux/can/error.h), as a controller's kernel reports it.
  bool writeError(uint32_t error_class, std::vector<uint8_t> data = {}) {
    data.resize(CAN_ERR_DLC, 0);
    return write(CAN_ERR_FLAG | error_class, data);
  }

  /// The frames that arrive until quiet_ms pass without one.
  std::vector<can_frame> drain(int quiet_ms = kQuietMs) {
    std::vector<can_frame> frames;
    for (;;) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, quiet_ms) <= 0) return frames;
      can_frame f{};
      if (::read(fd_, &f, sizeof f) == static_cast<ssize_t>(sizeof f)) frames.push_back(f);
    }
  }

  /// A kernel frame as the package's CanFrame (the id keeps its flag bits).
  static CanFrame toCanFrame(const can_frame& g) {
    CanFrame f;
    f.id = g.can_id;
    f.dlc = g.len;
    std::memcpy(f.data.data(), g.data, g.len);
    return f;
  }

 private:
  int fd_ = -1;
};

}  // namespace test
}  // namespace diff_drive_can
