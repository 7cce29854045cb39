// One check helper family, one message format: see parameter_check.h.
#include "diff_drive_can/core/parameter_check.h"

#include <cmath>
#include <sstream>

namespace diff_drive_can {

std::string ParameterCheck::text(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

void ParameterCheck::fail(const std::string& name, const std::string& value_text,
                          const std::string& rule) {
  errors_.push_back(key(name) + " = " + value_text + " must be " + rule);
}

void ParameterCheck::require(const std::string& name, const std::string& value_text, bool ok,
                             const std::string& rule) {
  if (!ok) fail(name, value_text, rule);
}

void ParameterCheck::finite(const std::string& name, double value) {
  require(name, text(value), std::isfinite(value), "finite");
}

void ParameterCheck::notNaN(const std::string& name, double value) {
  require(name, text(value), !std::isnan(value), "a number");
}

namespace {

std::string withReason(const std::string& rule, const std::string& why) {
  return why.empty() ? rule : rule + " (" + why + ")";
}

}  // namespace

void ParameterCheck::atLeast(const std::string& name, double value, double min,
                             const std::string& why) {
  if (!std::isfinite(value)) return finite(name, value);
  require(name, text(value), value >= min, withReason(">= " + text(min), why));
}

void ParameterCheck::atMost(const std::string& name, double value, double max,
                            const std::string& why) {
  if (!std::isfinite(value)) return finite(name, value);
  require(name, text(value), value <= max, withReason("<= " + text(max), why));
}

void ParameterCheck::positive(const std::string& name, double value) {
  if (!std::isfinite(value)) return finite(name, value);
  require(name, text(value), value > 0.0, "> 0");
}

void ParameterCheck::nonNegative(const std::string& name, double value) {
  atLeast(name, value, 0.0);
}

void ParameterCheck::negative(const std::string& name, double value) {
  if (!std::isfinite(value)) return finite(name, value);
  require(name, text(value), value < 0.0, "< 0");
}

void ParameterCheck::inRange(const std::string& name, int64_t value, int64_t min, int64_t max) {
  require(name, std::to_string(value), value >= min && value <= max,
          "in " + std::to_string(min) + ".." + std::to_string(max));
}

void ParameterCheck::append(const std::vector<std::string>& errors) {
  errors_.insert(errors_.end(), errors.begin(), errors.end());
}

}  // namespace diff_drive_can
