// obstab simulate im / obstab validate im: the time-domain IM drive of paper 002 (Section IV
// scenarios) and the small-signal validation of the observer + speed-adaptation closed loop.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "mismatch.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/sim/im_drive.hpp"
#include "sim_common.hpp"
#include "speeds.hpp"

namespace obstab::cli {

// Defined in im_commands.cpp (im_options.hpp, whose MethodOptions differs from the one below).
const MismatchSpec& im_mismatch_spec();
im::MotorParameters im_observer_parameters(const im::MotorParameters& motor, const Mismatch& m,
                                           const std::string& option);

namespace {

struct MethodOptions {
  std::string method;  // "" = from the configuration
  double k = NAN, zeta = NAN, wn_min = NAN;
};

void apply_method(Context& ctx, const MethodOptions& m, im::ObserverOptions& o) {
  if (!m.method.empty()) o.method = im::parse_observer_method(m.method, "--method");
  // The options' own rules first, so that a bad value is reported under the option given.
  if (std::isfinite(m.k)) require_positive("--k", m.k);
  if (std::isfinite(m.zeta)) require_positive("--zeta", m.zeta);
  if (std::isfinite(m.wn_min)) require_positive("--wn-min", m.wn_min);
  if (std::isfinite(m.k)) o.k = m.k;
  if (std::isfinite(m.zeta)) o.zeta = m.zeta;
  if (std::isfinite(m.wn_min)) o.wn_min = m.wn_min;
  throw_if_invalid(o.validate());
  // Options of another method do nothing: say so rather than accept them silently.
  const std::string method = im::to_string(o.method);
  if (std::isfinite(m.k) && o.method != im::ObserverMethod::conventional)
    ctx.warn("--k applies to --method conventional; ignored with method " + method);
  if (std::isfinite(m.zeta) && o.method != im::ObserverMethod::proposed)
    ctx.warn("--zeta applies to --method proposed; ignored with method " + method);
  if (std::isfinite(m.wn_min) && o.method != im::ObserverMethod::proposed)
    ctx.warn("--wn-min applies to --method proposed; ignored with method " + method);
}

void add_method_options(CLI::App& cmd, const std::shared_ptr<MethodOptions>& m) {
  cmd.add_option("--method", m->method,
                 "observer gains: conventional (12) or proposed (22) (default: im.observer.method)")
      ->check(one_of({"conventional", "proposed", "poles"}));
  cmd.add_option("--k", m->k, "conventional gains: pole ratio k (default im.observer.k)")
      ->check(finite_number());
  cmd.add_option("--zeta", m->zeta, "proposed gains: damping (default im.observer.zeta)")
      ->check(finite_number());
  cmd.add_option("--wn-min", m->wn_min, "proposed gains: minimum w_n (rad/s) (default im.observer.wn_min)")
      ->check(finite_number());
}

}  // namespace

void register_sim_im_commands(Cli& cli) {
  sim::register_im_drive_config(cli.schema());

  // ---- obstab simulate im ---------------------------------------------------------------------
  struct Simulate {
    ScenarioOptions scenario{"steady-1800"};
    double t_end = 0.0;
  };
  auto s = std::make_shared<Simulate>();
  auto ms = std::make_shared<MethodOptions>();
  auto mismatch = std::make_shared<std::vector<std::string>>();
  CLI::App& sim_im = add_simulate_command(
      cli, "im",
      "sensorless IM drive of paper 002 (plant (1)-(4), observer (5)-(8), flux-oriented control, "
      "10 kHz; Section IV scenarios, or your own with --scenario-file); columns t, speed_rpm, speed_rpm_est, "
      "speed_rpm_ref, T_L, T_e, i_ds, i_qs, "
      "i_ds_est, i_qs_est, rotor_flux, rotor_flux_est, current_error",
      [s, ms, mismatch](Context& ctx) {
        if (print_scenario(ctx, "im", s->scenario)) return;
        const sim::Scenario scenario = selected_scenario("im", s->scenario);
        sim::ImDriveOptions o = sim::read_im_drive_options(ctx.config());
        apply_method(ctx, *ms, o.observer);
        if (!mismatch->empty()) {
          // the observer's and the controller's copy of the parameters; the plant keeps the true ones
          const Mismatch mm = parse_mismatch("--mismatch", *mismatch, im_mismatch_spec());
          o.observer_model = im_observer_parameters(o.plant, mm, "--mismatch");
          ctx.progress() << "simulate im: the observer's parameters " << mm.text() << "\n";
        }
        const SimulationWork work{o.T_s,
                                  "sim.im.T_s = " + format_value(o.T_s),
                                  o.record_every,
                                  "sim.im.record_every",
                                  o.plant_substeps,
                                  "sim.im.plant_substeps"};
        require_t_end(s->t_end, work);
        sim::ImScenario sc = sim::im_scenario(scenario, o);
        if (s->t_end > 0) sc.t_end = s->t_end;
        require_scenario_t_end(sc.t_end, work, s->scenario);
        ctx.progress() << fmt::format("simulate im: {} with {} gains ({} s)\n", sc.name,
                                      im::to_string(o.observer.method), sc.t_end);
        const sim::ImSimulationResult r = sim::simulate_im_drive(o, sc);
        ctx.progress() << fmt::format(
            "simulate im: {:.6g} s simulated in {:.3f} s wall ({:.0f} simulated s per wall s); {}\n",
            r.simulated_seconds, r.wall_seconds, r.simulated_seconds / r.wall_seconds, r.message);
        if (r.diverged) ctx.warn("simulate im: " + r.message + " (time series up to there)");
        ctx.write(to_table(r.series));
      });
  cli.uses_paper_values(sim_im, {"im.observer", "sim.im"});
  add_scenario_options(sim_im, "im", s->scenario);
  add_method_options(sim_im, ms);
  sim_im.add_option("--t-end", s->t_end, "end time (s); 0 = the scenario's")
      ->check(finite_number())
      ->capture_default_str();
  sim_im
      .add_option("--mismatch", *mismatch,
                  "KEY=REL (repeatable): the observer's (and the controller's) parameter is (1 + REL) x the "
                  "motor's, REL > -1; KEY one of " +
                      im_mismatch_spec().key_list() +
                      " (im.L_m keeps the leakage inductances, im.L_sigma keeps L_m and L_s/L_r); the motor "
                      "keeps the true values")
      ->type_name("KEY=REL")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);

