#pragma once
// Transfer functions and stability conditions of paper 002: G(s) (7), G'22(s) (9), the speed
// estimation loop (10), the critical frequency (13)-(14), (19).
//
// Error sign (paper 002): e_i = i_s_est - i_s, Delta_omega_r = omega_r_est - omega_r.
// (7):  e_i = G(s) [J lambda_r_est (omega_r - omega_r_est)],  stationary frame, complex-vector form
//       G(s) = (s/c) / (s^2 + (x + j y) s + m + j n),
//   x + j y = H_1 - a_11 - a_22, m + j n = -a_22 (H_1 - a_11 + (H_2 - a_21)/c), so
//   x = h1 + R_s/(sigma L_s) + R_r/(sigma L_r), y = h2 - omega_r,
//   m = (1/tau_r)(h1 + R_s/(sigma L_s) + h3/c) + omega_r (h2 + h4/c),
//   n = (1/tau_r)(h2 + h4/c) - omega_r (h1 + R_s/(sigma L_s) + h3/c).
//   ERRATUM: x differs from the printed one (docs/errata.md).
// (9):  G'22(s), the transfer function from (omega_r - omega_r_est)|lambda_r| (q-axis input) to the
//       q-axis current error in the rotor-flux frame (synchronous speed omega_e):
//         G'22(s) = [G(s + j omega_e) + G*(s - j omega_e)]/2          (G*: conjugated coefficients)
//                 = (1/c) (s^3 + x s^2 + (w_e^2 + m) s + x w_e^2 + n w_e)
//                   / ((s^2 + x s - w_e^2 - w_e y + m)^2 + ((2 w_e + y) s + w_e x + n)^2).
//       (The paper writes "a_e" for omega_e and "approximately equal"; the equality is exact for the
//       linearized model.)
// (10): omega_r_est/omega_r = L/(1 + L),  L(s) = |lambda_r|^2 G'22(s)(K_P + K_I/s).
// (13)-(14): the numerator of G'22 is Hurwitz iff (Routh) x > 0, x w_e^2 + n w_e > 0 and
//       x (w_e^2 + m) > x w_e^2 + n w_e (i.e. x m > n w_e). With x > 0 the second is (13):
//       w_e (w_e - w_c) > 0, w_c = -n/x (14). For gains matching (16): x = A, n = D, w_c = -D/A (19).
//       Conventional gains (12): w_c = k omega_r R_s L_r/(R_s L_r + R_r L_s) (derived; 0.533 k omega_r
//       for Table I with L_s = L_r).
#include <complex>
#include <string>
#include <vector>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"

