// obstab simulate pmsm / obstab validate pmsm: the time-domain PMSM drive of paper 001 and the
// small-signal validation of (38), (39) against the nonlinear error dynamics.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/nonlinear.hpp"
#include "obstab/sim/pmsm_config.hpp"
#include "obstab/sim/pmsm_drive.hpp"
#include "obstab/sim/pmsm_validation.hpp"
#include "pmsm_mismatch.hpp"
#include "sim_common.hpp"
#include "speeds.hpp"

namespace obstab::cli {

void register_sim_pmsm_commands(Cli& cli) {
  sim::register_pmsm_drive_config(cli.schema());

  // ---- obstab simulate pmsm ---------------------------------------------------------------------
  struct Simulate {
    ScenarioOptions scenario{"resistance-adaptation"};
    std::string adaptation = "on";
    double t_end = 0;
    double resistance_error = 1.15;
    int record_every = 1;
  };
  auto s = std::make_shared<Simulate>();
  auto resistance_error = std::make_shared<CLI::Option*>(nullptr);
  auto mismatch = std::make_shared<PmsmMismatchOption>();
  CLI::App& sim_pmsm = add_simulate_command(
      cli, "pmsm",
      "sensorless PMSM drive of paper 001 (Section V scenarios, or your own with --scenario-file); columns "
      "t, omega_m, omega_m_est, "
      "omega_m_ref, theta_m_err, T_L, T_e, T_e_est, psi_pm, psi_pm_est, R_s, R_s_est, eps, "
      "omega_eps, i_d, i_q (SI, electrical rad/s and rad)",
      [s, resistance_error, mismatch](Context& ctx) {
        require_positive("--resistance-error", s->resistance_error);
        // The initial estimate R_s_est(0) = factor x R_s: beyond 1000 (or below 1/1000) it is no
        // estimate of the motor's resistance, and far beyond it overflows.
        if (!(s->resistance_error >= 1e-3 && s->resistance_error <= 1e3))
          throw InputError(
              fmt::format("--resistance-error = {}: must be within 0.001 .. 1000 (R_s_est(0) / R_s)",
                          format_value(s->resistance_error)));
        if (s->record_every < 1)
          throw InputError(fmt::format("--record-every = {}: must be >= 1", s->record_every));
        if (print_scenario(ctx, "pmsm", s->scenario)) return;
        sim::Scenario scenario = selected_scenario("pmsm", s->scenario);
        if ((*resistance_error)->count() > 0) {
          if (!s->scenario.file.empty())
            throw InputError(
                fmt::format("--resistance-error = {}: applies to --scenario resistance-error; "
                            "set R_s_est_factor in --scenario-file {}",
                            format_value(s->resistance_error), s->scenario.file));
        }
        if (s->scenario.file.empty() && s->scenario.name == "resistance-error")
          scenario.R_s_est_factor = s->resistance_error;
        else if ((*resistance_error)->count() > 0)
          ctx.warn("--resistance-error applies to --scenario resistance-error; ignored with --scenario " +
                   s->scenario.name);
        sim::PmsmSimulation setup = sim::read_pmsm_simulation(ctx.config(), scenario, s->adaptation == "on");
        if (mismatch->given()) {
          // the controller's motor model (observer and current controller): its L_d, L_q are
          // (1 + REL) x the motor's, its R_s, psi_pm (the initial estimates) (1 + REL) x the
          // scenario's
          const Mismatch mm = parse_mismatch("--mismatch", mismatch->typed, pmsm_mismatch_spec());
          pmsm::MotorParameters& c = setup.controller.motor;
          const pmsm::MotorParameters scaled = pmsm_observer_parameters(c, mm);
          c.R_s = scaled.R_s;
          c.psi_pm = scaled.psi_pm;
          const pmsm::MotorParameters from_motor = pmsm_observer_parameters(setup.plant.motor, mm);
          c.L_d = from_motor.L_d;
          c.L_q = from_motor.L_q;
          if (mm.has("pmsm.L_d") || mm.has("pmsm.L_q")) {
            if ((c.L_q - c.L_d) * (setup.plant.motor.L_q - setup.plant.motor.L_d) <= 0.0 &&
                setup.plant.motor.salient())
              throw InputError(
                  fmt::format("--mismatch: {}: gives the observer L_q - L_d = {:.6g} H against the "
                              "motor's {:.6g} H: the saliency must keep its sign (HF injection)",
                              mm.text(), c.L_q - c.L_d, setup.plant.motor.L_q - setup.plant.motor.L_d));
          }
          throw_if_invalid(setup.validate());
          ctx.progress() << "simulate pmsm: the observer's parameters " << mm.text() << "\n";
        }
        const SimulationWork work{setup.sampling.sampling_period,
                                  "sim.pmsm.f_s = " + format_value(ctx.config().get_double("sim.pmsm.f_s")),
                                  s->record_every,
                                  "--record-every",
                                  setup.sampling.substeps,
                                  "sim.pmsm.substeps"};
        require_t_end(s->t_end, work);
        if (s->t_end > 0) setup.t_end = s->t_end;
        require_scenario_t_end(setup.t_end, work, s->scenario);
        setup.sampling.record_every = s->record_every;
        ctx.progress() << fmt::format("simulate pmsm: {} ({} s, adaptation {})\n", scenario.name, setup.t_end,
                                      s->adaptation);
        const auto start = std::chrono::steady_clock::now();
        const sim::TimeSeries ts = sim::simulate_pmsm(setup);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        ctx.progress()
            << fmt::format("simulate pmsm: {} s simulated in {:.3f} s wall ({:.0f} simulated s per wall s)\n",
                           setup.t_end, wall, setup.t_end / wall);
        for (const char* c : {"omega_m", "theta_m_err", "R_s_est", "psi_pm_est"})
          for (double v : ts.column(c))
            if (!std::isfinite(v))
              throw std::runtime_error(
                  fmt::format("simulate pmsm: the simulation diverged ({} not finite)", c));
        ctx.write(to_table(ts));
      });
  cli.uses_paper_values(sim_pmsm, {"pmsm.J"});
  add_scenario_options(sim_pmsm, "pmsm", s->scenario);
  sim_pmsm.add_option("--adaptation", s->adaptation, "parameter adaptation (18), (19): on or off")
      ->check(one_of({"on", "off"}))
      ->capture_default_str();
  sim_pmsm.add_option("--t-end", s->t_end, "end time (s); 0 = the scenario's t_end")
      ->check(finite_number())
      ->capture_default_str();
  *resistance_error = sim_pmsm
                          .add_option("--resistance-error", s->resistance_error,
                                      "resistance-error scenario: R_s_est(0) / R_s (1); Fig. 13: 1.15")
                          ->check(finite_number())
                          ->capture_default_str();
  sim_pmsm.add_option("--record-every", s->record_every, "write every n-th sample (1)")
      ->capture_default_str();
  add_pmsm_mismatch_option(sim_pmsm, *mismatch,
                           "the controller's motor model (observer, current control) holds it, the motor the "
                           "true value; pmsm.R_s and pmsm.psi_pm scale the scenario's initial estimates");

  // ---- obstab validate pmsm ---------------------------------------------------------------------
  auto v = std::make_shared<sim::PmsmValidationOptions>();
  auto loop = std::make_shared<std::string>("flux");
  auto speed = std::make_shared<SpeedOption>();
  CLI::App& val_pmsm = add_validate_command(
      cli, "pmsm",
      "nonlinear error dynamics (20)-(21) from small perturbations of each state vs exp(A t) x0 "
      "of (38) or (39): trajectory errors, their order in the perturbation (2 expected), decay rates",
      [v, loop, speed](Context& ctx) {
        v->loop = pmsm::parse_loop(*loop);
        const pmsm::MotorParameters motor = pmsm::read_motor(ctx.config());
        v->speed_pu = speed->resolve(sim::PmsmValidationOptions{}.speed_pu, SpeedUnit::pu)
                          .in(SpeedUnit::pu, SpeedConversion::of(motor));
        const auto r = sim::validate_pmsm_small_signal(motor, pmsm::read_observer_tuning(ctx.config()), *v);
        if (!r.integration_ok) throw std::runtime_error("validate pmsm: " + r.message);
        Json doc;
        doc["loop"] = *loop;
        doc["speed_pu"] = v->speed_pu;
        doc["current_pu"] = v->current_pu;
        doc["torque_sign"] = v->torque_sign;
        doc["size"] = v->size;
        doc["t_end"] = r.t_end;
        doc["states"] = r.state_names;
        doc["state_scales"] = r.state_scales;
        add_validation_summary(doc, {r.eigenvalues, r.spectral_abscissa, r.linear_unstable, r.min_error_order,
                                     r.max_error_order, r.max_relative_error});
        doc["all_grow_linear"] = r.all_grow_linear;
        doc["all_grow_nonlinear"] = r.all_grow_nonlinear;
        Json cases = Json::array();
        for (const auto& c : r.cases) {
          Json j = validation_case_json(c);
          j["final_norm_nonlinear"] = c.final_norm_nonlinear;
          j["final_norm_linear"] = c.final_norm_linear;
          cases.push_back(j);
        }
        doc["cases"] = cases;
        ctx.write(doc);
      });
  val_pmsm.add_option("--loop", *loop, "flux (38) or resistance (39)")
      ->check(one_of({"flux", "resistance"}))
      ->capture_default_str();
  speed->add_options(val_pmsm, "operating-point speed",
                     fmt::format("default {} p.u.", sim::PmsmValidationOptions{}.speed_pu), "--speed",
                     SpeedUnit::pu);
  val_pmsm.add_option("--current", v->current_pu, "stator-current magnitude, MTPA (p.u. of I_B)")
      ->check(finite_number())
      ->capture_default_str();
  val_pmsm.add_option("--torque-sign", v->torque_sign, "1 or -1")->capture_default_str();
  val_pmsm.add_option("--size", v->size, "perturbation size (p.u. of the state scales); also size/2 is run")
      ->check(finite_number())
      ->capture_default_str();
  val_pmsm.add_option("--t-end", v->t_end, "horizon (s); 0 = automatic from the slowest eigenvalue")
      ->check(finite_number())
      ->capture_default_str();
  val_pmsm.add_option("--points", v->points, "output times on [0, t-end]")->capture_default_str();
}

}  // namespace obstab::cli
