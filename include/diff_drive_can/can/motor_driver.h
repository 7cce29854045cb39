// The base's side of the CAN link to its two DC-motor controllers (right wheel D, left
// wheel E): one SocketCan, the protocol codec, and the per-wheel state a control thread
// needs. No threads, no ROS, no blocking, no allocation after open(): the embedding loop
// polls fd(), calls processIncoming() and sendVoltages() each cycle, and recover() when
// status().can is not sendable and checkLink() reports the link up.
//
// Clock: every *_real_ns time is CLOCK_REALTIME in ns since the Unix epoch, the clock of the
// kernel receive stamps (SO_TIMESTAMPNS). `now_real_ns` arguments must come from the same
// clock (realtimeNs(), or ros::Time::now() without sim time); ages are
// now_real_ns − stamp_real_ns. The *_timeout_ns are durations [ns].
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "diff_drive_can/can/socketcan.h"
#include "diff_drive_can/core/protocol/can_protocol.h"
#include "diff_drive_can/core/protocol/feedback_plausibility.h"

namespace diff_drive_can {

struct MotorDriverConfig {
  std::string interface = "can0";         ///< SocketCAN interface, 1..15 characters
  int right_node_id = 1;                  ///< node id of the right wheel's (D) controller, 1..127
  int left_node_id = 2;                   ///< node id of the left wheel's (E) controller, 1..127
  double heartbeat_timeout = 0.35;        ///< [s] a controller without heartbeat longer is offline
  double feedback_timeout = 0.1;          ///< [s] a wheel without feedback longer is offline
  int max_frames_per_call = 128;          ///< [frames] bound on the reads of one processIncoming()
  uint32_t error_mask = can_error::kAll;  ///< error frames to receive (CAN_RAW_ERR_FILTER)
  /// SO_SNDBUF request [bytes]; the default asks for the kernel's minimum (≈ 6 frames in
  /// flight, 3 command cycles), so a stalled bus holds no backlog of stale commands: further
  /// sends return queue_full. 0: kernel default (hundreds of frames).
  int send_buffer_bytes = kSmallestSendBuffer;
  /// [tick/s] physical bound on a wheel's encoder rate (base_controller: 1.5 × the no-load
  /// speed at supply voltage, from the robot model). A sample above it is rejected. 0: not
  /// checked, and then every heartbeat lapse makes the next sample a baseline (without a
  /// rate bound a gap cannot be told from a restart).
  double max_ticks_per_second = 0.0;
  /// [s] receive-time jitter allowed on top of the stamps' Δt in the rate check.
  double receive_jitter = 0.02;
  /// [samples] this many rejected samples in a row make the wheel `implausible` (offline);
  /// as many mutually plausible ones in a row then take a new baseline.
  int implausible_run = 3;
  /// [s] a frame on one of our command ids (another sender) makes busConflict() true until
  /// the bus has been clean of them this long.
  double bus_conflict_clear_time = 1.0;

  /// The plausibility limits these settings give (feedback_plausibility.h).
  FeedbackPlausibilityLimits plausibilityLimits() const;