namespace obstab::im {

// Coefficients x, y, m, n of (7) for gains g at rotor speed omega_r (observer at omega_r_est = omega_r).
struct TransferCoefficients {
  double x, y, m, n;  // x, y: 1/s; m, n: 1/s^2
};
TransferCoefficients transfer_coefficients(const MotorParameters& motor, double omega_r,
                                           const ObserverGains<double>& g);

// Real polynomial ratio N(s)/D(s), coefficients in DESCENDING powers of s.
struct RealRational {
  std::vector<double> num, den;
  std::complex<double> operator()(std::complex<double> s) const;
};

// G(s) of (7) as a complex-coefficient rational: num = {1/c, 0}, den = {1, x + j y, m + j n}.
core::ComplexRational transfer_G(const MotorParameters& motor, const TransferCoefficients& t);
// G*: the same rational with conjugated coefficients (G*(s) = conj(G(conj s))).
core::ComplexRational conjugated_coefficients(const core::ComplexRational& G);

// G'22(s) of (9), closed form, as a real rational (numerator cubic, denominator quartic).
RealRational transfer_G22(const MotorParameters& motor, const TransferCoefficients& t, double omega_e);

// G'22(s) = [G(s + j omega_e) + G*(s - j omega_e)]/2 evaluated directly from G (independent of (9)).
std::complex<double> G22_by_rotation(const core::ComplexRational& G, double omega_e, std::complex<double> s);
// The same on a frequency grid, with the core complex frequency response of G on the shifted
// grids w + omega_e and w - omega_e (for G*).
core::FrequencyResponse G22_response_by_rotation(const core::ComplexRational& G, double omega_e,
                                                 const std::vector<double>& w);

// Bode data of G'22 (closed form (9)) at an operating point, for the observer gains of `observer`
// scheduled at omega_r_est = op.omega_r. Figs. 4 and 7.
core::FrequencyResponse bode_G22(const MotorParameters& motor, const ObserverOptions& observer,
                                 const OperatingPoint& op, const std::vector<double>& w);
struct BodeCurve {
  double speed_rpm, omega_r, omega_e;  // r/min; electrical rad/s
  core::FrequencyResponse response;
};
// One curve per speed (r/min) at a fixed slip frequency (rad/s) and rotor flux.
std::vector<BodeCurve> bode_G22_speeds(const MotorParameters& motor, const ObserverOptions& observer,
                                       const std::vector<double>& speeds_rpm, double omega_slip,
                                       double rotor_flux, const std::vector<double>& w);

// Routh-Hurwitz test of the numerator s^3 + a2 s^2 + a1 s + a0 of G'22 (see header comment):
// core::routh_hurwitz of the monic cubic with the coefficient magnitudes |a_k| and conditioning
// threshold 0, i.e. Hurwitz iff every entry of the Routh first column [1, a2, (a2 a1 - a0)/a2, a0]
// is positive (x > 0, x m > n w_e, x w_e^2 + n w_e > 0).
struct NumeratorRouthHurwitz {
  double a2, a1, a0;               // x, w_e^2 + m, x w_e^2 + n w_e
  core::RouthHurwitzResult routh;  // conclusive == false: a zero in the first column
  bool hurwitz() const { return routh.conclusive && routh.right_half_plane_roots == 0; }
};
NumeratorRouthHurwitz numerator_routh_hurwitz(const TransferCoefficients& t, double omega_e);

// Zeros of G'22 (the three roots of its numerator), sorted by (re, im).
std::vector<std::complex<double>> zeros_G22(const TransferCoefficients& t, double omega_e);

// Critical frequency (14): w_c = -n/x (rad/s), and condition (13): w_e (w_e - w_c) > 0.
double critical_frequency(const TransferCoefficients& t);
double critical_frequency(const MotorParameters& motor, double omega_r, const ObserverOptions& observer);
bool condition_13(double omega_e, double omega_c);

// Speed-estimation PI (8) gains. Paper 002 Section IV: K_P = 5, K_I = 6000 (empirical).
struct SpeedLoopOptions {
  double K_P = 5.0;              // proportional gain (rad/s per (Vs A)), finite, >= 0
  double K_I = 6000.0;           // integral gain (rad/s^2 per (Vs A)), finite, >= 0; K_P + K_I > 0
  std::string validate() const;  // "im.speed.K_P = ...: ..."
};

// Open speed loop L(s) = |lambda_r|^2 G'22(s) (K_P + K_I/s) of (10), as a real rational.
RealRational speed_loop(const MotorParameters& motor, const TransferCoefficients& t, double omega_e,
                        double rotor_flux, const SpeedLoopOptions& pi);
// Closed-loop poles of (10): roots of c s D(s) + |lambda_r|^2 (K_P s + K_I) N(s) (degree 5), sorted by (re,
// im).
std::vector<std::complex<double>> speed_loop_closed_loop_poles(const MotorParameters& motor,
                                                               const TransferCoefficients& t, double omega_e,
                                                               double rotor_flux, const SpeedLoopOptions& pi);

// Speed-loop analysis at one operating point: L(j w) on the grid, gain and phase margins over
// [w.front(), w.back()] (core::margins, with max(2000, w.size()) points), closed-loop poles.
struct SpeedLoopAnalysis {
  core::FrequencyResponse loop;  // L(j w)
  core::Margins margins;
  std::vector<std::complex<double>> closed_loop_poles;  // 5, sorted by (re, im)
  bool closed_loop_stable;                              // max Re < -marginal_tolerance max(1, |p|)
};
// marginal_tolerance >= 0: the relative band of core::classify (CLI: analysis.marginal_tolerance).
SpeedLoopAnalysis analyze_speed_loop(const MotorParameters& motor, const ObserverOptions& observer,
                                     const SpeedLoopOptions& pi, const OperatingPoint& op,
                                     const std::vector<double>& w, double marginal_tolerance = 1e-9);

// Critical frequency and condition (13) over a speed grid (r/min), at the observer's gains.
struct CriticalPoint {
  double speed_rpm, omega_r, omega_c;  // r/min; rad/s; rad/s (14)
};
std::vector<CriticalPoint> critical_frequency_over_speed(const MotorParameters& motor,
                                                         const ObserverOptions& observer,
                                                         const std::vector<double>& speeds_rpm);

}  // namespace obstab::im
