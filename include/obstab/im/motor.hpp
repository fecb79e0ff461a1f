#pragma once
// Induction-motor model of paper 002 (A. Yoo et al., "Gain design of an adaptive full-order
// observer using a pole placement technique for speed sensorless induction motor drives",
// J. Power Electronics 16(4), 2016), equations (1)-(4), and its operating point.
//
// Conventions of this module (obstab::im):
//  - States: stator current i_s and rotor flux lambda_r (paper: X = [i_ds i_qs lambda_dr lambda_qr]),
//    in the stationary (alpha-beta, paper superscript s) frame unless a name says otherwise.
//  - Complex-vector notation: a 2-vector [d q] is the complex number d + j q; the paper's
//    a I + b J (J = [0 -1; 1 0]) is the complex scalar a + j b.
//  - Estimation errors follow paper 002: e_i = i_s_est - i_s, e_lambda = lambda_r_est - lambda_r,
//    Delta_omega_r = omega_r_est - omega_r (ESTIMATE minus ACTUAL; paper 001/pmsm uses the opposite).
//  - Speeds: omega_r is the ELECTRICAL rotor speed (rad/s); *_rpm names are mechanical r/min.
//  - SI units throughout (Ohm, H, Vs, rad/s, s, N m).
#include <cmath>
#include <complex>
#include <string>

#include <Eigen/Dense>

#include "obstab/core/polynomial.hpp"

namespace obstab::im {

// How the total leakage given as the transient inductance sigma*L_s (Table I gives only L_m and
// sigma*L_s) is split between stator and rotor. With L_sigma = sigma*L_s = L_s - L_m^2/L_r:
//  equal   L_s = L_r = L,  L^2 - L_sigma L - L_m^2 = 0  ->  L = (L_sigma + sqrt(L_sigma^2 + 4 L_m^2))/2
//          (the only split; Table I motor: L = 69.562 mH, sigma = 0.0848). Any other split: give
//          L_s and L_r explicitly (im.L_s, im.L_r). The Gamma / inverse-Gamma splits (L_s = L_m or
//          L_r = L_m) are excluded because the module requires L_m < min(L_s, L_r).
enum class LeakageSplit { equal };

// Parses "equal"; throws obstab::InputError naming `key` otherwise.
LeakageSplit parse_leakage_split(const std::string& text, const std::string& key = "im.leakage_split");
std::string to_string(LeakageSplit split);

// Returns {L_s, L_r} (H) for the given magnetizing and transient inductances.
// Throws obstab::InputError when L_m <= 0 or L_sigma <= 0 (or not finite).
struct StatorRotorInductances {
  double L_s, L_r;
};
StatorRotorInductances split_leakage(double L_m, double L_sigma, LeakageSplit split);

// Motor parameters. Defaults: the 3.7 kW, 4-pole, 220 V, 60 Hz machine of Table I, with the
// equal leakage split (L_s = L_r).
struct MotorParameters {
  double R_s = 0.384;      // stator resistance (Ohm), > 0
  double R_r = 0.336;      // rotor resistance (Ohm), > 0
  double L_m = 66.547e-3;  // magnetizing inductance (H), > 0
  double L_s =
      split_leakage(66.547e-3, 5.9e-3, LeakageSplit::equal).L_s;  // stator inductance (H), > L_m^2/L_r
  double L_r = split_leakage(66.547e-3, 5.9e-3, LeakageSplit::equal).L_r;  // rotor inductance (H), > 0
  int poles = 4;       // number of poles (not pole pairs), even, >= 2
  double f_N = 60.0;   // rated frequency (Hz), > 0
  double U_N = 220.0;  // rated line-to-line rms voltage (V), > 0
  double I_N = 14.1;   // rated rms current (A), > 0
  double rated_rpm =
      1745.0;           // rated mechanical speed (r/min), 0 < rated_rpm < synchronous 60 f_N / (poles/2)
  double P_N = 3700.0;  // rated power (W), > 0 (documentation and rated torque only)

  // "" when valid, else "im.<field> = <value>: <rule> (<unit>)" for the first violated rule.
  // sigma <= 0 (L_m^2 >= L_s L_r) is reported as "im.L_m = ...: must be < sqrt(L_s L_r) ...".
  std::string validate() const;

  // Builds parameters from the Table I style data (L_m and the transient inductance sigma*L_s).
  static MotorParameters from_transient_inductance(double R_s, double R_r, double L_m, double L_sigma,
                                                   LeakageSplit split = LeakageSplit::equal);

