// `obstab pmsm sampled poles|stability|map|compare|matrix` and `obstab im sampled
// poles|stability|map|compare|matrix`: the
// sampled-data small-signal analysis of the time-domain drives (sim/sampled_linear.hpp; the
// discrete model is described in docs/sampled.md).
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "cli.hpp"
#include "im_options.hpp"
#include "obstab/constants.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/im_validation.hpp"
#include "obstab/sim/pmsm_config.hpp"
#include "obstab/sim/sampled_linear.hpp"
#include "pmsm_options.hpp"
#include "speeds.hpp"

namespace obstab::cli {
namespace {

// Largest sweep and work of one command: at most kMaxSampledPoints operating points, and points x
// settling samples at most kMaxSettleSamples (a few seconds of CPU).
constexpr long kMaxSampledPoints = 200;
constexpr double kMaxSettleSamples = 2e6;
// Sampling frequencies of pmsm sampled map (Hz).
constexpr double kMinSampling = 100, kMaxSampling = 1e6;

struct SampledOptions {
  SpeedRange speeds;
  SpeedOption speed;  // matrix
  long points = 21;
  double settle_time = 0.5;
};

void add_settle_option(CLI::App& cmd, SampledOptions& o) {
  cmd.add_option("--settle-time", o.settle_time,
                 "drive time run at each operating point before Newton's method on the periodic steady "
                 "state (s, > 0, <= 100)")
      ->check(finite_number())
      ->capture_default_str();
}

sim::SampledLinearOptions linear_options(const SampledOptions& o, double T_s, long points) {
  if (!(o.settle_time > 0 && o.settle_time <= 100))
    throw InputError(
        fmt::format("--settle-time = {}: must be > 0 and <= 100 (s)", format_value(o.settle_time)));
  const double samples = static_cast<double>(points) * std::ceil(o.settle_time / T_s);
  if (!(samples <= kMaxSettleSamples))
    throw InputError(fmt::format(
        "--settle-time = {}: {} operating points x {:.0f} samples of settling at T_s = {} s exceed "
        "{:.0f} drive samples (fewer points, a shorter settling or a lower sampling frequency)",
        format_value(o.settle_time), points, std::ceil(o.settle_time / T_s), format_value(T_s),
        kMaxSettleSamples));
  sim::SampledLinearOptions lo;
  lo.settle_time = o.settle_time;
  return lo;
}

// The speed grid of a sweep in p.u. and r/min (the range in the unit given; defaults in p.u.).
struct Grid {
  std::vector<double> pu, rpm;
};
Grid read_grid(const SampledOptions& o, const SpeedConversion& c, double default_min_pu,
               double default_max_pu) {
  const SpeedRange::Resolved r = o.speeds.resolve(c, default_min_pu, default_max_pu, SpeedUnit::pu);
  require_grid(r.min.option, r.min.value, r.max.option, r.max.value, "--points", o.points, kMaxSampledPoints);
  Grid g;
  g.pu = r.grid(o.points, SpeedUnit::pu, c);
  g.rpm = r.grid(o.points, SpeedUnit::rpm, c);
  for (double s : g.pu)
    if (!(std::abs(s) <= sim::kSampledMaxSpeedPu))
      throw InputError(fmt::format("{} .. {}: the speeds must be within +-{} p.u. for the sampled analysis",
                                   r.min.option, r.max.option, format_value(sim::kSampledMaxSpeedPu)));
  return g;
}

void add_range_options(CLI::App& cmd, SampledOptions& o, const std::string& min_default,
                       const std::string& max_default, bool pmsm_alias) {
  if (pmsm_alias)  // as pmsm poles: --speed-min, --speed-max in p.u.
    o.speeds.add_options(cmd, "lowest speed", "highest speed", min_default, max_default, "--speed-min",
                         "--speed-max", SpeedUnit::pu);
  else
    o.speeds.add_options(cmd, "lowest speed", "highest speed", min_default, max_default);
  cmd.add_option("--points", o.points, "number of speed grid points (>= 2, <= 200)")->capture_default_str();
}

// Columns of a sampled locus.
io::Table locus_columns() {
  io::Table t;
  t.add_double_column("speed_pu")
      .add_int_column("branch")
      .add_double_column("z_re")
      .add_double_column("z_im")
      .add_double_column("z_abs")
      .add_double_column("s_re", true)
      .add_double_column("s_im", true)
      .add_double_column("speed_rpm");
  return t;
}
void add_locus_rows(io::Table& t, double speed_pu, double speed_rpm, const sim::SampledLinearization& r) {
  for (std::size_t k = 0; k < r.z.size(); ++k) {
    const std::complex<double> z = r.z[k], s = r.s[k];
    t.add_row({speed_pu, static_cast<long>(k), z.real(), z.imag(), std::abs(z),
               std::isinf(s.real()) ? NAN : s.real(), std::isinf(s.real()) ? NAN : s.imag(), speed_rpm});
  }
}

// "warning: <what>: no periodic steady state to the tolerance at ..." for points whose Newton
// iteration did not converge.
void warn_unconverged(Context& ctx, const std::string& what, const std::vector<double>& speeds,
                      const char* unit) {
  if (speeds.empty()) return;
  std::string list;
  for (std::size_t i = 0; i < speeds.size() && i < 5; ++i) list += (i ? ", " : "") + format_value(speeds[i]);
  if (speeds.size() > 5) list += ", ...";
  ctx.warn(
      fmt::format("{}: the periodic steady state was not found to the tolerance at {} speed(s) ({} {}): "
                  "their eigenvalues "
                  "are those of the map at the drive's state after settling and Newton's iterations",
                  what, speeds.size(), list, unit));
}

Json matrix_json(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j) + 0.0);
    rows.push_back(row);
  }
  return rows;
}

