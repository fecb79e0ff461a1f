// `obstab im robust` and `obstab pmsm robust`: the robust stability margin of the observer over a
// box of parameter errors (docs/cli.md, "obstab im robust", "obstab pmsm robust").
//
// Method. The box B = {rel : |rel_k| <= REL_k}; at scale s the box s B. A combination is
// destabilizing when, at some point of the grid (IM: speed x slip; PMSM: speed x current), the
// closed loop of motor + observer linearized at the equilibrium connected to the exact observer's
// (im::linearize_loop, pmsm::linearize_loop with continuation) is not stable, or that equilibrium
// is lost. test(s): every corner of s B on the
// whole grid (early exit at the first destabilizing one); then, from the corner and grid point of
// the largest spectral abscissa, a local NLopt search (LN_BOBYQA, at most kPolishEvaluations
// evaluations) over s B at that grid point for a larger abscissa. Bisection on s between the
// largest scale found stable and the smallest found destabilizing, to the relative tolerance
// --tolerance; the upper end starts at 1 and doubles up to --max-scale. The result is a lower
// bound found by search, not a certificate: an interior combination, a point between the grid
// points or an instability the local search does not reach can give a smaller margin.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "cli.hpp"
#include "im_options.hpp"
#include "mismatch.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/im/config.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/nonlinear.hpp"
#include "pmsm_mismatch.hpp"
#include "speeds.hpp"

namespace obstab::cli {

namespace {

constexpr int kMaxKeys = 6;             // 2^6 = 64 corners
constexpr int kPolishEvaluations = 40;  // NLopt evaluations per polish
constexpr int kMaxBisections = 40;
constexpr long kMaxLinearizations = 20000;  // the work cap of one run

struct WorkCap {};  // thrown when kMaxLinearizations is reached

struct Witness {  // a destabilizing combination
  std::vector<double> rel;
  double speed_rpm = 0.0, slip = 0.0;  // the grid point (PMSM: speed_pu, current_pu)
  bool lost = false;                   // the equilibrium is lost (else: not stable)
  double max_real_part = 0.0;          // when not lost
};

struct Problem {
  std::vector<std::string> keys;
  std::vector<double> half;               // REL_k
  std::vector<double> speeds_rpm, slips;  // the grid (PMSM: speeds_pu x currents_pu)
  long evaluations = 0;                   // linearizations
  // The loop at one combination and grid point (i, j): the spectral abscissa, +inf when the
  // equilibrium is lost (or the observer invalid), nullopt when there is no isolated equilibrium
  // of the exact observer; stable the verdict.
  std::function<std::optional<double>(const std::vector<double>& rel, std::size_t i, std::size_t j,
                                      bool& stable)>
      evaluate;

  std::optional<double> abscissa(const std::vector<double>& rel, double speed_rpm, double slip,
                                 bool& stable) {
    const auto i = static_cast<std::size_t>(std::find(speeds_rpm.begin(), speeds_rpm.end(), speed_rpm) -
                                            speeds_rpm.begin());
    const auto j = static_cast<std::size_t>(std::find(slips.begin(), slips.end(), slip) - slips.begin());
    return evaluate(rel, i, j, stable);
  }
  // Counts one linearization; WorkCap at the work limit.
  void count() {
    if (++evaluations > kMaxLinearizations) throw WorkCap{};
  }

