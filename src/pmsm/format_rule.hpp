#pragma once
// Private helpers for the one-line validation messages "key = value: rule (unit)".
#include <cmath>
#include <string>

#include "obstab/error.hpp"

namespace obstab::pmsm::detail {

// The shared "key = value: rule" form of obstab/error.hpp.
inline std::string rule(const std::string& key, double value, const std::string& text) {
  return rule_message(key, value, text);
}
inline std::string rule(const std::string& key, int value, const std::string& text) {
  return rule_message(key, value, text);
}
// "" when value is finite and > 0, else the message.
inline std::string positive(const std::string& key, double value, const std::string& unit) {
  if (!std::isfinite(value)) return rule(key, value, "must be finite (" + unit + ")");
  if (!(value > 0)) return rule(key, value, "must be > 0 (" + unit + ")");
  return "";
}
inline std::string non_negative(const std::string& key, double value, const std::string& unit) {
  if (!std::isfinite(value)) return rule(key, value, "must be finite (" + unit + ")");
  if (!(value >= 0)) return rule(key, value, "must be >= 0 (" + unit + ")");
  return "";
}
inline std::string finite(const std::string& key, double value, const std::string& unit) {
  if (!std::isfinite(value)) return rule(key, value, "must be finite (" + unit + ")");
  return "";
}

}  // namespace obstab::pmsm::detail