Json linearization_json(const sim::SampledLinearization& r) {
  Json doc;
  doc["period_samples"] = r.period_samples;
  doc["sampling_period"] = r.sampling_period;
  doc["state_names"] = r.state_names;
  doc["state_scales"] = r.state_scales;
  doc["held_states"] = r.held_states;
  doc["fixed_point"] = std::vector<double>(r.fixed_point.data(), r.fixed_point.data() + r.fixed_point.size());
  doc["fixed_point_residual"] = r.fixed_point_residual;
  doc["converged"] = r.converged;
  doc["spectral_radius"] = r.spectral_radius;
  doc["stable"] = r.stable;
  Json z = Json::array(), s = Json::array();
  for (std::size_t k = 0; k < r.z.size(); ++k) {
    z.push_back(Json{{"re", r.z[k].real()}, {"im", r.z[k].imag()}});
    if (std::isinf(r.s[k].real()))
      s.push_back(Json{{"re", nullptr}, {"im", nullptr}});
    else
      s.push_back(Json{{"re", r.s[k].real()}, {"im", r.s[k].imag()}});
  }
  doc["z"] = z;
  doc["s"] = s;
  doc["Phi"] = matrix_json(r.Phi);
  return doc;
}

// ---- maps: speed x a second axis ----
// The second axis of a map: the sampling frequency (f_s), the PMSM current, the IM load or the
// computational delay (0: off, the reference rotated half a period ahead; 1: on, one and a half).
struct AxisGrid {
  std::string axis;
  std::vector<std::string> choices;
  std::string value_name;  // "current" or "load"
  double f_s_min = 2000, f_s_max = 10000;
  long f_s_points = 9;
  double min = 0, max = 1;
  long points = 5;
  std::vector<CLI::Option*> f_s_options, value_options;
};
struct AxisValues {
  std::string axis, column;
  std::vector<double> values;
};

void add_axis_options(CLI::App& cmd, AxisGrid& a, const std::string& value_help) {
  std::string list;
  for (const std::string& c : a.choices) list += (list.empty() ? "" : ", ") + c;
  cmd.add_option("--axis", a.axis, "the map's second axis: " + list)->capture_default_str();
  a.f_s_options = {cmd.add_option("--f-s-min", a.f_s_min, "lowest sampling frequency (Hz; --axis f_s)")
                       ->check(finite_number())
                       ->capture_default_str(),
                   cmd.add_option("--f-s-max", a.f_s_max, "highest sampling frequency (Hz; --axis f_s)")
                       ->check(finite_number())
                       ->capture_default_str(),
                   cmd.add_option("--f-s-points", a.f_s_points,
                                  "number of sampling frequencies (>= 2, <= 200; --axis f_s)")
                       ->capture_default_str()};
  const std::string v = "--" + a.value_name;
  a.value_options =
      {cmd.add_option(v + "-min", a.min, "lowest " + value_help + " (--axis " + a.value_name + ")")
           ->check(finite_number())
           ->capture_default_str(),
       cmd.add_option(v + "-max", a.max, "highest " + value_help + " (--axis " + a.value_name + ")")
           ->check(finite_number())
           ->capture_default_str(),
       cmd.add_option(v + "-points", a.points,
                      "number of " + a.value_name + " values (>= 2, <= 200; --axis " + a.value_name + ")")
           ->capture_default_str()};
}

void refuse_options(const std::vector<CLI::Option*>& options, const std::string& axis) {
  for (CLI::Option* o : options)
    if (o->count() > 0)
      throw InputError(
          fmt::format("{} = {}: only with --axis {}", o->get_name(), o->as<std::string>(), axis));
}

AxisValues resolve_axis(const AxisGrid& a, long speed_points) {
  if (std::find(a.choices.begin(), a.choices.end(), a.axis) == a.choices.end()) {
    std::string list;
    for (const std::string& c : a.choices) list += (list.empty() ? "" : ", ") + c;
    throw InputError(fmt::format("--axis = {}: must be one of {}", a.axis, list));
  }
  if (a.axis != "f_s") refuse_options(a.f_s_options, "f_s");
  if (a.axis != a.value_name) refuse_options(a.value_options, a.value_name);
  AxisValues v;
  v.axis = a.axis;
  if (a.axis == "f_s") {
    require_grid("--f-s-min", a.f_s_min, "--f-s-max", a.f_s_max, "--f-s-points", a.f_s_points,
                 kMaxSampledPoints);
    if (!(a.f_s_min >= kMinSampling))
      throw InputError(fmt::format("--f-s-min = {}: must be >= {} (Hz)", format_value(a.f_s_min),
                                   format_value(kMinSampling)));
    if (!(a.f_s_max <= kMaxSampling))
      throw InputError(fmt::format("--f-s-max = {}: must be <= {} (Hz)", format_value(a.f_s_max),
                                   format_value(kMaxSampling)));
    v.column = "f_s";
    v.values = core::linspace(a.f_s_min, a.f_s_max, static_cast<int>(a.f_s_points));
  } else if (a.axis == "delay") {
    v.column = "computational_delay";
    v.values = {0.0, 1.0};
  } else {
    const std::string o = "--" + a.value_name;
    require_grid(o + "-min", a.min, o + "-max", a.max, o + "-points", a.points, kMaxSampledPoints);
    const double lo = a.value_name == "current" ? 0.0 : -10.0;
    const double hi = a.value_name == "current" ? sim::kSampledMaxCurrentPu : 10.0;
    if (!(a.min >= lo))
      throw InputError(
          fmt::format("{}-min = {}: must be >= {} (p.u.)", o, format_value(a.min), format_value(lo)));
    if (!(a.max <= hi))
      throw InputError(
          fmt::format("{}-max = {}: must be <= {} (p.u.)", o, format_value(a.max), format_value(hi)));
    v.column = a.value_name + "_pu";
    v.values = core::linspace(a.min, a.max, static_cast<int>(a.points));
  }
  if (static_cast<double>(speed_points) * static_cast<double>(v.values.size()) > kMaxSampledPoints * 10.0)
    throw InputError(fmt::format("--points = {}: {} x {} operating points exceed {} (fewer points)",
                                 speed_points, speed_points, v.values.size(), kMaxSampledPoints * 10));
  return v;
}

