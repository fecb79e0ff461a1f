// `obstab tune pmsm` and `obstab tune im`: NLopt tuning of the observer gains, reported
// beside the configured (paper) gains.
//
//   obstab tune pmsm --loop flux --points 201 --format json
//   obstab tune pmsm --loop flux --format toml --out tuned.toml && obstab --config tuned.toml pmsm poles
//   obstab tune im --method proposed --format json
//   obstab tune im --format toml --out tuned.toml && obstab --config tuned.toml im map
//
// tune pmsm:
// JSON: {"problem", "loop", "params": {name: value}, "baseline": {name: value}, "objective",
//        "baseline_objective", "objective_unit": "1/s", "worst_speed_pu", "nlopt_result", "message",
//        "algorithm", "evaluations", "seconds", "feasible", "baseline_feasible",
//        "constraints": {name: value}, "baseline_constraints": {name: value}, "grid": {...}}.
// TOML (--format toml): the effective configuration with the tuned pmsm.observer.* values, which
// --config reads back.
// tune im: the worst speed-loop (10) phase margin over a speed grid (maximised) subject to a stable
// speed x slip map of the 5-state closed loop (tune/im_problems.hpp). JSON: {"problem": "im",
//   "method", "params", "baseline", "objective", "baseline_objective", "objective_unit": "deg",
//   "worst_speed_rpm", "nlopt_result", "message", "algorithm", "evaluations", "seconds", "feasible",
//   "baseline_feasible", "constraints", "baseline_constraints", "map_max_real_part",
//   "baseline_map_max_real_part", "grid": {...}}. TOML: the configuration with im.observer.method
// and the tuned im.observer.* values.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/tune/im_problems.hpp"
#include "obstab/tune/pmsm_problems.hpp"
#include "range_guard.hpp"
#include "speeds.hpp"

namespace obstab::cli {

namespace {

struct TuneOptions {
  std::string loop = "flux";
  SpeedRange speeds;  // default -1..1 p.u.
  int points = 201;
  std::optional<double> current_min, current_max;
  std::optional<int> current_points;
  int torque_sign = 1;
  std::string zeta_min = "0.2";
};

std::pair<std::string, std::pair<double, double>> parse_bound(const std::string& text) {
  const auto eq = text.find('='), colon = text.find(':', eq == std::string::npos ? 0 : eq);
  auto fail = [&]() {
    return InputError(fmt::format("--bounds = {}: must be NAME=LO:HI with finite numbers LO < HI", text));
  };
  if (eq == std::string::npos || colon == std::string::npos || eq == 0) throw fail();
  try {
    std::size_t n1 = 0, n2 = 0;
    const std::string lo = text.substr(eq + 1, colon - eq - 1), hi = text.substr(colon + 1);
    const double a = std::stod(lo, &n1), b = std::stod(hi, &n2);
    if (n1 != lo.size() || n2 != hi.size() || !std::isfinite(a) || !std::isfinite(b) || !(a < b))
      throw fail();
    return {text.substr(0, eq), {a, b}};
  } catch (const std::logic_error&) {
    throw fail();
  }
}

nlohmann::json values_json(const tune::Values& v) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, x] : v) j[k] = x;
  return j;
}

// The options both tune commands share: parameters, bounds, NLopt, output.
struct CommonOptions {
  std::vector<std::string> params;
  std::vector<std::string> bounds;  // NAME=LO:HI
  std::string algorithm;
  bool global = false;
  int max_evals = 1000;
  long long seed = 42;  // signed so that a negative value is rejected, not wrapped
  double xtol_rel = 1e-4;
  double ftol_rel = 1e-7;
  std::string format = "json";
  std::string out;
};

