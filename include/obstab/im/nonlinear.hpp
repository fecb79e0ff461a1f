#pragma once
// Nonlinear models of paper 002 as code: the induction motor (1)-(4), the speed-adaptive
// full-order observer (5) with its gains and the speed adaptation (8), each with its own copy of
// the motor parameters, and a builder that composes them at an operating point, finds the
// equilibrium by Newton's method and linearizes the composition with Eigen::AutoDiffScalar.
//
// Frame. Every model is written in a frame rotating at a fixed speed omega_k (rad/s); the
// stationary-frame equations (1)-(5) are rotation invariant (their coefficients are complex
// scalars a I + b J), so in that frame each complex state z gets the extra term -j omega_k z. The
// builder uses omega_k = omega_e = omega_r + omega_slip with the d axis along the motor's rotor
// flux, where the steady state of the operating point is an equilibrium.
//
// Error sign (paper 002): e_i = i_s_est - i_s, e_lambda = lambda_r_est - lambda_r,
// Delta_omega_r = omega_r_est - omega_r.
//
// Motor, states x = [i_d i_q lambda_d lambda_q], inputs u_s = [u_d u_q] and omega_r:
//   i_s'      = (a11 - j omega_k) i_s + a12(omega_r) lambda_r + b1 u_s
//   lambda_r' = a21 i_s + (a22(omega_r) - j omega_k) lambda_r
// Observer (5), states [i_d_est i_q_est lambda_d_est lambda_q_est omega_I], inputs the measured
// i_s and u_s; its own parameters (a11, a12, a21, a22, b1 of its MotorParameters) and the gains
// H_1 = h1 + j h2, H_2 = h3 + j h4 of observer_gains() scheduled at omega_r_est:
//   i_s_est'      = (a11 - j omega_k) i_s_est + a12(omega_r_est) lambda_r_est + b1 u_s - H_1 e_i
//   lambda_r_est' = a21 i_s_est + (a22(omega_r_est) - j omega_k) lambda_r_est - H_2 e_i
// with e_i = i_s_est - i_s, and the speed adaptation (8):
//   eps = (J lambda_r_est)^T e_i = lambda_d_est e_iq - lambda_q_est e_id,
//   omega_r_est = K_P eps + omega_I,  omega_I' = K_I eps.
// With the observer's parameters equal to the motor's, the linearization in the error coordinates
// e = x_est - x is closed_loop_linear() of closed_loop.hpp, and the observer error system with the
// speed estimate as input gives G'22 of (9) (transfer.hpp) as C (sI - A)^-1 B.
#include <string>

#include <Eigen/Dense>

#include "obstab/core/linearize.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"

namespace obstab::im {

// The motor (1)-(4) in the frame rotating at omega_k.
struct MotorModel {
  MotorParameters parameters;

  template <class T>
  Eigen::Matrix<T, 4, 1> derivative(const Eigen::Matrix<T, 4, 1>& x, const T& u_d, const T& u_q,
                                    const T& omega_r, double omega_k) const;
};

// The speed-adaptive full-order observer (5), (8) with its own motor parameters.
struct ObserverModel {
  MotorParameters parameters;  // the observer's copy of the motor parameters
  ObserverOptions gains;       // gain design of H_1, H_2 (scheduled at omega_r_est)
  SpeedLoopOptions speed;      // K_P, K_I of (8)

  // (5) with a given speed estimate; xh = [i_d_est i_q_est lambda_d_est lambda_q_est].
  template <class T>
  Eigen::Matrix<T, 4, 1> estimator_derivative(const Eigen::Matrix<T, 4, 1>& xh, const T& i_d, const T& i_q,
                                              const T& u_d, const T& u_q, const T& omega_r_est,
                                              double omega_k) const;
  // eps = (J lambda_r_est)^T e_i of (8).
  template <class T>
  T adaptation_signal(const Eigen::Matrix<T, 4, 1>& xh, const T& i_d, const T& i_q) const {
    return xh(2) * (xh(1) - i_q) - xh(3) * (xh(0) - i_d);
  }
  // omega_r_est = K_P eps + omega_I; z = [xh; omega_I].
  template <class T>
  T speed_estimate(const Eigen::Matrix<T, 5, 1>& z, const T& i_d, const T& i_q) const {
    const Eigen::Matrix<T, 4, 1> xh = z.template head<4>();
    return speed.K_P * adaptation_signal(xh, i_d, i_q) + z(4);
  }
  // (5) + (8); z = [xh; omega_I].
  template <class T>
  Eigen::Matrix<T, 5, 1> derivative(const Eigen::Matrix<T, 5, 1>& z, const T& i_d, const T& i_q, const T& u_d,
                                    const T& u_q, double omega_k) const;
};

// Motor + observer with the speed adaptation closed, in the frame rotating at omega_k. States
// x = [i_d i_q lambda_d lambda_q | i_d_est i_q_est lambda_d_est lambda_q_est | omega_I] (9),
// inputs u = [u_d u_q omega_r] (3). Follows the core::linearize callable convention.
struct AdaptiveLoopModel {
  MotorModel motor;
  ObserverModel observer;
  double omega_k = 0.0;  // frame speed (rad/s)

