// `obstab tune pmsm` (issue 5): NLopt tuning of the PMSM observer gains over the speed range of
// the flux loop (38) or the resistance loop (39), reported beside the configured (paper) gains.
//
//   obstab tune pmsm --loop flux --points 201 --format json
//   obstab tune pmsm --loop flux --format toml --out tuned.toml && obstab --config tuned.toml pmsm poles
//
// JSON: {"problem", "loop", "params": {name: value}, "baseline": {name: value}, "objective",
//        "baseline_objective", "objective_unit": "1/s", "worst_speed_pu", "nlopt_result", "message",
//        "algorithm", "evaluations", "seconds", "feasible", "baseline_feasible",
//        "constraints": {name: value}, "baseline_constraints": {name: value}, "grid": {...}}.
// TOML (--format toml): the effective configuration with the tuned pmsm.observer.* values, which
// --config reads back.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/tune/pmsm_problems.hpp"

namespace obstab::cli {

namespace {

struct TuneOptions {
  std::string loop = "flux";
  std::vector<std::string> params;
  std::vector<std::string> bounds;  // NAME=LO:HI
  std::string algorithm;
  bool global = false;
  int max_evals = 1000;
  unsigned long seed = 42;
  double xtol_rel = 1e-4;
  double ftol_rel = 1e-7;
  double speed_min = -1.0, speed_max = 1.0;
  int points = 201;
  std::optional<double> current_min, current_max;
  std::optional<int> current_points;
  int torque_sign = 1;
  std::string zeta_min = "0.2";
  std::string format = "json";
  std::string out;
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
    if (n1 != lo.size() || n2 != hi.size() || !std::isfinite(a) || !std::isfinite(b) || !(a < b)) throw fail();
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

}  // namespace

void register_tune_commands(Cli& cli) {
  CLI::App& group = cli.add_group("tune", "NLopt tuning of observer gains (issue 5)");
  auto o = std::make_shared<TuneOptions>();
  CLI::App& cmd = cli.add_command(
      group, "pmsm", "tune the PMSM flux-loop (38) or resistance-loop (39) gains", Output::Text,
      [o](Context& ctx) {
        const TuneOptions& opt = *o;
        if (opt.format != "json" && opt.format != "toml")
          throw InputError(fmt::format("--format = {}: must be json or toml", opt.format));
        const pmsm::MotorParameters motor = pmsm::read_motor(ctx.config());
        const pmsm::ObserverTuning base = pmsm::read_observer_tuning(ctx.config());
        tune::PmsmTuningOptions p;
        p.loop = pmsm::parse_loop(opt.loop);
        p.params = opt.params;
        for (const auto& b : opt.bounds) p.bounds.insert(parse_bound(b));
        p.speed_min_pu = opt.speed_min;
        p.speed_max_pu = opt.speed_max;
        p.speed_points = opt.points;
        if (opt.current_min || opt.current_max || opt.current_points) {
          p.current_min_pu = opt.current_min.value_or(opt.current_max.value_or(1.0));
          p.current_max_pu = opt.current_max.value_or(p.current_min_pu);
          p.current_points = opt.current_points.value_or(p.current_max_pu > p.current_min_pu ? 15 : 1);
        }
        p.torque_sign = opt.torque_sign;
        if (opt.zeta_min == "none") {
          p.zeta_min = NAN;
        } else {
          try {
            std::size_t n = 0;
            p.zeta_min = std::stod(opt.zeta_min, &n);
            if (n != opt.zeta_min.size() || !std::isfinite(p.zeta_min)) throw std::invalid_argument("");
          } catch (const std::logic_error&) {
            throw InputError(fmt::format("--zeta-min = {}: must be a number in [-1, 1] or none", opt.zeta_min));
          }
        }
        tune::TunerOptions t;
        t.algorithm = opt.algorithm;
        t.global_search = opt.global;
        t.max_evaluations = opt.max_evals;
        t.seed = opt.seed;
        t.xtol_rel = opt.xtol_rel;
        t.ftol_rel = opt.ftol_rel;
        t.quiet = ctx.quiet();
        t.progress_stream = &ctx.progress();
        const tune::PmsmTuningResult r = tune::tune_pmsm(motor, base, p, t);
        if (!ctx.quiet()) ctx.progress() << "tune pmsm: " << r.summary.BriefReport() << "\n";

        std::string content;
        if (opt.format == "toml") {
          io::Config tuned = ctx.config();
          for (const auto& [name, value] : r.summary.params)
            tuned.set("pmsm.observer." + name, fmt::format("{:.17g}", value));
          tuned.validate();
          content = fmt::format("# obstab tune pmsm --loop {}: {}\n# worst spectral abscissa {:.17g} 1/s "
                                "(configured gains: {:.17g} 1/s)\n",
                                opt.loop, r.summary.nlopt_result, r.summary.objective, r.baseline_objective) +
                    tuned.to_toml();
        } else {
          nlohmann::json j;
          j["problem"] = "pmsm";
          j["loop"] = opt.loop;
          j["params"] = values_json(r.summary.params);
          j["baseline"] = values_json(r.baseline);
          j["objective"] = r.summary.objective;
          j["baseline_objective"] = r.baseline_objective;
          j["objective_name"] = "worst spectral abscissa";
          j["objective_unit"] = "1/s";
          j["worst_speed_pu"] = r.tuned_spectrum.p1_at_max_real;
          j["worst_current_pu"] = r.tuned_spectrum.p2_at_max_real;
          j["min_damping"] = r.tuned_spectrum.min_damping;
          j["baseline_min_damping"] = r.baseline_spectrum.min_damping;
          j["nlopt_result"] = r.summary.nlopt_result;
          j["message"] = r.summary.message;
          j["algorithm"] = r.summary.algorithm;
          j["evaluations"] = r.summary.evaluations;
          j["seconds"] = r.summary.seconds;
          j["feasible"] = r.summary.feasible;
          j["baseline_feasible"] = r.baseline_feasible;
          nlohmann::json c = nlohmann::json::object(), bc = nlohmann::json::object();
          for (const auto& [k, x] : r.summary.constraints) c[k] = x;
          for (const auto& [k, x] : r.baseline_constraints) bc[k] = x;
          j["constraints"] = c;
          j["baseline_constraints"] = bc;
          j["grid"] = {{"speeds", r.grid.speeds_pu.size()}, {"currents", r.grid.currents_pu.size()}};
          content = j.dump(2) + "\n";
        }
        io::write_output(content, opt.out);
      });
  cmd.add_option("--loop", o->loop, "flux: alpha_fo_pu, k_psi_pu over |w| >= w_Delta (38); resistance: "
                                    "alpha_i_pu, alpha_R_pu over |w| < w_Delta x currents (39)")
      ->check(CLI::IsMember({"flux", "resistance"}))
      ->capture_default_str();
  cmd.add_option("--params", o->params, "tuned parameters, comma separated (alpha_fo_pu, k_psi_pu, alpha_i_pu, "
                                        "alpha_R_pu); default: the loop's pair")
      ->delimiter(',');
  cmd.add_option("--bounds", o->bounds, "bounds NAME=LO:HI (p.u.), repeatable; defaults alpha_fo_pu 0.1:3, "
                                        "k_psi_pu 0.01:1, alpha_i_pu 0.005:0.5, alpha_R_pu 0.001:0.1");
  cmd.add_option("--algorithm", o->algorithm, "NLopt algorithm, e.g. LN_COBYLA, LN_SBPLX, GN_DIRECT_L "
                                              "(default: LN_COBYLA with the damping constraint, else LN_SBPLX)");
  cmd.add_flag("--global", o->global, "global phase first (GN_ISRES / GN_DIRECT_L), then a local polish");
  cmd.add_option("--max-evals", o->max_evals, "maximum objective evaluations (>= 2)")->capture_default_str();
  cmd.add_option("--seed", o->seed, "seed of NLopt's random numbers (stochastic algorithms)")->capture_default_str();
  cmd.add_option("--xtol-rel", o->xtol_rel, "relative parameter tolerance (>= 0)")->check(finite_number())->capture_default_str();
  cmd.add_option("--ftol-rel", o->ftol_rel, "relative objective tolerance (>= 0, 0 = off)")->check(finite_number())->capture_default_str();
  cmd.add_option("--speed-min", o->speed_min, "lowest grid speed (p.u. of w_B)")->check(finite_number())->capture_default_str();
  cmd.add_option("--speed-max", o->speed_max, "highest grid speed (p.u. of w_B)")->check(finite_number())->capture_default_str();
  cmd.add_option("--points", o->points, "speed grid points; those in the loop's active range are used")->capture_default_str();
  cmd.add_option("--current-min", o->current_min, "lowest current (p.u. of I_B); default flux 1, resistance 0.1")->check(finite_number());
  cmd.add_option("--current-max", o->current_max, "highest current (p.u. of I_B); default flux 1, resistance 1.5")->check(finite_number());
  cmd.add_option("--current-points", o->current_points, "current grid points; default flux 1, resistance 15");
  cmd.add_option("--torque-sign", o->torque_sign, "sign of the MTPA torque: 1 or -1")
      ->check(CLI::IsMember({1, -1}))->capture_default_str();
  cmd.add_option("--zeta-min", o->zeta_min, "damping constraint min zeta >= ZETA over the grid, or none")->capture_default_str();
  cmd.add_option("--format", o->format, "json (result) or toml (configuration with the tuned gains)")
      ->check(CLI::IsMember({"json", "toml"}))->capture_default_str();
  cmd.add_option("--out", o->out, "output file (written atomically); default stdout");
}

}  // namespace obstab::cli
