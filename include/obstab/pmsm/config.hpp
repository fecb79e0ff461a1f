#pragma once
// Configuration keys of the PMSM module (paper 001) and readers building its parameter structs
// from an io::Config. Defaults are Table I and the Section V tuning. Keys:
//   pmsm.R_s, pmsm.L_d, pmsm.L_q, pmsm.psi_pm, pmsm.pole_pairs, pmsm.J, pmsm.U_N, pmsm.I_N,
//   pmsm.f_N, pmsm.T_N (MotorParameters), and pmsm.observer.alpha_fo_pu, k_psi_pu, psi_schedule,
//   alpha_R_pu, alpha_i_pu, omega_delta_pu, omega_psi_pu, u_c, f_c (ObserverTuning).
#include "obstab/io/config.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm {

/// Adds the pmsm.* keys (type, default, unit, rule, doc) and the cross-key check
/// omega_delta_pu < omega_psi_pu to the schema.
void register_config(io::Schema& schema);

/// Reads pmsm.* into MotorParameters; throws InputError when the values break validate().
MotorParameters read_motor(const io::Config& config);
/// Reads pmsm.observer.* into ObserverTuning; throws InputError when the values break validate().
ObserverTuning read_observer_tuning(const io::Config& config);

}  // namespace obstab::pmsm
