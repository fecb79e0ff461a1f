#pragma once
// Combined observer of paper 001: adaptive observer (4)-(10) with HF signal injection (11)-(17)
// and parameter adaptation (18), (19), gain schedules (35), (36). Tuning of Section V.
//
// Frames: the observer runs in the estimated rotor frame. Units SI unless the name says _pu
// (per unit of the base values of motor.hpp). Sign convention of paper 001:
// x_err = x - x_est (actual - estimate), e.g. theta_m_err = theta_m - theta_m_est.
//
// Every gain below is a template on the scalar type T (double, Eigen::AutoDiffScalar, ...) so that
// error_dynamics.hpp can evaluate the speed-dependent gains at the *estimated* speed and the
// AutoDiff Jacobian sees every dependence. The schedules are piecewise linear in |omega_m_est|
// (Fig. 3); comparisons are made on the value only, which AutoDiffScalar supports.
#include <string>

#include <Eigen/Core>

#include "obstab/pmsm/motor.hpp"

namespace obstab::pmsm {

/// How the PM-flux adaptation gain k_psi depends on the estimated speed.
enum class PsiSchedule {
  constant,   ///< k_psi = k'_psi at every speed (as in Fig. 5(a), (b))
  scheduled,  ///< k_psi = k'_psi g(omega_m_est), (35)
};
std::string to_string(PsiSchedule schedule);
/// "constant" or "scheduled"; else throws InputError naming pmsm.observer.psi_schedule.
PsiSchedule parse_psi_schedule(const std::string& text);

/// Observer tuning in per unit, defaults = Section V of paper 001. Config keys pmsm.observer.<field>.
struct ObserverTuning {
  double alpha_fo_pu = 0.667;  ///< speed-adaptation bandwidth alpha_fo (9) (p.u. of omega_B), > 0
  double k_psi_pu = 0.2;       ///< k'_psi / (omega_B L_d) of (35) (p.u.), >= 0
  PsiSchedule psi_schedule = PsiSchedule::constant;  ///< constant (Fig. 5) or scheduled by (35)
  double alpha_R_pu = 0.01;                          ///< alpha'_R of (36) (p.u. of omega_B), >= 0
  double alpha_i_pu = 0.067;     ///< alpha'_i of (17), zero-speed PI bandwidth of (15) (p.u.), > 0
  double omega_delta_pu = 0.13;  ///< transition speed omega_Delta of Fig. 3 (p.u.), > 0
  double omega_psi_pu = 0.2;     ///< speed omega_psi of Fig. 3 (p.u.), > omega_delta_pu
  double u_c = 40.0;             ///< zero-speed HF excitation amplitude u'_c of (17) (V), > 0
  double f_c = 833.0;            ///< HF excitation frequency f_c = omega_c / (2 pi) of (11) (Hz), > 0