  /// One message per invalid parameter, named `prefix` + key ("/can/right_node_id = 0 must
  /// be in 1..127", parameter_check.h); empty when valid. Includes SocketCanConfig's checks.
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

/// Copyable snapshot of one wheel's controller as seen from the bus.
struct WheelChannelState {
  uint8_t node_id = 0;
  // Latest feedback sample.
  bool has_sample = false;  ///< a feedback frame was received since open()
  /// Odometry sets its baseline from the latest sample and integrates nothing; nor does
  /// position_ticks move. A sample is a baseline when it is the first (since open()), after
  /// a heartbeat reported HeartbeatState::boot (the controller restarted its count), and
  /// when as many mutually plausible samples as implausible_run end an `implausible` state.
  /// Late feedback is not a baseline: the tick counter is absolute, and a step that is
  /// plausible over the gap (max_ticks_per_second) is the motion across it, integrated.
  /// Without a rate bound (max_ticks_per_second 0) a sample is also a baseline when no
  /// heartbeat came within heartbeat_timeout before its stamp, and when it is the first
  /// sample after such a heartbeat-less one or after processIncoming() saw the heartbeats
  /// lapse: the controller may have restarted unseen.
  bool baseline = false;
  int32_t ticks = 0;           ///< raw encoder count [tick], wraps modulo 2^32
  int64_t position_ticks = 0;  ///< unwrapped count [tick]: first raw count + Σ tickDelta
  int64_t stamp_real_ns = 0;   ///< kernel receive stamp [ns, realtime]
  double current = 0.0;        ///< armature current [A]
  uint8_t status = 0;          ///< protocol::kStatus* bits
  uint8_t counter = 0;         ///< rolling frame counter
  uint64_t sequence = 0;       ///< +1 per accepted sample; tells a caller a sample is new
  // The sample before it (valid when has_previous; never across a baseline).
  bool has_previous = false;
  int64_t previous_position_ticks = 0;  ///< [tick]
  int64_t previous_stamp_real_ns = 0;   ///< [ns, realtime]
  // Latest heartbeat.
  bool has_heartbeat = false;
  protocol::Heartbeat heartbeat;
  int64_t heartbeat_stamp_real_ns = 0;  ///< [ns, realtime]
  // Counters.
  uint64_t feedback_frames = 0;
  uint64_t heartbeat_frames = 0;
  /// Σ counterGap between consecutive accepted samples less than counter_window apart
  /// (across longer gaps the counter may have wrapped: not counted).
  uint64_t lost_feedback_frames = 0;
  uint64_t duplicate_feedback_frames = 0;  ///< same counter as the previous sample: dropped
  // Plausibility (feedback_plausibility.h): rejected samples change nothing above.
  uint64_t rejected_samples = 0;    ///< Σ of the four below
  uint64_t rejected_tick_rate = 0;  ///< tick step above the physical bound
  uint64_t rejected_counter = 0;    ///< counter repeated with other ticks, or stepped back
  uint64_t rejected_stamp = 0;      ///< receive stamp not advancing
  FeedbackVerdict last_rejection = FeedbackVerdict::plausible;
  int rejected_run = 0;  ///< rejected samples since the last accepted one
  /// rejected_run reached implausible_run: the controller counts as offline until as many
  /// mutually plausible samples in a row make a new baseline.
  bool implausible = false;
  uint64_t implausible_events = 0;  ///< times `implausible` was raised
  uint64_t malformed_frames = 0;    ///< this node's feedback/heartbeat that did not decode
  uint64_t baselines = 0;           ///< samples flagged baseline
  uint64_t offline_events = 0;      ///< online → offline transitions seen by processIncoming
  // The timeouts of the configuration, for online().
  int64_t heartbeat_timeout_ns = 0;
  int64_t feedback_timeout_ns = 0;

  bool heartbeatFresh(int64_t now_real_ns) const {
    return has_heartbeat && now_real_ns - heartbeat_stamp_real_ns <= heartbeat_timeout_ns;
  }
  bool feedbackFresh(int64_t now_real_ns) const {
    return has_sample && now_real_ns - stamp_real_ns <= feedback_timeout_ns;
  }
  /// Heartbeat and feedback both fresh at now_real_ns [ns, realtime], and the feedback plausible.
  bool online(int64_t now_real_ns) const {
    return heartbeatFresh(now_real_ns) && feedbackFresh(now_real_ns) && !implausible;
  }
};

/// Result of sendVoltages(): the codec status and the send result of each frame.
struct CommandSendResult {
  protocol::CodecStatus right_codec = protocol::CodecStatus::ok;
  protocol::CodecStatus left_codec = protocol::CodecStatus::ok;
  SendResult right = SendResult::not_ready;
  SendResult left = SendResult::not_ready;
  bool encoded() const {
    return right_codec == protocol::CodecStatus::ok && left_codec == protocol::CodecStatus::ok;
  }
  bool ok() const { return right == SendResult::sent && left == SendResult::sent; }
};

struct MotorDriverStatus {
  SocketCanStatus can;
  uint64_t unknown_frames = 0;               ///< identifiers of no protocol type or of other nodes
  uint64_t malformed_frames = 0;             ///< frames of our nodes that did not decode
  uint64_t foreign_command_frames = 0;       ///< commands to our nodes sent by someone else
  uint32_t last_foreign_command_id = 0;      ///< CAN id of the latest of them
  int64_t last_foreign_command_real_ns = 0;  ///< its kernel receive stamp [ns, realtime]
  uint64_t commands_sent = 0;                ///< command frames handed to the kernel
  uint64_t command_encode_errors = 0;        ///< sendVoltages() calls refused by the codec
  uint64_t read_cap_hits = 0;                ///< processIncoming() calls that stopped at the cap
  int64_t last_command_real_ns = 0;  ///< now_real_ns of the latest sendVoltages() [ns, realtime]
};

class MotorDriver {
 public:
  explicit MotorDriver(const MotorDriverConfig& config = MotorDriverConfig());

