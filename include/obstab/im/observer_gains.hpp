#pragma once
// Feedback gains of the speed-adaptive full-order observer of paper 002, (5)-(6), (11)-(22).
//
// Observer (5): d/dt [i_s_est; lambda_r_est] = [A_11 A_12_est; A_21 A_22_est][i_s_est; lambda_r_est]
//                 + [B_1; 0] V_s - [H_1; H_2](i_s_est - i_s),
//   H_1 = h1 I + h2 J,  H_2 = h3 I + h4 J   (complex: H_1 = h1 + j h2, H_2 = h3 + j h4).
// Error sign (paper 002): e_i = i_s_est - i_s, e_lambda = lambda_r_est - lambda_r.
// Error dynamics (6) at Delta_omega_r = 0:  d/dt [e_i; e_lambda] = A_err [e_i; e_lambda],
//   A_err = [A_11 - H_1, A_12; A_21 - H_2, A_22]  (observer_error_matrix below).
// Its characteristic equation in complex form is (11):
//   s^2 - {(a_r11 + a_r22 - h1) + j(a_i22 - h2)} s
//       - (a_r12 + j a_i12){c a_r11 - c h1 + a_r21 - h3 + j(-c h2 - h4)} = 0,
// (verified: it is det(sI - A_err) written with a_22 = -c a_12), and the four real poles of A_err are
// its two complex roots and their conjugates.
//
// All gain functions are templates on the scalar type of the estimated speed omega_r_est
// (electrical rad/s) so that the same code serves the time-domain observer and AutoDiff; the
// motor parameters and design constants are double.
//
// ERRATA: (17), (22) used with the signs of the last terms of h3, h4 corrected: docs/errata.md.
#include <array>
#include <complex>
#include <string>

#include <Eigen/Dense>

#include "obstab/constants.hpp"
#include "obstab/im/motor.hpp"

