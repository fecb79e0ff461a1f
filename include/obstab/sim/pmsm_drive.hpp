#pragma once
// Time-domain sensorless PMSM drive of paper 001 (Piippo, Hinkkanen, Luomi 2009), on the shared
// sampled-drive mechanism of sampled_drive.hpp:
//
//   PmsmPlant       the motor (1)-(3) in rotor coordinates with mechanics (or imposed speed),
//                   fed by an ideal inverter (stator voltage, stationary frame, held by the ZOH);
//   PmsmController  the discrete controller at f_s: combined observer (4)-(17) with parameter
//                   adaptation (18), (19), (35), (36), speed PI with active damping, MTPA current
//                   references, current PI in estimated rotor coordinates, HF injection (11),
//                   DC-link voltage limit;
//   scenarios       scenario files (obstab/sim/scenario.hpp; Section V, Figs. 7, 10, 13, are
//                   embedded) as PmsmSimulation set-ups, simulate_pmsm().
//
// The gains and schedules (7), (9), (13), (16), (17), (35), (36) and the MTPA locus come from
// obstab/pmsm/observer.hpp and obstab/pmsm/motor.hpp (written once there).
//
// Plant and controller parameters are separate objects: the controller's motor model holds the
// initial *estimates*; the adapted R_s_est, psi_pm_est are controller (observer) state and the
// plant's parameters are never written by the controller.
//
// Conventions: speeds are electrical (omega_m = p x mechanical), angles electrical; errors are
// actual - estimate (theta_m_err = theta_m - theta_m_est, wrapped to (-pi, pi]); SI units.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"
#include "obstab/sim/profile.hpp"
#include "obstab/sim/sampled_drive.hpp"
#include "obstab/sim/scenario.hpp"
#include "obstab/sim/time_series.hpp"

namespace obstab::sim {

// Wraps an angle to (-pi, pi].
double wrap_angle(double angle);

// ---- plant -------------------------------------------------------------------------------------

struct PmsmPlantParameters {
  pmsm::MotorParameters motor;     // the actual motor (Table I by default)
  StepProfile R_s_added{0.0};      // added to motor.R_s (Ohm); Fig. 10: +1 Ohm at 2 s
  StepProfile load_torque{0.0};    // T_L (N m), opposing positive speed when positive
  bool speed_imposed = false;      // true: omega_m = imposed_speed(t), the mechanics are not used
  StepProfile imposed_speed{0.0};  // electrical rad/s (used when speed_imposed)
  std::string validate() const;    // "" when valid
};

class PmsmPlant {
 public:
  // x = [psi_d, psi_q, omega_m, theta_m]: stator flux (Vs) in rotor coordinates, electrical
  // speed (rad/s), electrical angle (rad; not wrapped).
  using State = Eigen::Matrix<double, 4, 1>;
  using Input = Eigen::Vector2d;  // stator voltage u_s in stationary coordinates (V)
  struct Measurement {
    Eigen::Vector2d i_s_stator;  // stator current, stationary coordinates (A)
  };

  explicit PmsmPlant(PmsmPlantParameters parameters);  // throws InputError when invalid

  // (1), (2) in rotor coordinates: psi_s' = u_s - R_s i_s - omega_m J psi_s,
  // i_s = L^-1 (psi_s - psi_pm); mechanics omega_m' = p (T_e - T_L) / J with (3);
  // theta_m' = omega_m. u_s is rotated from stationary to rotor coordinates by e^{-J theta_m}.
  // The exogenous inputs R_s(t), T_L(t) and the imposed speed are sampled at t_k by
  // begin_interval and held over the sampling interval (steps act at sampling instants).
  State derivative(double t, const State& x, const Input& u_s_stator) const;
  Measurement measure(double t, const State& x) const;
  void begin_interval(double t_k);

  // Initial state at standstill, zero current, angle theta_m0.
  State initial_state(double theta_m0 = 0.0) const;

  // Helpers for recording (actual values).
  Eigen::Vector2d current(const State& x) const;                         // i_s in rotor coordinates (A)
  double torque(const State& x) const;                                   // T_e (3) (N m)
  double omega_m(double t, const State& x) const;                        // electrical speed (rad/s)
  double R_s(double t) const { return p_.motor.R_s + p_.R_s_added(t); }  // actual R_s (Ohm)
  double load_torque(double t) const { return p_.load_torque(t); }
  const PmsmPlantParameters& parameters() const { return p_; }