  template <class T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
                                                 const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const;
};

// Motor + observer with the speed estimate as an input (speed adaptation open). States
// x = [i_d i_q lambda_d lambda_q | i_d_est i_q_est lambda_d_est lambda_q_est] (8), inputs
// u = [u_d u_q omega_r omega_r_est] (4).
struct OpenEstimatorModel {
  MotorModel motor;
  ObserverModel observer;
  double omega_k = 0.0;

  template <class T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
                                                 const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const;
};

// Newton's method for the equilibrium: unknowns the motor states, the stator voltage and the
// observer states (11), equations the 9 state derivatives and lambda_r = |lambda_r| + j 0. With
// K_I = 0 the integrator state is constant and the equation omega_I' = 0 is replaced by
// omega_I = omega_r (the state of ClosedLoopModel::equilibrium_state()).
struct NewtonOptions {
  int max_iterations = 50;  // >= 1
  // Converged when the step |dz|_inf <= step_tolerance max(1, |z|_inf) (the step is applied; with
  // quadratic convergence the remaining error is then at rounding level), finite, > 0.
  double step_tolerance = 1e-10;
  // 0: one Newton solve from the initial guess below. n >= 1: continuation from the equilibrium of
  // the exact observer (observer parameters equal to the motor's): the observer's parameters move
  // along the straight line to the given ones in steps of at most 1/n of the way, each solve (at
  // most 20 damped Newton iterations) started from the previous equilibrium, a failed step halved down to
  // 1/(256 n), a step that moves the speed estimate by more than 0.1 max(1, |omega_r|, |omega_e|)
  // or the observer's flux by more than 0.1 |lambda_r| rejected as a jump to another branch, at most
  // 16 n solves; so the equilibrium found is the one connected to the exact observer's, and where
  // that branch ends (a fold) the error says how far along it was lost. 0 <= n <= 1000.
  int continuation_steps = 0;
  std::string validate() const;  // "im::NewtonOptions::max_iterations = ...: ..."
};

// The linearization of motor + observer at an operating point.
struct LoopLinearization {
  AdaptiveLoopModel model;  // the composed model (omega_k = omega_e)
  Eigen::VectorXd x0;       // equilibrium state (9)
  Eigen::VectorXd u0;       // equilibrium input [u_d u_q omega_r] (V, V, rad/s)
  int newton_iterations = 0;
  core::Linearization full;  // A (9x9), B (9x3) of model at (x0, u0), f0 ~ 0
  // In the coordinates [x (4) | e = x_est - x (4) | omega_I]: the rows of e and omega_I.
  // error.A: their dependence on [e, omega_I] (5x5), error.B: on omega_r, error.C: omega_r_est
  // as a function of [e, omega_I] (the layout of closed_loop_linear()).
  ClosedLoopLinear error;
  Eigen::Matrix<double, 5, 4> motor_coupling;  // their dependence on x (zero with equal parameters)
  // The observer error system of (9): states e (4), input (omega_r - omega_r_est) |lambda_r|,
  // output e_iq in the rotor-flux frame; C (sI - A)^-1 B = G'22(s).
  core::RealStateSpace observer_error;
  double omega_r_est = 0.0;  // the speed estimate K_P eps + omega_I at the equilibrium (rad/s)
};

// Composes MotorModel{point.motor} and ObserverModel{observer_parameters, point.observer,
// point.speed} at the operating point of `point` (omega_r, omega_slip, rotor_flux; frame speed
// omega_e), finds the equilibrium by Newton's method (Jacobians by AutoDiff) from the initial guess
// i_s = |lambda_r|/L_m, lambda_r = |lambda_r|, u_s = j omega_e |lambda_r|, observer states equal
// to the motor's and omega_I = omega_r, and linearizes with Eigen::AutoDiffScalar. Throws
// InputError for an invalid point, parameters or options, or when the operating point has no
// isolated equilibrium (the row- and column-equilibrated Newton Jacobian has smallest / largest
// singular value <= 1e-12, e.g. at omega_e = 0), and std::runtime_error when Newton's
// method does not converge; both messages name the operating point.
LoopLinearization linearize_loop(const ClosedLoopModel& point, const MotorParameters& observer_parameters,
                                 const NewtonOptions& newton = {});
// The same with the observer's parameters equal to the motor's.
LoopLinearization linearize_loop(const ClosedLoopModel& point, const NewtonOptions& newton = {});

}  // namespace obstab::im

