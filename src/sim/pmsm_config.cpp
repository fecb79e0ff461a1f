#include "obstab/sim/pmsm_config.hpp"

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::sim {

void register_pmsm_drive_config(io::Schema& s) {
  s.add_double("sim.pmsm.f_s", 5000.0, "Hz", "> 0", "PMSM drive: sampling frequency f_s (Section V: 5 kHz)");
  s.add_int("sim.pmsm.substeps", 1, "", ">= 1 and <= 10000",
            "PMSM drive: RK4 steps of the plant per sampling period");
  s.add_bool("sim.pmsm.computational_delay", true,
             "PMSM drive: one-sample delay between sampling and actuation");
  s.add_double("sim.pmsm.U_dc", 540.0, "V", "> 0", "PMSM drive: DC-link voltage; |u_s| <= U_dc / sqrt(3)");
  s.add_double("sim.pmsm.torque_limit", 22.0, "N m", "> 0", "PMSM drive: torque-reference limit");
  s.add_double("sim.pmsm.speed_bandwidth_pu", 0.067, "p.u.", "> 0",
               "PMSM drive: speed PI with active damping, bandwidth (p.u. of omega_B)");
  s.add_double("sim.pmsm.current_bandwidth_pu", 5.33, "p.u.", "> 0",
               "PMSM drive: current PI bandwidth (p.u. of omega_B)");
  s.add_bool("sim.pmsm.injection", true, "PMSM drive: HF injection (11) and PI (15) below omega_Delta");
  s.add_int("sim.pmsm.carrier_samples", 6, "", ">= 4 and <= 1000",
            "PMSM drive: samples per carrier period, f_c = f_s / carrier_samples");
  s.add_double("sim.pmsm.bpf_quality", 8.0, "", "> 0", "PMSM drive: quality factor of the band-pass filter");
}

namespace {
// Reads key into value when the pmsm module has registered it.
void read_if_known(const io::Config& c, const char* key, double& value) {
  if (c.schema().find(key)) value = c.get_double(key);
}
}  // namespace

pmsm::MotorParameters read_pmsm_motor(const io::Config& c) {
  pmsm::MotorParameters m;
  read_if_known(c, "pmsm.R_s", m.R_s);
  read_if_known(c, "pmsm.L_d", m.L_d);
  read_if_known(c, "pmsm.L_q", m.L_q);
  read_if_known(c, "pmsm.psi_pm", m.psi_pm);
  read_if_known(c, "pmsm.J", m.J);
  read_if_known(c, "pmsm.U_N", m.U_N);
  read_if_known(c, "pmsm.I_N", m.I_N);
  read_if_known(c, "pmsm.f_N", m.f_N);
  read_if_known(c, "pmsm.T_N", m.T_N);
  if (c.schema().find("pmsm.pole_pairs")) m.pole_pairs = static_cast<int>(c.get_int("pmsm.pole_pairs"));
  throw_if_invalid(m.validate());
  return m;
}

pmsm::ObserverTuning read_pmsm_tuning(const io::Config& c) {
  pmsm::ObserverTuning t;
  read_if_known(c, "pmsm.observer.alpha_fo_pu", t.alpha_fo_pu);
  read_if_known(c, "pmsm.observer.k_psi_pu", t.k_psi_pu);
  read_if_known(c, "pmsm.observer.alpha_R_pu", t.alpha_R_pu);
  read_if_known(c, "pmsm.observer.alpha_i_pu", t.alpha_i_pu);
  read_if_known(c, "pmsm.observer.omega_delta_pu", t.omega_delta_pu);
  read_if_known(c, "pmsm.observer.omega_psi_pu", t.omega_psi_pu);
  read_if_known(c, "pmsm.observer.u_c", t.u_c);
  read_if_known(c, "pmsm.observer.f_c", t.f_c);
  if (c.schema().find("pmsm.observer.psi_schedule"))
    t.psi_schedule = pmsm::parse_psi_schedule(c.get_string("pmsm.observer.psi_schedule"));
  throw_if_invalid(t.validate());
  return t;
}

PmsmSimulation read_pmsm_simulation(const io::Config& c, PmsmScenario scenario, bool adaptation,
                                    double resistance_error_factor) {
  PmsmSimulation sim = pmsm_scenario(scenario, read_pmsm_motor(c), read_pmsm_tuning(c), adaptation,
                                     resistance_error_factor);
  const double f_s = c.get_double("sim.pmsm.f_s");
  sim.sampling.sampling_period = 1.0 / f_s;
  sim.sampling.substeps = static_cast<int>(c.get_int("sim.pmsm.substeps"));
  sim.sampling.computational_delay = c.get_bool("sim.pmsm.computational_delay");
  sim.controller.sampling_period = sim.sampling.sampling_period;
  sim.controller.computational_delay = sim.sampling.computational_delay;
  PmsmControlOptions& o = sim.controller.control;
  o.U_dc = c.get_double("sim.pmsm.U_dc");
  o.torque_limit = c.get_double("sim.pmsm.torque_limit");
  o.speed_bandwidth_pu = c.get_double("sim.pmsm.speed_bandwidth_pu");
  o.current_bandwidth_pu = c.get_double("sim.pmsm.current_bandwidth_pu");
  o.injection = c.get_bool("sim.pmsm.injection");
  o.carrier_samples = static_cast<int>(c.get_int("sim.pmsm.carrier_samples"));
  o.bpf_quality = c.get_double("sim.pmsm.bpf_quality");
  throw_if_invalid(sim.validate());
  return sim;
}

}  // namespace obstab::sim