 private:
  PmsmPlantParameters p_;
  double R_s_held_ = 0, T_L_held_ = 0, omega_imposed_held_ = 0;  // over [t_k, t_k+1)
};

// ---- controller --------------------------------------------------------------------------------

namespace detail {
struct SampledStateAccess;  // the drives' full state for the sampled-data linearization
}

struct PmsmControlOptions {
  double speed_bandwidth_pu = 0.067;   // speed PI with active damping, alpha_s (p.u. of omega_B), > 0
  double current_bandwidth_pu = 5.33;  // current PI (IMC), alpha_c (p.u. of omega_B), > 0
  double torque_limit = 22.0;          // |T_ref| limit (N m), > 0; 1.57 T_N in Section V
  double U_dc = 540.0;                 // DC-link voltage (V), > 0; |u_s| <= U_dc / sqrt(3)
  bool injection = true;               // HF injection (11) with the PI (15) at |omega_est| < omega_Delta
  bool resistance_adaptation = true;   // (19) with (36)
  bool flux_adaptation = true;         // (18) with (35)
  // Above omega_Delta (f = 0 in (17)) the HF injection is "not used": omega_eps of (15) and its
  // integral state are set to 0 there (the Fig. 13 discussion speaks of the "removal of the
  // signal omega_eps as the speed increases above omega_Delta").
  int carrier_samples = 6;   // f_c = f_s / carrier_samples: the carrier is synchronized to
                             // the sampling (Section V: 833 Hz = 5 kHz / 6), >= 4
  double bpf_quality = 8.0;  // quality factor Q of the band-pass filter of i_d, i_q, > 0
  std::string validate() const;
};

struct PmsmControllerParameters {
  pmsm::MotorParameters motor;  // the controller's motor model; R_s and psi_pm are the initial
                                // estimates R_s_est(0), psi_pm_est(0)
  pmsm::ObserverTuning tuning;  // f_c is replaced by f_s / carrier_samples (synchronized carrier)
  PmsmControlOptions control;
  StepProfile speed_ref{0.0};       // omega_m_ref, electrical rad/s
  bool torque_control = false;      // true: no speed controller, T_ref = torque_ref(t) (limited);
                                    // with an imposed plant speed this holds an operating point
  StepProfile torque_ref{0.0};      // N m (used when torque_control)
  double sampling_period = 200e-6;  // must equal the drive's (s)
  bool computational_delay = true;  // must equal the drive's: the observer uses the voltage that
                                    // is actually applied and the carrier phase accounts for it
  std::string validate() const;
};

// What the controller knows at sample k (the values used in the update at t_k).
struct PmsmControllerSignals {
  double omega_m_est = 0;  // (8) (rad/s)
  double theta_m_est = 0;  // (10) (rad, not wrapped)
  double omega_m_ref = 0;  // rad/s
  double psi_pm_est = 0;   // (18) (Vs)
  double R_s_est = 0;      // (19) (Ohm)
  double eps = 0;          // (12) (A)
  double omega_eps = 0;    // (15) (rad/s)
  double T_e_est = 0;      // estimated torque from psi_pm_est and the measured current (N m)
  double T_ref = 0;        // torque reference after the limit (N m)
  Eigen::Vector2d i_s_ref = Eigen::Vector2d::Zero();  // MTPA current reference, est. frame (A)
};

class PmsmController {
 public:
  explicit PmsmController(PmsmControllerParameters parameters);  // throws InputError

  // One sampling period: measurements at t_k in, stator voltage (stationary frame) out, already
  // limited to the DC-link hexagon's inscribed circle U_dc / sqrt(3).
  Eigen::Vector2d update(double t_k, const PmsmPlant::Measurement& y);

  const PmsmControllerSignals& signals() const { return s_; }
  const PmsmControllerParameters& parameters() const { return p_; }
  // Observer state (for validation scripts): flux estimate in estimated coordinates.
  const Eigen::Vector2d& psi_s_est() const { return psi_s_est_; }
  // Overrides adapted parameters of the observer state (perturbations in validation scripts).
  void set_psi_pm_est(double psi_pm_est) { psi_pm_est_ = psi_pm_est; }
  void set_R_s_est(double R_s_est) { R_s_est_ = R_s_est; }

 private:
  struct Biquad {  // direct form II transposed
    double b0 = 0, b1 = 0, b2 = 0, a1 = 0, a2 = 0, z1 = 0, z2 = 0;
    double operator()(double x) {
      const double y = b0 * x + z1;
      z1 = b1 * x - a1 * y + z2;
      z2 = b2 * x - a2 * y;
      return y;
    }
  };
  Eigen::Vector2d mtpa_reference(double T_ref);
  friend struct detail::SampledStateAccess;  // src/sim/sampled_linear.cpp