  /// "" when valid, else "pmsm.observer.<field> = <value>: <rule> (<unit>)".
  std::string validate() const;
};

/// The tuning in SI units for a given motor (what the observer equations use).
struct ObserverConstants {
  double alpha_fo = 0;     ///< rad/s
  double k_psi_prime = 0;  ///< k'_psi (Ohm = Vs/(A s))
  PsiSchedule psi_schedule = PsiSchedule::constant;
  double alpha_R_prime = 0;  ///< rad/s
  double alpha_i_prime = 0;  ///< rad/s
  double omega_delta = 0;    ///< rad/s
  double omega_psi = 0;      ///< rad/s
  double u_c_prime = 0;      ///< V
  double omega_c = 0;        ///< rad/s
  double omega_B = 0;        ///< rad/s, base speed of (7)
  double I_B = 0;            ///< A, base current of (36)
  double L_d = 0, L_q = 0;   ///< H, inductances of the observer model (assumed exact)
};
/// Validates both (throws InputError) and converts: alpha = alpha_pu omega_B,
/// k'_psi = k_psi_pu omega_B L_d, omega_c = 2 pi f_c.
ObserverConstants observer_constants(const MotorParameters& motor, const ObserverTuning& tuning);

// ---- schedules of Fig. 3 (even in the speed) -------------------------------------------------

template <class T>
T abs_value(const T& x) {
  return x < 0.0 ? T(-x) : T(x);
}
template <class T>
T sign_value(const T& x) {  // -1, 0, +1 (as constants: zero derivative)
  return x > 0.0 ? T(1.0) : (x < 0.0 ? T(-1.0) : T(0.0));
}

/// f of Fig. 3: 1 at zero speed, falling linearly to 0 at |omega| = omega_delta, 0 above.
template <class T>
T schedule_f(const T& omega_est, double omega_delta) {
  const T w = abs_value(omega_est);
  if (w >= omega_delta) return T(0.0);
  return T(1.0 - w / omega_delta);
}
/// df/domega: -sign(omega)/omega_delta inside (-omega_delta, omega_delta), 0 outside; at the kinks
/// (0 and +-omega_delta) the one-sided values are undefined and 0 is returned (the slope only
/// multiplies terms that vanish at the operating point, see error_dynamics.hpp).
template <class T>
T schedule_f_slope(const T& omega_est, double omega_delta) {
  if (abs_value(omega_est) >= omega_delta) return T(0.0);
  return T(-sign_value(omega_est) / omega_delta);
}
/// g of Fig. 3: 0 up to |omega| = omega_delta, rising linearly to 1 at omega_psi, 1 above.
template <class T>
T schedule_g(const T& omega_est, double omega_delta, double omega_psi) {
  const T w = abs_value(omega_est);
  if (w <= omega_delta) return T(0.0);
  if (w >= omega_psi) return T(1.0);
  return T((w - omega_delta) / (omega_psi - omega_delta));
}

// ---- adaptive observer ------------------------------------------------------------------------

/// (7): observer gain lambda(omega_m_est, R_s_est), both branches:
///   |w| <= omega_B: 2 R_s_est (|w|/omega_B I + w/omega_B J);  |w| > omega_B: 2 R_s_est (I + sign(w) J).
template <class T>
Eigen::Matrix<T, 2, 2> observer_gain(const T& omega_est, const T& R_s_est, double omega_B) {
  T diag, off;
  if (abs_value(omega_est) <= omega_B) {
    diag = T(abs_value(omega_est) / omega_B);
    off = T(omega_est / omega_B);
  } else {
    diag = T(1.0);
    off = sign_value(omega_est);
  }
  Eigen::Matrix<T, 2, 2> lambda;
  lambda(0, 0) = T(2.0 * R_s_est * diag);
  lambda(0, 1) = T(-2.0 * R_s_est * off);  // J = [0 -1; 1 0]
  lambda(1, 0) = T(2.0 * R_s_est * off);
  lambda(1, 1) = T(2.0 * R_s_est * diag);
  return lambda;
}

/// (9): k_p = 2 alpha_fo / (psi_pm_est / L_q) (rad/(A s)).
template <class T>
T speed_gain_kp(double alpha_fo, const T& psi_pm_est, double L_q) {
  return T(2.0 * alpha_fo * L_q / psi_pm_est);
}
/// (9): k_i = alpha_fo^2 / (psi_pm_est / L_q) (rad/(A s^2)).
template <class T>
T speed_gain_ki(double alpha_fo, const T& psi_pm_est, double L_q) {
  return T(alpha_fo * alpha_fo * L_q / psi_pm_est);
}

// ---- HF signal injection ----------------------------------------------------------------------

/// (13): K_eps = (u_c / omega_c) (L_q - L_d) / (4 L_q L_d) (A); zero for a non-salient motor.
template <class T>
T injection_gain(const T& u_c, double omega_c, double L_d, double L_q) {
  return T(u_c / omega_c * (L_q - L_d) / (4.0 * L_q * L_d));
}
/// (16): gamma_p = alpha_i / (2 K_eps) (1/(A s)). Undefined for K_eps = 0 (L_d = L_q, or u_c = 0
/// at |omega| >= omega_Delta): use the product 2 K_eps gamma_p = alpha_i there.
template <class T>
T injection_gamma_p(const T& alpha_i, const T& K_eps) {
  return T(alpha_i / (2.0 * K_eps));
}
/// (16): gamma_i = alpha_i^2 / (6 K_eps) (1/(A s^2)); 2 K_eps gamma_i = alpha_i^2 / 3.
template <class T>
T injection_gamma_i(const T& alpha_i, const T& K_eps) {
  return T(alpha_i * alpha_i / (6.0 * K_eps));
}
/// (17): u_c = f(omega_m_est) u'_c (V).
template <class T>
T injection_amplitude(const ObserverConstants& c, const T& omega_est) {
  return T(schedule_f(omega_est, c.omega_delta) * c.u_c_prime);
}
/// (17): alpha_i = f(omega_m_est) alpha'_i (rad/s).
template <class T>
T injection_bandwidth(const ObserverConstants& c, const T& omega_est) {
  return T(schedule_f(omega_est, c.omega_delta) * c.alpha_i_prime);
}

// ---- parameter adaptation ---------------------------------------------------------------------

/// (35) when scheduled: k_psi = k'_psi g(omega_m_est); constant: k_psi = k'_psi (Ohm).
template <class T>
T psi_adaptation_gain(const ObserverConstants& c, const T& omega_est) {
  if (c.psi_schedule == PsiSchedule::constant) return T(c.k_psi_prime);
  return T(c.k_psi_prime * schedule_g(omega_est, c.omega_delta, c.omega_psi));
}
/// (36): k_R = alpha'_R f(omega_m_est) psi_pm_est i_q / I_B^2 (Ohm), i_q the q current (A).
template <class T>
T resistance_adaptation_gain(const ObserverConstants& c, const T& omega_est, const T& psi_pm_est,
                             const T& i_q) {
  return T(c.alpha_R_prime * schedule_f(omega_est, c.omega_delta) * psi_pm_est * i_q / (c.I_B * c.I_B));
}

}  // namespace obstab::pmsm
