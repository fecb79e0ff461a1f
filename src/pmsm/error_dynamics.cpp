#include "obstab/pmsm/error_dynamics.hpp"

#include <fmt/format.h>

#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

std::string to_string(Loop loop) { return loop == Loop::flux ? "flux" : "resistance"; }

Loop parse_loop(const std::string& text) {
  if (text == "flux") return Loop::flux;
  if (text == "resistance") return Loop::resistance;
  throw InputError("loop = " + text + ": must be \"flux\" or \"resistance\"");
}

const std::array<std::string, 7>& error_state_names() {
  static const std::array<std::string, 7> names{"psi_d_err",  "psi_q_err", "theta_m_err", "omega_m_err",
                                                "psi_pm_err", "omega_eps", "R_s_err"};
  return names;
}

ErrorDynamicsModel make_error_dynamics_model(const MotorParameters& motor, const ObserverTuning& tuning,
                                             const OperatingPoint& op, Loop loop) {
  ErrorDynamicsModel m;
  m.motor = motor;
  m.observer = observer_constants(motor, tuning);  // validates motor and tuning
  if (!std::isfinite(op.omega_m0) || !op.i_s0.allFinite() || !op.psi_s0.allFinite())
    throw InputError("operating point: omega_m0, i_s0 and psi_s0 must be finite");
  m.op = op;
  m.loop = loop;
  if (loop == Loop::resistance && !motor.salient())
    throw InputError(detail::rule("pmsm.L_q", motor.L_q,
                                  fmt::format("must differ from pmsm.L_d = {} for the resistance loop "
                                              "(K_eps = 0 in (13): HF signal injection gives no position "
                                              "information on a non-salient motor) (H)",
                                              motor.L_d)));
  return m;
}

}  // namespace obstab::pmsm
