// bus_recorder: every standard frame on the CAN interface, with its kernel receive stamp, into
// a `candump -L` log (~file), for `identify --candump` (bus_record.h). It sits beside can_driver
// (identify.launch): the command frames can_driver sends reach this socket looped back by the
// kernel as they are sent (on adapters with TX echo: as they left), the feedback frames as they
// arrived. Stamps are SO_TIMESTAMPNS, the same clock the base's driver uses.
// One thread: poll the socket, append lines, flush every 0.5 s and at exit.
#include <poll.h>
#include <ros/ros.h>

#include <cstdio>
#include <string>

#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/protocol/can_frame_text.h"
#include "diff_drive_can/ros/node_config.h"

using namespace diff_drive_can;

int main(int argc, char** argv) {
  ros::init(argc, argv, "bus_recorder");
  ros::NodeHandle nh, pnh("~");
  const std::string path = readParam<std::string>(pnh, "file", "");
  if (path.empty()) {
    ROS_FATAL("bus_recorder: ~file (the candump -L log to write) is not set");
    return 1;
  }
  SocketCanConfig cfg;
  cfg.interface = readParam<std::string>(nh, "can/interface", cfg.interface);
  cfg.error_mask = 0;
  if (!reportInvalid(cfg.validate(keyPrefix(nh, "can")))) return 1;
  SocketCan can;
  if (!can.open(cfg)) {
    ROS_FATAL("bus_recorder: cannot open CAN interface '%s': %s", cfg.interface.c_str(),
              can.status().message);
    return 1;
  }
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr) {
    ROS_FATAL("bus_recorder: cannot write %s", path.c_str());
    return 1;
  }
  ROS_INFO("bus_recorder: recording %s into %s", cfg.interface.c_str(), path.c_str());
  uint64_t lines = 0;
  ros::WallTime flushed = ros::WallTime::now();
  while (ros::ok()) {
    pollfd pfd{can.fd(), POLLIN, 0};
    poll(&pfd, 1, 100);
    CanFrame frame;
    int64_t stamp_real_ns = 0;
    for (int n = 0; n < 256; ++n) {
      const ReceiveResult r = can.receive(frame, stamp_real_ns);
      if (r != ReceiveResult::frame) break;
      CandumpRecord rec;
      rec.timestamp = 1e-9 * static_cast<double>(stamp_real_ns);
      rec.interface = cfg.interface;
      rec.frame = frame;
      const std::string line = toCandumpLine(rec);
      if (!line.empty()) {
        std::fprintf(out, "%s\n", line.c_str());
        ++lines;
      }
    }
    if ((ros::WallTime::now() - flushed).toSec() > 0.5) {
      std::fflush(out);
      flushed = ros::WallTime::now();
    }
  }
  std::fclose(out);
  ROS_INFO("bus_recorder: %lu frames written to %s", static_cast<unsigned long>(lines),
           path.c_str());
  return 0;
}