  // A destabilizing combination at scale s, or nullopt when the search finds none.
  std::optional<Witness> test(double s) {
    const std::size_t n = keys.size();
    double worst = -std::numeric_limits<double>::infinity();
    std::vector<double> worst_rel(n, 0.0);
    double worst_speed = 0.0, worst_slip = 0.0;
    for (unsigned corner = 0; corner < (1u << n); ++corner) {
      std::vector<double> rel(n);
      for (std::size_t k = 0; k < n; ++k) rel[k] = ((corner >> k) & 1u ? 1.0 : -1.0) * s * half[k];
      for (const double speed : speeds_rpm)
        for (const double slip : slips) {
          bool stable = true;
          const std::optional<double> a = abscissa(rel, speed, slip, stable);
          if (!a) continue;
          if (!stable) return Witness{rel, speed, slip, std::isinf(*a), std::isinf(*a) ? 0.0 : *a};
          if (*a > worst) {
            worst = *a;
            worst_rel = rel;
            worst_speed = speed;
            worst_slip = slip;
          }
        }
    }
    if (!std::isfinite(worst) || s == 0.0) return std::nullopt;
    // Local search for a larger abscissa at the worst grid point, from the worst corner.
    nlopt::opt opt(nlopt::LN_BOBYQA, static_cast<unsigned>(n));
    std::vector<double> lo(n), hi(n);
    for (std::size_t k = 0; k < n; ++k) {
      lo[k] = -s * half[k];
      hi[k] = s * half[k];
    }
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_maxeval(kPolishEvaluations);
    struct Data {
      Problem* p;
      double speed, slip;
      std::optional<Witness> found;
      bool capped = false;
    } data{this, worst_speed, worst_slip, std::nullopt, false};
    opt.set_max_objective(
        [](unsigned dim, const double* x, double*, void* d) -> double {
          auto* dd = static_cast<Data*>(d);
          const std::vector<double> rel(x, x + dim);
          bool stable = true;
          std::optional<double> a;
          try {
            a = dd->p->abscissa(rel, dd->speed, dd->slip, stable);
          } catch (const WorkCap&) {
            dd->capped = true;
            throw nlopt::forced_stop();
          }
          if (!a) return -1e300;
          if (!stable && !dd->found)
            dd->found = Witness{rel, dd->speed, dd->slip, std::isinf(*a), std::isinf(*a) ? 0.0 : *a};
          if (!stable) throw nlopt::forced_stop();
          return *a;
        },
        &data);
    std::vector<double> step(n);
    for (std::size_t k = 0; k < n; ++k) step[k] = 0.25 * s * half[k];
    opt.set_initial_step(step);
    std::vector<double> x = worst_rel;
    // start inside the box (BOBYQA needs a start within the bounds; a corner is on them)
    for (std::size_t k = 0; k < n; ++k) x[k] *= 0.999;
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const std::exception&) {  // forced stop (found) or an NLopt failure: the corners stand
    }
    if (data.capped && !data.found) throw WorkCap{};
    return data.found;
  }
};

// The bisection of the file comment: test(0) (the exact observer), then scales 1, 2, 4 ... up to
// scale_cap until one is destabilizing, then bisection to the relative tolerance.
struct Search {
  std::optional<Witness> witness;
  double s_lo = 0.0, s_hi = 0.0;
  bool capped = false, work_capped = false;
  int bisections = 0;
};
Search search(Problem& p, double tolerance, double scale_cap) {
  Search r;
  try {
    r.witness = p.test(0.0);  // the exact observer
    if (!r.witness) {
      double s = std::min(1.0, scale_cap);
      for (;;) {
        std::optional<Witness> w = p.test(s);
        if (w) {
          r.witness = w;
          r.s_hi = s;
          break;
        }
        r.s_lo = s;
        if (s >= scale_cap) {
          r.capped = true;
          break;
        }
        s = std::min(2.0 * s, scale_cap);
      }
      while (!r.capped && r.s_hi - r.s_lo > tolerance * r.s_hi && r.bisections < kMaxBisections) {
        const double mid = 0.5 * (r.s_lo + r.s_hi);
        ++r.bisections;
        std::optional<Witness> w = p.test(mid);
        if (w) {
          r.witness = w;
          r.s_hi = mid;
        } else {
          r.s_lo = mid;
        }
      }
    }
  } catch (const WorkCap&) {
    r.work_capped = true;
  }
  return r;
}

// The JSON fields and the stderr lines of a search shared by both commands.
void search_fields(Json& doc, const Search& r, double scale_cap, double tolerance, const Problem& p) {
  doc["margin"] = r.s_lo;
  doc["destabilizing_scale"] = r.witness ? Json(r.s_hi) : Json(nullptr);
  doc["capped"] = r.capped;
  doc["work_capped"] = r.work_capped;
  doc["max_scale"] = scale_cap;
  doc["tolerance"] = tolerance;
  Json box = Json::object();
  for (std::size_t k = 0; k < p.keys.size(); ++k) box[p.keys[k]] = p.half[k] + 0.0;
  doc["box"] = box;
}

Json rel_json(const std::vector<std::string>& keys, const std::vector<double>& rel) {
  Json j = Json::object();
  for (std::size_t k = 0; k < keys.size(); ++k) j[keys[k]] = rel[k] + 0.0;
  return j;
}

// "im.R_s = -0.05, im.R_r = +0.1"; box: "im.R_s = +-0.1, ..."
std::string rel_text(const std::vector<std::string>& keys, const std::vector<double>& rel, bool box = false) {
  std::string out;
  for (std::size_t k = 0; k < keys.size(); ++k)
    out += box ? fmt::format("{}{} = +-{:.4g}", k ? ", " : "", keys[k], rel[k])
               : fmt::format("{}{} = {:+.4g}", k ? ", " : "", keys[k], rel[k]);
  return out;
}

}  // namespace

