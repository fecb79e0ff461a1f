// `obstab pmsm bode` and `obstab pmsm margins`: the PMSM adaptation loops broken at one adaptation
// input (pmsm/analysis.hpp, pmsm/loop_response.hpp), their frequency response and margins at one speed or
// over a speed range. Column and key names are part of the public interface (docs/cli.md, "obstab pmsm").
#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/loop_response.hpp"
#include "obstab/pmsm/nonlinear.hpp"
#include "pmsm_mismatch.hpp"
#include "pmsm_options.hpp"
#include "speeds.hpp"

namespace obstab::cli {
namespace {

using pmsm::BrokenLoop;

struct LoopOptions {
  std::string loop = "speed";
  double current = 1.0;
  int torque_sign = 1;
  double w_min = 0.1, w_max = 1e5;
};

void add_loop_options(CLI::App& cmd, LoopOptions& o) {
  cmd.add_option(
         "--loop", o.loop,
         "where the loop is broken: speed (the speed adaptation (8) of the observer without parameter "
         "adaptation), flux (the PM-flux adaptation (18) in (38)) or resistance (the R_s adaptation "
         "(19) in (39))")
      ->check(one_of({"speed", "flux", "resistance"}))
      ->capture_default_str();
}
void add_point_options(CLI::App& cmd, LoopOptions& o) {
  add_mtpa_point_options(cmd, o.current, o.torque_sign);
}
void add_band_options(CLI::App& cmd, LoopOptions& o) {
  cmd.add_option("--w-min", o.w_min, "lowest frequency (rad/s), > 0")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--w-max", o.w_max, "highest frequency (rad/s)")
      ->check(finite_number())
      ->capture_default_str();
}

pmsm::AnalysisSetup read_loop_setup(const Context& ctx, const LoopOptions& o, BrokenLoop loop) {
  pmsm::AnalysisSetup s;
  s.motor = pmsm::read_motor(ctx.config());
  s.tuning = pmsm::read_observer_tuning(ctx.config());
  require_finite("--current", o.current);
  if (o.current < 0) throw InputError(fmt::format("--current = {}: must be >= 0 (p.u.)", o.current));
  require_current_in_range("--current", o.current);
  s.current_pu = o.current;
  s.torque_sign = o.torque_sign;
  s.loop = pmsm::closed_loop_of(loop);
  if (s.loop == pmsm::Loop::resistance && !s.motor.salient())
    throw InputError(fmt::format(
        "pmsm.L_q = {}: must differ from pmsm.L_d = {} for --loop resistance (K_eps = 0 in (13): HF signal "
        "injection gives no position information on a non-salient motor) (H)",
        s.motor.L_q, s.motor.L_d));
  throw_if_invalid(s.validate());
  return s;
}

void require_band(const LoopOptions& o) {
  require_positive("--w-min", o.w_min);
  require_positive("--w-max", o.w_max);
  if (o.w_min < kMinLoopFrequency)
    throw InputError(fmt::format("--w-min = {}: must be >= {} rad/s (L(s) has integrators at s = 0)",
                                 format_value(o.w_min), format_value(kMinLoopFrequency)));
  if (o.w_max > kMaxLoopFrequency)
    throw InputError(fmt::format("--w-max = {}: must be <= {} rad/s", format_value(o.w_max),
                                 format_value(kMaxLoopFrequency)));
  if (!(o.w_min < o.w_max))
    throw InputError(
        fmt::format("--w-max = {}: must be > --w-min = {}", format_value(o.w_max), format_value(o.w_min)));
}

// Why the broken loop is identically zero at this operating point ("" when it is not): the
// adaptation gain of the loop is zero there, so nothing is fed back.
std::string zero_loop_reason(const pmsm::ErrorDynamicsModel& m, BrokenLoop loop) {
  const pmsm::OperatingGains g = pmsm::operating_gains(m);
  if (loop == BrokenLoop::flux && g.k_psi0 == 0.0)
    return "the PM-flux adaptation gain k_psi of (35) is 0 at this speed (scheduled, |speed| <= "
           "pmsm.observer.omega_delta_pu)";
  if (loop == BrokenLoop::resistance && g.k_R0 == 0.0)
    return m.op.i_s0(1) == 0.0 ? "the R_s adaptation gain k_R of (36) is 0 at no load (i_q = 0)"
                               : "the R_s adaptation gain k_R of (36) is 0 at this speed (|speed| >= "
                                 "pmsm.observer.omega_delta_pu)";
  return "";
}

Json finite_or_null(double v) { return std::isfinite(v) ? Json(v + 0.0) : Json(nullptr); }

Json poles_json(const Eigen::VectorXcd& e) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < e.size(); ++i)
    a.push_back(Json{{"re", e(i).real() + 0.0}, {"im", e(i).imag() + 0.0}});
  return a;
}