namespace obstab::im {

template <class T>
struct ObserverGains {
  T h1{}, h2{}, h3{}, h4{};  // H_1 = h1 I + h2 J (1/s), H_2 = h3 I + h4 J (Ohm = V/A)
};

enum class ObserverMethod {
  conventional,  // (12): observer poles k times the motor poles [Kubota et al.]
  proposed,      // (21)-(22): s^2 + 2 zeta w_n s + w_n^2, w_n = max(wn_factor |omega_r_est|, wn_min)
  poles          // (15)-(17): any pair of roots of (11), fixed
};
ObserverMethod parse_observer_method(const std::string& text, const std::string& key = "im.observer.method");
std::string to_string(ObserverMethod method);

struct ObserverOptions {
  ObserverMethod method = ObserverMethod::proposed;
  double k = 1.3;     // conventional (12): pole ratio, > 0 (paper: 1.3 in the experiments, 1 in Fig. 3)
  double zeta = 1.0;  // proposed (21): damping, > 0 (paper: 1, quadruple real pole)
  double wn_min = 2.0 * pi<double> * 10.0;  // proposed: minimum w_n (rad/s), > 0;
                                            // not given in the paper; obstab default 2 pi 10 Hz = 62.83 rad/s
  double wn_factor = 1.0;  // proposed: w_n = max(wn_factor |omega_r_est|, wn_min), > 0 (dimensionless);
                           // paper: 1 (w_n = |omega_r|, Sec. III-C); obstab extension for tuning
  std::complex<double> pole1{-200.0, -50.0};  // poles (15): roots of (11) (rad/s), finite;
  std::complex<double> pole2{-300.0, 50.0};   //   the real system has these and their conjugates
  // "" when valid, else "im.observer.<field> = <value>: <rule> (<unit>)".
  std::string validate() const;
  // Non-fatal remarks (e.g. requested poles in the right half-plane), "" when none.
  std::string warnings() const;
};

// ---- (12): conventional gains, observer poles = k x motor poles ----
template <class T>
ObserverGains<T> conventional_gains(const MotorParameters& m, const T& omega_r_est, double k) {
  const double ar11 = m.a_r11(), ar22 = m.a_r22(), ar21 = m.a_r21(), c = m.c();
  const T ai22 = m.a_i22(omega_r_est);
  ObserverGains<T> g;
  g.h1 = T((1.0 - k) * (ar11 + ar22));
  g.h2 = (1.0 - k) * ai22;
  g.h3 = T((1.0 - k * k) * (c * ar11 + ar21) + c * (k - 1.0) * (ar11 + ar22));
  g.h4 = c * (k - 1.0) * ai22;
  return g;
}

// Coefficients of the desired complex characteristic polynomial (16): s^2 + (A + jB) s + (C + jD).
struct DesiredPolynomial {
  double A, B, C, D;
  static DesiredPolynomial from_roots(std::complex<double> pole1, std::complex<double> pole2) {
    const std::complex<double> p = -(pole1 + pole2), q = pole1 * pole2;
    return {p.real(), p.imag(), q.real(), q.imag()};
  }
};

// ---- (17), corrected (see ERRATA above): place the roots of (11) at s^2 + (A+jB)s + (C+jD) ----
template <class T>
ObserverGains<T> pole_placement_gains(const MotorParameters& m, const T& omega_r_est,
                                      const DesiredPolynomial& d) {
  const double ar11 = m.a_r11(), ar22 = m.a_r22(), ar21 = m.a_r21(), c = m.c(), tau_r = m.tau_r();
  const T wt = omega_r_est * tau_r;
  const T den = wt * wt + 1.0;
  ObserverGains<T> g;
  g.h1 = T(ar11 + ar22 + d.A);                                             // (17)
  g.h2 = omega_r_est + d.B;                                                // (17)
  g.h3 = ar21 - c * ar22 - c * d.A + c * tau_r * (d.C - wt * d.D) / den;   // (17) corrected sign
  g.h4 = -c * omega_r_est - c * d.B + c * tau_r * (wt * d.C + d.D) / den;  // (17) corrected sign
  return g;
}

template <class T>
ObserverGains<T> pole_placement_gains(const MotorParameters& m, const T& omega_r_est,
                                      std::complex<double> pole1, std::complex<double> pole2) {
  return pole_placement_gains(m, omega_r_est, DesiredPolynomial::from_roots(pole1, pole2));
}

// w_n of the proposed method: max(wn_factor |omega_r_est|, wn_min) (paper: wn_factor = 1).
template <class T>
T proposed_natural_frequency(const T& omega_r_est, double wn_min, double wn_factor = 1.0) {
  const T abs_w = wn_factor * (omega_r_est < 0.0 ? T(-omega_r_est) : T(omega_r_est));
  // The floor as 0 * abs_w + wn_min, not T(wn_min): with Eigen's AutoDiffScalar of dynamic size a
  // constant has an empty derivative vector, and an expression mixing it with a differentiated
  // value (c w_n^2 tau_r / den in (22)) has operands of different sizes (Eigen asserts; without
  // assertions the derivatives are read out of bounds). This keeps the derivative size.
  return abs_w > wn_min ? abs_w : T(0.0 * abs_w + wn_min);
}

// ---- (21)-(22), corrected (see ERRATA above) ----
template <class T>
ObserverGains<T> proposed_gains(const MotorParameters& m, const T& omega_r_est, double zeta, double wn_min,
                                double wn_factor = 1.0) {
  const double ar11 = m.a_r11(), ar22 = m.a_r22(), ar21 = m.a_r21(), c = m.c(), tau_r = m.tau_r();
  const T wn = proposed_natural_frequency(omega_r_est, wn_min, wn_factor);
  const T wt = omega_r_est * tau_r;
  const T den = wt * wt + 1.0;
  ObserverGains<T> g;
  g.h1 = ar11 + ar22 + 2.0 * zeta * wn;                                      // (22)
  g.h2 = omega_r_est;                                                        // (22)
  g.h3 = ar21 - c * ar22 - 2.0 * c * zeta * wn + c * wn * wn * tau_r / den;  // (22) corrected sign
  g.h4 = -c * omega_r_est + c * wn * wn * tau_r * wt / den;                  // (22) corrected sign
  return g;
}

// Gains of the chosen method at the estimated speed (the gain schedule used by the observer).
template <class T>
ObserverGains<T> observer_gains(const MotorParameters& m, const T& omega_r_est, const ObserverOptions& o) {
  switch (o.method) {
    case ObserverMethod::conventional:
      return conventional_gains(m, omega_r_est, o.k);
    case ObserverMethod::proposed:
      return proposed_gains(m, omega_r_est, o.zeta, o.wn_min, o.wn_factor);
    case ObserverMethod::poles:
      break;
  }
  return pole_placement_gains(m, omega_r_est, o.pole1, o.pole2);
}

// The two roots of (11) the method asks for at estimated speed omega_r_est (the four real poles are
// these and their conjugates): conventional k x motor_poles_complex; proposed roots of (21);
// poles {pole1, pole2}. Sorted by (re, im).
core::ComplexPair requested_poles_complex(const MotorParameters& m, double omega_r_est,
                                          const ObserverOptions& o);
// The same as the four poles of the real 4x4 error matrix: {p1, p2, conj(p1), conj(p2)}, sorted by (re, im).
std::array<std::complex<double>, 4> requested_poles(const MotorParameters& m, double omega_r_est,
                                                    const ObserverOptions& o);

// Observer error matrix of (6) at Delta_omega_r = 0, stationary frame, states [e_i; e_lambda]:
//   [(a_r11 - h1) I - h2 J,  a_r12 I + a_i12 J;  (a_r21 - h3) I - h4 J,  a_r22 I + a_i22 J].
template <class T>
Eigen::Matrix<T, 4, 4> observer_error_matrix(const MotorParameters& m, const T& omega_r,
                                             const ObserverGains<T>& g) {
  Eigen::Matrix<T, 4, 4> a;
  const T a11r = m.a_r11() - g.h1, a11i = -g.h2;
  const T a12r = T(m.a_r12()), a12i = m.a_i12(omega_r);
  const T a21r = m.a_r21() - g.h3, a21i = -g.h4;
  const T a22r = T(m.a_r22()), a22i = m.a_i22(omega_r);
  a << a11r, -a11i, a12r, -a12i, a11i, a11r, a12i, a12r, a21r, -a21i, a22r, -a22i, a21i, a21r, a22i, a22r;
  return a;
}

// Complex form of the characteristic polynomial (11) of the observer error matrix:
// s^2 + p s + q with p = -(a11 - H1 + a22), q = (a11 - H1) a22 - a12 (a21 - H2).
struct ComplexQuadratic {
  std::complex<double> p, q;
};
ComplexQuadratic observer_characteristic(const MotorParameters& m, double omega_r,
                                         const ObserverGains<double>& g);

// Eigenvalues of observer_error_matrix (4 real-system poles), sorted by (re, im).
std::array<std::complex<double>, 4> observer_poles(const MotorParameters& m, double omega_r,
                                                   const ObserverGains<double>& g);

}  // namespace obstab::im