// Highest sampling frequency of a map (for the settling work).
double highest_f_s(const AxisValues& a, double configured) {
  return a.axis == "f_s" ? a.values.back() : configured;
}

// The linearization of grid point (speed i, axis value j), warm-started from `previous` (the
// point at the previous speed and the same axis value; nullptr at the first).
using PointFunction = std::function<sim::SampledLinearization(std::size_t i, std::size_t j,
                                                              const sim::SampledLinearization* previous)>;

struct SampledMap {
  Grid grid;
  AxisValues axis;
  std::vector<std::optional<sim::SampledLinearization>> points;  // [j * speeds + i]; none: diverged
  const std::optional<sim::SampledLinearization>& at(std::size_t i, std::size_t j) const {
    return points[j * grid.pu.size() + i];
  }
};

SampledMap run_map(Context& ctx, const std::string& what, Grid grid, AxisValues axis,
                   const PointFunction& f) {
  SampledMap m;
  m.grid = std::move(grid);
  m.axis = std::move(axis);
  const std::size_t n = m.grid.pu.size(), total = n * m.axis.values.size();
  ctx.progress() << what << ": " << total << " operating points\n";
  long diverged = 0, unconverged = 0;
  for (std::size_t j = 0; j < m.axis.values.size(); ++j) {
    const sim::SampledLinearization* previous = nullptr;
    for (std::size_t i = 0; i < n; ++i) {
      try {
        m.points.emplace_back(f(i, j, previous));
        if (!m.points.back()->converged) ++unconverged;
        previous = &*m.points.back();
      } catch (const std::runtime_error&) {
        // The drive diverged while settling (its state overflowed): no steady state.
        m.points.emplace_back();
        ++diverged;
        previous = nullptr;
      }
    }
  }
  if (diverged > 0)
    ctx.warn(
        fmt::format("{}: the drive diverged while settling at {} of {} points (converged = 0, "
                    "spectral_radius empty, counted as not stable)",
                    what, diverged, total));
  if (unconverged > 0)
    ctx.warn(
        fmt::format("{}: the periodic steady state was not found to the tolerance at {} of {} points "
                    "(converged = 0)",
                    what, unconverged, total));
  return m;
}

void write_map(Context& ctx, const SampledMap& m) {
  io::Table t;
  t.add_double_column("speed_pu")
      .add_double_column(m.axis.column)
      .add_double_column("spectral_radius", true)
      .add_int_column("stable")
      .add_int_column("marginal")
      .add_int_column("converged")
      .add_double_column("speed_rpm");
  Json every = Json::array();
  std::optional<double> lowest;
  for (std::size_t j = 0; j < m.axis.values.size(); ++j) {
    bool all_stable = true;
    for (std::size_t i = 0; i < m.grid.pu.size(); ++i) {
      const auto& r = m.at(i, j);
      if (r)
        t.add_row({m.grid.pu[i], m.axis.values[j], r->spectral_radius, static_cast<long>(r->stable),
                   static_cast<long>(r->marginal), static_cast<long>(r->converged), m.grid.rpm[i]});
      else
        t.add_row({m.grid.pu[i], m.axis.values[j], NAN, 0L, 0L, 0L, m.grid.rpm[i]});
      all_stable = all_stable && r && r->stable;
    }
    every.push_back(all_stable);
    if (all_stable && !lowest) lowest = m.axis.values[j];
  }
  if (ctx.format() != io::Format::json) {
    ctx.write(t);
    return;
  }
  Json doc = cli::to_json(t);
  doc["axis"] = m.axis.axis;
  doc["stable_at_every_speed"] = every;
  if (m.axis.axis == "f_s") doc["lowest_stable_f_s"] = lowest ? Json(*lowest) : Json(nullptr);
  ctx.write(doc);
}

// The continuous model's verdict at grid point (i, j), given the sampled linearization there.
using ContinuousFunction =
    std::function<core::SpectrumVerdict(std::size_t i, std::size_t j, const sim::SampledLinearization& r)>;
// The drive's growth per period from x* + 1e-6 v at grid point (i, j)
// (SampledPeriodMap::perturbation_growth).
using GrowthFunction =
    std::function<double(std::size_t i, std::size_t j, const sim::SampledLinearization& r)>;

// |growth - 1| within this confirms a marginal sampled verdict.
constexpr double kMarginalGrowth = 1e-4;

core::Verdict sampled_verdict(const sim::SampledLinearization& r) {
  return r.stable ? core::Verdict::stable : r.marginal ? core::Verdict::marginal : core::Verdict::unstable;
}