double marginal_tolerance(const Context& ctx) {
  const core::StabilityOptions opt = stability_options(ctx.config());
  throw_if_invalid(opt.validate());
  return opt.marginal_tolerance;
}

// With --mismatch: motor + observer linearized at their equilibrium (the observer of [18] for the
// speed loop) and the loop broken in its matrix (pmsm::broken_loop_from_matrix).
pmsm::LoopLinearization mismatched_linearization(const pmsm::ErrorDynamicsModel& m, BrokenLoop loop,
                                                 const pmsm::MotorParameters& observer) {
  return loop == BrokenLoop::speed ? pmsm::linearize_speed_loop(m, observer)
                                   : pmsm::linearize_loop(m, observer);
}

const char* const kBodeMismatchEffect =
    "the loop of motor + observer linearized at their equilibrium, with the steady-state estimation "
    "errors (\"equilibrium\", JSON)";

}  // namespace

void register_pmsm_loop_commands(Cli& cli, CLI::App& group) {
  // ---- bode ----
  {
    struct Opts {
      LoopOptions l;
      SpeedOption speed;
      long points = 400;
      PmsmMismatchOption mismatch;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "bode",
        "frequency response L(j w) of an adaptation loop broken at its adaptation input, with gain and phase "
        "margins and the closed-loop verdict; CSV columns w_rad_s, re, im, mag_db, phase_deg (unwrapped), "
        "gain_margin_db, phase_crossover_w, phase_margin_deg, gain_crossover_w, closed_loop_stable",
        Output::data, [o](Context& ctx) {
          const GivenSpeed given = o->speed.required();
          require_band(o->l);
          require_grid("--w-min", o->l.w_min, "--w-max", o->l.w_max, "--points", o->points);
          const BrokenLoop loop = pmsm::parse_broken_loop(o->l.loop);
          const pmsm::AnalysisSetup s = read_loop_setup(ctx, o->l, loop);
          const double speed_pu = given.in(SpeedUnit::pu, SpeedConversion::of(s.motor));
          const pmsm::ClosedLoopBuilder builder(s);
          const pmsm::ErrorDynamicsModel m = builder.model(speed_pu);
          if (const std::string why = zero_loop_reason(m, loop); !why.empty())
            throw InputError(fmt::format("--loop {} at {} = {}: {}; the loop is open, L(s) = 0", o->l.loop,
                                         given.option,
                                         given.typed.empty() ? format_value(given.value) : given.typed, why));
          std::optional<Mismatch> mm;
          std::optional<pmsm::LoopLinearization> lin;
          if (o->mismatch.given()) {
            mm = parse_mismatch("--mismatch", o->mismatch.typed, pmsm_mismatch_spec());
            lin = mismatched_linearization(m, loop, pmsm_observer_parameters(s.motor, *mm));
          }
          const core::RealStateSpace L =
              lin ? pmsm::broken_loop_from_matrix(lin->A, loop) : pmsm::broken_loop_state_space(m, loop);
          const auto w = core::logspace(o->l.w_min, o->l.w_max, static_cast<int>(o->points));
          const core::FrequencyResponse fr = core::frequency_response(L, w);
          const pmsm::LoopMargins a =
              pmsm::loop_margins(L, o->l.w_min, o->l.w_max, std::max(2000, static_cast<int>(o->points)),
                                 marginal_tolerance(ctx));
          io::Table t;
          t.add_double_column("w_rad_s").add_double_column("re").add_double_column("im");
          t.add_double_column("mag_db").add_double_column("phase_deg");
          for (std::size_t i = 0; i < w.size(); ++i)
            t.add_row({fr.w[i], fr.value[i].real(), fr.value[i].imag(), fr.mag_db[i], fr.phase_deg[i]});
          const core::Margins& mg = a.margins;
          if (ctx.format() == io::Format::json) {
            Json doc = obstab::cli::to_json(t);
            doc["loop"] = o->l.loop;
            doc["speed_pu"] = speed_pu;
            doc["current_pu"] = s.current_pu;
            doc["input"] = L.input_names.front();
            doc["output"] = L.output_names.front();
            doc["margins"] = Json{{"gain_margin_db", finite_or_null(mg.gain_margin_db)},
                                  {"phase_crossover_w", finite_or_null(mg.phase_crossover_w)},
                                  {"phase_margin_deg", finite_or_null(mg.phase_margin_deg)},
                                  {"gain_crossover_w", finite_or_null(mg.gain_crossover_w)}};
            doc["closed_loop_poles"] = poles_json(a.closed_loop_poles);
            doc["closed_loop_stable"] = a.closed_loop_stable;
            if (lin) {
              doc["mismatch"] = pmsm_mismatch_json(*mm);
              doc["equilibrium"] = pmsm_equilibrium_json(*lin);
            }
            ctx.write(doc);
            return;
          }
          // margins repeated on every row (empty field = none: no crossover in [w-min, w-max])
          const std::size_t n = w.size();
          t.add_column("gain_margin_db", std::vector<double>(n, mg.gain_margin_db), true);
          t.add_column("phase_crossover_w", std::vector<double>(n, mg.phase_crossover_w), true);
          t.add_column("phase_margin_deg", std::vector<double>(n, mg.phase_margin_deg), true);
          t.add_column("gain_crossover_w", std::vector<double>(n, mg.gain_crossover_w), true);
          t.add_column("closed_loop_stable", std::vector<std::int64_t>(n, a.closed_loop_stable ? 1 : 0));
          ctx.write(t);
        });
    add_loop_options(cmd, o->l);
    o->speed.add_options(cmd, "speed", "required, in one of the three forms", "--speed", SpeedUnit::pu);
    add_point_options(cmd, o->l);
    add_band_options(cmd, o->l);
    cmd.add_option("--points", o->points, "number of frequencies (log spaced), >= 2")->capture_default_str();
    add_pmsm_mismatch_option(cmd, o->mismatch, kBodeMismatchEffect);
  }

  // ---- margins ----
  {
    struct Opts {
      LoopOptions l;
      SpeedRange speeds;
      long points = 101;
      long w_points = 2000;
      PmsmMismatchOption mismatch;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "margins",
        "gain and phase margins of an adaptation loop broken at its adaptation input, one row per speed; CSV "
        "columns speed_pu, gain_margin_db, phase_crossover_w, phase_margin_deg, gain_crossover_w, "
        "closed_loop_stable, max_real_part (1/s), speed_rpm",
        Output::data, [o](Context& ctx) {
          require_band(o->l);
          if (o->w_points < 2 || o->w_points > 1'000'000)
            throw InputError(fmt::format("--w-points = {}: must be in [2, 1000000]", o->w_points));
          const BrokenLoop loop = pmsm::parse_broken_loop(o->l.loop);
          const pmsm::AnalysisSetup s = read_loop_setup(ctx, o->l, loop);
          const SpeedConversion c = SpeedConversion::of(s.motor);
          const double wd = s.tuning.omega_delta_pu;
          const bool res = loop == BrokenLoop::resistance;
          // k_R of (36) is 0 at |speed| >= omega_delta_pu: the resistance loop's default grid is
          // the centres of --points equal cells of (-omega_delta_pu, omega_delta_pu).
          const double inner = res ? wd * (1.0 - 1.0 / static_cast<double>(std::max(o->points, 2L))) : 1.0;
          const SpeedRange::Resolved r = o->speeds.resolve(c, -inner, inner, SpeedUnit::pu);
          require_grid(r.min.option, r.min.value, r.max.option, r.max.value, "--points", o->points);
          require_grid_product("--points", o->points, "--w-points", o->w_points);
          r.min.in(SpeedUnit::pu, c);  // both ends in range, hence every point between them
          r.max.in(SpeedUnit::pu, c);
          r.min.in(SpeedUnit::rpm, c);
          r.max.in(SpeedUnit::rpm, c);
          const double tol = marginal_tolerance(ctx);
          const pmsm::ClosedLoopBuilder builder(s);
          std::optional<Mismatch> mm;
          pmsm::MotorParameters observer = s.motor;
          if (o->mismatch.given()) {
            mm = parse_mismatch("--mismatch", o->mismatch.typed, pmsm_mismatch_spec());
            observer = pmsm_observer_parameters(s.motor, *mm);
          }
          io::Table t;
          t.add_double_column("speed_pu")
              .add_double_column("gain_margin_db", true)
              .add_double_column("phase_crossover_w", true)
              .add_double_column("phase_margin_deg", true)
              .add_double_column("gain_crossover_w", true)
              .add_int_column("closed_loop_stable")
              .add_double_column("max_real_part")
              .add_double_column("speed_rpm");
          if (mm) t.add_double_column("theta_m_err_rad");
          long zero_loops = 0, unstable = 0, lost = 0;
          std::string first_reason;
          const auto rows = [&](io::RowSink& sink) {
            for (long i = 0; i < o->points; ++i) {
              const auto k = static_cast<std::size_t>(i);
              const double speed_pu = r.point(o->points, k, SpeedUnit::pu, c);
              const pmsm::ErrorDynamicsModel m = builder.model(speed_pu);
              std::optional<pmsm::LoopLinearization> lin;
              if (mm) {
                try {
                  lin = mismatched_linearization(m, loop, observer);
                } catch (const std::exception& e) {  // no isolated equilibrium, or the continuation lost it
                  if (first_reason.empty()) first_reason = fmt::format("at {} p.u.: {}", speed_pu, e.what());
                  ++lost;
                  continue;
                }
              }
              if (!zero_loop_reason(m, loop).empty()) ++zero_loops;
              const pmsm::LoopMargins a =
                  pmsm::loop_margins(lin ? pmsm::broken_loop_from_matrix(lin->A, loop)
                                         : pmsm::broken_loop_state_space(m, loop),
                                     o->l.w_min, o->l.w_max, static_cast<int>(o->w_points), tol);
              if (!a.closed_loop_stable) ++unstable;
              const core::Margins& mg = a.margins;
              std::vector<io::Cell> row = {speed_pu,
                                           mg.gain_margin_db,
                                           mg.phase_crossover_w,
                                           mg.phase_margin_deg,
                                           mg.gain_crossover_w,
                                           a.closed_loop_stable ? 1 : 0,
                                           a.max_real_part,
                                           r.point(o->points, k, SpeedUnit::rpm, c)};
              if (lin) row.emplace_back(lin->equilibrium.theta_m_err);
              sink.add_row(row);
            }
            if (mm && lost == o->points)
              throw std::runtime_error(fmt::format(
                  "pmsm margins --mismatch {}: no speed of the grid has an equilibrium (first {})",
                  mm->text(), first_reason));
          };
          const auto notes = [&] {
            if (lost > 0)
              ctx.warn(
                  fmt::format("pmsm margins: {} of {} speeds left out: no equilibrium of the mismatched "
                              "observer ({}; first {})",
                              lost, o->points, mm->text(), first_reason));
            if (zero_loops > 0)
              ctx.warn(
                  fmt::format("pmsm margins: at {} of {} speeds the adaptation gain of --loop {} is 0 (L(s) "
                              "= 0: infinite "
                              "margins, empty fields)",
                              zero_loops, o->points, o->l.loop));
          };
          if (ctx.format() != io::Format::json) {
            const std::unique_ptr<io::TableWriter> out = ctx.stream(t);
            rows(*out);
            out->finish();
            notes();
            return;
          }
          rows(t);
          Json doc = obstab::cli::to_json(t);
          doc["loop"] = o->l.loop;
          doc["current_pu"] = s.current_pu;
          doc["summary"] = Json{{"not_stable_points", unstable}, {"total_points", o->points - lost}};
          if (mm) {
            doc["mismatch"] = pmsm_mismatch_json(*mm);
            doc["summary"]["no_equilibrium_points"] = lost;
          }
          ctx.write(doc);
          notes();
        });
    add_loop_options(cmd, o->l);
    o->speeds
        .add_options(cmd, "lowest speed", "highest speed",
                     "default -1 p.u. (speed, flux), -omega_delta_pu (1 - 1/N) (resistance, N = --points: "
                     "the cell centres of (-omega_delta_pu, omega_delta_pu), where k_R of (36) is not 0)",
                     "default 1 p.u. (speed, flux), omega_delta_pu (1 - 1/N) (resistance)", "--speed-min",
                     "--speed-max", SpeedUnit::pu);
    cmd.add_option("--points", o->points, "number of speed grid points (>= 2)")->capture_default_str();
    add_point_options(cmd, o->l);
    add_band_options(cmd, o->l);
    cmd.add_option("--w-points", o->w_points,
                   "frequency grid points (log spaced) of the crossover search at each speed, >= 2")
        ->capture_default_str();
    add_pmsm_mismatch_option(cmd, o->mismatch,
                             "the loop of motor + observer linearized at their equilibrium at each speed, "
                             "with its position error (theta_m_err_rad); speeds without one left out");
  }
}

}  // namespace obstab::cli
