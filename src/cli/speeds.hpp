#pragma once
// The speed vocabulary of the commands (private to src/cli/). Every speed and every end of a
// speed range can be given in either unit:
//
//   --speed-rpm, --speed-rpm-min, --speed-rpm-max   mechanical r/min
//   --speed-pu,  --speed-pu-min,  --speed-pu-max    electrical p.u.: 1 p.u. = 2 pi f_N electrical rad/s
//                                                    = 60 f_N / p mechanical r/min
//
// (p = pmsm.pole_pairs or im.poles / 2, f_N = pmsm.f_N or im.f_N of the effective configuration;
// the Table I IM: 1 p.u. = 1800 r/min). A command may keep an older name beside these (the PMSM
// --speed, --speed-min, --speed-max in p.u.). Two forms of one speed are an InputError naming
// both options; so are the two ends of a range in different units. A grid is a linspace in the
// unit the user gave, converted point by point to the unit of the computation, so outputs in
// the user's unit are exact.
//
//   SpeedOption speed;                                   // registration
//   speed.add_options(cmd, "operating-point speed", "default im.rated_rpm");
//   ...                                                  // in the handler
//   const SpeedConversion c = SpeedConversion::of(motor);
//   const double rpm = speed.resolve(c, motor.rated_rpm, SpeedUnit::rpm).in(SpeedUnit::rpm, c);
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"

namespace obstab::pmsm {
struct MotorParameters;
}
namespace obstab::im {
struct MotorParameters;
}

namespace obstab::cli {

enum class SpeedUnit { pu, rpm };
// Largest speed magnitude a command accepts (electrical p.u.), checked by GivenSpeed::in.
constexpr double kMaxSpeedPu = 1000;

// Largest slip frequency magnitude, in rated electrical frequencies 2 pi f_N (as kMaxSpeedPu).
// InputError "<option> = <value>: must be within +-<limit> rad/s (...)" beyond it.
void require_slip_in_range(const std::string& option, double slip, const im::MotorParameters& motor);
// A slip option's value (rad/s): value as given when the option `given` was given; otherwise value
// is its default for the paper's 60 Hz motor and the result that default scaled to this motor,
// value x im.f_N / 60 Hz (the same fraction of the rated electrical frequency; the paper's motor
// gets value exactly).
double default_slip(double value, const CLI::Option* given, const im::MotorParameters& motor);
// Frequencies of a frequency response or a margin search (rad/s): within kMinFrequencyRatio ..
// kMaxFrequencyRatio times the rated electrical frequency 2 pi f_N; beyond them the loop
// L(jw) = |lambda_r|^2 G'22 (K_P + K_I/(jw)) overflows or is lost in rounding. InputError naming
// the option otherwise.
constexpr double kMinFrequencyRatio = 1e-6;
constexpr double kMaxFrequencyRatio = 1e6;
void require_frequency_in_range(const std::string& option, double w, const im::MotorParameters& motor);

// "p.u." or "r/min".
const char* unit_text(SpeedUnit unit);

// Mechanical r/min per electrical p.u. of one motor: 60 f_N / p.
class SpeedConversion {
 public:
  explicit SpeedConversion(double rpm_per_pu) : rpm_per_pu_(rpm_per_pu) {}
  static SpeedConversion of(const pmsm::MotorParameters& motor);  // 60 pmsm.f_N / pmsm.pole_pairs
  static SpeedConversion of(const im::MotorParameters& motor);    // 60 im.f_N / (im.poles / 2)
  double rpm_per_pu() const { return rpm_per_pu_; }
  // value (in unit from) in unit to; the value itself when the units agree.
  double convert(double value, SpeedUnit from, SpeedUnit to) const;

 private:
  double rpm_per_pu_;
};

// A speed as the user gave it (or its default): the value, its unit and the option naming it.
struct GivenSpeed {
  double value = 0;
  SpeedUnit unit = SpeedUnit::pu;
  std::string option;
  std::string typed;  // the value as typed ("" for a default)
  // The speed in unit_wanted; InputError when the conversion overflows or |speed| > kMaxSpeedPu.
  double in(SpeedUnit unit_wanted, const SpeedConversion& c) const;
};

// One speed: --speed-pu, --speed-rpm and optionally an older name (alias) in one of the units.
class SpeedOption {
 public:
  // what: e.g. "rotor speed"; default_help: e.g. "default im.rated_rpm" ("" = none).
  void add_options(CLI::App& cmd, const std::string& what, const std::string& default_help,
                   const std::string& alias = "", SpeedUnit alias_unit = SpeedUnit::pu,
                   const std::string& suffix = "");
  // The given form; nullopt when none is given. InputError when two are.
  std::optional<GivenSpeed> given() const;
  // The given form or, when none is given, default_value in default_unit.
  GivenSpeed resolve(double default_value, SpeedUnit default_unit) const;
  // The given form; InputError "<first option>: required (or ...)" when none is given.
  GivenSpeed required() const;

 private:
  struct Form {
    std::string name;
    SpeedUnit unit;
    double value = 0;
    CLI::Option* option = nullptr;
  };
  std::vector<Form> forms_;  // alias first, then --speed-pu, --speed-rpm
  std::string default_name(SpeedUnit unit) const;
  friend class SpeedRange;
};

// A speed range: --speed-pu-min/-max, --speed-rpm-min/-max and optionally an older pair in one
// of the units (the PMSM --speed-min/--speed-max in p.u.).
class SpeedRange {
 public:
  struct Resolved {
    GivenSpeed min, max;  // in the same unit
    SpeedUnit unit() const { return min.unit; }
    // core::linspace(min, max, points) in unit(), each point converted to unit_wanted.
    std::vector<double> grid(long points, SpeedUnit unit_wanted, const SpeedConversion& c) const;
    // Point i of that grid, without the vector (the same number as grid(...)[i]).
    double point(long points, std::size_t i, SpeedUnit unit_wanted, const SpeedConversion& c) const;
  };
  // min_what, max_what: e.g. "lowest speed"; min_default, max_default: e.g. "default -1800 r/min".
  void add_options(CLI::App& cmd, const std::string& min_what, const std::string& max_what,
                   const std::string& min_default, const std::string& max_default,
                   const std::string& alias_min = "", const std::string& alias_max = "",
                   SpeedUnit alias_unit = SpeedUnit::pu);
  // The given ends, a missing end from its default (default_min/max in default_unit, converted to
  // the unit of the given end). InputError for two forms of one end or ends in different units.
  // Call require_grid on the result (min.option, max.option name what the user gave).
  Resolved resolve(const SpeedConversion& c, double default_min, double default_max,
                   SpeedUnit default_unit) const;
  // Whether any end is given.
  bool any_given() const;

 private:
  SpeedOption min_, max_;
};

// Damping ratio and natural frequency of a continuous-time pole as MATLAB's damp defines them:
// wn = |p|, zeta = -cos(angle(p)) = -Re(p) / |p|; a pole at the origin has wn = 0, zeta = -1
// (angle(0) = 0).
struct Damping {
  double zeta = -1;
  double wn = 0;
};
Damping pole_damping(std::complex<double> pole);

}  // namespace obstab::cli