void register_im_robust_command(Cli& cli, CLI::App& group) {
  struct Opts {
    MethodOptions m;
    SpeedRange speeds;
    std::vector<std::string> vary;
    double slip_min = -30.0, slip_max = 30.0;
    long speed_points = 13, slip_points = 9;
    double tolerance = 0.01, max_scale = 8.0;
    CLI::Option *slip_min_opt = nullptr, *slip_max_opt = nullptr, *max_scale_opt = nullptr;
  };
  auto o = std::make_shared<Opts>();
  CLI::App& cmd = cli.add_command(
      group, "robust",
      "robust stability margin: the largest scale s of the box of observer parameter errors --vary (s = 1: "
      "the box given) for which the loop stays stable over the speed x slip grid; a lower bound found by "
      "corner enumeration and local search, not a certificate; JSON on stdout (or --out), a summary on "
      "stderr",
      Output::json, [o](Context& ctx) {
        const im::MotorParameters motor = im::read_motor(ctx.config());
        const SpeedConversion c = SpeedConversion::of(motor);
        const SpeedRange::Resolved range =
            resolve_speed_range(o->speeds, c, "--speed-points", o->speed_points);
        const double slip_min = default_slip(o->slip_min, o->slip_min_opt, motor);
        const double slip_max = default_slip(o->slip_max, o->slip_max_opt, motor);
        require_grid("--slip-min", slip_min, "--slip-max", slip_max, "--slip-points", o->slip_points);
        require_slip_in_range("--slip-min", slip_min, motor);
        require_slip_in_range("--slip-max", slip_max, motor);
        if (!(o->speed_points * o->slip_points <= 10000))
          throw InputError(fmt::format("--speed-points = {}, --slip-points = {}: at most 10000 grid points",
                                       o->speed_points, o->slip_points));
        if (!(std::isfinite(o->tolerance) && o->tolerance >= 1e-6 && o->tolerance <= 0.5))
          throw InputError("--tolerance = " + format_value(o->tolerance) + ": must be >= 1e-6 and <= 0.5");
        if (!(std::isfinite(o->max_scale) && o->max_scale >= 1.0))
          throw InputError("--max-scale = " + format_value(o->max_scale) + ": must be >= 1");
        const im::ObserverOptions observer = observer_from(ctx, o->m);
        const MismatchBox box = parse_mismatch_box("--vary", o->vary, im_mismatch_spec());
        if (box.half_widths.empty()) throw InputError("--vary: required (e.g. --vary im.R_s=+-0.2)");
        if (box.half_widths.size() > static_cast<std::size_t>(kMaxKeys))
          throw InputError(fmt::format("--vary: {} keys given; at most {} (2^{} corners)",
                                       box.half_widths.size(), kMaxKeys, kMaxKeys));
        double rel_max = 0.0;
        for (const auto& [key, rel] : box.half_widths) rel_max = std::max(rel_max, rel);
        // the observer's parameters stay > 0 while s REL < 1
        const double scale_cap = std::min(o->max_scale, 0.999 / rel_max);

        im::ClosedLoopModel model;
        model.motor = motor;
        model.observer = observer;
        model.speed = im::read_speed_loop(ctx.config());
        model.rotor_flux = im::read_rotor_flux(ctx.config());
        const double tolerance = stability_map_options(ctx.config()).marginal_tolerance;
        Problem p;
        for (const auto& [key, rel] : box.half_widths) {
          p.keys.push_back(key);
          p.half.push_back(rel);
        }
        p.speeds_rpm = core::linspace(range.min.in(SpeedUnit::rpm, c), range.max.in(SpeedUnit::rpm, c),
                                      static_cast<int>(o->speed_points));
        p.slips = core::linspace(slip_min, slip_max, static_cast<int>(o->slip_points));
        p.evaluate = [&p, &model, tolerance](const std::vector<double>& rel, std::size_t i, std::size_t j,
                                             bool& stable) -> std::optional<double> {
          Mismatch m;
          for (std::size_t k = 0; k < p.keys.size(); ++k) m.set(p.keys[k], rel[k], p.keys[k]);
          const im::MotorParameters obs = apply_mismatch(model.motor, m, im_mismatch_keys());
          stable = true;
          if (!obs.validate().empty()) {  // an invalid observer (e.g. sigma <= 0): treated as destabilizing
            stable = false;
            return std::numeric_limits<double>::infinity();
          }
          im::ClosedLoopModel point = model;
          point.omega_r = model.motor.rpm_to_electrical(p.speeds_rpm[i]);
          point.omega_slip = p.slips[j];
          p.count();
          const LoopPoint lp = evaluate_loop(point, obs, tolerance);
          if (lp.equilibrium == LoopPoint::Equilibrium::lost) {
            stable = false;
            return std::numeric_limits<double>::infinity();
          }
          if (!lp.determined) return std::nullopt;
          stable = lp.verdict.verdict == core::Verdict::stable;
          return lp.verdict.max_real_part;
        };
        // Every corner of the box at the cap must give a valid observer (e.g. sigma > 0).
        for (unsigned corner = 0; corner < (1u << p.keys.size()); ++corner) {
          Mismatch m;
          for (std::size_t k = 0; k < p.keys.size(); ++k)
            m.set(p.keys[k], ((corner >> k) & 1u ? 1.0 : -1.0) * p.half[k], box.typed[k]);
          im_observer_parameters(motor, m, "--vary");
        }
        ctx.progress() << fmt::format("im robust: {} corners x {} grid points per scale\n",
                                      1u << p.keys.size(), p.speeds_rpm.size() * p.slips.size());

        const Search r = search(p, o->tolerance, scale_cap);
        const std::optional<Witness>& witness = r.witness;
        const double s_lo = r.s_lo, s_hi = r.s_hi;
        const bool capped = r.capped, work_capped = r.work_capped;
        const int bisections = r.bisections;
        Json doc;
        search_fields(doc, r, scale_cap, o->tolerance, p);
        if (witness) {
          Json w{{"mismatch", rel_json(p.keys, witness->rel)},
                 {"speed_rpm", witness->speed_rpm + 0.0},
                 {"slip", witness->slip + 0.0},
                 {"reason", witness->lost ? "equilibrium lost" : "not stable"}};
          w["max_real_part"] = witness->lost ? Json(nullptr) : Json(witness->max_real_part);
          doc["destabilizing"] = w;
        } else {
          doc["destabilizing"] = nullptr;
        }
        doc["grid"] = Json{{"speed_rpm_min", p.speeds_rpm.front()},
                           {"speed_rpm_max", p.speeds_rpm.back()},
                           {"speed_points", o->speed_points},
                           {"slip_min", slip_min},
                           {"slip_max", slip_max},
                           {"slip_points", o->slip_points}};
        doc["bisections"] = bisections;
        doc["linearizations"] = std::min(p.evaluations, kMaxLinearizations);
        std::string text = fmt::format(
            "im robust: box {} over speed {:.6g}..{:.6g} r/min ({} points) x slip "
            "{:.6g}..{:.6g} rad/s ({} points)\n",
            rel_text(p.keys, p.half, true), p.speeds_rpm.front(), p.speeds_rpm.back(), o->speed_points,
            slip_min, slip_max, o->slip_points);
        if (witness && s_hi == 0.0)
          text += "  margin 0: the exact observer is not stable on the grid\n";
        else if (capped)
          text +=
              fmt::format("  margin >= {:.6g} (no destabilizing combination found up to the largest scale)\n",
                          s_lo);
        else
          text += fmt::format("  margin {:.6g} (destabilizing at scale {:.6g}; bisection tolerance {:g})\n",
                              s_lo, s_hi, o->tolerance);
        if (witness)
          text +=
              fmt::format("  destabilizing: {} at {:.6g} r/min, slip {:.6g} rad/s: {}\n",
                          rel_text(p.keys, witness->rel), witness->speed_rpm, witness->slip,
                          witness->lost ? std::string("the equilibrium is lost")
                                        : fmt::format("max real part {:.6g} 1/s", witness->max_real_part));
        if (work_capped)
          text += fmt::format("  stopped at the work limit of {} linearizations: the bracket so far\n",
                              kMaxLinearizations);
        text += fmt::format("  {} linearizations; a lower bound found by search, not a certificate\n",
                            std::min(p.evaluations, kMaxLinearizations));
        ctx.progress() << text;
        ctx.write(doc);
      });
  cli.uses_paper_values(cmd, {"im.observer"});
  add_method_options(cmd, o->m);
  cmd.add_option(
         "--vary", o->vary,
         "KEY=+-REL (repeatable, 1 to 6 keys): the box of relative errors of the observer's parameters, "
         "0 < REL < 1; keys as --mismatch")
      ->type_name("KEY=+-REL")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);
  add_speed_range_options(cmd, o->speeds);
  cmd.add_option("--speed-points", o->speed_points, "number of speeds, >= 2")->capture_default_str();
  o->slip_min_opt = cmd.add_option("--slip-min", o->slip_min,
                                   "lowest slip frequency (electrical rad/s; default -30 x im.f_N / 60 Hz)")
                        ->check(finite_number());
  o->slip_max_opt = cmd.add_option("--slip-max", o->slip_max,
                                   "highest slip frequency (electrical rad/s; default 30 x im.f_N / 60 Hz)")
                        ->check(finite_number());
  cmd.add_option("--slip-points", o->slip_points, "number of slip frequencies, >= 2")->capture_default_str();
  cmd.add_option("--tolerance", o->tolerance, "relative bisection tolerance on the scale, 1e-6..0.5")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--max-scale", o->max_scale, "largest scale searched, >= 1 (and below 1 / the largest REL)")
      ->check(finite_number())
      ->capture_default_str();
}

