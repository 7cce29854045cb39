// can-utils text format of classic CAN frames (`123#DEADBEEF`) and `candump -L` lines.
#include "diff_drive_can/core/protocol/can_frame_text.h"

#include <cmath>
#include <cstdint>

namespace diff_drive_can {
namespace {

constexpr uint32_t kMaxStandardId = 0x7FF;
constexpr std::size_t kMaxInterfaceLength = 15;  // IFNAMSIZ − 1
constexpr std::size_t kMaxSecondsDigits = 12;    // keeps the seconds exact in a double
constexpr std::size_t kMaxFractionDigits = 9;    // nanoseconds
constexpr const char* kHexDigits = "0123456789ABCDEF";

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }
bool isBlank(char c) { return c == ' ' || c == '\t'; }

/// "(SECONDS.FRACTION)" → seconds; digits only, exact decimal parsing (no locale).
bool parseTimestamp(const std::string& token, double& timestamp) {
  if (token.size() < 5 || token.front() != '(' || token.back() != ')') return false;
  const std::string body = token.substr(1, token.size() - 2);
  const std::size_t dot = body.find('.');
  if (dot == std::string::npos || dot == 0 || dot > kMaxSecondsDigits) return false;
  const std::size_t fraction_digits = body.size() - dot - 1;
  if (fraction_digits == 0 || fraction_digits > kMaxFractionDigits) return false;
  uint64_t seconds = 0;
  for (std::size_t i = 0; i < dot; ++i) {
    if (!isDigit(body[i])) return false;
    seconds = seconds * 10 + static_cast<uint64_t>(body[i] - '0');
  }
  uint64_t fraction = 0, denominator = 1;
  for (std::size_t i = dot + 1; i < body.size(); ++i) {
    if (!isDigit(body[i])) return false;
    fraction = fraction * 10 + static_cast<uint64_t>(body[i] - '0');
    denominator *= 10;
  }
  timestamp = static_cast<double>(seconds) +
              static_cast<double>(fraction) / static_cast<double>(denominator);
  return true;
}

bool validInterface(const std::string& name) {
  if (name.empty() || name.size() > kMaxInterfaceLength) return false;
  for (char c : name) {
    if (isBlank(c) || c == '\n' || c == '\r' || c == '\0') return false;
  }
  return true;
}

}  // namespace

std::string toCanUtilsText(const CanFrame& frame) {
  if (frame.id > kMaxStandardId || frame.dlc > frame.data.size()) return "";
  std::string text;
  text.reserve(4 + 2 * frame.dlc);
  for (int shift = 8; shift >= 0; shift -= 4) text += kHexDigits[(frame.id >> shift) & 0xF];
  text += '#';
  for (std::size_t i = 0; i < frame.dlc; ++i) {
    text += kHexDigits[frame.data[i] >> 4];
    text += kHexDigits[frame.data[i] & 0xF];
  }
  return text;
}

bool parseCanUtilsText(const std::string& text, CanFrame& frame) {
  if (text.size() < 4 || text[3] != '#') return false;
  CanFrame out;
  for (std::size_t i = 0; i < 3; ++i) {
    const int v = hexValue(text[i]);
    if (v < 0) return false;
    out.id = (out.id << 4) | static_cast<uint32_t>(v);
  }
  if (out.id > kMaxStandardId) return false;
  std::size_t pos = 4;
  while (pos < text.size()) {
    if (out.dlc == out.data.size()) return false;  // more than 8 bytes
    if (pos + 1 >= text.size()) return false;      // odd number of hex digits
    const int high = hexValue(text[pos]), low = hexValue(text[pos + 1]);
    if (high < 0 || low < 0) return false;
    out.data[out.dlc++] = static_cast<uint8_t>((high << 4) | low);
    pos += 2;
    // An optional "." separates two bytes; it may neither lead nor trail.
    if (pos < text.size() && text[pos] == '.') {
      if (pos + 1 == text.size()) return false;
      ++pos;
    }
  }
  frame = out;
  return true;
}

std::string toCandumpLine(const CandumpRecord& record) {
  const std::string frame_text = toCanUtilsText(record.frame);
  if (frame_text.empty() || !validInterface(record.interface) || !std::isfinite(record.timestamp) ||
      record.timestamp < 0.0) {
    return "";
  }
  const auto micros = static_cast<uint64_t>(std::llround(record.timestamp * 1e6));
  std::string seconds = std::to_string(micros / 1000000);
  if (seconds.size() < 10) seconds.insert(0, 10 - seconds.size(), '0');  // candump's %010lu
  std::string fraction = std::to_string(micros % 1000000);
  fraction.insert(0, 6 - fraction.size(), '0');
  std::string line = "(" + seconds + "." + fraction + ") " + record.interface + " " + frame_text;
  if (record.direction == 'R' || record.direction == 'T') {
    line += ' ';
    line += record.direction;
  } else if (record.direction != '\0') {
    return "";
  }
  return line;
}

bool parseCandumpLine(const std::string& line, CandumpRecord& record) {
  std::size_t end = line.size();
  while (end > 0 && (isBlank(line[end - 1]) || line[end - 1] == '\n' || line[end - 1] == '\r')) {
    --end;
  }
  const std::string body = line.substr(0, end);
  const std::size_t first_space = body.find(' ');
  if (first_space == std::string::npos) return false;
  const std::size_t second_space = body.find(' ', first_space + 1);
  if (second_space == std::string::npos) return false;
  CandumpRecord out;
  if (!parseTimestamp(body.substr(0, first_space), out.timestamp)) return false;
  out.interface = body.substr(first_space + 1, second_space - first_space - 1);
  if (!validInterface(out.interface)) return false;
  std::string frame_text = body.substr(second_space + 1);
  const std::size_t third_space = frame_text.find(' ');
  if (third_space != std::string::npos) {
    const std::string flag = frame_text.substr(third_space + 1);
    if (flag != "R" && flag != "T") return false;
    out.direction = flag[0];
    frame_text.resize(third_space);
  }
  if (!parseCanUtilsText(frame_text, out.frame)) return false;
  record = out;
  return true;
}

}  // namespace diff_drive_can
