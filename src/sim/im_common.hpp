#pragma once
// Helpers shared by the IM drive's sources (src/sim/im_*.cpp); not installed.
#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Core>

#include "obstab/constants.hpp"

namespace obstab::sim::im_detail {

inline bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
// A number in a scenario description, rounded to 10 significant digits for reading ("-175", not
// the round trip of 100 * -1.7499999999999998); error messages use obstab::format_value instead,
// which quotes the value exactly as given.
inline std::string describe_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

inline double rpm_to_rad_s(double rpm) { return rpm * 2.0 * pi<double> / 60.0; }
inline double rad_s_to_rpm(double w) { return w * 60.0 / (2.0 * pi<double>); }

// 2-D rotation by angle (stationary <-> rotor-flux frame).
inline Eigen::Vector2d rotate(const Eigen::Vector2d& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v(0) - s * v(1), s * v(0) + c * v(1)};
}

}  // namespace obstab::sim::im_detail
