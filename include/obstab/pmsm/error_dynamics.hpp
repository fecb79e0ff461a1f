#pragma once
// Nonlinear estimation-error dynamics of paper 001, (20)-(21), closed by the adaptation laws
// (8), (10), (15), (18), (19) with the gains (7), (9), (13), (16), (17), (35), (36).
// Written once, templated on the scalar type T: it serves the AutoDiff linearization (the
// cross-check of the closed-form matrices of linear_models.hpp), and the time-domain validation
// of include/obstab/sim/ integrates it.
//
// Sign convention of paper 001: x_err = x - x_est (actual - estimate).
// Frame: estimated rotor coordinates for psi_s_err and i_s_err; operating-point vectors i_s0,
// psi_s0 are in (actual) rotor coordinates.
//
// Assumptions (those of the paper's small-signal analysis, Section IV-B):
//  - the actual motor is held at the steady operating point: omega_m = omega_m0 and, in rotor
//    coordinates, i_s = i_s0, psi_s = psi_s0 (so in estimated coordinates i_s' = e^{J theta_err} i_s0,
//    psi_s' = e^{J theta_err} psi_s0); R_s and psi_pm are the actual values, the observer uses the
//    exact inductances and the same stator voltage, so the voltage cancels from (20a);
//  - the HF error signal is the ideal (13): eps = K_eps sin(2 theta_err) (LPF dynamics neglected).
//
// State x (7), names in state_names():
//   0 psi_d_err, 1 psi_q_err  stator-flux estimation error (Vs), estimated rotor frame
//   2 theta_m_err             rotor-position error theta_m - theta_m_est (rad, electrical)
//   3 omega_m_err             speed error omega_m - omega_m_est (rad/s, electrical)
//   4 psi_pm_err              PM-flux error psi_pm - psi_pm_est (Vs)
//   5 omega_eps               HF-injection speed correction of (14), (15) (rad/s)
//   6 R_s_err                 stator-resistance error R_s - R_s_est (Ohm)
// Loop::flux (38): PM-flux adaptation on, injection off: omega_eps and R_s_err are frozen (zero
// derivative; they stay at their initial value, 0 in the analysis).
// Loop::resistance (39): injection and R_s adaptation on, psi_pm_err frozen.
//
// How the adaptation laws become state equations (exact, not linearized):
//  (10) theta_m_est' = omega_m_est  =>  theta_m_err' = omega_m_err.
//  (8)  omega_m_est = -k_p i_q_err - x_w, x_w' = k_i i_q_err (the integral gain k_i is applied
//       inside the integral, as a discrete implementation does; with k_i constant this is (8)).
//       With omega_m_err = omega_m0 - omega_m_est as the state:
//       omega_m_err' = k_p i_q_err' + k_i i_q_err + k_p' i_q_err, k_p' = (k_p / psi_pm_est) psi_pm_err'
//       (k_p of (9) depends on psi_pm_est), and i_q_err' by the chain rule on (20b) below.
//       Had k_i multiplied the integral instead, k_i' x_w would add a first-order term
//       -(k_psi omega_m0 / psi_pm) i_d_err that the paper's (33) does not have.
//  (18) psi_pm_est' = -k_psi i_d_err  =>  psi_pm_err' = k_psi(omega_m_est) i_d_err, k_psi by (35).
//  (15) omega_eps = gamma_p eps + x_e, x_e' = gamma_i eps, with (16): gamma_p eps = (alpha_i / 2)
//       sin(2 theta_err), gamma_i eps = (alpha_i^2 / 6) sin(2 theta_err), alpha_i = f alpha'_i (17)
//       (K_eps cancels; finite at f = 0). So
//       omega_eps' = (alpha_i' / 2) sin(2 theta_err) + alpha_i cos(2 theta_err) omega_m_err
//                    + (alpha_i^2 / 6) sin(2 theta_err),   alpha_i' = -alpha'_i f'(w_est) omega_m_err'.
//  (19) R_s_est' = -k_R omega_eps  =>  R_s_err' = k_R omega_eps, k_R by (36) with i_q the measured
//       q current in estimated coordinates.
// Speed-dependent gains (7), (17), (35), (36) and (9) are all evaluated at the *estimated* values
// (omega_m_est = omega_m0 - omega_m_err, R_s_est, psi_pm_est). At the operating point each of them
// multiplies a quantity that is zero there (lambda and k_p, k_psi: i_s_err; alpha_i: sin 2 theta_err;
// k_R: omega_eps), so their derivatives with respect to the states do not enter the Jacobian:
// the linearized matrices use the gains frozen at omega_m0, R_s, psi_pm (see linear_models.hpp).
#include <array>
#include <string>

#include <Eigen/Core>

#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm {

