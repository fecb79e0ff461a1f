#include "obstab/pmsm/observer.hpp"

#include <fmt/format.h>

#include "fields.hpp"
#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

std::string to_string(PsiSchedule schedule) {
  return schedule == PsiSchedule::constant ? "constant" : "scheduled";
}

PsiSchedule parse_psi_schedule(const std::string& text) {
  if (text == "constant") return PsiSchedule::constant;
  if (text == "scheduled") return PsiSchedule::scheduled;
  throw InputError("pmsm.observer.psi_schedule = " + text + ": must be \"constant\" or \"scheduled\"");
}

std::string ObserverTuning::validate() const {
  // The field rules of src/pmsm/fields.hpp, then the cross-field rule.
  const std::string why =
      io::fields::check_fields(detail::observer_tuning_fields(), *this, detail::kFieldStyle);
  if (!why.empty()) return why;
  const std::string k = "pmsm.observer.";
  if (!(omega_delta_pu < omega_psi_pu))
    return detail::rule(k + "omega_delta_pu", omega_delta_pu,
                        fmt::format("must be < {}omega_psi_pu = {} (p.u.)", k, omega_psi_pu));
  return "";
}

ObserverConstants observer_constants(const MotorParameters& motor, const ObserverTuning& tuning) {
  throw_if_invalid(tuning.validate());
  const BaseValues b = base_values(motor);  // validates the motor
  ObserverConstants c;
  c.alpha_fo = tuning.alpha_fo_pu * b.omega_B;
  c.k_psi_prime = tuning.k_psi_pu * b.omega_B * motor.L_d;
  c.psi_schedule = tuning.psi_schedule;
  c.alpha_R_prime = tuning.alpha_R_pu * b.omega_B;
  c.alpha_i_prime = tuning.alpha_i_pu * b.omega_B;
  c.omega_delta = tuning.omega_delta_pu * b.omega_B;
  c.omega_psi = tuning.omega_psi_pu * b.omega_B;
  c.u_c_prime = tuning.u_c;
  c.omega_c = 2.0 * pi<double> * tuning.f_c;
  c.omega_B = b.omega_B;
  c.I_B = b.I_B;
  c.L_d = motor.L_d;
  c.L_q = motor.L_q;
  return c;
}

}  // namespace obstab::pmsm