  /// Validates the configuration and opens the socket, filtered to the feedback, heartbeat
  /// and command identifiers of both nodes. False when the configuration is invalid
  /// (configErrors()) or the socket is not sendable (status().can says why). Start-up only.
  bool open();
  /// Reopens the socket (drops every frame still queued in the old one). Loop-safe.
  bool recover();
  LinkState checkLink() { return can_.checkLink(); }
  /// For poll/epoll (POLLIN); −1 when closed. Changes on open()/recover().
  int fd() const { return can_.fd(); }

  /// Reads pending frames until would_block, a failure or max_frames_per_call, and updates
  /// the wheel states. now_real_ns [ns, realtime] is only used to note controllers that went
  /// offline (offline_events; their next sample is a baseline). Returns the number of
  /// frames read (data and error frames).
  int processIncoming(int64_t now_real_ns);

  /// Encodes E_D = e_right_V and E_E = e_left_V [V] with the enable flag and each node's
  /// rolling counter, and sends both frames (right first) without blocking. A command that
  /// does not encode (NaN, |E| > kMaxCommandVoltage) sends neither frame: the controllers'
  /// watchdog brakes once its time has passed. sendVoltages(0, 0, false, now) instead turns
  /// both bridges off at once (Enable = 0: the wheels coast, they are not braked; sendCommands()
  /// with Brake = 1 brakes them). A counter
  /// advances only when its frame was sent, so the counters on the bus are consecutive.
  CommandSendResult sendVoltages(double e_right_V, double e_left_V, bool enable,
                                 int64_t now_real_ns) {
    return sendCommands(e_right_V, e_left_V, enable, {{false, false}}, now_real_ns);
  }
  /// sendVoltages() with a Brake flag per wheel (index 0 right, 1 left): Brake = 1 overrides
  /// Enable in the controller (its bridge shorts the motor: a braked wheel).
  CommandSendResult sendCommands(double e_right_V, double e_left_V, bool enable,
                                 const std::array<bool, 2>& brake, int64_t now_real_ns);

  WheelChannelState right() const { return channels_[0].state; }
  WheelChannelState left() const { return channels_[1].state; }
  /// Both controllers online at now_real_ns [ns, realtime].
  bool online(int64_t now_real_ns) const {
    return channels_[0].state.online(now_real_ns) && channels_[1].state.online(now_real_ns);
  }
  /// Another sender put frames on our command ids within bus_conflict_clear_time before
  /// now_real_ns [ns, realtime]: the controllers may be obeying it, not us.
  bool busConflict(int64_t now_real_ns) const;

  /// What processIncoming() does with each data frame received at stamp_real_ns [ns, realtime]
  /// (for tests and the fuzzer: the frame-to-sample path without a socket).
  void processFrame(const CanFrame& frame, int64_t stamp_real_ns) {
    handleFrame(frame, stamp_real_ns);
  }

  MotorDriverStatus status() const;
  const MotorDriverConfig& config() const { return config_; }
  const std::vector<std::string>& configErrors() const { return config_errors_; }

 private:
  void handleFrame(const CanFrame& frame, int64_t stamp_real_ns);
  void reset();
  /// One wheel's controller: what the base knows of it and its receive-side state.
  struct Channel {
    WheelChannelState state;
    bool rebaseline = false;  ///< the next sample is a baseline
    /// The latest rejected sample and how many mutually plausible ones led to it.
    FeedbackReference candidate;
    int candidate_run = 0;
    bool was_online = false;
    uint8_t command_counter = 0;  ///< the counter of the next command frame
  };
  void handleFeedback(Channel& channel, const CanFrame& frame, int64_t stamp_real_ns);
  void handleHeartbeat(Channel& channel, const CanFrame& frame, int64_t stamp_real_ns);
  SendResult countSent(uint8_t& counter, SendResult r);  ///< counts a sent command

  MotorDriverConfig config_;
  std::vector<std::string> config_errors_;
  SocketCan can_;
  std::array<Channel, 2> channels_;  ///< [0] right (D), [1] left (E), as W = [ω_D ω_E]ᵀ
  FeedbackPlausibilityLimits limits_;
  MotorDriverStatus status_;
};

}  // namespace diff_drive_can