void write_compare(Context& ctx, const std::string& what, const SampledMap& m,
                   const ContinuousFunction& continuous, const GrowthFunction& growth) {
  io::Table t;
  t.add_double_column("speed_pu")
      .add_double_column(m.axis.column)
      .add_string_column("sampled")
      .add_double_column("spectral_radius", true)
      .add_string_column("continuous")
      .add_double_column("max_real_part")
      .add_double_column("drive_growth", true)
      .add_int_column("confirmed")
      .add_double_column("speed_rpm");
  long total = 0, disagree = 0, confirmed = 0, skipped = 0;
  for (std::size_t j = 0; j < m.axis.values.size(); ++j)
    for (std::size_t i = 0; i < m.grid.pu.size(); ++i) {
      const auto& r = m.at(i, j);
      ++total;
      if (!r || !r->converged) {
        ++skipped;
        continue;
      }
      const core::SpectrumVerdict c = continuous(i, j, *r);
      const core::Verdict v = sampled_verdict(*r);
      if (c.verdict == v) continue;
      ++disagree;
      const double g = growth(i, j, *r);
      const bool ok =
          std::isfinite(g) && (v == core::Verdict::stable     ? g < 1
                               : v == core::Verdict::unstable ? g > 1
                                                              : std::abs(g - 1) <= kMarginalGrowth);
      if (ok) ++confirmed;
      t.add_row({m.grid.pu[i], m.axis.values[j], core::to_string(v), r->spectral_radius,
                 core::to_string(c.verdict), c.max_real_part, g, static_cast<long>(ok), m.grid.rpm[i]});
    }
  ctx.progress() << fmt::format(
      "{}: the sampled and the continuous verdicts disagree at {} of {} points; the "
      "drive confirms the sampled verdict at {} of them\n",
      what, disagree, total - skipped, confirmed);
  if (skipped > 0)
    ctx.warn(
        fmt::format("{}: {} of {} points left out (no periodic steady state found)", what, skipped, total));
  if (ctx.format() != io::Format::json) {
    ctx.write(t);
    return;
  }
  Json doc = cli::to_json(t);
  doc["axis"] = m.axis.axis;
  doc["summary"] = Json{{"total_points", total - skipped},
                        {"disagreements", disagree},
                        {"confirmed", confirmed},
                        {"left_out", skipped}};
  ctx.write(doc);
}

// The JSON of `stability`: runs of unstable and marginal grid speeds, the spectral radius.
Json stability_json(const Grid& g, const std::vector<sim::SampledLinearization>& points) {
  auto runs = [&](auto&& in) {
    Json a = Json::array();
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!in(points[i])) continue;
      if (i == 0 || !in(points[i - 1])) a.push_back(Json::array({g.pu[i], g.pu[i]}));
      a.back()[1] = g.pu[i];
    }
    return a;
  };
  Json radius = Json::array();
  double max_radius = -1, at = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double r = points[i].spectral_radius;
    radius.push_back(r);
    if (r > max_radius) {
      max_radius = r;
      at = g.pu[i];
    }
  }
  Json doc;
  doc["unstable"] = runs([](const sim::SampledLinearization& r) { return !r.stable && !r.marginal; });
  doc["marginal"] = runs([](const sim::SampledLinearization& r) { return r.marginal; });
  doc["max_spectral_radius"] = max_radius;
  doc["speed_pu_at_max"] = at;
  doc["speed_pu"] = g.pu;
  doc["spectral_radius"] = radius;
  doc["period_samples"] = points.front().period_samples;
  doc["sampling_period"] = points.front().sampling_period;
  return doc;
}

// ---- PMSM ----
struct PmsmSampled : SampledOptions {
  double current = 1.0;
  int torque_sign = 1;
};
void check_current(const PmsmSampled& o) {
  require_finite("--current", o.current);
  if (!(o.current >= 0 && o.current <= sim::kSampledMaxCurrentPu))
    throw InputError(fmt::format("--current = {}: must be >= 0 and <= {} (p.u.) for the sampled analysis",
                                 format_value(o.current), format_value(sim::kSampledMaxCurrentPu)));
}
sim::PmsmSimulation pmsm_drive(const Context& ctx) {
  return sim::read_pmsm_simulation(ctx.config(), sim::PmsmScenario::flux_adaptation, true);
}

// The linearizations of a PMSM speed sweep.
struct PmsmSweep {
  Grid grid;
  std::vector<sim::SampledLinearization> points;
  std::vector<double> unconverged;  // p.u.
};
PmsmSweep pmsm_sweep(Context& ctx, const PmsmSampled& o) {
  check_current(o);
  const sim::PmsmSimulation drive = pmsm_drive(ctx);
  PmsmSweep w;
  w.grid = read_grid(o, SpeedConversion::of(drive.plant.motor), -1.0, 1.0);
  const sim::SampledLinearOptions lo = linear_options(o, drive.sampling.sampling_period, o.points);
  sim::pmsm_sampled_operating_point(drive, w.grid.pu.front(), o.current, o.torque_sign);  // checks first
  ctx.progress() << "pmsm sampled: " << w.grid.pu.size() << " operating points\n";
  for (double speed : w.grid.pu) {
    const sim::SampledLinearization* previous = w.points.empty() ? nullptr : &w.points.back();
    sim::SampledLinearization r =
        sim::linearize_pmsm_sampled(sim::pmsm_sampled_operating_point(drive, speed, o.current, o.torque_sign),
                                    lo, previous);
    w.points.push_back(std::move(r));
    if (!w.points.back().converged) w.unconverged.push_back(speed);
  }
  warn_unconverged(ctx, "pmsm sampled", w.unconverged, "p.u.");
  return w;
}

void add_pmsm_point_options(CLI::App& cmd, PmsmSampled& o) {
  add_mtpa_point_options(cmd, o.current, o.torque_sign);
  add_settle_option(cmd, o);
}

// ---- IM ----
struct ImSampled : SampledOptions {
  MethodOptions m;
  double load = 0.5;
  bool hold_speed = false;
};
void add_im_point_options(CLI::App& cmd, ImSampled& o) {
  cmd.add_option("--load", o.load, "load torque T_L (p.u. of the rated torque; < 0: regenerating)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_flag("--hold-speed", o.hold_speed,
               "hold the rotor speed (no mechanics, speed integrator held), as the IM analysis' closed loop");
  add_method_options(cmd, o.m);
  add_settle_option(cmd, o);
}
sim::ImDriveOptions im_drive(Context& ctx, const ImSampled& o) {
  require_finite("--load", o.load);
  if (!(std::abs(o.load) <= 10))
    throw InputError(
        fmt::format("--load = {}: must be within +-10 (p.u. of the rated torque)", format_value(o.load)));
  sim::ImDriveOptions d = sim::read_im_drive_options(ctx.config());
  d.observer = observer_from(ctx, o.m);
  if (d.dead_time != 0)
    throw InputError(fmt::format(
        "sim.im.dead_time = {}: must be 0 for the sampled analysis (s; the dead-time voltage is not "
        "differentiable in the current)",
        format_value(d.dead_time)));
  return d;
}

}  // namespace

