#include "obstab/pmsm/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "fields.hpp"
#include "obstab/error.hpp"
#include "obstab/pmsm/plausibility.hpp"

namespace obstab::pmsm {

void register_config(io::Schema& s) {
  // The keys of the two structs, from their field lists (src/pmsm/fields.hpp).
  io::fields::add_fields(s, detail::motor_fields());
  io::fields::add_fields(s, detail::observer_tuning_fields());
  s.set_default_source("pmsm", "paper 001 Table I");
  s.set_default_source("pmsm.observer", "paper 001 Section V");
  s.add_motor_family("pmsm", "paper 001",
                     {"pmsm.R_s", "pmsm.L_d", "pmsm.L_q", "pmsm.psi_pm", "pmsm.pole_pairs", "pmsm.U_N",
                      "pmsm.I_N", "pmsm.f_N", "pmsm.T_N"});
  s.mark_paper_value("pmsm", "pmsm.J");
  s.add_check("pmsm.observer.omega_delta_pu < pmsm.observer.omega_psi_pu",
              [](const io::Config& c) -> std::string {
                const double d = c.get_double("pmsm.observer.omega_delta_pu");
                const double p = c.get_double("pmsm.observer.omega_psi_pu");
                if (d < p) return "";
                return fmt::format(
                    "pmsm.observer.omega_delta_pu = {}: must be < pmsm.observer.omega_psi_pu = {} (p.u.)", d,
                    p);
              });
  register_plausibility(s);
}

MotorParameters read_motor(const io::Config& c) {
  MotorParameters m;
  io::fields::read_fields(c, detail::motor_fields(), m);
  throw_if_invalid(m.validate());
  return m;
}

ObserverTuning read_observer_tuning(const io::Config& c) {
  ObserverTuning t;
  io::fields::read_fields(c, detail::observer_tuning_fields(), t);
  throw_if_invalid(t.validate());
  return t;
}

namespace {
bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }
}  // namespace

bool is_paper_motor(const io::Config& config) {
  const MotorParameters m = read_motor(config);
  const MotorParameters t;  // Table I
  return same(m.R_s, t.R_s) && same(m.L_d, t.L_d) && same(m.L_q, t.L_q) && same(m.psi_pm, t.psi_pm) &&
         m.pole_pairs == t.pole_pairs && same(m.J, t.J) && same(m.U_N, t.U_N) && same(m.I_N, t.I_N) &&
         same(m.f_N, t.f_N) && same(m.T_N, t.T_N);
}

std::string motor_summary(const MotorParameters& m) {
  return fmt::format(
      "R_s = {:.4g} Ohm, L_d = {:.4g} mH, L_q = {:.4g} mH, psi_pm = {:.4g} Vs, p = {}, J = {:.4g} kg m^2, "
      "U_N = {:.4g} V, I_N = {:.4g} A, f_N = {:.4g} Hz, T_N = {:.4g} N m",
      m.R_s, m.L_d * 1e3, m.L_q * 1e3, m.psi_pm, m.pole_pairs, m.J, m.U_N, m.I_N, m.f_N, m.T_N);
}

std::string motor_identity(const io::Config& config) {
  return is_paper_motor(config) ? "paper 001, Table I"
                                : "your motor (" + motor_summary(read_motor(config)) + ")";
}

}  // namespace obstab::pmsm