void register_pmsm_robust_command(Cli& cli, CLI::App& group) {
  struct Opts {
    std::string loop = "flux";
    SpeedRange speeds;
    std::vector<std::string> vary;
    double current_min = 0.25, current_max = 1.0;
    long speed_points = 13, current_points = 4;
    int torque_sign = 1;
    double tolerance = 0.01, max_scale = 8.0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App& cmd = cli.add_command(
      group, "robust",
      "robust stability margin: the largest scale s of the box of observer parameter errors --vary (s = 1: "
      "the box given) for which (38) or (39) of motor + observer at their equilibrium stays stable over the "
      "speed x current grid; a lower bound found by corner enumeration and local search, not a certificate; "
      "JSON on stdout (or --out), a summary on stderr",
      Output::json, [o](Context& ctx) {
        pmsm::AnalysisSetup setup;
        setup.motor = pmsm::read_motor(ctx.config());
        setup.tuning = pmsm::read_observer_tuning(ctx.config());
        setup.loop = pmsm::parse_loop(o->loop);
        setup.torque_sign = o->torque_sign;
        const pmsm::MotorParameters& motor = setup.motor;
        if (setup.loop == pmsm::Loop::resistance && !motor.salient())
          throw InputError(
              fmt::format("pmsm.L_q = {}: must differ from pmsm.L_d = {} for --loop resistance (K_eps = 0 in "
                          "(13): HF signal "
                          "injection gives no position information on a non-salient motor) (H)",
                          motor.L_q, motor.L_d));
        throw_if_invalid(setup.validate());
        const SpeedConversion c = SpeedConversion::of(motor);
        // k_R of (36) is 0 at |speed| >= omega_delta_pu: the resistance loop's default speeds are
        // the centres of --speed-points equal cells of (-omega_delta_pu, omega_delta_pu).
        const double wd = setup.tuning.omega_delta_pu;
        const bool res = setup.loop == pmsm::Loop::resistance;
        const double inner =
            res ? wd * (1.0 - 1.0 / static_cast<double>(std::max(o->speed_points, 2L))) : 1.0;
        const SpeedRange::Resolved range = o->speeds.resolve(c, -inner, inner, SpeedUnit::pu);
        require_grid(range.min.option, range.min.value, range.max.option, range.max.value, "--speed-points",
                     o->speed_points);
        require_grid("--current-min", o->current_min, "--current-max", o->current_max, "--current-points",
                     o->current_points);
        if (o->current_min < 0)
          throw InputError(
              fmt::format("--current-min = {}: must be >= 0 (p.u.)", format_value(o->current_min)));
        require_current_in_range("--current-max", o->current_max);
        if (!(o->speed_points * o->current_points <= 10000))
          throw InputError(
              fmt::format("--speed-points = {}, --current-points = {}: at most 10000 grid points",
                          o->speed_points, o->current_points));
        if (!(std::isfinite(o->tolerance) && o->tolerance >= 1e-6 && o->tolerance <= 0.5))
          throw InputError("--tolerance = " + format_value(o->tolerance) + ": must be >= 1e-6 and <= 0.5");
        if (!(std::isfinite(o->max_scale) && o->max_scale >= 1.0))
          throw InputError("--max-scale = " + format_value(o->max_scale) + ": must be >= 1");
        const MismatchBox box = parse_mismatch_box("--vary", o->vary, pmsm_mismatch_spec());
        if (box.half_widths.empty()) throw InputError("--vary: required (e.g. --vary pmsm.L_q=+-0.2)");
        double rel_max = 0.0;
        for (const auto& [key, rel] : box.half_widths) rel_max = std::max(rel_max, rel);
        const double scale_cap = std::min(o->max_scale, 0.999 / rel_max);
        const double tolerance = stability_map_options(ctx.config()).marginal_tolerance;

        Problem p;
        for (const auto& [key, rel] : box.half_widths) {
          p.keys.push_back(key);
          p.half.push_back(rel);
        }
        p.speeds_rpm = core::linspace(range.min.in(SpeedUnit::pu, c), range.max.in(SpeedUnit::pu, c),
                                      static_cast<int>(o->speed_points));
        p.slips = core::linspace(o->current_min, o->current_max, static_cast<int>(o->current_points));
        // The models of the grid points; those without an isolated equilibrium of the exact
        // observer (zero speed in the flux loop, no load in the resistance loop) are left out.
        std::vector<std::optional<pmsm::ErrorDynamicsModel>> models(p.speeds_rpm.size() * p.slips.size());
        std::size_t left_out = 0;
        for (std::size_t j = 0; j < p.slips.size(); ++j) {
          pmsm::AnalysisSetup at = setup;
          at.current_pu = p.slips[j];
          const pmsm::ClosedLoopBuilder builder(at);
          for (std::size_t i = 0; i < p.speeds_rpm.size(); ++i) {
            const pmsm::ErrorDynamicsModel m = builder.model(p.speeds_rpm[i]);
            try {
              pmsm::linearize_loop(m);
              models[i * p.slips.size() + j] = m;
            } catch (const std::exception&) {
              ++left_out;
            }
          }
        }
        p.evaluate = [&p, &models, &motor, res, tolerance](const std::vector<double>& rel, std::size_t i,
                                                           std::size_t j,
                                                           bool& stable) -> std::optional<double> {
          const std::optional<pmsm::ErrorDynamicsModel>& m = models[i * p.slips.size() + j];
          stable = true;
          if (!m) return std::nullopt;
          std::vector<pmsm::ParameterMismatch> errors;
          for (std::size_t k = 0; k < p.keys.size(); ++k) errors.push_back({p.keys[k], rel[k]});
          const pmsm::MotorParameters obs = pmsm::mismatched_parameters(motor, errors);
          // the HF injection needs the saliency's sign: an observer without it is destabilizing
          if (res && !((obs.L_q - obs.L_d) * (motor.L_q - motor.L_d) > 0.0)) {
            stable = false;
            return std::numeric_limits<double>::infinity();
          }
          p.count();
          try {
            const pmsm::LoopLinearization lin = pmsm::linearize_loop(*m, obs);
            const core::SpectrumVerdict v = core::classify(core::eigenvalues(lin.A), tolerance);
            stable = v.verdict == core::Verdict::stable;
            return v.max_real_part;
          } catch (const std::exception&) {  // the equilibrium is lost (a fold, or Newton fails)
            stable = false;
            return std::numeric_limits<double>::infinity();
          }
        };
        if (left_out == models.size())
          throw InputError(
              fmt::format("--speed-min .. --speed-max, --current-min .. --current-max: no grid point "
                          "has an isolated equilibrium of the exact observer"));
        ctx.progress() << fmt::format("pmsm robust: {} corners x {} grid points per scale{}\n",
                                      1u << p.keys.size(), models.size() - left_out,
                                      left_out ? fmt::format(" ({} without an isolated equilibrium left out)",
                                                             left_out)
                                               : std::string());

        const Search r = search(p, o->tolerance, scale_cap);
        Json doc;
        search_fields(doc, r, scale_cap, o->tolerance, p);
        doc["loop"] = o->loop;
        // an infinite abscissa is a lost equilibrium or (resistance loop) a reversed saliency
        std::string reason = "not stable";
        if (r.witness && r.witness->lost) {
          std::vector<pmsm::ParameterMismatch> errors;
          for (std::size_t k = 0; k < p.keys.size(); ++k) errors.push_back({p.keys[k], r.witness->rel[k]});
          const pmsm::MotorParameters obs = pmsm::mismatched_parameters(motor, errors);
          reason = res && !((obs.L_q - obs.L_d) * (motor.L_q - motor.L_d) > 0.0) ? "saliency reversed"
                                                                                 : "equilibrium lost";
        }
        if (r.witness) {
          Json w{{"mismatch", rel_json(p.keys, r.witness->rel)},
                 {"speed_pu", r.witness->speed_rpm + 0.0},
                 {"current_pu", r.witness->slip + 0.0},
                 {"reason", reason}};
          w["max_real_part"] = r.witness->lost ? Json(nullptr) : Json(r.witness->max_real_part);
          doc["destabilizing"] = w;
        } else {
          doc["destabilizing"] = nullptr;
        }
        doc["grid"] = Json{{"speed_pu_min", p.speeds_rpm.front()},
                           {"speed_pu_max", p.speeds_rpm.back()},
                           {"speed_points", o->speed_points},
                           {"current_min", o->current_min},
                           {"current_max", o->current_max},
                           {"current_points", o->current_points},
                           {"left_out_points", static_cast<long>(left_out)}};
        doc["bisections"] = r.bisections;
        doc["linearizations"] = std::min(p.evaluations, kMaxLinearizations);
        std::string text = fmt::format(
            "pmsm robust: box {} over speed {:.6g}..{:.6g} p.u. ({} points) x current {:.6g}..{:.6g} p.u. "
            "({} "
            "points), --loop {}\n",
            rel_text(p.keys, p.half, true), p.speeds_rpm.front(), p.speeds_rpm.back(), o->speed_points,
            o->current_min, o->current_max, o->current_points, o->loop);
        if (r.witness && r.s_hi == 0.0)
          text += "  margin 0: the exact observer is not stable on the grid\n";
        else if (r.capped)
          text +=
              fmt::format("  margin >= {:.6g} (no destabilizing combination found up to the largest scale)\n",
                          r.s_lo);
        else
          text += fmt::format("  margin {:.6g} (destabilizing at scale {:.6g}; bisection tolerance {:g})\n",
                              r.s_lo, r.s_hi, o->tolerance);
        if (r.witness)
          text += fmt::format("  destabilizing: {} at {:.6g} p.u., current {:.6g} p.u.: {}\n",
                              rel_text(p.keys, r.witness->rel), r.witness->speed_rpm, r.witness->slip,
                              reason == "saliency reversed"
                                  ? std::string("the observer's saliency L_q - L_d is reversed")
                              : r.witness->lost
                                  ? std::string("the equilibrium is lost")
                                  : fmt::format("max real part {:.6g} 1/s", r.witness->max_real_part));
        if (r.work_capped)
          text += fmt::format("  stopped at the work limit of {} linearizations: the bracket so far\n",
                              kMaxLinearizations);
        text += fmt::format("  {} linearizations; a lower bound found by search, not a certificate\n",
                            std::min(p.evaluations, kMaxLinearizations));
        ctx.progress() << text;
        ctx.write(doc);
      });
  cmd.add_option(
         "--loop", o->loop,
         "flux: speed + PM-flux adaptation (38); resistance: speed + R_s adaptation with HF injection (39)")
      ->check(one_of({"flux", "resistance"}))
      ->capture_default_str();
  cmd.add_option(
         "--vary", o->vary,
         "KEY=+-REL (repeatable, 1 to 4 keys): the box of relative errors of the observer's parameters, "
         "0 < REL < 1; KEY one of " +
             pmsm_mismatch_spec().key_list())
      ->type_name("KEY=+-REL")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);
  o->speeds.add_options(cmd, "lowest speed", "highest speed",
                        "default -1 p.u. (flux), -omega_delta_pu (1 - 1/N) (resistance, N = --speed-points)",
                        "default 1 p.u. (flux), omega_delta_pu (1 - 1/N) (resistance)", "--speed-min",
                        "--speed-max", SpeedUnit::pu);
  cmd.add_option("--speed-points", o->speed_points, "number of speeds, >= 2")->capture_default_str();
  cmd.add_option("--current-min", o->current_min, "lowest current magnitude on the MTPA locus (p.u. of I_B)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--current-max", o->current_max, "highest current magnitude (p.u. of I_B)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--current-points", o->current_points, "number of currents, >= 2")->capture_default_str();
  cmd.add_option("--torque-sign", o->torque_sign, "sign of the electromagnetic torque: 1 or -1")
      ->check(CLI::IsMember({1, -1}))
      ->capture_default_str();
  cmd.add_option("--tolerance", o->tolerance, "relative bisection tolerance on the scale, 1e-6..0.5")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--max-scale", o->max_scale, "largest scale searched, >= 1 (and below 1 / the largest REL)")
      ->check(finite_number())
      ->capture_default_str();
}

}  // namespace obstab::cli