  // ---- obstab validate im ---------------------------------------------------------------------
  auto v = std::make_shared<sim::ImValidationOptions>();
  auto mv = std::make_shared<MethodOptions>();
  auto speed = std::make_shared<SpeedOption>();
  CLI::App& val_im = add_validate_command(
      cli, "im",
      "nonlinear observer (5) + speed adaptation (8), motor held at the operating point, from small "
      "perturbations of each error state vs exp(A t) e0 of the 5-state linear closed loop: "
      "trajectory errors and their order in the perturbation (2 expected)",
      [v, mv, speed](Context& ctx) {
        const sim::ImDriveOptions o = sim::read_im_drive_options(ctx.config());
        im::ObserverOptions observer = o.observer;
        apply_method(ctx, *mv, observer);
        sim::ImValidationOptions vo = *v;
        vo.speed_rpm = speed->resolve(sim::ImValidationOptions{}.speed_rpm, SpeedUnit::rpm)
                           .in(SpeedUnit::rpm, SpeedConversion::of(o.plant));
        if (vo.rotor_flux == 0.0) vo.rotor_flux = o.control.rotor_flux_ref;
        const auto r = sim::validate_im_small_signal(o.plant, observer, o.speed, vo);
        Json doc;
        doc["method"] = im::to_string(observer.method);
        doc["speed_rpm"] = vo.speed_rpm;
        doc["slip"] = vo.slip;
        doc["rotor_flux"] = vo.rotor_flux;
        doc["size"] = vo.size;
        doc["t_end"] = vo.t_end;
        doc["states"] = {"e_id", "e_iq", "e_lambda_d", "e_lambda_q", "omega_I"};
        doc["linear_model"] = r.linear_model;
        add_validation_summary(doc, {r.eigenvalues, r.spectral_abscissa, r.linear_unstable, r.min_error_order,
                                     r.max_error_order, r.max_relative_error});
        doc["all_grow_nonlinear"] = r.all_grow_nonlinear;
        doc["all_decay_nonlinear"] = r.all_decay_nonlinear;
        Json cases = Json::array();
        for (const auto& c : r.cases) cases.push_back(validation_case_json(c));
        doc["cases"] = cases;
        ctx.write(doc);
      });
  cli.uses_paper_values(val_im, {"im.observer"});
  add_method_options(val_im, mv);
  speed->add_options(val_im, "rotor speed",
                     fmt::format("default {} r/min", sim::ImValidationOptions{}.speed_rpm));
  val_im.add_option("--slip", v->slip, "slip frequency (electrical rad/s; < 0 regenerating)")
      ->check(finite_number())
      ->capture_default_str();
  val_im.add_option("--rotor-flux", v->rotor_flux, "rotor-flux magnitude (Vs); 0 = im.rotor_flux")
      ->check(finite_number())
      ->capture_default_str();
  val_im.add_option("--size", v->size, "perturbation size (times 0.5 A, 0.5 A, 0.02 Vs, 0.02 Vs, 5 rad/s)")
      ->check(finite_number())
      ->capture_default_str();
  val_im.add_option("--t-end", v->t_end, "horizon (s)")->check(finite_number())->capture_default_str();
}

}  // namespace obstab::cli