// ---------------------------------------------------------------------------------------------
namespace obstab::im {

template <class T>
Eigen::Matrix<T, 4, 1> MotorModel::derivative(const Eigen::Matrix<T, 4, 1>& x, const T& u_d, const T& u_q,
                                              const T& omega_r, double omega_k) const {
  const MotorParameters& p = parameters;
  const double a11 = p.a_r11(), a12r = p.a_r12(), a21 = p.a_r21(), a22r = p.a_r22(), b1 = p.b_1();
  const T a12i = p.a_i12(omega_r), a22i = p.a_i22(omega_r) - omega_k;
  Eigen::Matrix<T, 4, 1> f;
  f(0) = a11 * x(0) + omega_k * x(1) + a12r * x(2) - a12i * x(3) + b1 * u_d;
  f(1) = a11 * x(1) - omega_k * x(0) + a12i * x(2) + a12r * x(3) + b1 * u_q;
  f(2) = a21 * x(0) + a22r * x(2) - a22i * x(3);
  f(3) = a21 * x(1) + a22i * x(2) + a22r * x(3);
  return f;
}

template <class T>
Eigen::Matrix<T, 4, 1> ObserverModel::estimator_derivative(const Eigen::Matrix<T, 4, 1>& xh, const T& i_d,
                                                           const T& i_q, const T& u_d, const T& u_q,
                                                           const T& omega_r_est, double omega_k) const {
  const MotorParameters& p = parameters;
  const double a11 = p.a_r11(), a12r = p.a_r12(), a21 = p.a_r21(), a22r = p.a_r22(), b1 = p.b_1();
  const T a12i = p.a_i12(omega_r_est), a22i = p.a_i22(omega_r_est) - omega_k;
  const ObserverGains<T> g = observer_gains(p, omega_r_est, gains);
  const T e_d = xh(0) - i_d, e_q = xh(1) - i_q;
  Eigen::Matrix<T, 4, 1> f;
  f(0) = a11 * xh(0) + omega_k * xh(1) + a12r * xh(2) - a12i * xh(3) + b1 * u_d - (g.h1 * e_d - g.h2 * e_q);
  f(1) = a11 * xh(1) - omega_k * xh(0) + a12i * xh(2) + a12r * xh(3) + b1 * u_q - (g.h2 * e_d + g.h1 * e_q);
  f(2) = a21 * xh(0) + a22r * xh(2) - a22i * xh(3) - (g.h3 * e_d - g.h4 * e_q);
  f(3) = a21 * xh(1) + a22i * xh(2) + a22r * xh(3) - (g.h4 * e_d + g.h3 * e_q);
  return f;
}

template <class T>
Eigen::Matrix<T, 5, 1> ObserverModel::derivative(const Eigen::Matrix<T, 5, 1>& z, const T& i_d, const T& i_q,
                                                 const T& u_d, const T& u_q, double omega_k) const {
  const Eigen::Matrix<T, 4, 1> xh = z.template head<4>();
  const T eps = adaptation_signal(xh, i_d, i_q);
  const T w_est = speed.K_P * eps + z(4);
  Eigen::Matrix<T, 5, 1> f;
  f.template head<4>() = estimator_derivative(xh, i_d, i_q, u_d, u_q, w_est, omega_k);
  f(4) = speed.K_I * eps;
  return f;
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> AdaptiveLoopModel::operator()(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x, const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
  const Eigen::Matrix<T, 4, 1> xm = x.template head<4>();
  const Eigen::Matrix<T, 5, 1> z = x.template segment<5>(4);
  Eigen::Matrix<T, Eigen::Dynamic, 1> f(9);
  f.template head<4>() = motor.derivative(xm, u(0), u(1), u(2), omega_k);
  f.template segment<5>(4) = observer.derivative(z, xm(0), xm(1), u(0), u(1), omega_k);
  return f;
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> OpenEstimatorModel::operator()(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x, const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
  const Eigen::Matrix<T, 4, 1> xm = x.template head<4>();
  const Eigen::Matrix<T, 4, 1> xh = x.template segment<4>(4);
  Eigen::Matrix<T, Eigen::Dynamic, 1> f(8);
  f.template head<4>() = motor.derivative(xm, u(0), u(1), u(2), omega_k);
  f.template segment<4>(4) = observer.estimator_derivative(xh, xm(0), xm(1), u(0), u(1), u(3), omega_k);
  return f;
}

}  // namespace obstab::im