// After register_pmsm_commands, register_im_commands and the drives' configuration
// (register_sim_pmsm_commands, register_sim_im_commands).
void register_sampled_commands(Cli& cli) {
  // ------------------------------------------------------------------ pmsm sampled
  {
    CLI::App* group =
        cli.app().get_subcommand("pmsm")->add_subcommand("sampled",
                                                         "sampled-data small-signal analysis of the digital "
                                                         "drive (obstab simulate pmsm's, sim.pmsm.* keys) in "
                                                         "the z-plane");
    group->require_subcommand(1);
    group->fallthrough();

    auto p = std::make_shared<PmsmSampled>();
    CLI::App& poles =
        cli.add_command(*group, "poles",
                        "eigenvalues z of the drive's one-carrier-period map against speed; CSV columns "
                        "speed_pu, branch, z_re, "
                        "z_im, z_abs, s_re, s_im (s = ln(z) / (M T_s), 1/s; empty for z = 0), speed_rpm",
                        Output::data, [p](Context& ctx) {
                          const PmsmSweep w = pmsm_sweep(ctx, *p);
                          io::Table t = locus_columns();
                          for (std::size_t i = 0; i < w.points.size(); ++i)
                            add_locus_rows(t, w.grid.pu[i], w.grid.rpm[i], w.points[i]);
                          ctx.write(t);
                        });
    add_range_options(poles, *p, "default -1 p.u.", "default 1 p.u.", true);
    add_pmsm_point_options(poles, *p);

    auto s = std::make_shared<PmsmSampled>();
    CLI::App& stability = cli.add_command(
        *group, "stability",
        "unstable and marginal speed intervals of the sampled drive (|z| > 1, |z| = 1 within 1e-9 at grid "
        "points; ends at grid points)",
        Output::json, [s](Context& ctx) {
          const PmsmSweep w = pmsm_sweep(ctx, *s);
          const Json doc = stability_json(w.grid, w.points);
          ctx.write(doc);
        });
    add_range_options(stability, *s, "default -1 p.u.", "default 1 p.u.", true);
    add_pmsm_point_options(stability, *s);

    // map and compare: speed x (f_s | current | delay)
    struct PmsmMap : PmsmSampled {
      AxisGrid axis;
      CLI::App* app = nullptr;
    };
    // The drives of the grid's axis values and the point function; checked before the sweep.
    struct PmsmGrid {
      Grid grid;
      AxisValues axis;
      sim::SampledLinearOptions lo;
      std::vector<sim::PmsmSimulation> drives;  // per axis value, at the first speed
      std::vector<double> currents;             // per axis value
    };
    auto pmsm_grid = [](Context& ctx, PmsmMap& o) {
      check_current(o);
      PmsmGrid pg;
      const sim::PmsmSimulation drive = pmsm_drive(ctx);
      pg.grid = read_grid(o, SpeedConversion::of(drive.plant.motor), -1.0, 1.0);
      pg.axis = resolve_axis(o.axis, o.points);
      CLI::Option* current = o.app->get_option("--current");
      if (pg.axis.axis == "current" && current->count() > 0)
        throw InputError(fmt::format("--current = {}: not with --axis current (the axis gives the current)",
                                     current->as<std::string>()));
      const double f_max = highest_f_s(pg.axis, 1.0 / drive.sampling.sampling_period);
      linear_options(o, 1.0 / f_max, 1);  // --settle-time in range
      // Settling work at the highest f_s bounds the whole grid.
      const long points = static_cast<long>(pg.grid.pu.size() * pg.axis.values.size());
      const double work = static_cast<double>(points) * std::ceil(o.settle_time * f_max);
      if (!(work <= kMaxSettleSamples))
        throw InputError(
            fmt::format("--settle-time = {}: {} operating points x {:.0f} samples of settling at f_s = {} Hz "
                        "exceed {:.0f} "
                        "drive samples (fewer points, a shorter --settle-time or a lower sampling frequency)",
                        format_value(o.settle_time), points, std::ceil(o.settle_time * f_max),
                        format_value(f_max), kMaxSettleSamples));
      pg.lo = linear_options(o, 1.0 / f_max, 1);
      for (double v : pg.axis.values) {
        sim::PmsmSimulation d = drive;
        double current_pu = o.current;
        if (pg.axis.axis == "f_s") d.sampling.sampling_period = d.controller.sampling_period = 1.0 / v;
        if (pg.axis.axis == "delay")
          d.sampling.computational_delay = d.controller.computational_delay = v != 0;
        if (pg.axis.axis == "current") current_pu = v;
        sim::pmsm_sampled_operating_point(d, pg.grid.pu.front(), current_pu, o.torque_sign);
        pg.drives.push_back(std::move(d));
        pg.currents.push_back(current_pu);
      }
      return pg;
    };
    auto pmsm_point = [](const PmsmGrid& pg, const PmsmMap& o, std::size_t i, std::size_t j) {
      return sim::pmsm_sampled_operating_point(pg.drives[j], pg.grid.pu[i], pg.currents[j], o.torque_sign);
    };
    auto run_pmsm_map = [pmsm_point](Context& ctx, const std::string& what, const PmsmGrid& pg,
                                     const PmsmMap& o) {
      return run_map(ctx, what, pg.grid, pg.axis,
                     [&](std::size_t i, std::size_t j, const sim::SampledLinearization* previous) {
                       return sim::linearize_pmsm_sampled(pmsm_point(pg, o, i, j), pg.lo, previous);
                     });
    };
    const std::string map_columns =
        "; columns speed_pu, f_s (Hz) | current_pu | computational_delay (0, 1), ";
    auto add_map_options = [](CLI::App& cmd, PmsmMap& o) {
      o.app = &cmd;
      o.points = 11;
      o.axis.axis = "f_s";
      o.axis.choices = {"f_s", "current", "delay"};
      o.axis.value_name = "current";
      o.axis.min = 0;
      o.axis.max = 1;
      o.axis.points = 5;
      add_range_options(cmd, o, "default -1 p.u.", "default 1 p.u.", true);
      add_axis_options(cmd, o.axis, "MTPA current (p.u. of I_B)");
      add_pmsm_point_options(cmd, o);
    };

    auto mp = std::make_shared<PmsmMap>();
    CLI::App& map = cli.add_command(*group, "map",
                                    "spectral radius of the sampled drive over a speed x sampling-frequency "
                                    "(--axis f_s), speed x current "
                                    "(--axis current) or speed x computational-delay (--axis delay) grid" +
                                        map_columns +
                                        "spectral_radius (empty where the drive diverged while settling), "
                                        "stable, marginal, converged (1 or "
                                        "0; 0: no fixed point found), speed_rpm; JSON adds "
                                        "stable_at_every_speed (per axis value) and, with "
                                        "--axis f_s, lowest_stable_f_s (the lowest grid f_s at which every "
                                        "grid speed is stable, null when "
                                        "none)",
                                    Output::data, [mp, pmsm_grid, run_pmsm_map](Context& ctx) {
                                      const PmsmGrid pg = pmsm_grid(ctx, *mp);
                                      write_map(ctx, run_pmsm_map(ctx, "pmsm sampled map", pg, *mp));
                                    });
    add_map_options(map, *mp);

    auto cp = std::make_shared<PmsmMap>();
    CLI::App& compare = cli.add_command(
        *group, "compare",
        "the grid points of `map` (same options) where the sampled verdict differs from that of (38) (or "
        "(39) "
        "where R_s_est is adapted), each checked by running the drive from its fixed point with a small "
        "perturbation" +
            map_columns +
            "sampled, spectral_radius, continuous (verdicts), max_real_part (1/s), drive_growth (per "
            "period), "
            "confirmed (1: the growth agrees with the sampled verdict), speed_rpm; a summary on stderr",
        Output::data, [cp, pmsm_grid, run_pmsm_map, pmsm_point](Context& ctx) {
          const PmsmGrid pg = pmsm_grid(ctx, *cp);
          const SampledMap m = run_pmsm_map(ctx, "pmsm sampled compare", pg, *cp);
          write_compare(
              ctx, "pmsm sampled compare", m,
              [&](std::size_t i, std::size_t j, const sim::SampledLinearization& r) {
                const sim::PmsmSimulation point = pmsm_point(pg, *cp, i, j);
                pmsm::AnalysisSetup a;
                a.motor = point.plant.motor;
                a.tuning = point.controller.tuning;
                a.current_pu = pg.currents[j];
                a.torque_sign = cp->torque_sign;
                const bool resistance =
                    std::find(r.state_names.begin(), r.state_names.end(), "R_s_est") != r.state_names.end();
                a.loop = resistance ? pmsm::Loop::resistance : pmsm::Loop::flux;
                const Eigen::MatrixXd A = pmsm::ClosedLoopBuilder(a)(pg.grid.pu[i]);
                return core::classify(Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues());
              },
              [&](std::size_t i, std::size_t j, const sim::SampledLinearization& r) {
                return sim::PmsmPeriodMap(pmsm_point(pg, *cp, i, j), pg.lo.settle_time)
                    .perturbation_growth(r);
              });
        });
    add_map_options(compare, *cp);

    auto m = std::make_shared<PmsmSampled>();
    CLI::App& matrix = cli.add_command(
        *group, "matrix",
        "the one-carrier-period map's Jacobian Phi at one speed, with its state names, fixed point and "
        "eigenvalues",
        Output::json, [m](Context& ctx) {
          check_current(*m);
          const sim::PmsmSimulation drive = pmsm_drive(ctx);
          const SpeedConversion c = SpeedConversion::of(drive.plant.motor);
          const GivenSpeed given = m->speed.required();
          const double speed_pu = given.in(SpeedUnit::pu, c);
          if (!(std::abs(speed_pu) <= sim::kSampledMaxSpeedPu))
            throw InputError(fmt::format("{} = {}: must be within +-{} p.u. for the sampled analysis",
                                         given.option, given.typed, format_value(sim::kSampledMaxSpeedPu)));
          const sim::SampledLinearization r =
              sim::linearize_pmsm_sampled(sim::pmsm_sampled_operating_point(drive, speed_pu, m->current,
                                                                            m->torque_sign),
                                          linear_options(*m, drive.sampling.sampling_period, 1));
          if (!r.converged) warn_unconverged(ctx, "pmsm sampled matrix", {speed_pu}, "p.u.");
          Json doc;
          doc["speed_pu"] = speed_pu;
          doc["speed_rpm"] = given.in(SpeedUnit::rpm, c);
          doc["current_pu"] = m->current;
          doc["torque_sign"] = m->torque_sign;
          doc.update(linearization_json(r));
          ctx.write(doc);
        });
    m->speed.add_options(matrix, "speed", "required, in one of the three forms", "--speed", SpeedUnit::pu);
    add_pmsm_point_options(matrix, *m);
  }

  // ------------------------------------------------------------------ im sampled
  {
    CLI::App* group =
        cli.app().get_subcommand("im")->add_subcommand("sampled",
                                                       "sampled-data small-signal analysis of the digital "
                                                       "drive (obstab simulate im's, sim.im.* keys) in the "
                                                       "z-plane");
    group->require_subcommand(1);
    group->fallthrough();

    auto p = std::make_shared<ImSampled>();
    CLI::App& poles =
        cli.add_command(*group, "poles",
                        "eigenvalues z of the drive's one-sample map against speed; CSV columns speed_pu, "
                        "branch, z_re, z_im, "
                        "z_abs, s_re, s_im (s = ln(z) / T_s, 1/s; empty for z = 0), speed_rpm",
                        Output::data, [p](Context& ctx) {
                          const sim::ImDriveOptions d = im_drive(ctx, *p);
                          const SpeedConversion c = SpeedConversion::of(d.plant);
                          const Grid g = read_grid(*p, c, 0.05, 1.0);
                          const sim::SampledLinearOptions lo = linear_options(*p, d.T_s, p->points);
                          ctx.progress() << "im sampled: " << g.pu.size() << " operating points\n";
                          io::Table t = locus_columns();
                          std::vector<double> unconverged;
                          sim::SampledLinearization r;
                          for (std::size_t i = 0; i < g.pu.size(); ++i) {
                            r = sim::linearize_im_sampled(d, g.rpm[i], p->load * d.plant.rated_torque(), lo,
                                                          p->hold_speed, i > 0 ? &r : nullptr);
                            if (!r.converged) unconverged.push_back(g.rpm[i]);
                            add_locus_rows(t, g.pu[i], g.rpm[i], r);
                          }
                          warn_unconverged(ctx, "im sampled", unconverged, "r/min");
                          ctx.write(t);
                        });
    cli.uses_paper_values(poles, {"im.observer"});
    add_range_options(poles, *p, "default 0.05 p.u.", "default 1 p.u.", false);
    add_im_point_options(poles, *p);

    auto st = std::make_shared<ImSampled>();
    CLI::App& stability = cli.add_command(
        *group, "stability",
        "unstable and marginal speed intervals of the sampled drive (|z| > 1, |z| = 1 within 1e-9 at grid "
        "points; ends at grid points)",
        Output::json, [st](Context& ctx) {
          const sim::ImDriveOptions d = im_drive(ctx, *st);
          const Grid g = read_grid(*st, SpeedConversion::of(d.plant), 0.05, 1.0);
          const sim::SampledLinearOptions lo = linear_options(*st, d.T_s, st->points);
          ctx.progress() << "im sampled: " << g.pu.size() << " operating points\n";
          std::vector<sim::SampledLinearization> points;
          std::vector<double> unconverged;
          for (std::size_t i = 0; i < g.pu.size(); ++i) {
            const sim::SampledLinearization* previous = points.empty() ? nullptr : &points.back();
            sim::SampledLinearization r =
                sim::linearize_im_sampled(d, g.rpm[i], st->load * d.plant.rated_torque(), lo, st->hold_speed,
                                          previous);
            if (!r.converged) unconverged.push_back(g.rpm[i]);
            points.push_back(std::move(r));
          }
          warn_unconverged(ctx, "im sampled", unconverged, "r/min");
          ctx.write(stability_json(g, points));
        });
    cli.uses_paper_values(stability, {"im.observer"});
    add_range_options(stability, *st, "default 0.05 p.u.", "default 1 p.u.", false);
    add_im_point_options(stability, *st);

    // map and compare: speed x (load | f_s | delay)
    struct ImMap : ImSampled {
      AxisGrid axis;
      CLI::App* app = nullptr;
    };
    struct ImGrid {
      Grid grid;
      AxisValues axis;
      sim::SampledLinearOptions lo;
      std::vector<sim::ImDriveOptions> drives;  // per axis value
      std::vector<double> loads;                // per axis value (N m)
    };
    auto im_grid = [](Context& ctx, ImMap& o, bool compare) {
      ImGrid ig;
      const sim::ImDriveOptions drive = im_drive(ctx, o);
      ig.grid = read_grid(o, SpeedConversion::of(drive.plant), 0.05, 1.0);
      ig.axis = resolve_axis(o.axis, o.points);
      CLI::Option* load = o.app->get_option("--load");
      if (ig.axis.axis == "load" && load->count() > 0)
        throw InputError(fmt::format("--load = {}: not with --axis load (the axis gives the load)",
                                     load->as<std::string>()));
      if (compare) o.hold_speed = true;  // the continuous closed loop holds the speed
      const double f_max = highest_f_s(ig.axis, 1.0 / drive.T_s);
      linear_options(o, 1.0 / f_max, 1);
      const long points = static_cast<long>(ig.grid.pu.size() * ig.axis.values.size());
      const double work = static_cast<double>(points) * std::ceil(o.settle_time * f_max);
      if (!(work <= kMaxSettleSamples))
        throw InputError(
            fmt::format("--settle-time = {}: {} operating points x {:.0f} samples of settling at f_s = {} Hz "
                        "exceed {:.0f} "
                        "drive samples (fewer points, a shorter --settle-time or a lower sampling frequency)",
                        format_value(o.settle_time), points, std::ceil(o.settle_time * f_max),
                        format_value(f_max), kMaxSettleSamples));
      ig.lo = linear_options(o, 1.0 / f_max, 1);
      for (double v : ig.axis.values) {
        sim::ImDriveOptions d = drive;
        double load_pu = o.load;
        if (ig.axis.axis == "f_s") d.T_s = 1.0 / v;
        if (ig.axis.axis == "delay") d.control.computational_delay = v != 0;
        if (ig.axis.axis == "load") load_pu = v;
        throw_if_invalid(d.validate());
        ig.drives.push_back(std::move(d));
        ig.loads.push_back(load_pu * drive.plant.rated_torque());
      }
      return ig;
    };
    auto run_im_map = [](Context& ctx, const std::string& what, const ImGrid& ig, const ImMap& o) {
      return run_map(ctx, what, ig.grid, ig.axis,
                     [&](std::size_t i, std::size_t j, const sim::SampledLinearization* previous) {
                       return sim::linearize_im_sampled(ig.drives[j], ig.grid.rpm[i], ig.loads[j], ig.lo,
                                                        o.hold_speed, previous);
                     });
    };
    auto add_map_options = [](CLI::App& cmd, ImMap& o, bool hold_flag) {
      o.app = &cmd;
      o.points = 11;
      o.axis.axis = "load";
      o.axis.choices = {"load", "f_s", "delay"};
      o.axis.value_name = "load";
      o.axis.min = -1;
      o.axis.max = 1;
      o.axis.points = 9;
      add_range_options(cmd, o, "default 0.05 p.u.", "default 1 p.u.", false);
      add_axis_options(cmd, o.axis, "load torque T_L (p.u. of the rated torque; < 0: regenerating)");
      cmd.add_option("--load", o.load, "load torque T_L (p.u. of the rated torque; < 0: regenerating)")
          ->check(finite_number())
          ->capture_default_str();
      if (hold_flag)
        cmd.add_flag("--hold-speed", o.hold_speed,
                     "hold the rotor speed (no mechanics, speed integrator held), as the IM analysis' closed "
                     "loop");
      add_method_options(cmd, o.m);
      add_settle_option(cmd, o);
    };
    const std::string map_columns = "; columns speed_pu, load_pu | f_s (Hz) | computational_delay (0, 1), ";

    auto mp = std::make_shared<ImMap>();
    CLI::App& map = cli.add_command(
        *group, "map",
        "spectral radius of the sampled drive over a speed x load (--axis load), speed x sampling-frequency "
        "(--axis f_s) or speed x computational-delay (--axis delay) grid" +
            map_columns +
            "spectral_radius (empty where the drive diverged while settling), stable, marginal, converged, "
            "speed_rpm; JSON adds stable_at_every_speed and, with --axis f_s, lowest_stable_f_s",
        Output::data, [mp, im_grid, run_im_map](Context& ctx) {
          const ImGrid ig = im_grid(ctx, *mp, false);
          write_map(ctx, run_im_map(ctx, "im sampled map", ig, *mp));
        });
    cli.uses_paper_values(map, {"im.observer"});
    add_map_options(map, *mp, true);

    auto cp = std::make_shared<ImMap>();
    CLI::App& compare = cli.add_command(
        *group, "compare",
        "the grid points of `map` (same options; the rotor speed held, as in the continuous closed loop) "
        "where "
        "the sampled verdict differs from that of the IM analysis' closed loop (6)+(8), each checked by "
        "running the drive from its fixed point with a small perturbation" +
            map_columns +
            "sampled, spectral_radius, continuous (verdicts), max_real_part (1/s), drive_growth (per "
            "sample), "
            "confirmed, speed_rpm; a summary on stderr",
        Output::data, [cp, im_grid, run_im_map](Context& ctx) {
          const ImGrid ig = im_grid(ctx, *cp, true);
          const SampledMap m = run_im_map(ctx, "im sampled compare", ig, *cp);
          write_compare(
              ctx, "im sampled compare", m,
              [&](std::size_t i, std::size_t j, const sim::SampledLinearization&) {
                const sim::ImDriveOptions& d = ig.drives[j];
                const double p = d.plant.pole_pairs();
                const double omega_m = ig.grid.rpm[i] * 2.0 * pi<double> / 60.0;
                const im::OperatingPoint op =
                    im::operating_point_from_torque(d.plant, p * omega_m,
                                                    ig.loads[j] + d.mechanics.B * omega_m,
                                                    d.control.rotor_flux_ref);
                const sim::ImHeldObserver held = sim::im_held_observer(d.plant, d.observer, d.speed, op);
                return im::closed_loop_spectrum_verdict(sim::im_held_closed_loop_model(held));
              },
              [&](std::size_t i, std::size_t j, const sim::SampledLinearization& r) {
                return sim::ImPeriodMap(ig.drives[j], ig.grid.rpm[i], ig.loads[j], ig.lo.settle_time, true)
                    .perturbation_growth(r, 1e-6, 2000);
              });
        });
    cli.uses_paper_values(compare, {"im.observer"});
    add_map_options(compare, *cp, false);

    auto m = std::make_shared<ImSampled>();
    CLI::App& matrix = cli.add_command(
        *group, "matrix",
        "the one-sample map's Jacobian Phi at one speed, with its state names, fixed point and "
        "eigenvalues",
        Output::json, [m](Context& ctx) {
          const sim::ImDriveOptions d = im_drive(ctx, *m);
          const SpeedConversion c = SpeedConversion::of(d.plant);
          const GivenSpeed given = m->speed.required();
          const double rpm = given.in(SpeedUnit::rpm, c), speed_pu = given.in(SpeedUnit::pu, c);
          if (!(std::abs(speed_pu) <= sim::kSampledMaxSpeedPu))
            throw InputError(fmt::format("{} = {}: must be within +-{} p.u. for the sampled analysis",
                                         given.option, given.typed, format_value(sim::kSampledMaxSpeedPu)));
          const sim::SampledLinearization r =
              sim::linearize_im_sampled(d, rpm, m->load * d.plant.rated_torque(),
                                        linear_options(*m, d.T_s, 1), m->hold_speed);
          if (!r.converged) warn_unconverged(ctx, "im sampled matrix", {rpm}, "r/min");
          Json doc;
          doc["speed_rpm"] = rpm;
          doc["speed_pu"] = speed_pu;
          doc["load_pu"] = m->load;
          doc["hold_speed"] = m->hold_speed;
          doc.update(linearization_json(r));
          ctx.write(doc);
        });
    cli.uses_paper_values(matrix, {"im.observer"});
    m->speed.add_options(matrix, "rotor speed", "required, in one of the two forms");
    add_im_point_options(matrix, *m);
  }
}

}  // namespace obstab::cli