void add_common_options(CLI::App& cmd, CommonOptions& o, const std::string& params_help,
                        const std::string& bounds_help, const std::string& algorithm_help) {
  cmd.add_option("--params", o.params, params_help)->delimiter(',');
  cmd.add_option("--bounds", o.bounds, bounds_help);
  cmd.add_option("--algorithm", o.algorithm, algorithm_help);
  cmd.add_flag("--global", o.global, "global phase first (GN_ISRES / GN_DIRECT_L), then a local polish");
  cmd.add_option("--max-evals", o.max_evals, "maximum objective evaluations (>= 2)")->capture_default_str();
  cmd.add_option("--seed", o.seed, "seed of NLopt's random numbers (stochastic algorithms), >= 0")
      ->capture_default_str();
  cmd.add_option("--xtol-rel", o.xtol_rel, "relative parameter tolerance (>= 0)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--ftol-rel", o.ftol_rel, "relative objective tolerance (>= 0, 0 = off)")
      ->check(finite_number())
      ->capture_default_str();
}

void add_output_options(CLI::App& cmd, CommonOptions& o) {
  cmd.add_option("--format", o.format, "json (result) or toml (configuration with the tuned gains)")
      ->check(one_of({"json", "toml"}))
      ->capture_default_str();
  cmd.add_option("--out", o.out, "output file (written atomically); default stdout");
}

// The range guard (RangeGuard) at the grid point of the worst spectral abscissa, for the tuned
// and for the configured gains: where that verdict is undetermined, the objective (the PMSM's) or
// the map constraint (the IM's) is rounding noise, and a warning line says so.
void guard_pmsm_result(Context& ctx, const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& base,
                       const tune::PmsmTuningOptions& p, const tune::PmsmTuningResult& r) {
  RangeGuard guard;
  for (const auto& [tuning, stats] :
       {std::pair<const pmsm::ObserverTuning*, const tune::SpectrumStats*>{&r.tuned, &r.tuned_spectrum},
        {&base, &r.baseline_spectrum}}) {
    if (!std::isfinite(stats->max_real_part)) continue;
    pmsm::AnalysisSetup setup;
    setup.motor = motor;
    setup.tuning = *tuning;
    setup.current_pu = stats->p2_at_max_real;
    setup.torque_sign = p.torque_sign;
    setup.loop = p.loop;
    const pmsm::ClosedLoopBuilder builder(setup);
    const double w = stats->p1_at_max_real;
    const Eigen::MatrixXd A = p.loop == pmsm::Loop::flux ? Eigen::MatrixXd(builder.flux(w))
                                                         : Eigen::MatrixXd(builder.resistance(w));
    if (A.allFinite()) guard.resolved(A);
  }
  if (guard.undetermined > 0)
    ctx.warn(guard.warning(fmt::format("tune pmsm: the worst spectral abscissa of {} of {} gain sets (tuned, "
                                       "configured) is",
                                       guard.undetermined, guard.checked),
                           ctx.inputs()));
}

void guard_im_result(Context& ctx, const im::AnalysisSetup& plant, const tune::ImTuningResult& r) {
  RangeGuard guard;
  for (const auto& [observer, stats] :
       {std::pair<const im::ObserverOptions*, const tune::SpectrumStats*>{&r.tuned, &r.tuned_map},
        {&plant.observer, &r.baseline_map}}) {
    if (!std::isfinite(stats->max_real_part)) continue;
    im::ClosedLoopModel model;
    static_cast<im::AnalysisSetup&>(model) = plant;
    model.observer = *observer;
    model.omega_r = plant.motor.rpm_to_electrical(stats->p1_at_max_real);
    model.omega_slip = stats->p2_at_max_real;
    const Eigen::MatrixXd A = im::closed_loop_matrix(model);
    if (A.allFinite()) guard.resolved(A);
  }
  if (guard.undetermined > 0)
    ctx.warn(guard.warning(fmt::format("tune im: the map's largest spectral abscissa of {} of {} gain sets "
                                       "(tuned, configured) is",
                                       guard.undetermined, guard.checked),
                           ctx.inputs()));
}

