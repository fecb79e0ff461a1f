#include "obstab/sim/pmsm_config.hpp"

#include <cmath>

#include <fmt/format.h>

#include "obstab/error.hpp"
#include "obstab/pmsm/config.hpp"
#include "pmsm_fields.hpp"

namespace obstab::sim {

void register_pmsm_drive_config(io::Schema& s) {
  // The motor and observer keys (pmsm.*) are the pmsm module's. The obstab CLI registers them
  // through the pmsm module first; a schema built with the drive's keys only gets them here, so
  // that read_pmsm_simulation always reads the configuration (never built-in defaults).
  if (s.find("pmsm.R_s") == nullptr) pmsm::register_config(s);
  // The drive's keys, from their field list (src/sim/pmsm_fields.hpp).
  io::fields::add_fields(s, detail::pmsm_drive_fields());
  s.set_default_source("sim.pmsm", "paper 001 Section V");
  s.set_default_source("sim.pmsm.substeps", "obstab choice");
  s.set_default_source("sim.pmsm.bpf_quality", "obstab choice");
}

PmsmSimulation read_pmsm_simulation(const io::Config& c, PmsmScenario scenario, bool adaptation,
                                    double resistance_error_factor) {
  Scenario s = embedded_scenario("pmsm", to_string(scenario));
  if (scenario == PmsmScenario::resistance_error) s.R_s_est_factor = resistance_error_factor;
  return read_pmsm_simulation(c, s, adaptation);
}

PmsmSimulation read_pmsm_simulation(const io::Config& c, const Scenario& scenario, bool adaptation) {
  // pmsm.* keys: the pmsm module's readers (written once, src/pmsm/config.cpp).
  PmsmSimulation sim =
      pmsm_simulation(scenario, pmsm::read_motor(c), pmsm::read_observer_tuning(c), adaptation);
  io::fields::read_fields(c, detail::pmsm_drive_fields(), sim);
  const double f_s = c.get_double("sim.pmsm.f_s");
  const PmsmControlOptions& o = sim.controller.control;
  // The drive synchronizes its carrier to the sampling, f_c = f_s / carrier_samples (Section V:
  // 5 kHz / 6 = 833 Hz), so pmsm.observer.f_c is not used by the drive; a value set on purpose
  // that the drive would not apply is an error rather than a silent override.
  const double f_c_drive = f_s / static_cast<double>(o.carrier_samples);
  const double f_c_key = c.get_double("pmsm.observer.f_c");
  if (c.origin("pmsm.observer.f_c") != "default" && std::abs(f_c_key - f_c_drive) > 0.01 * f_c_drive)
    throw InputError(
        fmt::format("pmsm.observer.f_c = {}: the drive's carrier is f_c = sim.pmsm.f_s / "
                    "sim.pmsm.carrier_samples = {} "
                    "(Hz); set those keys to change it",
                    format_value(f_c_key), format_value(f_c_drive)));
  throw_if_invalid(sim.validate());
  return sim;
}

}  // namespace obstab::sim
