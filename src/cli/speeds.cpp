// See speeds.hpp.
#include "speeds.hpp"

#include <cmath>

#include <fmt/format.h>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/scan.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/pmsm/motor.hpp"

namespace obstab::cli {

const char* unit_text(SpeedUnit unit) { return unit == SpeedUnit::pu ? "p.u." : "r/min"; }

SpeedConversion SpeedConversion::of(const pmsm::MotorParameters& motor) {
  return SpeedConversion(60.0 * motor.f_N / motor.pole_pairs);
}

SpeedConversion SpeedConversion::of(const im::MotorParameters& motor) {
  return SpeedConversion(60.0 * motor.f_N / motor.pole_pairs());
}

double SpeedConversion::convert(double value, SpeedUnit from, SpeedUnit to) const {
  if (from == to) return value;
  return from == SpeedUnit::pu ? value * rpm_per_pu_ : value / rpm_per_pu_;
}

double GivenSpeed::in(SpeedUnit unit_wanted, const SpeedConversion& c) const {
  const double v = c.convert(value, unit, unit_wanted);
  if (!std::isfinite(v))
    throw InputError(fmt::format("{} = {}: must be finite in {} too ({} r/min per p.u.)", option,
                                 typed.empty() ? fmt::format("{}", value) : typed, unit_text(unit_wanted),
                                 c.rpm_per_pu()));
  const double pu = c.convert(value, unit, SpeedUnit::pu);
  if (!(std::abs(pu) <= kMaxSpeedPu))
    throw InputError(
        fmt::format("{} = {}: must be within +-{} p.u. (+-{} r/min for this motor; no drive runs "
                    "faster, and beyond it the models lose their precision or overflow)",
                    option, typed.empty() ? fmt::format("{}", value) : typed, kMaxSpeedPu,
                    kMaxSpeedPu * c.rpm_per_pu()));
  return v;
}

void require_slip_in_range(const std::string& option, double slip, const im::MotorParameters& motor) {
  // No drive runs at slips beyond kMaxSpeedPu rated electrical frequencies, and the model loses its
  // precision there (the verdicts would be rounding noise).
  const double limit = kMaxSpeedPu * motor.rated_omega_e();
  if (!(std::abs(slip) <= limit))
    throw InputError(
        fmt::format("{} = {}: must be within +-{} rad/s ({} times the rated electrical frequency "
                    "2 pi f_N of this motor; beyond it the model loses its precision)",
                    option, format_value(slip), format_value(limit), kMaxSpeedPu));
}

double default_slip(double value, const CLI::Option* given, const im::MotorParameters& motor) {
  if (given != nullptr && given->count() > 0) return value;
  return value * motor.f_N / 60.0;
}

void require_frequency_in_range(const std::string& option, double w, const im::MotorParameters& motor) {
  const double lo = kMinFrequencyRatio * motor.rated_omega_e(),
               hi = kMaxFrequencyRatio * motor.rated_omega_e();
  if (!(w >= lo && w <= hi))
    throw InputError(
        fmt::format("{} = {}: must be within {} .. {} rad/s ({} .. {} times the rated electrical "
                    "frequency 2 pi f_N of this motor; beyond them the loop overflows or is lost "
                    "in rounding)",
                    option, format_value(w), format_value(lo), format_value(hi),
                    format_value(kMinFrequencyRatio), format_value(kMaxFrequencyRatio)));
}

namespace {

std::string unit_help(SpeedUnit unit) {
  return unit == SpeedUnit::pu ? "electrical p.u., 1 p.u. = 2 pi f_N rad/s = 60 f_N / pole pairs r/min"
                               : "mechanical r/min";
}

std::string help_text(const std::string& what, SpeedUnit unit, const std::string& default_help) {
  return fmt::format("{} ({}){}", what, unit_help(unit), default_help.empty() ? "" : "; " + default_help);
}

std::string as_typed(const CLI::Option* option) {
  const auto& r = option->results();
  return r.empty() ? std::string() : r.back();
}

}  // namespace

void SpeedOption::add_options(CLI::App& cmd, const std::string& what, const std::string& default_help,
                              const std::string& alias, SpeedUnit alias_unit, const std::string& suffix) {
  forms_.clear();
  forms_.reserve(3);  // the options keep pointers to the values
  if (!alias.empty()) forms_.push_back({alias, alias_unit, 0.0, nullptr});
  forms_.push_back({"--speed-pu" + suffix, SpeedUnit::pu, 0.0, nullptr});
  forms_.push_back({"--speed-rpm" + suffix, SpeedUnit::rpm, 0.0, nullptr});
  for (Form& f : forms_) {
    std::string help = help_text(what, f.unit, default_help);
    if (&f == &forms_.front() && !alias.empty()) help += "; same as --speed-pu" + suffix;
    f.option = cmd.add_option(f.name, f.value, help)->check(finite_number());
  }
}

std::optional<GivenSpeed> SpeedOption::given() const {
  const Form* found = nullptr;
  for (const Form& f : forms_) {
    if (f.option->count() == 0) continue;
    if (found)
      throw InputError(fmt::format("{} = {}: conflicts with {} = {} (two forms of the same speed; give one)",
                                   f.name, as_typed(f.option), found->name, as_typed(found->option)));
    found = &f;
  }
  if (!found) return std::nullopt;
  return GivenSpeed{found->value, found->unit, found->name, as_typed(found->option)};
}

std::string SpeedOption::default_name(SpeedUnit unit) const {
  for (const Form& f : forms_)  // the alias first: the name the command had before
    if (f.unit == unit) return f.name;
  return forms_.front().name;
}

GivenSpeed SpeedOption::resolve(double default_value, SpeedUnit default_unit) const {
  if (auto g = given()) return *g;
  return GivenSpeed{default_value, default_unit, default_name(default_unit), {}};
}

GivenSpeed SpeedOption::required() const {
  if (auto g = given()) return *g;
  std::string others;
  for (std::size_t i = 1; i < forms_.size(); ++i) others += (i > 1 ? " or " : "") + forms_[i].name;
  throw InputError(fmt::format("{}: required (or {})", forms_.front().name, others));
}

void SpeedRange::add_options(CLI::App& cmd, const std::string& min_what, const std::string& max_what,
                             const std::string& min_default, const std::string& max_default,
                             const std::string& alias_min, const std::string& alias_max,
                             SpeedUnit alias_unit) {
  min_.add_options(cmd, min_what, min_default, alias_min, alias_unit, "-min");
  max_.add_options(cmd, max_what, max_default, alias_max, alias_unit, "-max");
}

bool SpeedRange::any_given() const { return min_.given().has_value() || max_.given().has_value(); }

SpeedRange::Resolved SpeedRange::resolve(const SpeedConversion& c, double default_min, double default_max,
                                         SpeedUnit default_unit) const {
  const std::optional<GivenSpeed> lo = min_.given(), hi = max_.given();
  if (lo && hi && lo->unit != hi->unit)
    throw InputError(
        fmt::format("{} = {}: in {}, but {} = {} is in {} (give both ends of the range in one unit)",
                    hi->option, hi->typed, unit_text(hi->unit), lo->option, lo->typed, unit_text(lo->unit)));
  // The form (alias, --speed-pu..., --speed-rpm...) the user chose names the other end too.
  auto index_of = [](const SpeedOption& o, const std::string& name) {
    for (std::size_t i = 0; i < o.forms_.size(); ++i)
      if (o.forms_[i].name == name) return i;
    return std::size_t{0};
  };
  Resolved r;
  if (!lo && !hi) {
    r.min = min_.resolve(default_min, default_unit);
    r.max = max_.resolve(default_max, default_unit);
    return r;
  }
  const GivenSpeed& g = lo ? *lo : *hi;
  const std::size_t form = index_of(lo ? min_ : max_, g.option);
  r.min =
      lo ? *lo : GivenSpeed{c.convert(default_min, default_unit, g.unit), g.unit, min_.forms_[form].name, {}};
  r.max =
      hi ? *hi : GivenSpeed{c.convert(default_max, default_unit, g.unit), g.unit, max_.forms_[form].name, {}};
  return r;
}

std::vector<double> SpeedRange::Resolved::grid(long points, SpeedUnit unit_wanted,
                                               const SpeedConversion& c) const {
  min.in(unit_wanted, c);  // both ends finite in unit_wanted, hence every point between them
  max.in(unit_wanted, c);
  std::vector<double> v = core::linspace(min.value, max.value, static_cast<int>(points));
  for (double& x : v) x = c.convert(x, unit(), unit_wanted);
  return v;
}

double SpeedRange::Resolved::point(long points, std::size_t i, SpeedUnit unit_wanted,
                                   const SpeedConversion& c) const {
  const double x = core::linspace_point(min.value, max.value, static_cast<std::size_t>(points), i);
  return c.convert(x, unit(), unit_wanted);
}

Damping pole_damping(std::complex<double> pole) {
  const double wn = std::abs(pole);
  if (wn == 0.0) return Damping{-1.0, 0.0};
  return Damping{-pole.real() / wn + 0.0, wn};  // + 0.0: no -0 for a pole on the imaginary axis
}

}  // namespace obstab::cli