  // ---- derived quantities, paper notation (1)-(4) ----
  double sigma() const { return 1.0 - L_m * L_m / (L_s * L_r); }  // leakage factor
  double L_sigma() const { return sigma() * L_s; }                // transient inductance sigma L_s (H)
  double tau_r() const { return L_r / R_r; }                      // rotor time constant (s)
  double c() const { return sigma() * L_s * L_r / L_m; }          // c = sigma L_s L_r / L_m (H), (6)
  double pole_pairs() const { return 0.5 * poles; }
  double a_r11() const { return -(R_s / (sigma() * L_s) + (1.0 - sigma()) / (sigma() * tau_r())); }  // (3)
  double a_r12() const { return L_m / (sigma() * L_s * L_r) / tau_r(); }  // (3) = 1/(c tau_r)
  template <class T>
  T a_i12(const T& omega_r) const {
    return -omega_r * (L_m / (sigma() * L_s * L_r));
  }                                                // (3) = -omega_r/c
  double a_r21() const { return L_m / tau_r(); }   // (3)
  double a_r22() const { return -1.0 / tau_r(); }  // (3)
  template <class T>
  T a_i22(const T& omega_r) const {
    return omega_r;
  }                                                     // (3)
  double b_1() const { return 1.0 / (sigma() * L_s); }  // (3)

  // ---- speeds ----
  double rpm_to_electrical(double rpm) const;    // mechanical r/min -> electrical rad/s
  double electrical_to_rpm(double omega) const;  // electrical rad/s -> mechanical r/min
  double rated_omega_r() const { return rpm_to_electrical(rated_rpm); }    // electrical rad/s
  double rated_omega_e() const;                                            // 2 pi f_N (rad/s)
  double rated_slip() const { return rated_omega_e() - rated_omega_r(); }  // electrical rad/s
  double rated_torque() const;                                             // P_N / omega_m,N (N m)

  // ---- state-space model (3)-(4), stationary frame, X = [i_ds i_qs lambda_dr lambda_qr] ----
  Eigen::Matrix4d A(double omega_r) const;  // (3)
  Eigen::Matrix<double, 4, 2> B() const;    // (3): [b_1 I; 0]
  Eigen::Matrix<double, 2, 4> C() const;    // (4): [I 0]
  // Torque (N m) from stator current and rotor flux (any common frame):
  // T = 1.5 p (L_m/L_r) (lambda_r x i_s) = 1.5 p (L_m/L_r)(lambda_d i_q - lambda_q i_d).
  double torque(const Eigen::Vector2d& i_s, const Eigen::Vector2d& lambda_r) const;
};

// Default rotor-flux magnitude (Vs) of the motor: the flux for which the steady state at the rated
// point (rotor speed rated_omega_r(), synchronous speed 2 pi f_N, i.e. the rated slip) needs exactly
// the rated phase-voltage peak sqrt(2/3) U_N. In the rotor-flux frame the steady state is
//   i_s = (|lambda_r|/L_m)(1 + j omega_slip tau_r),
//   u_s = (R_s + j omega_e sigma L_s) i_s + j omega_e (L_m/L_r) |lambda_r|,
// linear in |lambda_r|, so |lambda_r| = sqrt(2/3) U_N / |u_s / |lambda_r||.
// Table I motor (equal split): 0.4333 Vs (rated current then 11.9 A rms, below I_N = 14.1 A).
double rated_rotor_flux(const MotorParameters& motor);

// Operating point of the linearization: rotor speed, slip frequency and rotor-flux magnitude.
struct OperatingPoint {
  double omega_r = 0.0;     // electrical rotor speed (rad/s), finite
  double omega_slip = 0.0;  // slip frequency omega_e - omega_r (electrical rad/s), finite;
                            // omega_r * omega_slip < 0 is the regenerating (braking) quadrant
  double rotor_flux =
      rated_rotor_flux(MotorParameters{});  // |lambda_r| (Vs), > 0; default: Table I rated flux
  double omega_e() const { return omega_r + omega_slip; }  // synchronous speed (rad/s)
  std::string validate() const;                            // names fields "omega_r", ...
};

// Operating point from torque instead of slip: omega_slip = T R_r / (1.5 p |lambda_r|^2)
// (steady state in the rotor-flux frame: i_q = omega_slip tau_r |lambda_r| / L_m).
OperatingPoint operating_point_from_torque(const MotorParameters& motor, double omega_r, double torque,
                                           double rotor_flux);
double torque_at(const MotorParameters& motor, const OperatingPoint& op);  // inverse of the above

// Steady-state stator current and voltage (rotor-flux frame, d along lambda_r) at an operating point.
struct SteadyState {
  std::complex<double> i_s, u_s, lambda_r;
};
SteadyState steady_state(const MotorParameters& motor, const OperatingPoint& op);

// ---- helpers for complex-vector <-> real 2x2 blocks ----
// a + j b  ->  a I + b J = [a -b; b a]
inline Eigen::Matrix2d complex_block(std::complex<double> z) {
  Eigen::Matrix2d m;
  m << z.real(), -z.imag(), z.imag(), z.real();
  return m;
}

// The two roots of the complex-coefficient characteristic equation of the motor (the four poles of
// A(omega_r) are these and their conjugates): s^2 - (a11 + a22) s + a11 a22 - a12 a21 = 0, with
// a11 = a_r11, a12 = a_r12 + j a_i12, a21 = a_r21, a22 = a_r22 + j a_i22 (the observer equation (11)
// with H_1 = H_2 = 0), solved by core::quadratic_roots. Sorted by real part, then imaginary part.
core::ComplexPair motor_poles_complex(const MotorParameters& motor, double omega_r);

}  // namespace obstab::im
