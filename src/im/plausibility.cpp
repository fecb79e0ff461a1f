// Plausibility checks of induction-motor data. Ranges and their arguments:
// include/obstab/im/plausibility.hpp.
#include "obstab/im/plausibility.hpp"

#include <cmath>
#include <complex>
#include <optional>
#include <string>

#include "../plausibility_config.hpp"
#include "obstab/im/config.hpp"

namespace obstab::im {

namespace {

using Candidate = core::PlausibilityCandidate;

const char* const kUN = "U_N is the line-to-line rms voltage in V";
const char* const kIN = "I_N is the rms phase current in A";
const char* const kFN = "is it in Hz?";

struct Keys {
  Candidate R_s, R_r, L_m, L_sigma, L_s, L_r, poles, f_N, U_N, I_N, rpm, P_N;
};

Keys candidates(const MotorParameters& m) {
  Keys k;
  k.R_s = {"im.R_s", m.R_s, "is it in mOhm?", "is it in Ohm?"};
  k.R_r = {"im.R_r", m.R_r, "is it in mOhm?", "is it in Ohm?"};
  k.L_m = {"im.L_m", m.L_m, "is it in mH?", "is it in H?"};
  k.L_sigma = {"im.L_sigma", m.L_sigma(), "is it in mH?", "is it in H?"};
  k.L_s = {"im.L_s", m.L_s, "is it in mH?", "is it in H?"};
  k.L_r = {"im.L_r", m.L_r, "is it in mH?", "is it in H?"};
  k.poles = {"im.poles",
             static_cast<double>(m.poles),
             "is it the number of poles (not pole pairs)?",
             "is it the number of poles (not pole pairs)?",
             false,
             true};
  k.f_N = {"im.f_N", m.f_N, kFN, kFN, false, true};
  k.U_N = {"im.U_N", m.U_N, kUN, kUN, false, true};
  k.I_N = {"im.I_N", m.I_N, kIN, kIN, false, true};
  k.rpm = {"im.rated_rpm",
           m.rated_rpm,
           "is it in r/min (not rad/s)?",
           "is it the rated (not synchronous) speed?",
           false,
           true};
  k.P_N = {"im.P_N", m.P_N, "set im.P_N to the motor's rated power (W)", "is it in W (not kW)?", true};
  return k;
}

struct RatedPoint {
  double flux;     // |lambda_r| (Vs) that needs U_B
  double current;  // |i_s| (A, peak)
  double torque;   // air-gap torque (N m)
};

RatedPoint rated_point(const MotorParameters& m) {
  OperatingPoint op;
  op.omega_r = m.rated_omega_r();
  op.omega_slip = m.rated_slip();
  op.rotor_flux = rated_rotor_flux(m);
  return {op.rotor_flux, std::abs(steady_state(m, op).i_s), torque_at(m, op)};
}

double base_current(const MotorParameters& m) { return std::sqrt(2.0) * m.I_N; }

}  // namespace

std::vector<core::PlausibilityFinding> plausibility(const MotorParameters& m,
                                                    const core::ChangedKeys& changed,
                                                    std::optional<double> rotor_flux) {
  const double U_B = std::sqrt(2.0 / 3.0) * m.U_N, I_B = base_current(m), omega_B = m.rated_omega_e();
  const double Z_B = U_B / I_B, L_B = Z_B / omega_B;
  const Keys k = candidates(m);
  const RatedPoint r = rated_point(m);
  core::PlausibilityChecker c(changed);
  c.range("R_s / Z_B", m.R_s / Z_B, 0.002, 0.3, {k.R_s, k.U_N, k.I_N});
  c.range("R_r / Z_B", m.R_r / Z_B, 0.002, 0.3, {k.R_r, k.U_N, k.I_N});
  c.range("L_m / L_B", m.L_m / L_B, 0.5, 10.0, {k.L_m, k.L_s, k.L_r, k.U_N, k.I_N, k.f_N});
  c.range("L_sigma / L_B", m.L_sigma() / L_B, 0.02, 1.0,
          {k.L_sigma, k.L_s, k.L_r, k.L_m, k.U_N, k.I_N, k.f_N});
  c.range("sigma", m.sigma(), 0.01, 0.3, {k.L_sigma, core::flipped(k.L_m), k.L_s, k.L_r});
  c.range("omega_B tau_r", omega_B * m.tau_r(), 10.0, 3000.0,
          {core::flipped(k.R_r), k.L_r, k.L_m, k.L_sigma, k.f_N});
  c.range("omega_B sigma L_s / R_s", omega_B * m.L_sigma() / m.R_s, 0.3, 300.0,
          {core::flipped(k.R_s), k.L_sigma, k.L_s, k.L_r, k.L_m, k.f_N});
  c.range("rated slip", m.rated_slip() / m.rated_omega_e(), 0.003, 0.12, {k.rpm, k.poles, k.f_N});
  c.range("|i_s| / I_B at the rated point", r.current / I_B, 0.5, 1.6,
          {k.I_N, k.U_N, k.rpm, core::flipped(k.L_m), core::flipped(k.L_sigma), core::flipped(k.L_s),
           core::flipped(k.L_r), core::flipped(k.R_s), core::flipped(k.R_r), k.f_N, k.poles});
  c.range("P_N / (sqrt(3) U_N I_N)", m.P_N / (std::sqrt(3.0) * m.U_N * m.I_N), 0.3, 0.95,
          {k.P_N, k.U_N, k.I_N});
  c.range("T_N / T_e at the rated point", m.rated_torque() / r.torque, 0.5, 1.6,
          {k.P_N, k.rpm, k.R_r, k.U_N, k.L_m, k.L_sigma, k.L_s, k.L_r, k.R_s, k.f_N, k.poles});
  if (rotor_flux) {
    const Candidate
        flux{"im.rotor_flux", *rotor_flux, "is it in Vs (not mVs)?",
             "set im.rotor_flux to the motor's flux (its default is the paper motor's rated flux)", true};
    c.range("rotor_flux / rated flux", *rotor_flux / r.flux, 0.2, 1.3,
            {flux, k.U_N, k.f_N, k.rpm, k.L_m, k.L_sigma, k.L_s, k.L_r, k.R_s, k.R_r, k.poles});
  }
  return c.warnings();
}

core::PlausibilityFinding impossibility(const MotorParameters& m, const core::ChangedKeys& changed) {
  Keys k = candidates(m);
  k.U_N.hint_high = k.U_N.hint_low = "is it in V, the line-to-line rms voltage?";
  k.P_N.hint_high = k.P_N.hint_low = "is P_N the rated output power in W?";
  // An error only when the rated power is given (with P_N at its default the warning names it).
  if (!changed || changed(k.P_N.key)) {
    core::PlausibilityFinding f =
        core::limit_error("P_N / (sqrt(3) U_N I_N)", m.P_N / (std::sqrt(3.0) * m.U_N * m.I_N), 1.0,
                          "the rated power cannot exceed the apparent power: efficiency x power factor <= 1",
                          {k.P_N, k.U_N, k.I_N}, changed);
    if (!f.key.empty()) return f;
  }
  return core::limit_error("|i_s| / I_B at the rated point", rated_point(m).current / base_current(m), 20.0,
                           "the rated voltage at rated speed and slip would drive more than 20 I_N",
                           {k.I_N, k.U_N, core::flipped(k.L_m), core::flipped(k.L_sigma),
                            core::flipped(k.L_s), core::flipped(k.L_r), core::flipped(k.R_s),
                            core::flipped(k.R_r), k.rpm, k.f_N},
                           changed);
}

void register_plausibility(io::Schema& s) {
  // im.L_sigma is ignored (so never counts as set) when im.L_s and im.L_r are given.
  const auto changed_keys = [](const io::Config& c) -> core::ChangedKeys {
    return [&c, user_set = obstab::detail::user_set_keys(c)](const std::string& key) {
      if (key == "im.L_sigma" && c.has("im.L_s")) return false;
      return user_set(key);
    };
  };
  obstab::detail::register_plausibility(
      s, "im",
      [](const io::Config& c, const core::ChangedKeys& changed) {
        return impossibility(read_motor(c), changed);
      },
      [](const io::Config& c, const core::ChangedKeys& changed) {
        return plausibility(read_motor(c), changed, read_rotor_flux(c));
      },
      changed_keys);
}

}  // namespace obstab::im
