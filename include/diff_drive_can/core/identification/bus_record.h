// An identification record from the bus itself: every command and feedback frame of a run with
// its kernel stamp (a `candump -L` log, written by bus_recorder beside can_driver), turned into
// the voltage and encoder samples identify() fits. The ROS topics excite records are stamped
// two hand-offs before the frames reach the bus (p99 33 ms inside user-mode-linux): errors in
// variables that shrink M (doc/identification.md). Here:
//   voltages: each command frame (0x200 + id) at its stamp, the time it was on the bus (a local
//             socket sees the sender's frame looped back as it is sent, or, on adapters with
//             TX echo, as it left); E = voltage if Enable and not Brake, else 0 (a braking
//             bridge shorts the armature: 0 V);
//   encoders: each feedback frame (0x180 + id) timed by its controller's counter clock, not by
//             its receive stamp (which is late by the send delay, bursts, a loaded host): per
//             wheel and per segment (split at receive gaps longer than `gap`), the unwrapped
//             counter n, T̂ = LS slope of the lower envelope of the stamps t_r on n (the least
//             delayed frame of every 32), the floor a = min(t_r − T̂·n), and
//             the sample time t_s = a + T̂·n (the frames with the least delay define it). The
//             counter advances per frame *sent*: where a controller skipped frames (a blocked
//             transmitter, a schedule restarted after a stall) the least delay of the frames
//             after it steps up by whole periods; those frames are re-indexed by the step
//             (windows of 32 frames and 0.25 s of receive time each side: a burst arrives at
//             one instant with its last frame on time, a pause keeps every later frame late),
//             and each stretch between pauses gets its own floor;
//             the left wheel's angle is interpolated linearly to the right wheel's sample times.
// Pure: records in, samples out; allocates (an offline tool's input, not the loop).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "diff_drive_can/core/identification/identification.h"
#include "diff_drive_can/core/protocol/can_frame_text.h"

namespace diff_drive_can {

struct BusRecordParameters {
  uint8_t right_node_id = 1;                    ///< can/right_node_id
  uint8_t left_node_id = 2;                     ///< can/left_node_id
  std::array<double, 2> ticks_per_rad{{0, 0}};  ///< encoder ticks per wheel radian (right, left)
  double gap = 0.25;                     ///< [s] a receive gap longer than this splits a segment
  std::size_t min_segment_samples = 20;  ///< shorter segments are dropped (no clock fit)
};

/// What the record held and how its clocks fitted, per wheel (0 right, 1 left).
struct BusRecordStats {
  std::size_t command_frames = 0, feedback_frames = 0, other_frames = 0;
  std::array<std::size_t, 2> segments{{0, 0}};
  std::array<double, 2> period{{0, 0}};       ///< T̂ of the longest segment [s]
  std::array<double, 2> delay_p99{{0, 0}};    ///< receive stamp − sample time, 99th pct. [s]
  std::array<std::size_t, 2> pauses{{0, 0}};  ///< counter pauses re-indexed
  std::size_t paired = 0;                     ///< encoder samples with both wheels
};

struct BusRecord {
  std::vector<EncoderSample> encoders;  ///< t [s] since the first frame
  std::vector<VoltageSample> voltages;  ///< t [s] since the first frame
  BusRecordStats stats;
};

/// The record of `frames` (in file order, stamps in seconds since the epoch).
/// @pre params.ticks_per_rad both > 0.
BusRecord busRecord(const std::vector<CandumpRecord>& frames, const BusRecordParameters& params);

}  // namespace diff_drive_can
