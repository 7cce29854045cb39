// doc/diff_drive_can.dbc against the C++ codec: the DBC is the source of truth for the signal
// layout (house style 8), so for every message and signal this test encodes values with the
// C++ encoder and reads the bits back with the DBC's start bit, length, byte order, sign,
// factor and offset — and the other way round, packs bits by the DBC and decodes them in
// C++. A DBC that disagrees with the code (or a signal one side has and the other lacks)
// fails here. IDs, DLCs, node names, min/max limits and the State value table are checked
// too.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "diff_drive_can/core/protocol/can_protocol.h"

using namespace diff_drive_can;
using namespace diff_drive_can::protocol;

namespace {

constexpr const char* kDbcPath = PACKAGE_SOURCE_DIR "/doc/diff_drive_can.dbc";
constexpr double kPhysTol = 1e-9;  ///< DBC vs. C++ physical value, both exact decimals [unit]
constexpr int kRandomTrials = 500;

struct DbcSignal {
  std::string name;
  int start_bit = 0;  ///< Intel: position of the LSB in the little-endian payload
  int length = 0;     ///< [bit]
  bool little_endian = true;
  bool is_signed = false;
  double factor = 1.0;          ///< [unit/bit]
  double offset = 0.0;          ///< [unit]
  double min = 0.0, max = 0.0;  ///< physical range [unit]
  std::string unit;
};

struct DbcMessage {
  uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::string transmitter;
  std::vector<DbcSignal> signals;
};

struct Dbc {
  std::vector<std::string> nodes;
  std::vector<DbcMessage> messages;
  std::map<std::pair<uint32_t, std::string>, std::map<long, std::string>> value_tables;
  int unparsed_signal_lines = 0;
};

/// A small parser for the subset of DBC this package writes: BU_, BO_, SG_ (no multiplexing)
/// and VAL_. An SG_ line it cannot read is counted, so the test fails rather than skips it.
Dbc parseDbc(std::istream& in) {
  static const std::regex bu(R"re(^BU_\s*:\s*(.*)$)re");
  static const std::regex bo(R"re(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$)re");
  static const std::regex sg(
      R"re(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,()]+),([^,()]+)\)\s*)re"
      R"re(\[([^|\]]+)\|([^|\]]+)\]\s*"([^"]*)"\s+.*$)re");
  static const std::regex val(R"re(^VAL_\s+(\d+)\s+(\w+)\s+(.*);\s*$)re");
  static const std::regex val_entry(R"re((-?\d+)\s+"([^"]*)")re");
  Dbc dbc;
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (std::regex_match(line, m, bu)) {
      std::istringstream names(m[1].str());
      for (std::string n; names >> n;) dbc.nodes.push_back(n);
    } else if (std::regex_match(line, m, bo)) {
      DbcMessage msg;
      msg.id = static_cast<uint32_t>(std::stoul(m[1].str()));
      msg.name = m[2].str();
      msg.dlc = std::stoi(m[3].str());
      msg.transmitter = m[4].str();
      dbc.messages.push_back(msg);
    } else if (line.find(" SG_ ") == 0 || line.find("\tSG_ ") == 0) {
      if (!std::regex_match(line, m, sg) || dbc.messages.empty()) {
        ++dbc.unparsed_signal_lines;
        ADD_FAILURE() << "cannot parse: " << line;
        continue;
      }
      DbcSignal s;
      s.name = m[1].str();
      s.start_bit = std::stoi(m[2].str());
      s.length = std::stoi(m[3].str());
      s.little_endian = m[4].str() == "1";
      s.is_signed = m[5].str() == "-";
      s.factor = std::stod(m[6].str());
      s.offset = std::stod(m[7].str());
      s.min = std::stod(m[8].str());
      s.max = std::stod(m[9].str());
      s.unit = m[10].str();
      dbc.messages.back().signals.push_back(s);
    } else if (std::regex_match(line, m, val)) {
      auto& table = dbc.value_tables[{static_cast<uint32_t>(std::stoul(m[1].str())), m[2].str()}];
      const std::string entries = m[3].str();
      for (auto it = std::sregex_iterator(entries.begin(), entries.end(), val_entry);
           it != std::sregex_iterator(); ++it) {
        table[std::stol((*it)[1].str())] = (*it)[2].str();
      }
    }
  }
  return dbc;
}

const Dbc& dbc() {
  static const Dbc parsed = [] {
    std::ifstream in(kDbcPath);
    EXPECT_TRUE(in.good()) << "cannot open " << kDbcPath;
    return parseDbc(in);
  }();
  return parsed;
}

uint64_t payloadOf(const CanFrame& f) {
  uint64_t p = 0;
  for (std::size_t i = 0; i < f.data.size(); ++i) p |= static_cast<uint64_t>(f.data[i]) << (8 * i);
  return p;
}

uint64_t maskOf(const DbcSignal& s) {
  return (s.length == 64 ? ~uint64_t{0} : ((uint64_t{1} << s.length) - 1)) << s.start_bit;
}

/// Raw value of an Intel signal: bits start..start+length−1 of the little-endian payload,
/// sign-extended when the DBC says '-'.
int64_t extractRaw(const CanFrame& f, const DbcSignal& s) {
  const uint64_t bits = (payloadOf(f) & maskOf(s)) >> s.start_bit;
  if (s.is_signed && (bits >> (s.length - 1)) & 1) {
    return static_cast<int64_t>(bits) - (int64_t{1} << s.length);
  }
  return static_cast<int64_t>(bits);
}

void insertRaw(CanFrame& f, const DbcSignal& s, int64_t raw) {
  const uint64_t bits = (static_cast<uint64_t>(raw) << s.start_bit) & maskOf(s);
  const uint64_t p = (payloadOf(f) & ~maskOf(s)) | bits;
  for (std::size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<uint8_t>(p >> (8 * i));
}

/// Physical value = raw · factor + offset (the DBC's linear conversion).
double physOf(const DbcSignal& s, int64_t raw) {
  return static_cast<double>(raw) * s.factor + s.offset;
}

/// Raw limits of a signal: its DBC [min, max] converted back to bits.
int64_t rawMin(const DbcSignal& s) { return std::llround((s.min - s.offset) / s.factor); }
int64_t rawMax(const DbcSignal& s) { return std::llround((s.max - s.offset) / s.factor); }

// The C++ side, seen as signal name → physical value, one binding per frame type.
using Values = std::map<std::string, double>;

struct Binding {
  FrameType type;
  const char* name_prefix;  ///< DBC message name = prefix + "_" + node id
  std::function<CodecStatus(uint8_t, const Values&, CanFrame&)> encode;
  std::function<CodecStatus(const CanFrame&, uint8_t, Values&)> decode;
  std::set<std::string> signal_names;
  std::set<std::string> range_checked;  ///< signals whose DBC min/max the encoder enforces
};

struct Bit {
  const char* suffix;
  uint8_t mask;
};
const std::vector<Bit> kStatusBits = {
    {"Enabled", kStatusEnabled},           {"Watchdog", kStatusWatchdog},
    {"Saturated", kStatusSaturated},       {"Overcurrent", kStatusOvercurrent},
    {"Undervoltage", kStatusUndervoltage}, {"Fault", kStatusFault}};

uint8_t bitsFrom(const Values& v, const std::string& prefix) {
  uint8_t bits = 0;
  for (const Bit& b : kStatusBits) {
    if (v.at(prefix + b.suffix) != 0.0) bits |= b.mask;
  }
  return bits;
}

void bitsTo(uint8_t bits, const std::string& prefix, Values& v) {
  for (const Bit& b : kStatusBits) v[prefix + b.suffix] = (bits & b.mask) ? 1.0 : 0.0;
}

std::set<std::string> withBits(std::set<std::string> names, const std::string& prefix) {
  for (const Bit& b : kStatusBits) names.insert(prefix + b.suffix);
  return names;
}

const std::vector<Binding>& bindings() {
  static const std::vector<Binding> all = {
      {FrameType::command,
       "MotorCommand",
       [](uint8_t node, const Values& v, CanFrame& f) {
         VoltageCommand c;
         c.voltage = v.at("Voltage");
         c.enable = v.at("Enable") != 0.0;
         c.brake = v.at("Brake") != 0.0;
         c.counter = static_cast<uint8_t>(v.at("Counter"));
         return encodeCommand(node, c, f);
       },
       [](const CanFrame& f, uint8_t node, Values& v) {
         VoltageCommand c;
         const CodecStatus s = decodeCommand(f, node, c);
         v = {{"Voltage", c.voltage},
              {"Enable", c.enable},
              {"Brake", c.brake},
              {"Counter", c.counter}};
         return s;
       },
       {"Voltage", "Enable", "Brake", "Counter"},
       {"Voltage"}},
      {FrameType::feedback,
       "EncoderFeedback",
       [](uint8_t node, const Values& v, CanFrame& f) {
         EncoderFeedback fb;
         fb.ticks = static_cast<int32_t>(v.at("Ticks"));
         fb.current = v.at("Current");
         fb.status = bitsFrom(v, "Status");
         fb.counter = static_cast<uint8_t>(v.at("Counter"));
         return encodeFeedback(node, fb, f);
       },
       [](const CanFrame& f, uint8_t node, Values& v) {
         EncoderFeedback fb;
         const CodecStatus s = decodeFeedback(f, node, fb);
         v = {{"Ticks", fb.ticks}, {"Current", fb.current}, {"Counter", fb.counter}};
         bitsTo(fb.status, "Status", v);
         return s;
       },
       withBits({"Ticks", "Current", "Counter"}, "Status"),
       {"Current"}},
      {FrameType::heartbeat,
       "Heartbeat",
       [](uint8_t node, const Values& v, CanFrame& f) {
         Heartbeat hb;
         // Via int, so that −1 becomes 255 (defined) and is refused as out_of_range.
         const int state = static_cast<int>(v.at("State"));
         hb.state = static_cast<HeartbeatState>(static_cast<uint8_t>(state));
         hb.errors = bitsFrom(v, "Latched");
         hb.supply_voltage = v.at("SupplyVoltage");
         return encodeHeartbeat(node, hb, f);
       },
       [](const CanFrame& f, uint8_t node, Values& v) {
         Heartbeat hb;
         const CodecStatus s = decodeHeartbeat(f, node, hb);
         v = {{"State", static_cast<double>(hb.state)}, {"SupplyVoltage", hb.supply_voltage}};
         bitsTo(hb.errors, "Latched", v);
         return s;
       },
       withBits({"State", "SupplyVoltage"}, "Latched"),
       {"State", "SupplyVoltage"}},
  };
  return all;
}

const Binding* bindingFor(FrameType type) {
  for (const Binding& b : bindings()) {
    if (b.type == type) return &b;
  }
  return nullptr;
}

std::mt19937& rng() {
  static std::mt19937 gen(1793);
  return gen;
}
int64_t uniformRaw(const DbcSignal& s) {
  return std::uniform_int_distribution<int64_t>(rawMin(s), rawMax(s))(rng());
}

/// Raw values to try for every signal: its two limits, zero if inside, then random.
std::vector<std::map<std::string, int64_t>> rawSamples(const DbcMessage& msg) {
  std::vector<std::map<std::string, int64_t>> samples(3 + kRandomTrials);
  for (const DbcSignal& s : msg.signals) {
    samples[0][s.name] = rawMin(s);
    samples[1][s.name] = rawMax(s);
    samples[2][s.name] = std::max<int64_t>(rawMin(s), std::min<int64_t>(0, rawMax(s)));
    for (int k = 0; k < kRandomTrials; ++k) samples[3 + k][s.name] = uniformRaw(s);
  }
  return samples;
}

}  // namespace

TEST(CanDbc, ParsesAndDeclaresTheNodes) {
  ASSERT_EQ(dbc().unparsed_signal_lines, 0);
  const std::vector<std::string> expected = {"Base", "MotorController_1", "MotorController_2"};
  EXPECT_EQ(dbc().nodes, expected);
}

TEST(CanDbc, MessagesHaveTheCodesIdsDlcsAndTransmitters) {
  // Three frame types × nodes 1 (right, D) and 2 (left, E) = 6 messages.
  ASSERT_EQ(dbc().messages.size(), 6u);
  std::set<uint32_t> seen;
  for (const DbcMessage& msg : dbc().messages) {
    SCOPED_TRACE(msg.name);
    FrameType type;
    uint8_t node = 0;
    ASSERT_EQ(parseFrameId(msg.id, type, node), CodecStatus::ok) << std::hex << msg.id;
    EXPECT_TRUE(node == 1 || node == 2);
    EXPECT_EQ(msg.id, frameId(type, node));
    const Binding* b = bindingFor(type);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(msg.name, std::string(b->name_prefix) + "_" + std::to_string(node));
    const int expected_dlc = type == FrameType::command    ? kCommandDlc
                             : type == FrameType::feedback ? kFeedbackDlc
                                                           : kHeartbeatDlc;
    EXPECT_EQ(msg.dlc, expected_dlc);
    EXPECT_EQ(msg.transmitter, type == FrameType::command
                                   ? std::string("Base")
                                   : "MotorController_" + std::to_string(node));
    seen.insert(msg.id);
  }
  EXPECT_EQ(seen, (std::set<uint32_t>{0x201, 0x202, 0x181, 0x182, 0x701, 0x702}));
}

TEST(CanDbc, SignalsAreTheCodesAndFitTheirFrame) {
  for (const DbcMessage& msg : dbc().messages) {
    SCOPED_TRACE(msg.name);
    FrameType type;
    uint8_t node = 0;
    ASSERT_EQ(parseFrameId(msg.id, type, node), CodecStatus::ok);
    std::set<std::string> names;
    uint64_t used = 0;
    for (const DbcSignal& s : msg.signals) {
      SCOPED_TRACE(s.name);
      names.insert(s.name);
      EXPECT_TRUE(s.little_endian) << "the protocol is Intel byte order (@1)";
      ASSERT_GT(s.length, 0);
      ASSERT_LE(s.start_bit + s.length, 8 * msg.dlc) << "signal beyond the DLC";
      EXPECT_EQ(used & maskOf(s), 0u) << "overlaps another signal";
      used |= maskOf(s);
      EXPECT_GT(s.factor, 0.0);
      EXPECT_LE(s.min, s.max);
      // [min, max] must be representable in the signal's bits.
      const int64_t lo = s.is_signed ? -(int64_t{1} << (s.length - 1)) : 0;
      const int64_t hi =
          s.is_signed ? (int64_t{1} << (s.length - 1)) - 1 : (int64_t{1} << s.length) - 1;
      EXPECT_GE(rawMin(s), lo);
      EXPECT_LE(rawMax(s), hi);
    }
    EXPECT_EQ(names, bindingFor(type)->signal_names) << "DBC and C++ have different signals";
  }
}

TEST(CanDbc, UnitsAndScalesMatchTheHeader) {
  for (const DbcMessage& msg : dbc().messages) {
    for (const DbcSignal& s : msg.signals) {
      SCOPED_TRACE(msg.name + "." + s.name);
      if (s.name == "Voltage") {
        EXPECT_EQ(s.unit, "V");
        EXPECT_DOUBLE_EQ(s.factor, kVoltageScale);
        EXPECT_DOUBLE_EQ(s.max, kMaxCommandVoltage);
        EXPECT_DOUBLE_EQ(s.min, -kMaxCommandVoltage);
      } else if (s.name == "Current") {
        EXPECT_EQ(s.unit, "A");
        EXPECT_DOUBLE_EQ(s.factor, kCurrentScale);
        EXPECT_DOUBLE_EQ(s.min, kMinCurrent);
        EXPECT_DOUBLE_EQ(s.max, kMaxCurrent);
      } else if (s.name == "SupplyVoltage") {
        EXPECT_EQ(s.unit, "V");
        EXPECT_DOUBLE_EQ(s.factor, kSupplyVoltageScale);
        EXPECT_DOUBLE_EQ(s.min, 0.0);
        EXPECT_DOUBLE_EQ(s.max, kMaxSupplyVoltage);
      } else if (s.name == "Ticks") {
        EXPECT_EQ(s.unit, "tick");
      }
      EXPECT_DOUBLE_EQ(s.offset, 0.0);
    }
  }
}

TEST(CanDbc, CppEncoderAgreesWithDbcLayout) {
  for (const DbcMessage& msg : dbc().messages) {
    SCOPED_TRACE(msg.name);
    FrameType type;
    uint8_t node = 0;
    ASSERT_EQ(parseFrameId(msg.id, type, node), CodecStatus::ok);
    const Binding& b = *bindingFor(type);
    uint64_t dbc_bits = 0;
    for (const DbcSignal& s : msg.signals) dbc_bits |= maskOf(s);
    for (const auto& raws : rawSamples(msg)) {
      Values sent;
      for (const DbcSignal& s : msg.signals) sent[s.name] = physOf(s, raws.at(s.name));
      CanFrame f;
      ASSERT_EQ(b.encode(node, sent, f), CodecStatus::ok);
      EXPECT_EQ(f.id, msg.id);
      ASSERT_EQ(f.dlc, msg.dlc);
      for (const DbcSignal& s : msg.signals) {
        EXPECT_EQ(extractRaw(f, s), raws.at(s.name)) << s.name;
        EXPECT_NEAR(physOf(s, extractRaw(f, s)), sent.at(s.name), kPhysTol) << s.name;
      }
      EXPECT_EQ(payloadOf(f) & ~dbc_bits, 0u) << "the encoder wrote bits the DBC does not define";
    }
  }
}

TEST(CanDbc, DbcLayoutDecodesWithCppDecoder) {
  for (const DbcMessage& msg : dbc().messages) {
    SCOPED_TRACE(msg.name);
    FrameType type;
    uint8_t node = 0;
    ASSERT_EQ(parseFrameId(msg.id, type, node), CodecStatus::ok);
    const Binding& b = *bindingFor(type);
    for (const auto& raws : rawSamples(msg)) {
      CanFrame f;
      f.id = msg.id;
      f.dlc = static_cast<uint8_t>(msg.dlc);
      for (const DbcSignal& s : msg.signals) insertRaw(f, s, raws.at(s.name));
      Values got;
      ASSERT_EQ(b.decode(f, node, got), CodecStatus::ok);
      for (const DbcSignal& s : msg.signals) {
        EXPECT_NEAR(got.at(s.name), physOf(s, raws.at(s.name)), kPhysTol) << s.name;
      }
    }
  }
}

TEST(CanDbc, EncoderEnforcesTheDbcLimits) {
  // One LSB beyond the DBC's min or max is out_of_range in C++, the limits themselves are ok.
  for (const DbcMessage& msg : dbc().messages) {
    FrameType type;
    uint8_t node = 0;
    ASSERT_EQ(parseFrameId(msg.id, type, node), CodecStatus::ok);
    const Binding& b = *bindingFor(type);
    for (const DbcSignal& s : msg.signals) {
      if (b.range_checked.count(s.name) == 0) continue;
      SCOPED_TRACE(msg.name + "." + s.name);
      Values v;
      for (const DbcSignal& other : msg.signals) v[other.name] = physOf(other, 0);
      CanFrame f;
      for (double limit : {s.min, s.max}) {
        v[s.name] = limit;
        EXPECT_EQ(b.encode(node, v, f), CodecStatus::ok) << limit;
      }
      v[s.name] = s.min - s.factor;
      EXPECT_EQ(b.encode(node, v, f), CodecStatus::out_of_range);
      v[s.name] = s.max + s.factor;
      EXPECT_EQ(b.encode(node, v, f), CodecStatus::out_of_range);
    }
  }
}

TEST(CanDbc, StateValueTableNamesTheControllerStates) {
  for (uint32_t id : {0x701u, 0x702u}) {
    const auto it = dbc().value_tables.find({id, "State"});
    ASSERT_NE(it, dbc().value_tables.end()) << std::hex << id;
    // 0 boot, 1 disabled, 2 enabled, 3 fault — exactly the enum and its toString.
    ASSERT_EQ(it->second.size(), 4u);
    for (const auto& [value, label] : it->second) {
      EXPECT_EQ(label, toString(static_cast<HeartbeatState>(value))) << value;
    }
  }
  for (uint32_t id : {0x201u, 0x202u}) {
    EXPECT_EQ(dbc().value_tables.count({id, "Enable"}), 1u);
    EXPECT_EQ(dbc().value_tables.count({id, "Brake"}), 1u);
  }
}
