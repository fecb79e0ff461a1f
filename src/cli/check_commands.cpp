// `obstab check --require "<requirement>" [--require ...]`: the stability requirements of
// include/obstab/testing.hpp from the command line. Exit 0 when every requirement
// holds, 1 when one fails (the report on stdout says which and where), 2 on bad input.
//
// Requirement syntax (words separated by spaces; docs/cli.md, "obstab check"):
//   flux-loop stable over A..B pu [margin S rad/s]              (38) Re <= -S over speeds A..B
//   resistance-loop stable over A..B pu [margin S rad/s]        (39)
//   flux-loop damping >= Z over A..B pu                         (also resistance-loop)
//   flux-loop phase-margin >= X deg over A..B pu [band W1..W2 rad/s]   (38) broken at psi_pm_est
//   resistance-loop gain-margin >= G dB over A..B pu            (39) broken at R_s_est
//   pmsm-speed-loop phase-margin >= X deg over A..B pu          [18] broken at omega_m_est
//     (PMSM margins: phase-margin ... deg or gain-margin ... dB; the closed loop must be stable too)
//   speed-loop phase-margin >= X deg over A..B rpm [slip S rad/s]      IM (10)
//   critical-frequency zero over A..B rpm [tolerance T rad/s]          IM (14)
//   speed-slip-map stable over A..B rpm slip C..D rad/s                IM (10) on the map
// Every speed range is "A..B pu" (electrical p.u.) or "A..B rpm" (mechanical r/min), on either
// machine: 1 p.u. = 60 f_N / pole pairs r/min of the configured motor (speeds.hpp).
// optional modifiers, any order: points N (speed grid), slip-points M (map), current C pu and
// torque-sign 1|-1 (PMSM operating point).
//
// The motor and tuning come from the effective configuration (the pmsm.* and im.* keys of
// --config / --set, read by pmsm::read_motor / read_observer_tuning and im::read_motor /
// read_observer / read_speed_loop / read_rotor_flux), the stability options from analysis.*
// (boundary_tolerance, marginal_tolerance, max_bisections; analysis.threads does not apply:
// the checks run on one thread, and a non-default value gets a warning).
#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/testing.hpp"
#include "pmsm_options.hpp"
#include "range_guard.hpp"
#include "speeds.hpp"