tune::TunerOptions tuner_options(const CommonOptions& o, Context& ctx) {
  if (o.max_evals < 2) throw InputError(fmt::format("--max-evals = {}: must be >= 2", o.max_evals));
  if (!(o.xtol_rel >= 0)) throw InputError(fmt::format("--xtol-rel = {}: must be >= 0", o.xtol_rel));
  if (!(o.ftol_rel >= 0))
    throw InputError(fmt::format("--ftol-rel = {}: must be >= 0 (0 = off)", o.ftol_rel));
  if (o.seed < 0) throw InputError(fmt::format("--seed = {}: must be >= 0", o.seed));
  tune::TunerOptions t;
  t.algorithm = o.algorithm;
  t.global_search = o.global;
  t.max_evaluations = o.max_evals;
  t.seed = static_cast<unsigned long>(o.seed);
  t.xtol_rel = o.xtol_rel;
  t.ftol_rel = o.ftol_rel;
  t.quiet = ctx.quiet();
  t.progress_stream = &ctx.progress();
  throw_if_invalid(t.validate());
  return t;
}

// Most grid points one tuning run may evaluate (--max-evals x the grid's points): about a minute
// or two of CPU for the PMSM loops, longer for the IM's map. Not configurable.
constexpr double kMaxTuningWork = 1e8;
constexpr int kMaxEvaluations = 1'000'000;

void require_tuning_work(const CommonOptions& o, long long grid_points, const std::string& grid_options) {
  if (o.max_evals > kMaxEvaluations)
    throw InputError(
        fmt::format("--max-evals = {}: must be <= {} (the evaluation limit)", o.max_evals, kMaxEvaluations));
  if (static_cast<double>(o.max_evals) * static_cast<double>(grid_points) > kMaxTuningWork)
    throw InputError(
        fmt::format("--max-evals = {}: must be <= {} with {} = {} grid points (at most {:g} "
                    "grid-point evaluations per run; lower --max-evals or the grid)",
                    o.max_evals, static_cast<long long>(kMaxTuningWork / static_cast<double>(grid_points)),
                    grid_options, grid_points, kMaxTuningWork));
}

std::map<std::string, std::pair<double, double>> parse_bounds(const std::vector<std::string>& texts) {
  std::map<std::string, std::pair<double, double>> out;
  for (const auto& text : texts) {
    auto b = parse_bound(text);
    if (!out.insert(b).second)
      throw InputError(fmt::format("--bounds = {}: bounds of {} given twice", text, b.first));
  }
  return out;
}

// "none" -> NaN (constraint off), else a finite number.
double number_or_none(const std::string& option, const std::string& text, const std::string& rule) {
  if (text == "none") return NAN;
  try {
    std::size_t n = 0;
    const double v = std::stod(text, &n);
    if (n != text.size() || !std::isfinite(v)) throw std::invalid_argument("");
    return v;
  } catch (const std::logic_error&) {
    throw InputError(fmt::format("{} = {}: {}", option, text, rule));
  }
}

nlohmann::json run_json(const tune::Summary& s) {
  nlohmann::json j;
  j["params"] = values_json(s.params);
  j["objective"] = s.objective;
  j["nlopt_result"] = s.nlopt_result;
  j["message"] = s.message;
  j["algorithm"] = s.algorithm;
  j["evaluations"] = s.evaluations;
  j["seconds"] = s.seconds;
  j["feasible"] = s.feasible;
  nlohmann::json c = nlohmann::json::object();
  for (const auto& [k, x] : s.constraints) c[k] = x;
  j["constraints"] = c;
  return j;
}

}  // namespace