/// Which adaptation loop is closed.
enum class Loop {
  flux,        ///< speed + PM-flux adaptation, medium and high speeds, (38)
  resistance,  ///< speed + stator-resistance adaptation with HF injection, low speeds, (39)
};
std::string to_string(Loop loop);
/// "flux" or "resistance"; else throws InputError naming `loop`.
Loop parse_loop(const std::string& text);

/// Indices of the state of error_dynamics().
enum ErrorState : int {
  psi_d_err = 0,
  psi_q_err = 1,
  theta_m_err = 2,
  omega_m_err = 3,
  psi_pm_err = 4,
  omega_eps = 5,
  R_s_err = 6,
  error_state_count = 7,
};
/// {"psi_d_err", "psi_q_err", "theta_m_err", "omega_m_err", "psi_pm_err", "omega_eps", "R_s_err"}.
const std::array<std::string, 7>& error_state_names();

template <class T>
using Vector2T = Eigen::Matrix<T, 2, 1>;
template <class T>
using ErrorVector = Eigen::Matrix<T, 7, 1>;

/// Everything the error dynamics need (SI, double): the actual motor, the observer constants and
/// the operating point at which the motor is held.
struct ErrorDynamicsModel {
  MotorParameters motor;       ///< actual motor (observer inductances are these too)
  ObserverConstants observer;  ///< SI observer constants (observer_constants())
  OperatingPoint op;           ///< actual motor operating point (rotor frame)
  Loop loop = Loop::flux;
};

/// Builds and validates the model. Throws InputError for invalid motor or tuning, and for the
/// resistance loop with L_d = L_q (K_eps = 0 in (13): the HF injection gives no position
/// information on a non-salient motor).
ErrorDynamicsModel make_error_dynamics_model(const MotorParameters& motor, const ObserverTuning& tuning,
                                             const OperatingPoint& op, Loop loop);

/// (20b), (21): stator-current estimation error i_s_err = i_s' - i_s_est (A), estimated rotor frame,
/// for the motor held at the operating point:
///   i_s_err = e^{J th} i_s0 - L^{-1} (e^{J th} psi_s0 - psi_s_err - (psi_pm - psi_pm_err) [1 0]^T).
/// Equal to (20b) because psi_s0 = L i_s0 + psi_pm [1 0]^T.
template <class T>
Vector2T<T> current_error(const ErrorDynamicsModel& m, const Vector2T<T>& psi_s_err, const T& theta_err,
                          const T& psi_pm_err_value) {
  using std::cos;
  using std::sin;
  const T c = cos(theta_err), s = sin(theta_err);
  const double i_d0 = m.op.i_s0(0), i_q0 = m.op.i_s0(1);
  const double psi_d0 = m.op.psi_s0(0), psi_q0 = m.op.psi_s0(1);
  const T psi_pm_est = T(m.motor.psi_pm - psi_pm_err_value);
  // Actual current and flux in estimated rotor coordinates.
  const T i_d = T(c * i_d0 - s * i_q0), i_q = T(s * i_d0 + c * i_q0);
  const T psi_d_est = T(c * psi_d0 - s * psi_q0 - psi_s_err(0));
  const T psi_q_est = T(s * psi_d0 + c * psi_q0 - psi_s_err(1));
  Vector2T<T> i_err;
  i_err(0) = T(i_d - (psi_d_est - psi_pm_est) / m.motor.L_d);  // (5), (6)
  i_err(1) = T(i_q - psi_q_est / m.motor.L_q);
  return i_err;
}

/// (20a): d/dt psi_s_err = -(R_s I + lambda) i_s_err - omega_m_est J psi_s_err - R_s_err i_s_est
///                         - omega_eps J psi_s_est,
/// with lambda = lambda(omega_m_est, R_s_est) of (7), omega_m_est = omega_m0 - omega_m_err,
/// R_s_est = R_s - R_s_err. The open-loop model (22) / (37) is this with omega_m_err = 0.
template <class T>
Vector2T<T> flux_error_derivative(const ErrorDynamicsModel& m, const Vector2T<T>& psi_s_err,
                                  const T& theta_err, const T& omega_err, const T& psi_pm_err_value,
                                  const T& omega_eps_value, const T& R_s_err_value) {
  using std::cos;
  using std::sin;
  const T c = cos(theta_err), s = sin(theta_err);
  const double psi_d0 = m.op.psi_s0(0), psi_q0 = m.op.psi_s0(1);
  const T omega_est = T(m.op.omega_m0 - omega_err);
  const T R_s_est = T(m.motor.R_s - R_s_err_value);
  const T psi_pm_est = T(m.motor.psi_pm - psi_pm_err_value);
  const T psi_d_est = T(c * psi_d0 - s * psi_q0 - psi_s_err(0));
  const T psi_q_est = T(s * psi_d0 + c * psi_q0 - psi_s_err(1));
  const T i_d_est = T((psi_d_est - psi_pm_est) / m.motor.L_d);  // (5)
  const T i_q_est = T(psi_q_est / m.motor.L_q);
  const Vector2T<T> i_err = current_error<T>(m, psi_s_err, theta_err, psi_pm_err_value);
  const Eigen::Matrix<T, 2, 2> lambda = observer_gain<T>(omega_est, R_s_est, m.observer.omega_B);
  const double R_s = m.motor.R_s;
  Vector2T<T> d;
  // J v = [-v_q, v_d]
  d(0) = T(-(R_s * i_err(0) + lambda(0, 0) * i_err(0) + lambda(0, 1) * i_err(1)) + omega_est * psi_s_err(1) -
           R_s_err_value * i_d_est + omega_eps_value * psi_q_est);
  d(1) = T(-(R_s * i_err(1) + lambda(1, 0) * i_err(0) + lambda(1, 1) * i_err(1)) - omega_est * psi_s_err(0) -
           R_s_err_value * i_q_est - omega_eps_value * psi_d_est);
  return d;
}

