// `obstab pmsm sampled poles|stability|matrix` and `obstab im sampled poles|matrix`: the
// sampled-data small-signal analysis of the time-domain drives (sim/sampled_linear.hpp; the
// discrete model is described in docs/sampled.md).
#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "im_options.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/sim/im_drive.hpp"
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
    w.points.push_back(
        sim::linearize_pmsm_sampled(sim::pmsm_sampled_operating_point(drive, speed, o.current, o.torque_sign),
                                    lo));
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
          // Runs of grid points with the same verdict: unstable (|z| > 1 + tolerance), marginal.
          auto runs = [&](auto&& in) {
            Json a = Json::array();
            for (std::size_t i = 0; i < w.points.size(); ++i) {
              if (!in(w.points[i])) continue;
              if (i == 0 || !in(w.points[i - 1])) a.push_back(Json::array({w.grid.pu[i], w.grid.pu[i]}));
              a.back()[1] = w.grid.pu[i];
            }
            return a;
          };
          Json radius = Json::array();
          double max_radius = -1, at = 0;
          for (std::size_t i = 0; i < w.points.size(); ++i) {
            const double r = w.points[i].spectral_radius;
            radius.push_back(r);
            if (r > max_radius) {
              max_radius = r;
              at = w.grid.pu[i];
            }
          }
          Json doc;
          doc["unstable"] = runs([](const sim::SampledLinearization& r) { return !r.stable && !r.marginal; });
          doc["marginal"] = runs([](const sim::SampledLinearization& r) { return r.marginal; });
          doc["max_spectral_radius"] = max_radius;
          doc["speed_pu_at_max"] = at;
          doc["speed_pu"] = w.grid.pu;
          doc["spectral_radius"] = radius;
          doc["period_samples"] = w.points.front().period_samples;
          doc["sampling_period"] = w.points.front().sampling_period;
          ctx.write(doc);
        });
    add_range_options(stability, *s, "default -1 p.u.", "default 1 p.u.", true);
    add_pmsm_point_options(stability, *s);

    struct Rates {
      double min = 2000, max = 10000;
      long points = 9;
    };
    auto mp = std::make_shared<PmsmSampled>();
    mp->points = 11;
    auto rates = std::make_shared<Rates>();
    CLI::App& map = cli.add_command(
        *group, "map",
        "spectral radius of the sampled drive over a speed x sampling-frequency grid; CSV columns speed_pu, "
        "f_s "
        "(Hz), spectral_radius (empty where the drive diverged while settling), stable, marginal, converged "
        "(1 "
        "or 0; 0: no fixed point found), speed_rpm; JSON adds lowest_stable_f_s (the lowest grid f_s at "
        "which "
        "every grid speed is stable, null when none)",
        Output::data, [mp, rates](Context& ctx) {
          check_current(*mp);
          require_grid("--f-s-min", rates->min, "--f-s-max", rates->max, "--f-s-points", rates->points,
                       kMaxSampledPoints);
          if (!(rates->min >= kMinSampling))
            throw InputError(fmt::format("--f-s-min = {}: must be >= {} (Hz)", format_value(rates->min),
                                         format_value(kMinSampling)));
          if (!(rates->max <= kMaxSampling))
            throw InputError(fmt::format("--f-s-max = {}: must be <= {} (Hz)", format_value(rates->max),
                                         format_value(kMaxSampling)));
          const sim::PmsmSimulation drive = pmsm_drive(ctx);
          const Grid g = read_grid(*mp, SpeedConversion::of(drive.plant.motor), -1.0, 1.0);
          const std::vector<double> rate_grid =
              core::linspace(rates->min, rates->max, static_cast<int>(rates->points));
          if (static_cast<double>(mp->points) * rates->points > kMaxSampledPoints * 10.0)
            throw InputError(
                fmt::format("--f-s-points = {}: {} x {} operating points exceed {} (fewer points)",
                            rates->points, mp->points, rates->points, kMaxSampledPoints * 10));
          linear_options(*mp, 1.0 / rates->max, 1);  // --settle-time in range
          // Settling work at the highest f_s bounds the whole grid.
          const double work =
              static_cast<double>(mp->points) * rates->points * std::ceil(mp->settle_time * rates->max);
          if (!(work <= kMaxSettleSamples))
            throw InputError(
                fmt::format("--f-s-max = {}: {} operating points x {:.0f} samples of settling exceed "
                            "{:.0f} drive samples (fewer points, a shorter --settle-time or a lower "
                            "--f-s-max)",
                            format_value(rates->max), mp->points * rates->points,
                            std::ceil(mp->settle_time * rates->max), kMaxSettleSamples));
          const sim::SampledLinearOptions lo =
              linear_options(*mp, 1.0 / rates->max, mp->points * rates->points);
          std::vector<sim::PmsmSimulation> drives;  // per f_s; checked before the sweep starts
          for (double f_s : rate_grid) {
            sim::PmsmSimulation d = drive;
            d.sampling.sampling_period = d.controller.sampling_period = 1.0 / f_s;
            sim::pmsm_sampled_operating_point(d, g.pu.front(), mp->current, mp->torque_sign);
            drives.push_back(std::move(d));
          }
          ctx.progress() << "pmsm sampled map: " << g.pu.size() * rate_grid.size() << " operating points\n";
          io::Table t;
          t.add_double_column("speed_pu")
              .add_double_column("f_s")
              .add_double_column("spectral_radius", true)
              .add_int_column("stable")
              .add_int_column("marginal")
              .add_int_column("converged")
              .add_double_column("speed_rpm");
          long diverged = 0, unconverged = 0;
          std::optional<double> lowest;
          for (std::size_t j = 0; j < rate_grid.size(); ++j) {
            const double f_s = rate_grid[j];
            const sim::PmsmSimulation& d = drives[j];
            bool all_stable = true;
            for (std::size_t i = 0; i < g.pu.size(); ++i) {
              const sim::PmsmSimulation point =
                  sim::pmsm_sampled_operating_point(d, g.pu[i], mp->current, mp->torque_sign);
              try {
                const sim::SampledLinearization r = sim::linearize_pmsm_sampled(point, lo);
                all_stable = all_stable && r.stable;
                if (!r.converged) ++unconverged;
                t.add_row({g.pu[i], f_s, r.spectral_radius, static_cast<long>(r.stable),
                           static_cast<long>(r.marginal), static_cast<long>(r.converged), g.rpm[i]});
              } catch (const std::runtime_error&) {
                // The drive diverged while settling (its state overflowed): no steady state.
                all_stable = false;
                ++diverged;
                t.add_row({g.pu[i], f_s, NAN, 0L, 0L, 0L, g.rpm[i]});
              }
            }
            if (all_stable && !lowest) lowest = f_s;
          }
          if (diverged > 0)
            ctx.warn(
                fmt::format("pmsm sampled map: the drive diverged while settling at {} of {} points "
                            "(converged = 0, spectral_radius empty, counted as not stable)",
                            diverged, g.pu.size() * rate_grid.size()));
          if (unconverged > 0)
            ctx.warn(fmt::format(
                "pmsm sampled map: the periodic steady state was not found to the tolerance at {} "
                "of {} points (converged = 0)",
                unconverged, g.pu.size() * rate_grid.size()));
          if (ctx.format() != io::Format::json) {
            ctx.write(t);
            return;
          }
          Json doc = cli::to_json(t);
          doc["lowest_stable_f_s"] = lowest ? Json(*lowest) : Json(nullptr);
          ctx.write(doc);
        });
    add_range_options(map, *mp, "default -1 p.u.", "default 1 p.u.", true);
    map.add_option("--f-s-min", rates->min, "lowest sampling frequency (Hz)")
        ->check(finite_number())
        ->capture_default_str();
    map.add_option("--f-s-max", rates->max, "highest sampling frequency (Hz)")
        ->check(finite_number())
        ->capture_default_str();
    map.add_option("--f-s-points", rates->points, "number of sampling frequencies (>= 2, <= 200)")
        ->capture_default_str();
    add_pmsm_point_options(map, *mp);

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
                          for (std::size_t i = 0; i < g.pu.size(); ++i) {
                            const sim::SampledLinearization r =
                                sim::linearize_im_sampled(d, g.rpm[i], p->load * d.plant.rated_torque(), lo,
                                                          p->hold_speed);
                            if (!r.converged) unconverged.push_back(g.rpm[i]);
                            add_locus_rows(t, g.pu[i], g.rpm[i], r);
                          }
                          warn_unconverged(ctx, "im sampled", unconverged, "r/min");
                          ctx.write(t);
                        });
    cli.uses_paper_values(poles, {"im.observer"});
    add_range_options(poles, *p, "default 0.05 p.u.", "default 1 p.u.", false);
    add_im_point_options(poles, *p);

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