void register_tune_commands(Cli& cli) {
  CLI::App& group = cli.add_group("tune", "NLopt tuning of observer gains");

  // ------------------------------------------------------------------ tune pmsm
  {
    struct Opts {
      TuneOptions p;
      CommonOptions c;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "pmsm", "tune the PMSM flux-loop (38) or resistance-loop (39) gains", Output::text,
        [o](Context& ctx) {
          const TuneOptions& opt = o->p;
          const CommonOptions& com = o->c;
          const pmsm::MotorParameters motor = pmsm::read_motor(ctx.config());
          const pmsm::ObserverTuning base = pmsm::read_observer_tuning(ctx.config());
          tune::PmsmTuningOptions p;
          p.loop = pmsm::parse_loop(opt.loop);
          p.params = com.params;
          p.bounds = parse_bounds(com.bounds);
          const SpeedConversion conversion = SpeedConversion::of(motor);
          const SpeedRange::Resolved speeds = opt.speeds.resolve(conversion, -1.0, 1.0, SpeedUnit::pu);
          // The grid, checked here in the options' own terms (the library checks it again in p.u.).
          if (opt.points < 1 || opt.points > kMaxGridPoints)
            throw InputError(fmt::format("--points = {}: must be >= 1 and <= {} (grid size limit)",
                                         opt.points, kMaxGridPoints));
          if (opt.points > 1 && !(speeds.min.value < speeds.max.value))
            throw InputError(fmt::format("{} = {}: must be < {} = {}", speeds.min.option,
                                         format_value(speeds.min.value), speeds.max.option,
                                         format_value(speeds.max.value)));
          p.speed_min_pu = speeds.min.in(SpeedUnit::pu, conversion);
          p.speed_max_pu = speeds.max.in(SpeedUnit::pu, conversion);
          p.speed_points = opt.points;
          if (opt.current_min || opt.current_max || opt.current_points) {
            p.current_min_pu = opt.current_min.value_or(opt.current_max.value_or(1.0));
            p.current_max_pu = opt.current_max.value_or(p.current_min_pu);
            p.current_points = opt.current_points.value_or(p.current_max_pu > p.current_min_pu ? 15 : 1);
            if (opt.current_min) require_current_in_range("--current-min", *opt.current_min);
            if (opt.current_max) require_current_in_range("--current-max", *opt.current_max);
            if (!(p.current_min_pu >=
                  0))  // the lowest current is --current-max's when --current-min is absent
              throw InputError(fmt::format("{} = {}: must be >= 0 (p.u. of I_B)",
                                           opt.current_min ? "--current-min" : "--current-max",
                                           format_value(p.current_min_pu)));
            if (p.current_points < 1 || p.current_points > kMaxGridPoints)
              throw InputError(fmt::format("--current-points = {}: must be >= 1 and <= {} (grid size limit)",
                                           p.current_points, kMaxGridPoints));
            if (p.current_points > 1 ? !(p.current_min_pu < p.current_max_pu)
                                     : !(p.current_min_pu <= p.current_max_pu))
              throw InputError(
                  fmt::format("--current-max = {}: must be {} --current-min = {} (p.u. of I_B{})",
                              format_value(p.current_max_pu),
                              p.current_points > 1 ? ">" : ">=", format_value(p.current_min_pu),
                              p.current_points > 1 ? fmt::format("; --current-points = {}", p.current_points)
                                                   : ""));
          }
          // The loop's default current grid (tune/pmsm_problems.hpp): one point for the flux loop, 15 for
          // the resistance loop.
          const long currents =
              p.current_points > 0 ? p.current_points : (p.loop == pmsm::Loop::resistance ? 15 : 1);
          require_grid_product("--points", opt.points, "--current-points", currents);
          require_tuning_work(o->c, static_cast<long long>(opt.points) * currents,
                              "--points x --current-points");
          p.torque_sign = opt.torque_sign;
          p.zeta_min = number_or_none("--zeta-min", opt.zeta_min, "must be a number in [-1, 1] or none");
          if (!std::isnan(p.zeta_min) && !(p.zeta_min >= -1.0 && p.zeta_min <= 1.0))
            throw InputError(
                fmt::format("--zeta-min = {}: must be a number in [-1, 1] or none", opt.zeta_min));
          const tune::TunerOptions t = tuner_options(com, ctx);
          const tune::PmsmTuningResult r = tune::tune_pmsm(motor, base, p, t);
          if (!ctx.quiet()) ctx.progress() << "tune pmsm: " << r.summary.BriefReport() << "\n";
          guard_pmsm_result(ctx, motor, base, p, r);

          std::string content;
          if (com.format == "toml") {
            io::Config tuned = ctx.config();
            for (const auto& [name, value] : r.summary.params)
              tuned.set("pmsm.observer." + name, fmt::format("{:.17g}", value));
            tuned.validate();
            content = fmt::format(
                          "# obstab tune pmsm --loop {}: {}\n# worst spectral abscissa {:.17g} 1/s "
                          "(configured gains: {:.17g} 1/s)\n",
                          opt.loop, r.summary.nlopt_result, r.summary.objective, r.baseline_objective) +
                      tuned.to_toml();
          } else {
            nlohmann::json j = run_json(r.summary);
            j["problem"] = "pmsm";
            j["loop"] = opt.loop;
            j["baseline"] = values_json(r.baseline);
            j["baseline_objective"] = r.baseline_objective;
            j["objective_name"] = "worst spectral abscissa";
            j["objective_unit"] = "1/s";
            j["worst_speed_pu"] = r.tuned_spectrum.p1_at_max_real;
            j["worst_current_pu"] = r.tuned_spectrum.p2_at_max_real;
            j["min_damping"] = r.tuned_spectrum.min_damping;
            j["baseline_min_damping"] = r.baseline_spectrum.min_damping;
            j["baseline_feasible"] = r.baseline_feasible;
            nlohmann::json bc = nlohmann::json::object();
            for (const auto& [k, x] : r.baseline_constraints) bc[k] = x;
            j["baseline_constraints"] = bc;
            j["grid"] = {{"speeds", r.grid.speeds_pu.size()},
                         {"currents", r.grid.currents_pu.size()},
                         {"omega_delta_pu", base.omega_delta_pu}};
            content = j.dump(2) + "\n";
          }
          io::write_output(content, com.out);
        });
    cmd.add_option("--loop", o->p.loop,
                   "flux: alpha_fo_pu, k_psi_pu over |w| >= w_Delta (38); resistance: "
                   "alpha_i_pu, alpha_R_pu over |w| < w_Delta x currents (39)")
        ->check(one_of({"flux", "resistance"}))
        ->capture_default_str();
    add_common_options(cmd, o->c,
                       "tuned parameters, comma separated (alpha_fo_pu, k_psi_pu, alpha_i_pu, alpha_R_pu); "
                       "default: the loop's pair",
                       "bounds NAME=LO:HI (p.u.), repeatable; defaults alpha_fo_pu 0.1:3, k_psi_pu 0.01:1, "
                       "alpha_i_pu 0.005:0.5, alpha_R_pu 0.001:0.1",
                       "NLopt algorithm, e.g. LN_COBYLA, LN_SBPLX, GN_DIRECT_L (default: LN_COBYLA with the "
                       "damping constraint, else LN_SBPLX)");
    TuneOptions& p = o->p;
    p.speeds.add_options(cmd, "lowest grid speed", "highest grid speed", "default -1 p.u.", "default 1 p.u.",
                         "--speed-min", "--speed-max", SpeedUnit::pu);
    cmd.add_option("--points", p.points, "speed grid points; those in the loop's active range are used")
        ->capture_default_str();
    cmd.add_option("--current-min", p.current_min,
                   "lowest current (p.u. of I_B); default flux 1, resistance 0.1")
        ->check(finite_number());
    cmd.add_option("--current-max", p.current_max,
                   "highest current (p.u. of I_B); default flux 1, resistance 1.5")
        ->check(finite_number());
    cmd.add_option("--current-points", p.current_points,
                   "current grid points; default flux 1, resistance 15");
    cmd.add_option("--torque-sign", p.torque_sign, "sign of the MTPA torque: 1 or -1")
        ->check(CLI::IsMember({1, -1}))
        ->capture_default_str();
    cmd.add_option("--zeta-min", p.zeta_min, "damping constraint min zeta >= ZETA over the grid, or none")
        ->capture_default_str();
    add_output_options(cmd, o->c);
  }

  // ------------------------------------------------------------------ tune im
  {
    struct Opts {
      CommonOptions c;
      std::string method;
      SpeedRange speeds;  // default minus to plus the synchronous speed (-1800..1800 r/min, paper)
      double slip = 0.0, slip_min = -30.0, slip_max = 30.0;  // rad/s at 60 Hz, scaled by im.f_N / 60
      CLI::Option *slip_min_opt = nullptr, *slip_max_opt = nullptr;
      long speed_points = 25, slip_points = 13;
      double w_min = 0.1, w_max = 1e4;
      std::string sigma_min = "0.001";
      CLI::Option* method_opt = nullptr;
    };
    auto o = std::make_shared<Opts>();
    // Each evaluation sweeps the margins and the map (about 5 ms of CPU on the default grids); the
    // proposed 3-parameter problem converges in about 110 evaluations, so 300 keeps a default run
    // within a few seconds even when COBYLA cannot converge (e.g. an infeasible conventional map).
    o->c.max_evals = 300;
    CLI::App& cmd = cli.add_command(
        group, "im",
        "tune the IM observer gains (paper 002): maximise the worst speed-loop (10) phase margin over speed "
        "subject to a stable speed x slip map",
        Output::text, [o](Context& ctx) {
          const CommonOptions& com = o->c;
          im::AnalysisSetup plant;
          plant.motor = im::read_motor(ctx.config());
          const SpeedConversion conversion = SpeedConversion::of(plant.motor);
          const SpeedRange::Resolved speeds = o->speeds.resolve(conversion, -conversion.rpm_per_pu(),
                                                                conversion.rpm_per_pu(), SpeedUnit::rpm);
          const double slip_min = default_slip(o->slip_min, o->slip_min_opt, plant.motor);
          const double slip_max = default_slip(o->slip_max, o->slip_max_opt, plant.motor);
          require_grid(speeds.min.option, speeds.min.value, speeds.max.option, speeds.max.value,
                       "--speed-points", o->speed_points);
          require_grid("--slip-min", slip_min, "--slip-max", slip_max, "--slip-points", o->slip_points);
          require_grid_product("--speed-points", o->speed_points, "--slip-points", o->slip_points);
          require_tuning_work(com, o->speed_points * (o->slip_points + 1),
                              "--speed-points x (--slip-points + 1)");
          require_finite("--slip", o->slip);
          require_slip_in_range("--slip", o->slip, plant.motor);
          require_slip_in_range("--slip-min", slip_min, plant.motor);
          require_slip_in_range("--slip-max", slip_max, plant.motor);
          require_positive("--w-min", o->w_min);
          require_positive("--w-max", o->w_max);
          require_frequency_in_range("--w-min", o->w_min, plant.motor);
          require_frequency_in_range("--w-max", o->w_max, plant.motor);
          if (!(o->w_min < o->w_max))
            throw InputError(fmt::format("--w-min = {}: must be < --w-max = {} (rad/s)", o->w_min, o->w_max));
          plant.speed = im::read_speed_loop(ctx.config());
          plant.rotor_flux = im::read_rotor_flux(ctx.config());
          plant.observer = im::read_observer(ctx.config());
          const im::ObserverOptions& base = plant.observer;
          tune::ImTuningOptions p;
          const std::string method = o->method_opt->count() ? o->method : im::to_string(base.method);
          if (method != "proposed" && method != "conventional")
            throw InputError(
                fmt::format("{} = {}: tune im tunes the proposed or the conventional gains; give "
                            "--method proposed|conventional",
                            o->method_opt->count() ? "--method" : "im.observer.method", method));
          p.method = im::parse_observer_method(method, "--method");
          p.params = com.params;
          p.bounds = parse_bounds(com.bounds);
          p.speed_rpm_min = speeds.min.in(SpeedUnit::rpm, conversion);
          p.speed_rpm_max = speeds.max.in(SpeedUnit::rpm, conversion);
          p.speed_points = static_cast<int>(o->speed_points);
          p.slip = o->slip;
          p.slip_min = slip_min;
          p.slip_max = slip_max;
          p.slip_points = static_cast<int>(o->slip_points);
          p.w_min = o->w_min;
          p.w_max = o->w_max;
          p.sigma_min = number_or_none("--sigma-min", o->sigma_min, "must be a number >= 0 (1/s) or none");
          if (!std::isnan(p.sigma_min) && p.sigma_min < 0)
            throw InputError(
                fmt::format("--sigma-min = {}: must be a number >= 0 (1/s) or none", o->sigma_min));
          const tune::TunerOptions t = tuner_options(com, ctx);
          const tune::ImTuningResult r = tune::tune_im(plant, p, t);
          if (!ctx.quiet()) ctx.progress() << "tune im: " << r.summary.BriefReport() << "\n";
          guard_im_result(ctx, plant, r);

          std::string content;
          if (com.format == "toml") {
            io::Config tuned = ctx.config();
            tuned.set("im.observer.method", method);
            for (const auto& [name, value] : r.summary.params)
              tuned.set("im.observer." + name, fmt::format("{:.17g}", value));
            tuned.validate();
            content = fmt::format(
                          "# obstab tune im --method {}: {}\n# worst speed-loop phase margin {:.17g} deg "
                          "(configured gains: {:.17g} deg)\n",
                          method, r.summary.nlopt_result, r.summary.objective, r.baseline_objective) +
                      tuned.to_toml();
          } else {
            nlohmann::json j = run_json(r.summary);
            j["problem"] = "im";
            j["method"] = method;
            j["baseline"] = values_json(r.baseline);
            j["baseline_objective"] = r.baseline_objective;
            j["objective_name"] = "worst speed-loop phase margin";
            j["objective_unit"] = "deg";
            j["worst_speed_rpm"] = r.tuned_margins.p_at_worst_phase_margin;
            j["slip"] = p.slip;
            j["map_max_real_part"] = r.tuned_map.max_real_part;
            j["baseline_map_max_real_part"] = r.baseline_map.max_real_part;
            j["baseline_feasible"] = r.baseline_feasible;
            nlohmann::json bc = nlohmann::json::object();
            for (const auto& [k, x] : r.baseline_constraints) bc[k] = x;
            j["baseline_constraints"] = bc;
            j["grid"] = {{"margin_speeds", r.grid.margin_speeds_rpm.size()},
                         {"map_points", r.grid.map_points.size()},
                         {"excluded_margin_points", r.grid.excluded_margin_points},
                         {"excluded_map_points", r.grid.excluded_map_points}};
            content = j.dump(2) + "\n";
          }
          io::write_output(content, com.out);
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    o->method_opt = cmd.add_option("--method", o->method,
                                   "proposed (21)-(22): zeta, wn_min, wn_factor; conventional (12): k "
                                   "(default: im.observer.method)")
                        ->check(one_of({"proposed", "conventional"}));
    add_common_options(cmd, o->c,
                       "tuned parameters, comma separated: proposed zeta, wn_min, wn_factor; conventional k; "
                       "default: all of the method's",
                       "bounds NAME=LO:HI, repeatable; defaults zeta 0.3:3, wn_min 5:500 (rad/s), "
                       "wn_factor 0.2:5, k 0.5:3",
                       "NLopt algorithm, e.g. LN_COBYLA, LN_SBPLX, GN_ISRES (default: LN_COBYLA with the map "
                       "constraint, else LN_SBPLX)");
    o->speeds.add_options(cmd, "lowest speed", "highest speed",
                          "default minus the synchronous speed, -1800 r/min for the paper's motor",
                          "default the synchronous speed, 1800 r/min for the paper's motor");
    cmd.add_option("--speed-points", o->speed_points, "number of speeds (phase margins and map), >= 2")
        ->capture_default_str();
    cmd.add_option("--slip", o->slip, "slip frequency of the phase-margin grid (electrical rad/s)")
        ->check(finite_number())
        ->capture_default_str();
    o->slip_min_opt =
        cmd.add_option("--slip-min", o->slip_min,
                       "lowest map slip frequency (electrical rad/s; default -30 x im.f_N / 60 Hz)")
            ->check(finite_number());
    o->slip_max_opt =
        cmd.add_option("--slip-max", o->slip_max,
                       "highest map slip frequency (electrical rad/s; default 30 x im.f_N / 60 Hz)")
            ->check(finite_number());
    cmd.add_option("--slip-points", o->slip_points, "number of map slip frequencies, >= 2")
        ->capture_default_str();
    cmd.add_option("--w-min", o->w_min, "lowest frequency of the margin search (rad/s), > 0")
        ->check(finite_number())
        ->capture_default_str();
    cmd.add_option("--w-max", o->w_max, "highest frequency of the margin search (rad/s)")
        ->check(finite_number())
        ->capture_default_str();
    cmd.add_option(
           "--sigma-min", o->sigma_min,
           "map constraint: every closed-loop pole at every map point (w_e != 0) has Re <= -SIGMA (1/s), "
           "or none")
        ->capture_default_str();
    add_output_options(cmd, o->c);
  }
}

}  // namespace obstab::cli
