// The can-utils text format of a classic CAN frame, `201#DC050100`: what `candump -L` writes
// after the timestamp and interface, and what `cansend` reads. Used by logs, fixtures and
// tools (house style 8). Pure string functions, no sockets; they allocate, so they belong in
// tools and tests, not in the control loop.
//
//   frame      := ID "#" DATA           ID: exactly 3 hex digits, ≤ 7FF (standard 11-bit)
//   DATA       := { BYTE [ "." ] }      0..8 bytes of 2 hex digits, optional "." between bytes
//   candump -L := "(" SECONDS "." FRACTION ")" " " IFACE " " frame [ " " ( "R" | "T" ) ]
//
// The optional direction flag is what `candump -L -x` and `asc2log` append: R received,
// T transmitted by this host.
//
// Not accepted (not used by this protocol): extended 29-bit IDs (8 digits), remote frames
// (`123#R`), CAN FD (`123##…`), the len8_dlc suffix (`_X`).
#pragma once

#include <string>

#include "diff_drive_can/core/protocol/can_protocol.h"

namespace diff_drive_can {

/// One line of a `candump -L` log.
struct CandumpRecord {
  double timestamp = 0.0;  ///< kernel receive time [s] since the Unix epoch
  std::string interface;   ///< e.g. "can0", "vcan0" (1..15 characters, no blanks)
  CanFrame frame;
  char direction = '\0';  ///< 'R' received, 'T' transmitted, '\0' not logged
};

/// `ID#DATA` with upper-case hex, e.g. "201#DC050100"; "" when the frame has id > 0x7FF or
/// dlc > 8 (not representable as a standard frame).
std::string toCanUtilsText(const CanFrame& frame);
/// Parses `ID#DATA` (upper- or lower-case hex); false on any deviation from the grammar,
/// with `frame` left unchanged. Bytes beyond the dlc are zero.
bool parseCanUtilsText(const std::string& text, CanFrame& frame);

/// `(1700000000.123456) vcan0 201#DC050100` (timestamp rounded to the microsecond, as
/// candump writes it, then " R" or " T" when direction is set); "" when the frame, interface,
/// timestamp or direction is not representable.
std::string toCandumpLine(const CandumpRecord& record);
/// Parses one `candump -L` line; trailing blanks and a line end ("\n", "\r\n") are accepted.
/// False on any other deviation, with `record` left unchanged.
bool parseCandumpLine(const std::string& line, CandumpRecord& record);

}  // namespace diff_drive_can
