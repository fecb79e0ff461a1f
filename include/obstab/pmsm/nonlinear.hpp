#pragma once
// Nonlinear models of paper 001 as code: the PMSM (1), (2) in rotor coordinates, the averaged
// HF-injection error signal (13), and the combined adaptive observer (5)-(10), (14)-(19) in
// estimated rotor coordinates, each with its own copy of the motor parameters; and a builder that
// composes them at an operating point, finds the equilibrium by Newton's method and linearizes the
// composition with Eigen::AutoDiffScalar.
//
// Sign convention of paper 001: x_err = x - x_est (actual - estimate).
//
// Frames. The motor is written in its rotor frame (d axis along the PM flux, angle theta_m); the
// observer in its estimated rotor frame (angle theta_m_est). A vector v of the rotor frame is
// e^{J theta_m_err} v in the estimated frame, theta_m_err = theta_m - theta_m_est, so the composition
// carries theta_m_err as a state (theta_m_err' = omega_m - omega_m_est) and rotates the stator
// voltage and the measured current into the observer's frame.
//
// Motor (1), (2), state psi_s = [psi_d psi_q], inputs u_s = [u_d u_q] (rotor frame) and the
// electrical speed omega_m (an input: the constant-speed small-signal analysis of the paper):
//   psi_s' = u_s - R_s i_s - omega_m J psi_s,   i_s = L^{-1} (psi_s - [psi_pm 0]^T).
// HF injection, the averaged model (13): the observer commands the carrier amplitude
// u_c = f(omega_m_est) u'_c (17) on its d axis; the demodulated q current of the motor gives
//   eps = K_eps sin(2 theta_m_err),  K_eps = (u_c / omega_c) (L_q - L_d) / (4 L_q L_d)
// with the motor's inductances (the carrier current flows in the motor). The carrier dynamics, the
// band-pass and low-pass filters and the resistive part of the HF impedance are neglected, as in
// (13); the carrier has zero mean and does not enter the fundamental-frequency equations.
// Observer, state z = [psi_d_est psi_q_est x_w psi_pm_est x_e R_s_est] (its own R_s, L_d, L_q,
// psi_pm; the estimates psi_pm_est, R_s_est are states), inputs the stator voltage u_s' and the
// measured current i_s' in its frame and the error signal eps:
//   (5), (6)  i_s_est = L_est^{-1} (psi_s_est - [psi_pm_est 0]^T),  i_s_err = i_s' - i_s_est
//   (8), (9)  omega_m_est = -k_p i_q_err - x_w,  x_w' = k_i i_q_err,  k_p, k_i at psi_pm_est, L_q_est
//   (15),(16) omega_eps = gamma_p eps + x_e,  x_e' = gamma_i eps
//   (14)      psi_s_est' = u_s' - R_s_est i_s_est - (omega_m_est - omega_eps) J psi_s_est
//                          + lambda(omega_m_est, R_s_est) i_s_err                          (7)
//   (18)      psi_pm_est' = -k_psi(omega_m_est) i_d_err                                    (35)
//   (19)      R_s_est' = -k_R(omega_m_est, psi_pm_est, i_q') omega_eps                      (36)
// The integral gains k_i, gamma_i act inside their integrals (as error_dynamics.hpp). The gains of
// (16) are gamma_p = alpha_i / (2 K_eps), gamma_i = alpha_i^2 / (6 K_eps) with the observer's
// K_eps (its inductances, its amplitude u_c); alpha_i = f alpha'_i and K_eps = f K'_eps (K'_eps at
// u'_c) carry the same factor f(omega_m_est) of (17), so gamma_p = alpha'_i / (2 K'_eps) and
// gamma_i = f alpha'_i^2 / (6 K'_eps): finite where the injection is off (f = 0). With the motor's
// inductances in eps, gamma_p eps = (alpha_i / 2) rho sin(2 theta_m_err) with
// rho = K_eps(motor) / K_eps(observer), 1 for exact inductances.
// Loop::flux (38): PM-flux adaptation on, no injection (u_c = 0, omega_eps = x_e, x_e and R_s_est
// frozen). Loop::resistance (39): injection and R_s adaptation on, psi_pm_est frozen.
//
// The builder holds the motor at the operating point of the model (rotor-frame current i_s0 at
// omega_m0, the stator voltage u_s0 = R_s i_s0 + omega_m0 J psi_s0 that keeps it there), the
// assumption of the paper's small-signal analysis, and linearizes the observer around it. In the
// error coordinates of (37)-(39)
//   psi_s_err = e^{J theta_m_err} psi_s - psi_s_est,  omega_m_err = omega_m - omega_m_est,
//   psi_pm_err = psi_pm - psi_pm_est,  R_s_err = R_s - R_s_est,  omega_eps of (15),
// the voltage cancels from psi_s_err' exactly (both models see the same u_s), and with the
// observer's parameters equal to the motor's the rows of these errors do not depend on the motor's
// flux deviation, so their Jacobian is (38) or (39) of linear_models.hpp; the psi_s_err rows are
// the open-loop model (37). At every equilibrium omega_m_est = omega_m (theta_m_err is constant),
// so the speed-scheduled gains are those at omega_m0.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/linearize.hpp"
#include "obstab/pmsm/error_dynamics.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm {

/// e^{J angle} v = [cos(a) v_d - sin(a) v_q, sin(a) v_d + cos(a) v_q].
template <class T>
Vector2T<T> rotate_by(const Vector2T<T>& v, const T& angle) {
  using std::cos;
  using std::sin;
  const T c = cos(angle), s = sin(angle);
  Vector2T<T> r;
  r(0) = T(c * v(0) - s * v(1));
  r(1) = T(s * v(0) + c * v(1));
  return r;
}

/// The PMSM (1), (2) in rotor coordinates and its averaged HF response (13).
struct MotorModel {
  MotorParameters parameters;

  /// (2) solved for the current: i_s = L^{-1} (psi_s - [psi_pm 0]^T) (A).
  template <class T>
  Vector2T<T> current(const Vector2T<T>& psi_s) const;
  /// (1): psi_s' = u_s - R_s i_s - omega_m J psi_s (V).
  template <class T>
  Vector2T<T> derivative(const Vector2T<T>& psi_s, const Vector2T<T>& u_s, const T& omega_m) const;
  /// (13): eps = K_eps(u_c, motor L_d, L_q) sin(2 theta_m_err) (A) for the carrier amplitude u_c (V)
  /// at omega_c (rad/s) on the estimated d axis.
  template <class T>
  T injection_error_signal(const T& u_c, double omega_c, const T& theta_m_err) const {
    using std::sin;
    return T(injection_gain(u_c, omega_c, parameters.L_d, parameters.L_q) * sin(T(2.0 * theta_m_err)));
  }
};

/// The combined adaptive observer of paper 001 with its own motor parameters.
struct ObserverModel {
  MotorParameters parameters;   ///< the observer's copy: R_s, L_d, L_q, psi_pm (the others unused)
  ObserverConstants constants;  ///< SI tuning; its L_d, L_q are those of `parameters`
  Loop loop = Loop::flux;

  /// Indices of the observer state z (6).
  static constexpr int psi_d_est = 0, psi_q_est = 1, x_w = 2, psi_pm_est = 3, x_e = 4, R_s_est = 5;
  template <class T>
  using State = Eigen::Matrix<T, 6, 1>;

