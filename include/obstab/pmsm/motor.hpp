#pragma once
// PMSM model of paper 001 (Piippo, Hinkkanen, Luomi, "Adaptation of motor parameters in sensorless
// PMSM drives", IEEE Trans. Ind. Appl. 45(1), 2009): parameters of Table I, base values of
// Section V, the flux (2) and torque (3) equations, and operating points on the
// maximum-torque-per-ampere (MTPA) locus [19].
//
// Frame: rotor coordinates (d axis along the PM flux). Vectors are [d, q]. Units: SI (V, A, Ohm,
// H, Vs, rad/s, N m, kg m^2); speeds are electrical (omega_m = p * mechanical speed).
// Sign convention of paper 001 (used throughout obstab::pmsm): x_err = x - x_est (actual - estimate).
#include <string>

#include <Eigen/Core>

#include "obstab/constants.hpp"

namespace obstab::pmsm {

/// Motor data of Table I of paper 001 (the six-pole 2.2 kW, 1500 r/min interior-magnet PMSM).
/// Constant inductances (no saturation), as in the paper's analysis and simulations.
struct MotorParameters {
  double R_s = 3.59;      ///< stator resistance (Ohm), > 0            [config pmsm.R_s]
  double L_d = 36.0e-3;   ///< direct-axis inductance (H), > 0         [config pmsm.L_d]
  double L_q = 51.0e-3;   ///< quadrature-axis inductance (H), > 0     [config pmsm.L_q]
  double psi_pm = 0.545;  ///< permanent-magnet flux (Vs), > 0         [config pmsm.psi_pm]
  int pole_pairs = 3;     ///< number of pole pairs p, >= 1 and <= 1000 [config pmsm.pole_pairs]
  double J = 0.015;       ///< total moment of inertia (kg m^2), > 0   [config pmsm.J]
  double U_N = 370.0;     ///< nominal voltage, rms line-to-line (V), > 0 [config pmsm.U_N]
  double I_N = 4.3;       ///< nominal current, rms (A), > 0           [config pmsm.I_N]
  double f_N = 75.0;      ///< nominal frequency (Hz), > 0             [config pmsm.f_N]
  double T_N = 14.0;      ///< nominal torque (N m), > 0 (informative)  [config pmsm.T_N]

  /// "" when valid, else one line "pmsm.<field> = <value>: <rule> (<unit>)".
  std::string validate() const;
  /// L_d != L_q (relative difference above 1e-12): the machine has magnetic saliency.
  bool salient() const;
};

/// Base values of Section V: U_B = sqrt(2/3) U_N (peak phase voltage), I_B = sqrt(2) I_N (peak
/// phase current), omega_B = 2 pi f_N. Derived: psi_B = U_B / omega_B, Z_B = U_B / I_B,
/// L_B = Z_B / omega_B, T_B = (3 p / 2) psi_B I_B.
struct BaseValues {
  double U_B = 0;      ///< V
  double I_B = 0;      ///< A
  double omega_B = 0;  ///< rad/s (electrical)
  double psi_B = 0;    ///< Vs
  double Z_B = 0;      ///< Ohm
  double L_B = 0;      ///< H
  double T_B = 0;      ///< N m

  // Per-unit helpers: x_pu = x / x_B and back.
  double speed_to_pu(double omega) const { return omega / omega_B; }
  double speed_from_pu(double pu) const { return pu * omega_B; }
  double current_to_pu(double i) const { return i / I_B; }
  double current_from_pu(double pu) const { return pu * I_B; }
  double voltage_to_pu(double u) const { return u / U_B; }
  double voltage_from_pu(double pu) const { return pu * U_B; }
  double flux_to_pu(double psi) const { return psi / psi_B; }
  double flux_from_pu(double pu) const { return pu * psi_B; }
  double impedance_to_pu(double z) const { return z / Z_B; }
  double impedance_from_pu(double pu) const { return pu * Z_B; }
  double inductance_to_pu(double l) const { return l / L_B; }
  double inductance_from_pu(double pu) const { return pu * L_B; }
  double torque_to_pu(double t) const { return t / T_B; }
  double torque_from_pu(double pu) const { return pu * T_B; }
};

/// Base values of the motor (throws InputError when motor.validate() fails).
BaseValues base_values(const MotorParameters& motor);

/// (2): psi_s = L i_s + [psi_pm, 0]^T (rotor coordinates).
Eigen::Vector2d stator_flux(const MotorParameters& motor, const Eigen::Vector2d& i_s);

/// (3): T_e = (3 p / 2) psi_s^T J^T i_s = (3 p / 2) (psi_d i_q - psi_q i_d) (N m).
double electromagnetic_torque(const MotorParameters& motor, const Eigen::Vector2d& psi_s,
                              const Eigen::Vector2d& i_s);

/// MTPA current vector of magnitude |i_s| = current (A, >= 0) [19]:
///   i_d = 2 (L_d - L_q) I^2 / (psi_pm + sqrt(psi_pm^2 + 8 (L_d - L_q)^2 I^2)),
///   i_q = torque_sign * sqrt(I^2 - i_d^2)
/// (the rationalised form of i_d = (-psi_pm + sqrt(psi_pm^2 + 8 dL^2 I^2)) / (4 dL), finite for
/// dL = L_d - L_q = 0 where it gives i_d = 0). torque_sign is +1 or -1.
Eigen::Vector2d mtpa_current(const MotorParameters& motor, double current, int torque_sign = 1);

/// A steady-state operating point of the motor (rotor coordinates, subscript 0 of the paper).
struct OperatingPoint {
  double omega_m0 = 0;                               ///< electrical rotor speed (rad/s)
  Eigen::Vector2d i_s0 = Eigen::Vector2d::Zero();    ///< stator current [i_d0, i_q0] (A)
  Eigen::Vector2d psi_s0 = Eigen::Vector2d::Zero();  ///< stator flux (2) (Vs)
  double T_e0 = 0;                                   ///< electromagnetic torque (3) (N m)
  double speed_pu = 0;                               ///< omega_m0 / omega_B
  double current_pu = 0;                             ///< |i_s0| / I_B
};

/// Operating point with an arbitrary current vector (A) at speed omega_m0 (rad/s).
OperatingPoint operating_point(const MotorParameters& motor, double omega_m0, const Eigen::Vector2d& i_s0);

/// MTPA operating point from the speed (p.u. of omega_B, any sign), the current magnitude (p.u. of
/// I_B, >= 0) and the torque sign (+1 motoring direction of positive torque, -1 negative torque).
/// Throws InputError for non-finite input, negative current or a torque sign other than +-1.
OperatingPoint mtpa_operating_point(const MotorParameters& motor, double speed_pu, double current_pu,
                                    int torque_sign = 1);

/// MTPA operating point producing the torque T_e (N m, any sign) at speed_pu: the current
/// magnitude is found by bisection on the monotonic MTPA torque-current curve to 1e-13 relative.
OperatingPoint mtpa_operating_point_for_torque(const MotorParameters& motor, double speed_pu, double torque);

}  // namespace obstab::pmsm
