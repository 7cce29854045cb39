// The base's side of the CAN link to the two motor controllers: see motor_driver.h.
#include "diff_drive_can/motor_driver.h"

#include <cmath>
#include <limits>

#include "diff_drive_can/parameter_check.h"

namespace diff_drive_can {
namespace {

int64_t secondsToNs(double seconds) { return std::llround(seconds * 1e9); }

SocketCanConfig socketConfig(const MotorDriverConfig& config) {
  SocketCanConfig socket;
  socket.interface = config.interface;
  socket.error_mask = config.error_mask;
  socket.send_buffer_bytes = config.send_buffer_bytes;
  for (int node : {config.right_node_id, config.left_node_id}) {
    for (protocol::FrameType type : {protocol::FrameType::feedback, protocol::FrameType::heartbeat,
                                     protocol::FrameType::command}) {
      socket.rx_ids.push_back(protocol::frameId(type, static_cast<uint8_t>(node)));
    }
  }
  return socket;
}

}  // namespace

std::vector<std::string> MotorDriverConfig::validate(const std::string& prefix) const {
  ParameterCheck c(prefix);
  const SocketCanConfig socket = socketConfig(*this);
  c.append(socket.validate(prefix));
  const std::size_t errors_before_ids = c.errors().size();
  c.inRange("right_node_id", right_node_id, protocol::kMinNodeId, protocol::kMaxNodeId);
  c.inRange("left_node_id", left_node_id, protocol::kMinNodeId, protocol::kMaxNodeId);
  if (c.errors().size() == errors_before_ids) {
    c.require("left_node_id", std::to_string(left_node_id), left_node_id != right_node_id,
              "other than " + c.key("right_node_id"));
  }
  c.positive("heartbeat_timeout", heartbeat_timeout);
  c.positive("feedback_timeout", feedback_timeout);
  c.inRange("max_frames_per_call", max_frames_per_call, 1, std::numeric_limits<int>::max());
  return c.errors();
}

MotorDriver::MotorDriver(const MotorDriverConfig& config) : config_(config) {}

bool MotorDriver::open() {
  config_errors_ = config_.validate();
  if (!config_errors_.empty()) return false;
  for (WheelChannelState* wheel : {&right_, &left_}) {
    *wheel = WheelChannelState();
    wheel->heartbeat_timeout_ns = secondsToNs(config_.heartbeat_timeout);
    wheel->feedback_timeout_ns = secondsToNs(config_.feedback_timeout);
  }
  right_.node_id = config_.right_node_id;
  left_.node_id = config_.left_node_id;
  right_rebaseline_ = left_rebaseline_ = false;
  right_was_online_ = left_was_online_ = false;
  right_counter_ = left_counter_ = 0;
  status_ = MotorDriverStatus();
  return can_.open(socketConfig(config_));
}

bool MotorDriver::recover() { return can_.recover(); }

int MotorDriver::processIncoming(int64_t now_ns) {
  int frames = 0;
  while (frames < config_.max_frames_per_call) {
    CanFrame frame;
    int64_t stamp_ns = 0;
    const ReceiveResult r = can_.receive(frame, stamp_ns);
    if (r == ReceiveResult::frame) {
      ++frames;
      handleFrame(frame, stamp_ns);
    } else if (r == ReceiveResult::error_frame) {
      ++frames;
    } else {
      break;
    }
  }
  if (frames >= config_.max_frames_per_call) ++status_.read_cap_hits;
  struct {
    WheelChannelState& wheel;
    bool& was_online;
    bool& rebaseline;
  } wheels[2] = {{right_, right_was_online_, right_rebaseline_},
                 {left_, left_was_online_, left_rebaseline_}};
  for (auto& w : wheels) {
    const bool online = w.wheel.online(now_ns);
    if (w.was_online && !online) ++w.wheel.offline_events;
    // Without heartbeats the controller may have restarted its count unseen: rebaseline.
    // Late feedback alone (a stalled bus or sender) keeps the counter's continuity.
    if (!w.wheel.heartbeatFresh(now_ns)) w.rebaseline = true;
    w.was_online = online;
  }
  return frames;
}

void MotorDriver::handleFrame(const CanFrame& frame, int64_t stamp_ns) {
  protocol::FrameType type;
  uint8_t node = 0;
  if (protocol::parseFrameId(frame.id, type, node) != protocol::CodecStatus::ok) {
    ++status_.unknown_frames;
    return;
  }
  const bool is_right = node == config_.right_node_id;
  if (!is_right && node != config_.left_node_id) {
    ++status_.unknown_frames;
    return;
  }
  WheelChannelState& wheel = is_right ? right_ : left_;
  bool& rebaseline = is_right ? right_rebaseline_ : left_rebaseline_;
  switch (type) {
    case protocol::FrameType::feedback:
      handleFeedback(wheel, rebaseline, frame, stamp_ns);
      break;
    case protocol::FrameType::heartbeat:
      handleHeartbeat(wheel, rebaseline, frame, stamp_ns);
      break;
    case protocol::FrameType::command:
      ++status_.foreign_command_frames;  // our own frames are not looped back to us
      break;
  }
}

void MotorDriver::handleFeedback(WheelChannelState& wheel, bool& rebaseline, const CanFrame& frame,
                                 int64_t stamp_ns) {
  protocol::EncoderFeedback feedback;
  if (protocol::decodeFeedback(frame, wheel.node_id, feedback) != protocol::CodecStatus::ok) {
    ++wheel.malformed_frames;
    ++status_.malformed_frames;
    return;
  }
  ++wheel.feedback_frames;
  const int64_t gap_ns = stamp_ns - wheel.stamp_ns;
  const bool continuous = wheel.has_sample && gap_ns >= 0;
  if (continuous && gap_ns <= wheel.feedback_timeout_ns && feedback.counter == wheel.counter &&
      feedback.ticks == wheel.ticks) {
    ++wheel.duplicate_feedback_frames;
    return;
  }
  // The tick counter is absolute, so a late sample still continues it. A sample is a baseline
  // when it is the first, when the stamps went backwards, when the controller's heartbeats
  // lapsed (it may have restarted unseen) or when it reported a restart (boot).
  const bool heartbeat_fresh = wheel.heartbeatFresh(stamp_ns);
  const bool baseline = !continuous || !heartbeat_fresh || rebaseline;
  rebaseline = !heartbeat_fresh;
  if (baseline) {
    if (!wheel.has_sample) wheel.position_ticks = feedback.ticks;
    wheel.has_previous = false;
    ++wheel.baselines;
  } else {
    wheel.lost_feedback_frames += protocol::counterGap(feedback.counter, wheel.counter);
    wheel.previous_position_ticks = wheel.position_ticks;
    wheel.previous_stamp_ns = wheel.stamp_ns;
    wheel.has_previous = true;
    wheel.position_ticks += protocol::tickDelta(feedback.ticks, wheel.ticks);
  }
  wheel.baseline = baseline;
  wheel.has_sample = true;
  wheel.ticks = feedback.ticks;
  wheel.current = feedback.current;
  wheel.status = feedback.status;
  wheel.counter = feedback.counter;
  wheel.stamp_ns = stamp_ns;
  ++wheel.sequence;
}

void MotorDriver::handleHeartbeat(WheelChannelState& wheel, bool& rebaseline, const CanFrame& frame,
                                  int64_t stamp_ns) {
  protocol::Heartbeat heartbeat;
  if (protocol::decodeHeartbeat(frame, wheel.node_id, heartbeat) != protocol::CodecStatus::ok) {
    ++wheel.malformed_frames;
    ++status_.malformed_frames;
    return;
  }
  ++wheel.heartbeat_frames;
  wheel.has_heartbeat = true;
  wheel.heartbeat = heartbeat;
  wheel.heartbeat_stamp_ns = stamp_ns;
  // A controller that (re)boots restarts its encoder count.
  if (heartbeat.state == protocol::ControllerState::boot) rebaseline = true;
}

CommandSendResult MotorDriver::sendVoltages(double e_right_V, double e_left_V, bool enable,
                                            int64_t now_ns) {
  status_.last_command_ns = now_ns;
  CommandSendResult result;
  CanFrame right_frame, left_frame;
  protocol::VoltageCommand command;
  command.enable = enable;
  command.voltage = e_right_V;
  command.counter = right_counter_;
  result.right_codec = protocol::encodeCommand(config_.right_node_id, command, right_frame);
  command.voltage = e_left_V;
  command.counter = left_counter_;
  result.left_codec = protocol::encodeCommand(config_.left_node_id, command, left_frame);
  if (!result.encoded()) {
    ++status_.command_encode_errors;
    result.right = result.left = SendResult::failed;
    return result;
  }
  result.right = sendCommand(right_counter_, right_frame);
  result.left = sendCommand(left_counter_, left_frame);
  return result;
}

SendResult MotorDriver::sendCommand(uint8_t& counter, const CanFrame& frame) {
  const SendResult r = can_.send(frame);
  if (r == SendResult::sent) {
    ++counter;
    ++status_.commands_sent;
  }
  return r;
}

MotorDriverStatus MotorDriver::status() const {
  MotorDriverStatus s = status_;
  s.can = can_.status();
  return s;
}

}  // namespace diff_drive_can