  /// (5): i_s_est = L_est^{-1} (psi_s_est - [psi_pm_est 0]^T).
  template <class T>
  Vector2T<T> current_estimate(const State<T>& z) const {
    Vector2T<T> i;
    i(0) = T((z(psi_d_est) - z(psi_pm_est)) / parameters.L_d);
    i(1) = T(z(psi_q_est) / parameters.L_q);
    return i;
  }
  /// (6): i_s_err = i_s' - i_s_est, i_meas = i_s' the measured current in the estimated frame.
  template <class T>
  Vector2T<T> current_error(const State<T>& z, const Vector2T<T>& i_meas) const {
    return Vector2T<T>(i_meas - current_estimate(z));
  }
  /// (8), (9): omega_m_est = -k_p i_q_err - x_w (rad/s).
  template <class T>
  T speed_estimate(const State<T>& z, const Vector2T<T>& i_meas) const {
    const T k_p = speed_gain_kp<T>(constants.alpha_fo, z(psi_pm_est), parameters.L_q);
    return T(-k_p * current_error(z, i_meas)(1) - z(x_w));
  }
  /// (17): the carrier amplitude u_c = f(omega_m_est) u'_c (V); 0 in Loop::flux (no injection).
  template <class T>
  T carrier_amplitude(const T& omega_m_est) const {
    if (loop == Loop::flux) return T(0.0);
    return injection_amplitude<T>(constants, omega_m_est);
  }
  /// (15), (16): omega_eps = gamma_p eps + x_e (rad/s); x_e in Loop::flux.
  template <class T>
  T speed_correction(const State<T>& z, const T& eps) const {
    if (loop == Loop::flux) return z(x_e);
    return T(injection_gamma_p<T>(T(constants.alpha_i_prime), T(zero_speed_injection_gain())) * eps + z(x_e));
  }
  /// K'_eps: (13) with the observer's inductances at the zero-speed amplitude u'_c (A).
  double zero_speed_injection_gain() const {
    return injection_gain(constants.u_c_prime, constants.omega_c, parameters.L_d, parameters.L_q);
  }
  /// z' of (8), (14), (15), (18), (19) (see the file comment), u_meas = u_s' and i_meas = i_s' in the
  /// estimated frame, eps the demodulated error signal (13).
  template <class T>
  State<T> derivative(const State<T>& z, const Vector2T<T>& u_meas, const Vector2T<T>& i_meas,
                      const T& eps) const;
};

/// Motor + observer with every adaptation of `observer.loop` closed; follows the core::linearize
/// callable convention. States x (9) = [psi_d psi_q | psi_d_est psi_q_est theta_m_err x_w psi_pm_est
/// x_e R_s_est], inputs u (3) = [u_d u_q omega_m] (rotor-frame voltage, electrical speed).
struct LoopModel {
  MotorModel motor;
  ObserverModel observer;

  static constexpr int n_states = 9, n_inputs = 3;
  /// Index of theta_m_err in x; x(2 + i) and the error coordinate 2 + i of error_coordinates()
  /// belong to the same error state i of error_dynamics.hpp (ErrorState).
  static constexpr int theta_index = 4;

