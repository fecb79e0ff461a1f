#pragma once
// Configuration keys of the PMSM drive simulation (sim.pmsm.*) and the reader building a
// PmsmSimulation from an io::Config. The motor and observer keys (pmsm.*) belong to the pmsm
// module: read_pmsm_simulation reads them with pmsm::read_motor and pmsm::read_observer_tuning
// (obstab/pmsm/config.hpp), and register_pmsm_drive_config registers them (pmsm::register_config)
// when the schema does not have them yet.
#include "obstab/io/config.hpp"
#include "obstab/sim/pmsm_drive.hpp"

namespace obstab::sim {

// Keys (defaults = Section V of paper 001):
//   sim.pmsm.f_s = 5000 (Hz)              sampling (and switching) frequency
//   sim.pmsm.substeps = 1                 RK4 steps of the plant per sampling period
//   sim.pmsm.computational_delay = true   one-sample delay between sampling and actuation
//   sim.pmsm.U_dc = 540 (V)               DC-link voltage, |u_s| <= U_dc / sqrt(3); derived: 540 V x U_N /
//   370 V sim.pmsm.torque_limit = 22 (N m)      torque-reference limit; derived: 22 N m x T_N / 14 N m
//   sim.pmsm.speed_bandwidth_pu = 0.067   speed PI with active damping (p.u. of omega_B)
//   sim.pmsm.current_bandwidth_pu = 5.33  current PI (p.u. of omega_B)
//   sim.pmsm.injection = true             HF injection (11) with the PI (15) below omega_Delta
//   sim.pmsm.carrier_samples = 6          f_c = f_s / carrier_samples (833 Hz)
//   sim.pmsm.bpf_quality = 8              Q of the band-pass filter of the HF current
//   sim.pmsm.psi_schedule = "scheduled"   k_psi of (18): scheduled by (35) or constant (the drive's
//                                         own key: pmsm.observer.psi_schedule is the analysis'
//                                         choice, constant as in Fig. 5)
void register_pmsm_drive_config(io::Schema& schema);

// The scenario set-up of pmsm_scenario() with the configured motor, observer tuning and drive
// options. Throws InputError when the result is invalid, and when pmsm.observer.f_c is set (not
// the default) to a value more than 1 % off the drive's synchronized carrier
// sim.pmsm.f_s / sim.pmsm.carrier_samples (the drive would not apply it).
PmsmSimulation read_pmsm_simulation(const io::Config& config, PmsmScenario scenario, bool adaptation,
                                    double resistance_error_factor = 1.15);
// The same for a scenario (a file read with read_scenario_file, or embedded_scenario).
PmsmSimulation read_pmsm_simulation(const io::Config& config, const Scenario& scenario, bool adaptation);

}  // namespace obstab::sim
