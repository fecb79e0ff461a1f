#pragma once
// Helpers shared by src/tune/*.cpp (the tuner and the pmsm and im tuning problems).
// Internal: not installed.
#include <string>
#include <vector>

#include "obstab/core/frequency_response.hpp"

namespace obstab::tune::detail {

/// "a, b, c": parameter names for messages.
inline std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// n points from lo to hi (core::linspace), or {lo} alone for n = 1.
inline std::vector<double> grid_of(double lo, double hi, int n) {
  return n == 1 ? std::vector<double>{lo} : core::linspace(lo, hi, n);
}

}  // namespace obstab::tune::detail