  PmsmControllerParameters p_;
  pmsm::ObserverConstants c_;
  double T_s_ = 0, omega_c_ = 0, K_eps_prime_ = 0, gamma_p_ = 0, gamma_i_prime_ = 0;
  double demod_phase_ = 0, u_max_ = 0;
  double k_p_speed_ = 0, k_i_speed_ = 0, b_a_ = 0;
  Eigen::Vector2d k_p_current_, k_i_current_;
  std::vector<double> carrier_cos_, carrier_sin_;  // one carrier period
  std::vector<double> demod_buffer_;               // moving average over one carrier period
  double demod_sum_ = 0;
  std::vector<double> omega_buffer_;  // moving average of omega_est (control)
  double omega_sum_ = 0;
  int demod_index_ = 0;
  long k_ = 0;
  Biquad bpf_d_, bpf_q_;
  // observer state
  Eigen::Vector2d psi_s_est_ = Eigen::Vector2d::Zero();
  double theta_m_est_ = 0, x_omega_ = 0, psi_pm_est_ = 0, R_s_est_ = 0, x_eps_ = 0;
  // control state
  double x_speed_ = 0;
  Eigen::Vector2d x_current_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d u_next_ = Eigen::Vector2d::Zero();  // reference computed at k-1 (delay)
  double mtpa_current_ = 0;                           // warm start of the MTPA solver
  PmsmControllerSignals s_;
};

// ---- scenarios and simulation ------------------------------------------------------------------

enum class PmsmScenario {
  flux_adaptation,        // Fig. 7
  resistance_adaptation,  // Fig. 10
  resistance_error,       // Fig. 13
};
std::string to_string(PmsmScenario scenario);
// "flux-adaptation", "resistance-adaptation", "resistance-error"; else throws InputError.
PmsmScenario parse_pmsm_scenario(const std::string& text);

struct PmsmSimulation {
  PmsmPlantParameters plant;
  PmsmControllerParameters controller;
  SampledDriveOptions sampling;  // f_s = 5 kHz, delay on
  double t_end = 1.0;            // s
  double theta_m0 = 0;           // initial rotor angle (rad); the estimate starts at 0
  std::string validate() const;  // also checks sampling vs controller consistency
};

// The set-up of a scenario (drive = "pmsm") for a motor: speed reference speed_pu x omega_B
// (omega_B = 2 pi f_N), load load_pu x T_N, actual R_s(t) = R_s_factor(t) x R_s (as
// R_s_added = (R_s_factor - 1) x R_s), observer's initial estimates R_s_est_factor x R_s and
// psi_pm_est_factor x psi_pm, t_end; f_s = 5 kHz with the computational delay.
// adaptation = false switches off both adaptation laws (the injection stays on).
// Throws InputError when the motor is invalid or the scenario is not a PMSM one.
PmsmSimulation pmsm_simulation(const Scenario& scenario, const pmsm::MotorParameters& motor = {},
                               const pmsm::ObserverTuning& tuning = {}, bool adaptation = true);

// Section V set-ups of paper 001 for a motor, from the embedded scenario files
// (scenarios/pmsm/NAME.toml; actual = estimate except the parameter named):
//  flux-adaptation (Fig. 7): psi_pm_est(0) = 1.15 psi_pm; omega_ref 0 -> 0.5 p.u. at 0.5 s;
//    T_L = T_N at 1 s; t_end 1.5 s.
//  resistance-adaptation (Fig. 10): R_s_est(0) = 0.85 R_s; omega_ref = 0; T_L = T_N at 1 s;
//    R_s x 1.2785515320334262 at 2 s (+1 Ohm for the Table I motor); t_end 3 s.
//  resistance-error (Fig. 13): R_s_est(0) = 1.15 R_s (resistance_error_factor); omega_ref = 0;
//    T_L = T_N at 1 s; omega_ref -> 0.15 p.u. at 2 s; t_end 3 s.
// adaptation = false switches off both adaptation laws (the injection stays on).
PmsmSimulation pmsm_scenario(PmsmScenario scenario, const pmsm::MotorParameters& motor = {},
                             const pmsm::ObserverTuning& tuning = {}, bool adaptation = true,
                             double resistance_error_factor = 1.15);

// Columns of simulate_pmsm, in this order (public contract):
// t, omega_m, omega_m_est, omega_m_ref, theta_m_err, T_L, T_e, T_e_est, psi_pm, psi_pm_est,
// R_s, R_s_est, eps, omega_eps, i_d, i_q  (SI: s, rad/s electrical, rad, N m, Vs, Ohm, A, rad/s, A;
// i_d, i_q: actual current in rotor coordinates).
const std::vector<std::string>& pmsm_time_series_columns();

// Runs the simulation and records every sampling.record_every-th sample.
TimeSeries simulate_pmsm(const PmsmSimulation& simulation);

}  // namespace obstab::sim