  template <class T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
                                                 const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const;
  /// The observer state z (6) of x.
  template <class T>
  typename ObserverModel::State<T> observer_state(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const;
  /// The measured current i_s' = e^{J theta_m_err} i_s in the estimated frame.
  template <class T>
  Vector2T<T> measured_current(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const;
  /// The error signal (13) the observer receives at x.
  template <class T>
  T error_signal(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const;
  /// w = [psi_d psi_q | psi_d_err psi_q_err theta_m_err omega_m_err psi_pm_err omega_eps R_s_err]:
  /// the motor flux and the 7 error states of error_dynamics.hpp (in its order) as functions of x, u.
  template <class T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> error_coordinates(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
                                                        const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const;
};

/// Newton's method for the equilibrium: the unknowns are the 7 observer-side states of x (the
/// motor is held at the operating point); a state whose equation is identically zero at omega_m0
/// (a frozen adaptation, or a gain that is zero there: k_psi(omega_m0) = 0 of (35), alpha_i = 0 of
/// (17) above omega_Delta, which also makes k_R = 0, or alpha'_R = 0) is pinned at its initial
/// value (x_e = 0, psi_pm_est and R_s_est at the observer's parameters).
struct NewtonOptions {
  int max_iterations = 50;  // >= 1
  // Converged when the step |dz|_inf <= step_tolerance max(1, |z|_inf) (the step is applied), > 0.
  double step_tolerance = 1e-10;
  std::string validate() const;  // "pmsm::NewtonOptions::max_iterations = ...: ..."
};

/// The steady-state estimation errors at the equilibrium (x_err = actual - estimate).
struct LoopEquilibrium {
  double theta_m_err = 0;  ///< rotor-position error (rad, electrical)
  /// Speed error omega_m - omega_m_est (rad/s, electrical): zero at every equilibrium (the
  /// position error is constant), reported as computed.
  double omega_m_err = 0;
  double psi_pm_err = 0;  ///< PM-flux error (Vs); in Loop::resistance the observer's fixed error
  double R_s_err = 0;     ///< stator-resistance error (Ohm); in Loop::flux the observer's fixed error
  double omega_eps = 0;   ///< HF-injection speed correction (15) (rad/s)
  Eigen::Vector2d psi_s_err = Eigen::Vector2d::Zero();  ///< stator-flux error, estimated frame (Vs)
  Eigen::Vector2d i_s_err = Eigen::Vector2d::Zero();    ///< current error (6) (A)
};

/// The linearization of motor + observer at an operating point.
struct LoopLinearization {
  LoopModel model;     ///< the composed model
  Eigen::VectorXd x0;  ///< equilibrium state (9)
  Eigen::VectorXd u0;  ///< input [u_d u_q omega_m] (V, V, rad/s)
  int newton_iterations = 0;
  core::Linearization full;  ///< A (9x9), B (9x3) of model at (x0, u0), f0 ~ 0
  LoopEquilibrium equilibrium;
  /// In the error coordinates w of LoopModel::error_coordinates(), the rows of the 7 error states:
  /// `error` their dependence on the error states (ErrorState order; the motor held at the point),
  /// `motor_coupling` on the motor flux (zero with equal parameters).
  Eigen::Matrix<double, 7, 7> error = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 2> motor_coupling = Eigen::Matrix<double, 7, 2>::Zero();
  /// (38) (5x5) for Loop::flux or (39) (6x6) for Loop::resistance: `error` restricted to
  /// closed_loop_state_indices(loop); names closed_loop_state_names(loop). From
  /// linearize_speed_loop(): the 4x4 matrix of the first four of those states.
  Eigen::MatrixXd A;
  std::vector<std::string> state_names;
  /// (37): the psi_s_err rows with theta_m_err, psi_pm_err, R_s_err, omega_eps as inputs and the
  /// current error (6) as output (OpenLoopModel layout).
  OpenLoopModel open_loop;
};

/// No equilibrium found for a parameter error: the continuation of linearize_loop() followed the
/// equilibrium from the exact observer parameters to `fraction` (0 ... 1) of the error, where the
/// position error was `theta_m_err` (rad), and Newton's method did not converge beyond (typically a
/// fold of the equilibrium, where a real eigenvalue of the loop reaches zero).
class NoEquilibriumError : public std::runtime_error {
 public:
  NoEquilibriumError(const std::string& message, double fraction, double theta_m_err)
      : std::runtime_error(message), fraction_(fraction), theta_m_err_(theta_m_err) {}
  double fraction() const { return fraction_; }
  double theta_m_err() const { return theta_m_err_; }

 private:
  double fraction_ = 0.0, theta_m_err_ = 0.0;
};

/// Composes MotorModel{model.motor} and ObserverModel{observer_parameters, constants, model.loop}
/// at the operating point model.op (omega_m0, i_s0), finds the equilibrium by Newton's method
/// (Jacobians by AutoDiff) and linearizes with Eigen::AutoDiffScalar. Newton's method starts from
/// the observer at the motor's state (theta_m_err = 0, i_s_est = i_s0, omega_m_est = omega_m0,
/// estimates at the observer's parameters). With a parameter error the equilibrium is followed by
/// continuation from the exact parameters (the motor's state) along the straight line to the
/// observer's, in steps that move theta_m_err by at most 0.1 rad (halved on failure, down to 1/1024
/// of the error), so that the equilibrium is the one connected to the exact one; newton_iterations
/// counts every iteration. The observer's constants are model.observer with its inductances L_d,
/// L_q and k'_psi = k_psi_pu omega_B L_d (observer_constants()) taken from observer_parameters.
/// Throws InputError for invalid parameters or options, for Loop::resistance
/// with a non-salient motor or observer, and when the operating point has no isolated equilibrium
/// (the row- and column-equilibrated Newton Jacobian has smallest / largest singular value <=
/// 1e-12: e.g. omega_m0 = 0 in Loop::flux, where the position is not observable, or no load in
/// Loop::resistance, where R_s is not), also for a resistance loop whose observer has the
/// saliency of the other sign (L_q - L_d); NoEquilibriumError when the continuation stops, and
/// std::runtime_error when Newton's method does not converge with exact parameters. The messages
/// name the operating point.
LoopLinearization linearize_loop(const ErrorDynamicsModel& model, const MotorParameters& observer_parameters,
                                 const NewtonOptions& newton = {});
/// The same with the observer's parameters equal to the motor's.
LoopLinearization linearize_loop(const ErrorDynamicsModel& model, const NewtonOptions& newton = {});
/// The speed-adaptive observer of [18] without parameter adaptation (model.loop must be
/// Loop::flux; psi_pm_est stays at the observer's psi_pm): linearize_loop() with k'_psi = 0, and A
/// the 4x4 matrix of [psi_d_err, psi_q_err, theta_m_err, omega_m_err] (speed_loop_matrix() of
/// linear_models.hpp for equal parameters). Throws as linearize_loop(), and InputError for
/// Loop::resistance.
LoopLinearization linearize_speed_loop(const ErrorDynamicsModel& model,
                                       const MotorParameters& observer_parameters,
                                       const NewtonOptions& newton = {});

/// A relative error of one observer parameter: the observer's value is (1 + relative) times the
/// motor's. Keys (those of the motor configuration): "pmsm.R_s", "pmsm.L_d", "pmsm.L_q",
/// "pmsm.psi_pm".
struct ParameterMismatch {
  std::string key;
  double relative = 0.0;  ///< finite, > -1
};
/// {"pmsm.R_s", "pmsm.L_d", "pmsm.L_q", "pmsm.psi_pm"}.
const std::vector<std::string>& mismatch_keys();
/// The observer's parameters: `motor` with each listed parameter scaled by (1 + relative). Throws
/// InputError "<key> = <relative>: <rule>" for an unknown key, a key given twice, or a relative
/// error that is not finite and > -1.
MotorParameters mismatched_parameters(const MotorParameters& motor,
                                      const std::vector<ParameterMismatch>& mismatches);

}  // namespace obstab::pmsm

// ---------------------------------------------------------------------------------------------
namespace obstab::pmsm {

template <class T>
Vector2T<T> MotorModel::current(const Vector2T<T>& psi_s) const {
  Vector2T<T> i;
  i(0) = T((psi_s(0) - parameters.psi_pm) / parameters.L_d);
  i(1) = T(psi_s(1) / parameters.L_q);
  return i;
}

template <class T>
Vector2T<T> MotorModel::derivative(const Vector2T<T>& psi_s, const Vector2T<T>& u_s, const T& omega_m) const {
  const Vector2T<T> i = current(psi_s);
  Vector2T<T> d;
  // J v = [-v_q, v_d]
  d(0) = T(u_s(0) - parameters.R_s * i(0) + omega_m * psi_s(1));
  d(1) = T(u_s(1) - parameters.R_s * i(1) - omega_m * psi_s(0));
  return d;
}

template <class T>
typename ObserverModel::State<T> ObserverModel::derivative(const State<T>& z, const Vector2T<T>& u_meas,
                                                           const Vector2T<T>& i_meas, const T& eps) const {
  const ObserverConstants& oc = constants;
  const Vector2T<T> i_est = current_estimate(z);
  const Vector2T<T> i_err = Vector2T<T>(i_meas - i_est);
  const T psi_pm = z(psi_pm_est), R_s = z(R_s_est);
  const T w_est = speed_estimate(z, i_meas);
  const T w_eps = speed_correction(z, eps);
  const Eigen::Matrix<T, 2, 2> lambda = observer_gain<T>(w_est, R_s, oc.omega_B);  // (7)
  const T w_flux = T(w_est - w_eps);
  State<T> d;
  // (14); J v = [-v_q, v_d]
  d(psi_d_est) = T(u_meas(0) - R_s * i_est(0) + w_flux * z(psi_q_est) + lambda(0, 0) * i_err(0) +
                   lambda(0, 1) * i_err(1));
  d(psi_q_est) = T(u_meas(1) - R_s * i_est(1) - w_flux * z(psi_d_est) + lambda(1, 0) * i_err(0) +
                   lambda(1, 1) * i_err(1));
  d(x_w) = T(speed_gain_ki<T>(oc.alpha_fo, psi_pm, parameters.L_q) * i_err(1));  // (8), (9)
  if (loop == Loop::flux) {
    d(psi_pm_est) = T(-psi_adaptation_gain<T>(oc, w_est) * i_err(0));  // (18), (35)
    d(x_e) = T(0.0);
    d(R_s_est) = T(0.0);
  } else {
    d(psi_pm_est) = T(0.0);
    // (15), (16): gamma_i = alpha_i^2 / (6 K_eps) = f alpha'_i^2 / (6 K'_eps), see the file comment
    const T f = schedule_f<T>(w_est, oc.omega_delta);
    d(x_e) = T(f * injection_gamma_i<T>(T(oc.alpha_i_prime), T(zero_speed_injection_gain())) * eps);
    d(R_s_est) = T(-resistance_adaptation_gain<T>(oc, w_est, psi_pm, i_meas(1)) * w_eps);  // (19), (36)
  }
  return d;
}

template <class T>
typename ObserverModel::State<T> LoopModel::observer_state(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const {
  typename ObserverModel::State<T> z;
  z << x(2), x(3), x(5), x(6), x(7), x(8);
  return z;
}

template <class T>
Vector2T<T> LoopModel::measured_current(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const {
  const Vector2T<T> psi_s = x.template head<2>();
  return rotate_by<T>(motor.current(psi_s), x(theta_index));
}

template <class T>
T LoopModel::error_signal(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) const {
  const typename ObserverModel::State<T> z = observer_state(x);
  const T w_est = observer.speed_estimate(z, measured_current(x));
  return motor.injection_error_signal(observer.carrier_amplitude(w_est), observer.constants.omega_c,
                                      x(theta_index));
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> LoopModel::operator()(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x, const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
  const Vector2T<T> psi_s = x.template head<2>();
  const Vector2T<T> u_s = u.template head<2>();
  const T theta = x(theta_index), w_m = u(2);
  const typename ObserverModel::State<T> z = observer_state(x);
  const Vector2T<T> i_meas = measured_current(x);
  const T eps = error_signal(x);
  const typename ObserverModel::State<T> dz = observer.derivative(z, rotate_by<T>(u_s, theta), i_meas, eps);
  Eigen::Matrix<T, Eigen::Dynamic, 1> f(n_states);
  f.template head<2>() = motor.derivative(psi_s, u_s, w_m);
  f(2) = dz(ObserverModel::psi_d_est);
  f(3) = dz(ObserverModel::psi_q_est);
  f(theta_index) = T(w_m - observer.speed_estimate(z, i_meas));  // (10)
  f(5) = dz(ObserverModel::x_w);
  f(6) = dz(ObserverModel::psi_pm_est);
  f(7) = dz(ObserverModel::x_e);
  f(8) = dz(ObserverModel::R_s_est);
  return f;
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> LoopModel::error_coordinates(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x, const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
  const Vector2T<T> psi_s = x.template head<2>();
  const T theta = x(theta_index);
  const typename ObserverModel::State<T> z = observer_state(x);
  const Vector2T<T> psi_rot = rotate_by<T>(psi_s, theta);
  Eigen::Matrix<T, Eigen::Dynamic, 1> w(n_states);
  w(0) = psi_s(0);
  w(1) = psi_s(1);
  w(2) = T(psi_rot(0) - x(2));  // psi_s_err = e^{J theta_m_err} psi_s - psi_s_est
  w(3) = T(psi_rot(1) - x(3));
  w(4) = theta;
  w(5) = T(u(2) - observer.speed_estimate(z, measured_current(x)));  // omega_m_err
  w(6) = T(motor.parameters.psi_pm - x(6));                          // psi_pm_err
  w(7) = observer.speed_correction(z, error_signal(x));              // omega_eps
  w(8) = T(motor.parameters.R_s - x(8));                             // R_s_err
  return w;
}

}  // namespace obstab::pmsm
