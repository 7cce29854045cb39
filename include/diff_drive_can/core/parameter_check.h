// The one way the package checks a setting and words what is wrong with it. Every validate()
// of a parameter struct and every ROS parameter reader uses it, so every message has one
// format, naming the key the user can edit:
//   "<prefix><name> = <value> must be <rule>"
//   e.g. "/base_controller/linear/x/max_velocity = -1 must be >= 0 (the axis must be able to stop)"
//        "config/robot.yaml: body/mass = nan must be finite"
// The prefix says where the struct's settings live: the resolved ROS namespace with the
// struct's own path ("/robot1/can/"), or a YAML file and its path ("config/robot.yaml: ").
// ROS-free; start-up only (it allocates).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace diff_drive_can {

class ParameterCheck {
 public:
  explicit ParameterCheck(std::string prefix = "") : prefix_(std::move(prefix)) {}

  /// The full key of `name`: prefix + name.
  std::string key(const std::string& name) const { return prefix_ + name; }

  /// Finite and > 0.
  void positive(const std::string& name, double value);
  /// Finite and >= 0.
  void nonNegative(const std::string& name, double value);
  /// Finite and < 0.
  void negative(const std::string& name, double value);
  /// Finite and >= min; `why` (optional) is appended to the rule in parentheses.
  void atLeast(const std::string& name, double value, double min, const std::string& why = "");
  /// Finite and <= max; `why` (optional) is appended to the rule in parentheses.
  void atMost(const std::string& name, double value, double max, const std::string& why = "");
  /// Finite (any sign).
  void finite(const std::string& name, double value);
  /// Not NaN (±inf allowed, e.g. a disabled limit).
  void notNaN(const std::string& name, double value);
  /// An integer in min..max.
  void inRange(const std::string& name, int64_t value, int64_t min, int64_t max);
  /// Any other rule: when !ok, "<key> = <value_text> must be <rule>".
  void require(const std::string& name, const std::string& value_text, bool ok,
               const std::string& rule);
  /// Records "<key> = <value_text> must be <rule>" unconditionally.
  void fail(const std::string& name, const std::string& value_text, const std::string& rule);

  bool ok() const { return errors_.empty(); }
  /// One message per invalid setting, in the order checked.
  const std::vector<std::string>& errors() const { return errors_; }
  /// Appends messages of another check (e.g. a member struct's validate()).
  void append(const std::vector<std::string>& errors);

  /// A number as it appears in the messages ("0.05", "-1", "nan", "inf").
  static std::string text(double value);

 private:
  std::string prefix_;
  std::vector<std::string> errors_;
};

}  // namespace diff_drive_can