/// The closed-loop nonlinear error dynamics x' = F(x) of the loop m.loop (see the header comment
/// for the state and the derivation). F(0) = 0: the operating point is an equilibrium.
template <class T>
ErrorVector<T> error_dynamics(const ErrorDynamicsModel& m, const ErrorVector<T>& x) {
  using std::cos;
  using std::sin;
  const ObserverConstants& oc = m.observer;
  const Vector2T<T> psi_s_err = x.template head<2>();
  const T theta_err = x(theta_m_err), omega_err = x(omega_m_err);
  const T psi_pm_err_value = x(psi_pm_err), omega_eps_value = x(omega_eps);
  const T R_s_err_value = x(R_s_err);
  const bool flux_loop = m.loop == Loop::flux;

  const T omega_est = T(m.op.omega_m0 - omega_err);
  const T psi_pm_est = T(m.motor.psi_pm - psi_pm_err_value);
  const T c = cos(theta_err), s = sin(theta_err);
  const double i_d0 = m.op.i_s0(0), i_q0 = m.op.i_s0(1);
  const double psi_d0 = m.op.psi_s0(0), psi_q0 = m.op.psi_s0(1);
  const T i_d_meas = T(c * i_d0 - s * i_q0), i_q_meas = T(s * i_d0 + c * i_q0);  // i_s'
  const T psi_d_act = T(c * psi_d0 - s * psi_q0);                                // psi_s' (d)

  // (20a)
  const Vector2T<T> dpsi = flux_error_derivative<T>(m, psi_s_err, theta_err, omega_err, psi_pm_err_value,
                                                    omega_eps_value, R_s_err_value);
  const Vector2T<T> i_err = current_error<T>(m, psi_s_err, theta_err, psi_pm_err_value);

  // (10)
  const T dtheta = omega_err;
  // (18) with (35)
  const T dpsi_pm = flux_loop ? T(psi_adaptation_gain<T>(oc, omega_est) * i_err(0)) : T(0.0);
  // Chain rule on (20b): i_err' = theta_err' J i_s' - L^{-1}(theta_err' J psi_s' - psi_s_err'
  //                               + psi_pm_err' [1 0]^T); only the q component is needed.
  const T di_q = T(dtheta * i_d_meas - (dtheta * psi_d_act - dpsi(1)) / m.motor.L_q);
  // (8), (9)
  const T k_p = speed_gain_kp<T>(oc.alpha_fo, psi_pm_est, m.motor.L_q);
  const T k_i = speed_gain_ki<T>(oc.alpha_fo, psi_pm_est, m.motor.L_q);
  const T domega = T(k_p * di_q + k_i * i_err(1) + k_p / psi_pm_est * dpsi_pm * i_err(1));

  ErrorVector<T> dx;
  dx(psi_d_err) = dpsi(0);
  dx(psi_q_err) = dpsi(1);
  dx(theta_m_err) = dtheta;
  dx(omega_m_err) = domega;
  dx(psi_pm_err) = dpsi_pm;
  if (flux_loop) {
    dx(omega_eps) = T(0.0);
    dx(R_s_err) = T(0.0);
  } else {
    // (15)-(17)
    const T alpha_i = injection_bandwidth<T>(oc, omega_est);
    const T dalpha_i = T(-oc.alpha_i_prime * schedule_f_slope<T>(omega_est, oc.omega_delta) * domega);
    const T s2 = sin(T(2.0 * theta_err)), c2 = cos(T(2.0 * theta_err));
    dx(omega_eps) = T(0.5 * dalpha_i * s2 + alpha_i * c2 * omega_err + alpha_i * alpha_i / 6.0 * s2);
    // (19) with (36)
    dx(R_s_err) = T(resistance_adaptation_gain<T>(oc, omega_est, psi_pm_est, i_q_meas) * omega_eps_value);
  }
  return dx;
}

/// The state x (7) as a 7-vector of double with the operating-point values (all zero).
inline ErrorVector<double> error_equilibrium() { return ErrorVector<double>::Zero(); }

}  // namespace obstab::pmsm
