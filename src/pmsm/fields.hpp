#pragma once
// The configuration fields of pmsm::MotorParameters and pmsm::ObserverTuning, described once
// (private to the library; src/io/fields.hpp). Each list generates the schema entries
// (src/pmsm/config.cpp), the readers read_motor / read_observer_tuning and the field checks of
// MotorParameters::validate() (src/pmsm/motor.cpp) and ObserverTuning::validate()
// (src/pmsm/observer.cpp). Cross-field rules (omega_delta_pu < omega_psi_pu) stay as code there.
#include "../io/fields.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm::detail {

// validate() messages: "must be finite (U)" for non-finite values, else "must be <rule> (U)".
inline constexpr io::fields::Style kFieldStyle = io::fields::Style::separate;

inline const io::fields::FieldList<MotorParameters>& motor_fields() {
  using namespace io::fields;
  using M = MotorParameters;
  static const FieldList<M> list = {
      number("pmsm.R_s", &M::R_s, "Ohm", "> 0", "stator resistance R_s"),
      number("pmsm.L_d", &M::L_d, "H", "> 0", "direct-axis inductance L_d"),
      number("pmsm.L_q", &M::L_q, "H", "> 0", "quadrature-axis inductance L_q"),
      number("pmsm.psi_pm", &M::psi_pm, "Vs", "> 0", "permanent-magnet flux psi_pm"),
      integer("pmsm.pole_pairs", &M::pole_pairs, "", ">= 1 and <= 1000", "number of pole pairs p")
          .with_message_unit("integer"),
      number("pmsm.J", &M::J, "kg m^2", "> 0", "total moment of inertia"),
      number("pmsm.U_N", &M::U_N, "V", "> 0", "nominal voltage, rms line-to-line; U_B = sqrt(2/3) U_N"),
      number("pmsm.I_N", &M::I_N, "A", "> 0", "nominal current, rms; I_B = sqrt(2) I_N"),
      number("pmsm.f_N", &M::f_N, "Hz", "> 0", "nominal frequency; omega_B = 2 pi f_N"),
      number("pmsm.T_N", &M::T_N, "N m", "> 0", "nominal torque"),
  };
  return list;
}

// Section V: u'_c = 40 V for U_B = sqrt(2/3) 370 V = 302.1 V, i.e. 0.1324 U_B; the same per-unit
// amplitude for the configured motor (exactly 40 V for Table I).
inline double derived_u_c(const io::Config& c) {
  return ObserverTuning{}.u_c * (c.get_double("pmsm.U_N") / MotorParameters{}.U_N);
}

inline const io::fields::FieldList<ObserverTuning>& observer_tuning_fields() {
  using namespace io::fields;
  using T = ObserverTuning;
  static const FieldList<T> list = {
      number("pmsm.observer.alpha_fo_pu", &T::alpha_fo_pu, "p.u.", "> 0",
             "speed-adaptation bandwidth alpha_fo of (9) (Section V)"),
      number("pmsm.observer.k_psi_pu", &T::k_psi_pu, "p.u.", ">= 0",
             "PM-flux adaptation gain k'_psi / (omega_B L_d) of (35) (Section V: 0.2)"),
      choice<T, PsiSchedule>(
          "pmsm.observer.psi_schedule", &T::psi_schedule, {"constant", "scheduled"},
          [](PsiSchedule p) { return to_string(p); },
          [](const std::string& s) { return parse_psi_schedule(s); },
          "k_psi constant as in Fig. 5, or scheduled by (35)"),
      number("pmsm.observer.alpha_R_pu", &T::alpha_R_pu, "p.u.", ">= 0",
             "resistance-adaptation bandwidth alpha'_R of (36) (Section V)"),
      number("pmsm.observer.alpha_i_pu", &T::alpha_i_pu, "p.u.", "> 0",
             "zero-speed bandwidth alpha'_i of the HF-injection PI (15), (17) (Section V)"),
      number("pmsm.observer.omega_delta_pu", &T::omega_delta_pu, "p.u.", "> 0",
             "transition speed omega_Delta of Fig. 3 (Section V)"),
      number("pmsm.observer.omega_psi_pu", &T::omega_psi_pu, "p.u.", "> 0",
             "speed omega_psi of Fig. 3 above which k_psi = k'_psi (Section V)"),
      number("pmsm.observer.u_c", &T::u_c, "V", "> 0", "zero-speed HF excitation amplitude u'_c of (17)")
          .derived({"paper's 40 V = 0.1324 U_B: u_c = 40 V x (U_N / 370 V)", {"pmsm.U_N"}, derived_u_c}),
      number("pmsm.observer.f_c", &T::f_c, "Hz", "> 0", "HF excitation frequency f_c of (11)"),
  };
  return list;
}

}  // namespace obstab::pmsm::detail