namespace obstab::cli {
namespace {

// ---- configuration: the modules' own readers (pmsm/config.hpp, im/config.hpp) ------------------

pmsm::AnalysisSetup read_pmsm(const io::Config& c) {
  pmsm::AnalysisSetup s;
  s.motor = pmsm::read_motor(c);
  s.tuning = pmsm::read_observer_tuning(c);
  return s;
}

testing::ImSetup read_im(const io::Config& c) {
  testing::ImSetup s;
  s.motor = im::read_motor(c);
  s.observer = im::read_observer(c);
  s.speed = im::read_speed_loop(c);
  s.rotor_flux = im::read_rotor_flux(c);
  return s;
}

// ---- the requirement language ------------------------------------------------------------------

class Parser {
 public:
  explicit Parser(std::string text) : text_(std::move(text)) {
    std::istringstream in(text_);
    for (std::string w; in >> w;) words_.push_back(w);
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw InputError(fmt::format("--require \"{}\": {}", text_, why));
  }
  bool done() const { return pos_ >= words_.size(); }
  std::string next(const char* expected) {
    if (done()) fail(fmt::format("ends early, expected {}", expected));
    return words_[pos_++];
  }
  void expect(const std::string& word) {
    const auto w = next(("'" + word + "'").c_str());
    if (w != word) fail(fmt::format("word {} is '{}', expected '{}'", pos_, w, word));
  }
  double number(const char* what) {
    const auto w = next(what);
    return to_number(w, what);
  }
  double to_number(const std::string& w, const char* what) const {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(w, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != w.size() || w.empty()) fail(fmt::format("'{}' is not a number ({})", w, what));
    if (!std::isfinite(v)) fail(fmt::format("{} = {}: must be finite", what, w));
    return v;
  }
  int count(const char* what) {
    const double v = number(what);
    if (v != std::floor(v) || v < 1 || v > 1e6)
      fail(fmt::format("{} = {}: must be an integer in [1, 1000000]", what, v));
    return static_cast<int>(v);
  }
  // "A..B" followed by the unit word.
  testing::Range range(const char* what, const std::string& unit) {
    testing::Range r = numbers(what);
    expect(unit);
    return r;
  }
  // "A..B" followed by pu or rpm.
  testing::Range speed_range(const char* what, SpeedUnit& unit) {
    testing::Range r = numbers(what);
    const auto w = next("'pu' or 'rpm'");
    if (w != "pu" && w != "rpm") fail(fmt::format("word {} is '{}', expected 'pu' or 'rpm'", pos_, w));
    unit = w == "pu" ? SpeedUnit::pu : SpeedUnit::rpm;
    return r;
  }
  // "A..B" with A < B.
  testing::Range numbers(const char* what) {
    const auto w = next(what);
    const auto dots = w.find("..", 1);
    if (dots == std::string::npos) fail(fmt::format("'{}' is not a range A..B ({})", w, what));
    // Exactly two dots: "0...1" is neither 0..0.1 nor 0.0..1.
    if (dots + 2 < w.size() && w[dots + 2] == '.')
      fail(fmt::format("'{}' is not a range A..B ({}; two dots between the numbers)", w, what));
    testing::Range r;
    r.lo = to_number(w.substr(0, dots), what);
    r.hi = to_number(w.substr(dots + 2), what);
    if (r.lo >= r.hi) fail(fmt::format("{} {}: must have A < B", what, w));
    return r;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
  std::vector<std::string> words_;
  std::size_t pos_ = 0;
};

// The ends of a speed range given in unit `from` in the unit of the predicate.
void to_unit(testing::Range& r, SpeedUnit from, SpeedUnit to, const SpeedConversion& c) {
  r.lo = c.convert(r.lo, from, to);
  r.hi = c.convert(r.hi, from, to);
}

// Speeds beyond kMaxSpeedPu are refused up front, as the other commands' speed options are.
void require_speeds_in_range(const Parser& p, const testing::Range& r, SpeedUnit unit,
                             const SpeedConversion& c) {
  for (const double end : {r.lo, r.hi}) {
    const double pu = c.convert(end, unit, SpeedUnit::pu);
    if (!(std::abs(pu) <= kMaxSpeedPu))
      p.fail(
          fmt::format("speed range end {} {}: must be within +-{} p.u. (+-{} r/min for this motor; no drive "
                      "runs faster, and beyond it the models lose their precision or overflow)",
                      format_value(end), unit_text(unit), kMaxSpeedPu, kMaxSpeedPu * c.rpm_per_pu()));
  }
}

// At most `limit` indices spread evenly over 0 .. n - 1 (both ends included).
std::vector<std::size_t> spread_indices(std::size_t n, std::size_t limit) {
  std::vector<std::size_t> out;
  if (n == 0) return out;
  const std::size_t count = std::min(n, limit);
  for (std::size_t k = 0; k < count; ++k)
    out.push_back(count == 1
                      ? 0
                      : static_cast<std::size_t>((static_cast<double>(k) * static_cast<double>(n - 1)) /
                                                 static_cast<double>(count - 1)));
  return out;
}

struct Requirement {
  std::string text;
  std::function<testing::CheckResult()> run;
  long long points = 0;  // grid points evaluated (speeds x slips)
  // The range guard of a stability requirement (RangeGuard) on at most kMaxGuardedPoints of its
  // grid points; empty for the requirements that give no stability verdict.
  std::function<RangeGuard()> guard;
};

// Most grid points of all requirements of one `check` run together. Not configurable.
constexpr long long kMaxCheckPoints = 10'000'000;
// Most speeds of one margin requirement. Not configurable.
constexpr int kMaxMarginSpeeds = 100'000;

Requirement parse_requirement(const std::string& text, const io::Config& config) {
  Parser p(text);
  const std::string subject = p.next(
      "a subject (flux-loop, resistance-loop, pmsm-speed-loop, speed-loop, critical-frequency, "
      "speed-slip-map)");
  const bool pmsm_speed = subject == "pmsm-speed-loop";
  const bool pmsm_subject = subject == "flux-loop" || subject == "resistance-loop" || pmsm_speed;
  std::string property;
  double threshold = 0;
  // "phase-margin >= X deg" or "gain-margin >= G dB" of a PMSM loop
  const auto margin_property = [&] {
    p.expect(">=");
    if (property == "phase-margin") {
      threshold = p.number("phase margin");
      p.expect("deg");
    } else {
      threshold = p.number("gain margin");
      p.expect("dB");
    }
  };
  if (pmsm_speed) {
    property = p.next("'phase-margin' or 'gain-margin'");
    if (property != "phase-margin" && property != "gain-margin")
      p.fail(fmt::format("'{}' after {}: expected 'phase-margin' or 'gain-margin'", property, subject));
    margin_property();
  } else if (pmsm_subject) {
    property = p.next("'stable', 'damping', 'phase-margin' or 'gain-margin'");
    if (property == "damping") {
      p.expect(">=");
      threshold = p.number("damping");
    } else if (property == "phase-margin" || property == "gain-margin") {
      margin_property();
    } else if (property != "stable") {
      p.fail(fmt::format("'{}' after {}: expected 'stable', 'damping', 'phase-margin' or 'gain-margin'",
                         property, subject));
    }
  } else if (subject == "speed-loop") {
    p.expect("phase-margin");
    p.expect(">=");
    threshold = p.number("phase margin");
    p.expect("deg");
  } else if (subject == "critical-frequency") {
    p.expect("zero");
  } else if (subject == "speed-slip-map") {
    p.expect("stable");
  } else {
    p.fail(
        fmt::format("unknown subject '{}' (expected flux-loop, resistance-loop, pmsm-speed-loop, speed-loop, "
                    "critical-frequency or speed-slip-map)",
                    subject));
  }
  p.expect("over");
  SpeedUnit speed_unit = SpeedUnit::pu;
  testing::Range speeds = p.speed_range("speed range", speed_unit);
  testing::Range slips{0, 0, 1};
  bool have_slip_range = false;
  const bool margin_property_given = property == "phase-margin" || property == "gain-margin";
  testing::FrequencyBand band;
  double margin = 0, tolerance = 1e-9, slip = 0, current = -1;
  int torque_sign = 0, slip_points = 21;
  while (!p.done()) {
    const auto w = p.next("a modifier");
    if (w == "margin" && pmsm_subject && property == "stable") {
      margin = p.number("margin");
      p.expect("rad/s");
      if (margin < 0) p.fail(fmt::format("margin = {}: must be >= 0 (rad/s)", margin));
    } else if (w == "points") {
      speeds.points = p.count("points");
      if (speeds.points < 2) p.fail("points = 1: must be >= 2");
    } else if (w == "current" && pmsm_subject) {
      current = p.number("current");
      p.expect("pu");
      if (current < 0) p.fail(fmt::format("current = {}: must be >= 0 (p.u.)", current));
    } else if (w == "torque-sign" && pmsm_subject) {
      const double v = p.number("torque-sign");
      if (v != 1 && v != -1) p.fail(fmt::format("torque-sign = {}: must be 1 or -1", v));
      torque_sign = static_cast<int>(v);
    } else if (w == "band" && margin_property_given) {
      const testing::Range b = p.range("frequency band", "rad/s");
      if (!(b.lo >= kMinLoopFrequency && b.hi <= kMaxLoopFrequency))
        p.fail(fmt::format("frequency band {:g}..{:g}: must lie within {:g}..{:g} rad/s", b.lo, b.hi,
                           kMinLoopFrequency, kMaxLoopFrequency));
      band.w_min = b.lo;
      band.w_max = b.hi;
    } else if (w == "slip" && subject == "speed-loop") {
      slip = p.number("slip");
      p.expect("rad/s");
    } else if (w == "slip" && subject == "speed-slip-map") {
      slips = p.range("slip range", "rad/s");
      have_slip_range = true;
    } else if (w == "slip-points" && subject == "speed-slip-map") {
      slip_points = p.count("slip-points");
      if (slip_points < 2) p.fail("slip-points = 1: must be >= 2");
    } else if (w == "tolerance" && subject == "critical-frequency") {
      tolerance = p.number("tolerance");
      p.expect("rad/s");
      if (tolerance < 0) p.fail(fmt::format("tolerance = {}: must be >= 0 (rad/s)", tolerance));
    } else {
      p.fail(fmt::format("unexpected '{}' (modifiers of {}: {})", w, subject,
                         margin_property_given ? "points N, current C pu, torque-sign 1|-1, band W1..W2 rad/s"
                         : pmsm_subject
                             ? "margin S rad/s (stable only), points N, current C pu, torque-sign 1|-1"
                         : subject == "speed-loop"         ? "slip S rad/s, points N"
                         : subject == "critical-frequency" ? "tolerance T rad/s, points N"
                                                           : "slip C..D rad/s, points N, slip-points M"));
    }
  }
  if (subject == "speed-slip-map") {
    if (!have_slip_range) p.fail("speed-slip-map needs 'slip C..D rad/s'");
    slips.points = slip_points;
  }
  // a margin requirement searches a frequency grid at every speed (band.points evaluations)
  if (margin_property_given && speeds.points > kMaxMarginSpeeds)
    p.fail(
        fmt::format("points = {}: must be <= {} for a margin requirement (each speed searches {} "
                    "frequencies)",
                    speeds.points, kMaxMarginSpeeds, band.points));
  if (static_cast<long long>(speeds.points) * slips.points > kMaxGridPoints)
    p.fail(fmt::format("grid of {} x {} points: must have at most {} points", speeds.points, slips.points,
                       kMaxGridPoints));

  Requirement r{text, {}, static_cast<long long>(speeds.points) * slips.points, {}};
  if (pmsm_subject) {
    auto setup = read_pmsm(config);
    require_speeds_in_range(p, speeds, speed_unit, SpeedConversion::of(setup.motor));
    to_unit(speeds, speed_unit, SpeedUnit::pu, SpeedConversion::of(setup.motor));
    setup.loop = subject == "resistance-loop" ? pmsm::Loop::resistance : pmsm::Loop::flux;
    if (current >= 0) setup.current_pu = current;
    if (torque_sign != 0) setup.torque_sign = torque_sign;
    throw_if_invalid(setup.validate());
    if (margin_property_given) {
      const pmsm::BrokenLoop loop = pmsm_speed               ? pmsm::BrokenLoop::speed
                                    : subject == "flux-loop" ? pmsm::BrokenLoop::flux
                                                             : pmsm::BrokenLoop::resistance;
      if (property == "phase-margin" && (threshold < -180 || threshold > 180))
        p.fail(fmt::format("phase margin = {}: must be in [-180, 180] (deg)", threshold));
      core::StabilityOptions options = stability_options(config);  // analysis.* keys
      throw_if_invalid(options.validate());
      const double tol = options.marginal_tolerance;
      if (property == "phase-margin")
        r.run = [=] {
          return testing::pmsm_phase_margin_at_least(setup, loop, speeds, threshold, band, tol);
        };
      else
        r.run = [=] { return testing::pmsm_gain_margin_at_least(setup, loop, speeds, threshold, band, tol); };
      return r;
    }
    if (property == "damping") {
      if (threshold < -1 || threshold > 1) p.fail(fmt::format("damping = {}: must be in [-1, 1]", threshold));
      r.run = [=] { return testing::pmsm_damping_at_least(setup, speeds, threshold); };
    } else {
      core::StabilityOptions options = stability_options(config);  // analysis.* keys
      throw_if_invalid(options.validate());
      r.run = [=] { return testing::pmsm_loop_stable(setup, speeds, margin, options); };
      r.guard = [=] {
        RangeGuard guard;
        const core::MatrixBuilder A_of = pmsm::speed_builder(setup);
        const std::vector<double> grid = speeds.grid();
        for (const std::size_t i : spread_indices(grid.size(), kMaxGuardedPoints))
          guard.resolved_requirement_point(A_of(grid[i]), options.marginal_tolerance);
        return guard;
      };
    }
    return r;
  }
  const auto setup = read_im(config);
  throw_if_invalid(setup.validate());
  require_speeds_in_range(p, speeds, speed_unit, SpeedConversion::of(setup.motor));
  to_unit(speeds, speed_unit, SpeedUnit::rpm, SpeedConversion::of(setup.motor));
  if (subject == "speed-loop") {
    if (threshold < -180 || threshold > 180)
      p.fail(fmt::format("phase margin = {}: must be in [-180, 180] (deg)", threshold));
    r.run = [=] { return testing::im_phase_margin_at_least(setup, speeds, threshold, slip); };
  } else if (subject == "critical-frequency") {
    r.run = [=] { return testing::im_critical_frequency_zero(setup, speeds, tolerance); };
  } else {
    const double marginal_tolerance = config.get_double("analysis.marginal_tolerance");
    r.run = [=] { return testing::im_map_stable(setup, speeds, slips, marginal_tolerance); };
    r.guard = [=] {
      RangeGuard guard;
      im::ClosedLoopModel model;
      static_cast<im::AnalysisSetup&>(model) = setup;
      const std::vector<double> sp = speeds.grid(), sl = slips.grid();
      for (const std::size_t k : spread_indices(sp.size() * sl.size(), kMaxGuardedPoints)) {
        model.omega_r = setup.motor.rpm_to_electrical(sp[k / sl.size()]);
        model.omega_slip = sl[k % sl.size()];
        guard.resolved_requirement_point(im::closed_loop_matrix(model), marginal_tolerance);
      }
      return guard;
    };
  }
  return r;
}

}  // namespace

void register_check_command(Cli& cli) {
  auto requires_ = std::make_shared<std::vector<std::string>>();
  CLI::App& check = cli.add_command(
      cli.app(), "check",
      "check stability requirements (obstab/testing.hpp); exit 0 when all hold, 1 when one fails, 2 on bad "
      "input",
      Output::text, [requires_](Context& ctx) {
        // Parse every requirement first: a typo in the third is bad input, not a failure.
        std::vector<Requirement> list;
        long long points = 0;
        for (const auto& text : *requires_) {
          list.push_back(parse_requirement(text, ctx.config()));
          points += list.back().points;
          if (points > kMaxCheckPoints)
            throw InputError(
                fmt::format("--require: {} requirements of {} grid points in all: must be at most {} "
                            "points in one run (split them over several runs)",
                            list.size(), points, kMaxCheckPoints));
        }
        // After parsing: on bad input stderr is the one error line.
        if (ctx.config().origin("analysis.threads") != "default")
          ctx.warn(
              fmt::format("analysis.threads = {} ({}): does not apply to check (its grids run on one thread)",
                          ctx.config().get_int("analysis.threads"), ctx.config().origin("analysis.threads")));
        std::string report;
        int failed = 0;
        RangeGuard guard;
        int undetermined = 0;
        for (const auto& r : list) {
          const auto result = r.run();
          // A verdict beyond double precision at some grid points: the requirement is neither shown
          // to hold nor to fail there.
          // A failed requirement with a point determined not stable fails; one that fails or holds
          // only where the verdict is undetermined is UNDETERMINED.
          const RangeGuard g = r.guard ? r.guard() : RangeGuard{};
          const bool open = g.undetermined > 0 && (result.ok || g.determined_not_stable == 0);
          const char* status = open ? "UNDETERMINED" : result.ok ? "PASS" : "FAIL";
          if (!result.ok || open) ++failed;
          report += fmt::format("{} {}\n  {}\n", status, r.text, result.message);
          if (open) {
            report += fmt::format(
                "  the verdict is undetermined at {} of {} checked grid points (beyond double "
                "precision)\n",
                g.undetermined, g.checked);
            ++undetermined;
            guard.merge(g);
          }
        }
        report += fmt::format("{} of {} requirements hold\n", list.size() - static_cast<std::size_t>(failed),
                              list.size());
        ctx.write_text(report);
        if (undetermined > 0)
          ctx.warn(guard.warning(fmt::format("check: {} of {} requirements are", undetermined, list.size()),
                                 ctx.inputs()));
        if (failed > 0)
          throw std::runtime_error(
              fmt::format("{} of {} requirements failed (see the report on stdout)", failed, list.size()));
      });
  cli.uses_paper_values(check, {"im.observer"});
  check
      .add_option(
          "--require", *requires_,
          "a requirement, e.g. \"flux-loop stable over 0.05..1 pu margin 1 rad/s\" (repeatable; speed ranges "
          "A..B pu or A..B rpm on either machine, 1 p.u. = 60 f_N / pole pairs r/min; syntax in docs/cli.md, "
          "'obstab check')")
      ->required();
}

}  // namespace obstab::cli
