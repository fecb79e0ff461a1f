// Plausibility checks of PMSM motor data. Ranges and their arguments: include/obstab/pmsm/plausibility.hpp.
#include "obstab/pmsm/plausibility.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "../plausibility_config.hpp"
#include "obstab/pmsm/config.hpp"

namespace obstab::pmsm {

namespace {

using Candidate = core::PlausibilityCandidate;

// Hints per key (for a quantity above / below its range where the direction matters).
const char* const kUN = "U_N is the line-to-line rms voltage in V";
const char* const kIN = "I_N is the rms phase current in A";
const char* const kFN = "is it in Hz (not rad/s or r/min)?";

struct Keys {
  Candidate R_s, L_d, L_q, psi_pm, p, J, U_N, I_N, f_N, T_N;
};

Keys candidates(const MotorParameters& m) {
  Keys k;
  k.R_s = {"pmsm.R_s", m.R_s, "is it in mOhm?", "is it in Ohm?"};
  k.L_d = {"pmsm.L_d", m.L_d, "is it in mH?", "is it in H?"};
  k.L_q = {"pmsm.L_q", m.L_q, "is it in mH?", "is it in H?"};
  k.psi_pm = {"pmsm.psi_pm", m.psi_pm, "is it in mVs?", "is it in Vs?"};
  k.p = {"pmsm.pole_pairs",
         static_cast<double>(m.pole_pairs),
         "is it the number of pole pairs (not poles)?",
         "is it the number of pole pairs (not poles)?",
         false,
         true};
  k.J = {"pmsm.J", m.J, "is it in kg m^2 (not kg cm^2)?", "is it in kg m^2?"};
  k.U_N = {"pmsm.U_N", m.U_N, kUN, kUN, false, true};
  k.I_N = {"pmsm.I_N", m.I_N, kIN, kIN, false, true};
  k.f_N = {"pmsm.f_N", m.f_N, kFN, kFN, false, true};
  k.T_N = {"pmsm.T_N", m.T_N, "set pmsm.T_N to the motor's rated torque (N m)",
           "set pmsm.T_N to the motor's rated torque (N m)", true};
  return k;
}

// The MTPA steady state at the rated point: rated speed omega_B and rated current I_B.
//  - voltage: |u_s| with u_s = R_s i_s + omega J psi_s (rotor coordinates, d/dt = 0);
//  - torque: the MTPA torque at the rated current.
// Data so far out of range that the operating point overflows give infinite values.
struct RatedMtpaPoint {
  double voltage = std::numeric_limits<double>::infinity();
  double torque = std::numeric_limits<double>::infinity();
};

RatedMtpaPoint rated_mtpa_point(const MotorParameters& m) {
  RatedMtpaPoint out;
  try {
    const OperatingPoint op = mtpa_operating_point(m, 1.0, 1.0);
    const double u_d = m.R_s * op.i_s0(0) - op.omega_m0 * op.psi_s0(1);
    const double u_q = m.R_s * op.i_s0(1) + op.omega_m0 * op.psi_s0(0);
    const double u = std::hypot(u_d, u_q);
    if (std::isfinite(u)) out.voltage = u;
    if (std::isfinite(op.T_e0)) out.torque = op.T_e0;
  } catch (const std::exception&) {
    // no operating point: both stay infinite
  }
  return out;
}

// The rated mechanical power T_N omega_m,N = T_N omega_B / p (W).
double rated_power(const MotorParameters& m, const BaseValues& b) { return m.T_N * b.omega_B / m.pole_pairs; }

}  // namespace

std::vector<core::PlausibilityFinding> plausibility(const MotorParameters& m,
                                                    const core::ChangedKeys& changed) {
  const BaseValues b = base_values(m);
  const Keys k = candidates(m);
  core::PlausibilityChecker c(changed);
  c.range("R_s / Z_B", m.R_s / b.Z_B, 0.002, 0.3, {k.R_s, k.U_N, k.I_N});
  c.range("L_d / L_B", m.L_d / b.L_B, 0.02, 4.0, {k.L_d, k.U_N, k.I_N, k.f_N});
  c.range("L_q / L_B", m.L_q / b.L_B, 0.02, 4.0, {k.L_q, k.U_N, k.I_N, k.f_N});
  {
    Candidate d = core::flipped(k.L_d), q = k.L_q;
    d.hint_low = q.hint_low = "are L_d and L_q swapped?";
    c.range("L_q / L_d", m.L_q / m.L_d, 0.75, 8.0, {d, q});
  }
  c.range("psi_pm omega_B / U_B", m.psi_pm * b.omega_B / b.U_B, 0.3, 1.5, {k.psi_pm, k.f_N, k.U_N});
  c.range("omega_B L_d / R_s", b.omega_B * m.L_d / m.R_s, 0.3, 500.0, {core::flipped(k.R_s), k.L_d, k.f_N});
  c.range("L_d I_B / psi_pm", m.L_d * b.I_B / m.psi_pm, 0.03, 3.0, {k.L_d, core::flipped(k.psi_pm), k.I_N});
  const RatedMtpaPoint rated = rated_mtpa_point(m);
  c.range("T_N / T_MTPA(I_B)", m.T_N / rated.torque, 0.25, 1.3,
          {k.T_N, core::flipped(k.psi_pm), k.I_N, k.p, k.L_d, k.L_q});
  c.range("T_N omega_B / (p sqrt(3) U_N I_N)", rated_power(m, b) / (std::sqrt(3.0) * m.U_N * m.I_N), 0.1, 1.0,
          {k.T_N, k.f_N, k.p, k.U_N, k.I_N});
  c.range("|u_s| / U_B at rated speed and current on MTPA", rated.voltage / b.U_B, 0.4, 1.5,
          {k.U_N, k.f_N, k.psi_pm, k.L_q, k.L_d, k.R_s, k.I_N});
  c.range("J omega_B / (p T_N) (s)", m.J * b.omega_B / (m.pole_pairs * m.T_N), 5e-4, 100.0,
          {k.J, k.T_N, k.f_N, k.p});
  return c.warnings();
}

core::PlausibilityFinding impossibility(const MotorParameters& m, const core::ChangedKeys& changed) {
  const BaseValues b = base_values(m);
  Keys k = candidates(m);
  k.U_N.hint_high = k.U_N.hint_low = "is it in V, the line-to-line rms voltage?";
  k.f_N.hint_high = k.f_N.hint_low = "is it in Hz?";
  k.T_N.hint_high = k.T_N.hint_low = "is T_N in N m and f_N in Hz?";
  // An error only when the rated torque is given (with T_N at its default the warning names it).
  if (!changed || changed(k.T_N.key)) {
    core::PlausibilityFinding f =
        core::limit_error("T_N omega_B / (p sqrt(3) U_N I_N)",
                          rated_power(m, b) / (std::sqrt(3.0) * m.U_N * m.I_N), 1.0,
                          "the rated power cannot exceed the apparent power: efficiency x power factor <= 1",
                          {k.T_N, k.f_N, k.U_N, k.I_N, k.p}, changed);
    if (!f.key.empty()) return f;
  }
  return core::limit_error("|u_s| / U_B at rated speed and current on MTPA",
                           rated_mtpa_point(m).voltage / b.U_B, 1e4,
                           "no motor needs 10^4 times its rated voltage at its rated point",
                           {k.psi_pm, k.L_q, k.L_d, k.R_s, k.I_N, k.U_N, k.f_N}, changed);
}

void register_plausibility(io::Schema& s) {
  obstab::detail::register_plausibility(
      s, "pmsm",
      [](const io::Config& c, const core::ChangedKeys& changed) {
        return impossibility(read_motor(c), changed);
      },
      [](const io::Config& c, const core::ChangedKeys& changed) {
        return plausibility(read_motor(c), changed);
      });
}

}  // namespace obstab::pmsm
