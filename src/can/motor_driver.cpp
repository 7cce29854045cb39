// The base's side of the CAN link to the two motor controllers: see motor_driver.h.
#include "diff_drive_can/can/motor_driver.h"

#include <cmath>
#include <limits>

#include "diff_drive_can/core/parameter_check.h"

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
  c.atLeast("max_ticks_per_second", max_ticks_per_second, 0.0, "0: unchecked");
  c.nonNegative("receive_jitter", receive_jitter);
  c.positive("bus_conflict_clear_time", bus_conflict_clear_time);
  c.inRange("implausible_run", implausible_run, 1, std::numeric_limits<int>::max());
  c.inRange("max_frames_per_call", max_frames_per_call, 1, std::numeric_limits<int>::max());
  return c.errors();
}

MotorDriver::MotorDriver(const MotorDriverConfig& config) : config_(config) { reset(); }

void MotorDriver::reset() {
  const int node_ids[2] = {config_.right_node_id, config_.left_node_id};
  for (int i = 0; i < 2; ++i) {
    channels_[i] = Channel();
    channels_[i].state.node_id = node_ids[i];
    channels_[i].state.heartbeat_timeout_ns = secondsToNs(config_.heartbeat_timeout);
    channels_[i].state.feedback_timeout_ns = secondsToNs(config_.feedback_timeout);
  }
  status_ = MotorDriverStatus();
  limits_ = config_.plausibilityLimits();
}

FeedbackPlausibilityLimits MotorDriverConfig::plausibilityLimits() const {
  FeedbackPlausibilityLimits limits;
  limits.max_ticks_per_second = max_ticks_per_second;
  limits.jitter_s = receive_jitter;
  // The counter is meaningful within the feedback timeout (≤ 1 kHz feedback: ≤ 100 frames
  // in the default 0.1 s, fewer than the 128 that make a step forward unambiguous).
  limits.counter_window_ns = secondsToNs(feedback_timeout);
  return limits;
}

bool MotorDriver::open() {
  config_errors_ = config_.validate();
  if (!config_errors_.empty()) return false;
  reset();
  return can_.open(socketConfig(config_));
}

bool MotorDriver::recover() { return can_.recover(); }

int MotorDriver::processIncoming(int64_t now_real_ns) {
  int frames = 0;
  while (frames < config_.max_frames_per_call) {
    CanFrame frame;
    int64_t stamp_real_ns = 0;
    const ReceiveResult r = can_.receive(frame, stamp_real_ns);
    if (r == ReceiveResult::frame) {
      ++frames;
      handleFrame(frame, stamp_real_ns);
    } else if (r == ReceiveResult::error_frame) {
      ++frames;
    } else {
      break;
    }
  }
  if (frames >= config_.max_frames_per_call) ++status_.read_cap_hits;
  for (Channel& c : channels_) {
    const bool online = c.state.online(now_real_ns);
    if (c.was_online && !online) ++c.state.offline_events;
    // Without heartbeats and without a rate bound the controller may have restarted its
    // count unseen: rebaseline. With the bound, the step over the gap tells (handleFeedback).
    if (!c.state.heartbeatFresh(now_real_ns) && !(limits_.max_ticks_per_second > 0.0)) {
      c.rebaseline = true;
    }
    c.was_online = online;
  }
  return frames;
}

void MotorDriver::handleFrame(const CanFrame& frame, int64_t stamp_real_ns) {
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
  Channel& channel = channels_[is_right ? 0 : 1];
  switch (type) {
    case protocol::FrameType::feedback:
      handleFeedback(channel, frame, stamp_real_ns);
      break;
    case protocol::FrameType::heartbeat:
      handleHeartbeat(channel, frame, stamp_real_ns);
      break;
    case protocol::FrameType::command:
      ++status_.foreign_command_frames;  // our own frames are not looped back to us
      status_.last_foreign_command_id = frame.id;
      status_.last_foreign_command_real_ns = stamp_real_ns;
      break;
  }
}

void MotorDriver::handleFeedback(Channel& channel, const CanFrame& frame, int64_t stamp_real_ns) {
  WheelChannelState& wheel = channel.state;
  bool& rebaseline = channel.rebaseline;
  FeedbackReference& candidate = channel.candidate;
  int& candidate_run = channel.candidate_run;
  protocol::EncoderFeedback feedback;
  if (protocol::decodeFeedback(frame, wheel.node_id, feedback) != protocol::CodecStatus::ok) {
    ++wheel.malformed_frames;
    ++status_.malformed_frames;
    return;
  }
  ++wheel.feedback_frames;
  const bool rate_checked = limits_.max_ticks_per_second > 0.0;
  const FeedbackReference sample{feedback.ticks, feedback.counter, stamp_real_ns};
  bool baseline = !wheel.has_sample || rebaseline;
  if (!baseline) {
    const FeedbackReference last{wheel.ticks, wheel.counter, wheel.stamp_real_ns};
    const FeedbackVerdict verdict = checkFeedback(last, feedback, stamp_real_ns, limits_);
    if (verdict == FeedbackVerdict::duplicate) {
      ++wheel.duplicate_feedback_frames;
      return;
    }
    if (verdict != FeedbackVerdict::plausible) {
      // Rejected: nothing of the wheel's sample changes. A run of mutually plausible
      // rejected samples ends an implausible state with a new baseline.
      ++wheel.rejected_samples;
      if (verdict == FeedbackVerdict::tick_rate)
        ++wheel.rejected_tick_rate;
      else if (verdict == FeedbackVerdict::stamp_not_advancing)
        ++wheel.rejected_stamp;
      else
        ++wheel.rejected_counter;
      wheel.last_rejection = verdict;
      const bool follows =
          candidate_run > 0 &&
          checkFeedback(candidate, feedback, stamp_real_ns, limits_) == FeedbackVerdict::plausible;
      candidate_run = follows ? candidate_run + 1 : 1;
      candidate = sample;
      if (++wheel.rejected_run >= config_.implausible_run && !wheel.implausible) {
        wheel.implausible = true;
        ++wheel.implausible_events;
      }
      if (!(wheel.implausible && candidate_run >= config_.implausible_run)) return;
      baseline = true;  // the controller's stream continues from here: follow it
    }
  }
  // Without a rate bound a sample without a fresh heartbeat is a baseline, and so is the
  // next one (the controller may restart unseen); with the bound, the step judged it.
  const bool heartbeat_fresh = wheel.heartbeatFresh(stamp_real_ns);
  if (!rate_checked && !heartbeat_fresh) baseline = true;
  rebaseline = !rate_checked && !heartbeat_fresh;
  wheel.rejected_run = 0;
  wheel.implausible = false;
  candidate_run = 0;
  if (baseline) {
    if (!wheel.has_sample) wheel.position_ticks = feedback.ticks;
    wheel.has_previous = false;
    ++wheel.baselines;
  } else {
    if (stamp_real_ns - wheel.stamp_real_ns <= limits_.counter_window_ns) {
      wheel.lost_feedback_frames += protocol::counterGap(feedback.counter, wheel.counter);
    }
    wheel.previous_position_ticks = wheel.position_ticks;
    wheel.previous_stamp_real_ns = wheel.stamp_real_ns;
    wheel.has_previous = true;
    wheel.position_ticks += protocol::tickDelta(feedback.ticks, wheel.ticks);
  }
  wheel.baseline = baseline;
  wheel.has_sample = true;
  wheel.ticks = feedback.ticks;
  wheel.current = feedback.current;
  wheel.status = feedback.status;
  wheel.counter = feedback.counter;
  wheel.stamp_real_ns = stamp_real_ns;
  ++wheel.sequence;
}

void MotorDriver::handleHeartbeat(Channel& channel, const CanFrame& frame, int64_t stamp_real_ns) {
  WheelChannelState& wheel = channel.state;
  protocol::Heartbeat heartbeat;
  if (protocol::decodeHeartbeat(frame, wheel.node_id, heartbeat) != protocol::CodecStatus::ok) {
    ++wheel.malformed_frames;
    ++status_.malformed_frames;
    return;
  }
  ++wheel.heartbeat_frames;
  wheel.has_heartbeat = true;
  wheel.heartbeat = heartbeat;
  wheel.heartbeat_stamp_real_ns = stamp_real_ns;
  // A controller that (re)boots restarts its encoder count.
  if (heartbeat.state == protocol::HeartbeatState::boot) channel.rebaseline = true;
}

CommandSendResult MotorDriver::sendCommands(double e_right_V, double e_left_V, bool enable,
                                            const std::array<bool, 2>& brake, int64_t now_real_ns) {
  status_.last_command_real_ns = now_real_ns;
  CommandSendResult result;
  CanFrame frames[2];
  const double E[2] = {e_right_V, e_left_V};
  for (int i = 0; i < 2; ++i) {
    protocol::VoltageCommand command;
    command.enable = enable;
    command.voltage = E[i];
    command.brake = brake[i];
    command.counter = channels_[i].command_counter;
    const protocol::CodecStatus codec = protocol::encodeCommand(
        static_cast<uint8_t>(channels_[i].state.node_id), command, frames[i]);
    (i == 0 ? result.right_codec : result.left_codec) = codec;
  }
  if (!result.encoded()) {
    ++status_.command_encode_errors;
    result.right = result.left = SendResult::failed;
    return result;
  }
  // Both frames in one system call: the controllers are woken once per period.
  SendResult sent[2];
  can_.sendBatch(frames, 2, sent);
  result.right = countSent(channels_[0].command_counter, sent[0]);
  result.left = countSent(channels_[1].command_counter, sent[1]);
  return result;
}

SendResult MotorDriver::countSent(uint8_t& counter, SendResult r) {
  if (r == SendResult::sent) {
    ++counter;
    ++status_.commands_sent;
  }
  return r;
}

bool MotorDriver::busConflict(int64_t now_real_ns) const {
  return status_.foreign_command_frames > 0 && now_real_ns - status_.last_foreign_command_real_ns <=
                                                   secondsToNs(config_.bus_conflict_clear_time);
}

MotorDriverStatus MotorDriver::status() const {
  MotorDriverStatus s = status_;
  s.can = can_.status();
  return s;
}

}  // namespace diff_drive_can
