#pragma once
// Plant of the IM drive of paper 002 in separate parts, as in motulator's drive model (machine,
// mechanical system, converter): the induction machine (1)-(4) (electrical states, stationary
// frame), the mechanics (rotor speed from the torques), the inverter (commanded to applied
// voltage), and ImPlant composing them for sim::SampledDrive. Sign conventions, frames and speed
// units: sim/im_drive.hpp.
#include <string>

#include <Eigen/Core>

#include "obstab/im/motor.hpp"
#include "obstab/sim/im_options.hpp"
#include "obstab/sim/profile.hpp"

namespace obstab::sim {

// The coefficients of (3) of one motor, evaluated once (the hot loop reads them, the formulas are
// im::MotorParameters'): A11 = a_r11 I, A12 = a_r12 I + a_i12(w) J, A21 = a_r21 I,
// A22 = a_r22 I + w J, B1 = b_1 I; c = sigma L_s L_r / L_m; p pole pairs; torque constant
// k_t = 3/2 p L_m / L_r.
struct ImCoefficients {
  double a_r11, a_r12, a_i12_per_speed, a_r21, a_r22, b_1, c, sigma, tau_r, pole_pairs, k_t;
  // a_i12_per_speed = a_i12(w) / w = -1/c
};
ImCoefficients im_coefficients(const im::MotorParameters& motor);

// ---- machine ----
// (1)-(2): derivative of [i_ds, i_qs, lambda_dr, lambda_qr] (stationary frame) at electrical
// rotor speed omega_r for stator voltage v_s.
template <class T>
Eigen::Matrix<T, 4, 1> im_machine_derivative(const ImCoefficients& a, const Eigen::Matrix<T, 4, 1>& x,
                                             const Eigen::Matrix<T, 2, 1>& v_s, const T& omega_r);

// ---- mechanics ----
// J domega_m/dt = T_e - T_L - B omega_m: the derivative of the mechanical speed omega_m (rad/s).
template <class T>
T im_mechanics_derivative(const ImMechanics& mechanics, const T& T_e, const T& T_L, const T& omega_m) {
  return (T_e - T_L - mechanics.B * omega_m) / mechanics.J;
}

// Templated model equations (one function per model: used by the RK4 integrator, by the
// continuous-time validation and by AutoDiff linearization).
// (1)-(4) with mechanics: im_machine_derivative and im_mechanics_derivative together.
// x = [i_ds, i_qs, lambda_dr, lambda_qr, omega_m] (stationary frame); returns dx/dt for stator
// voltage v_s and load torque T_L (positive = braking at positive speed).
template <class T>
Eigen::Matrix<T, 5, 1> im_plant_derivative(const ImCoefficients& a, const ImMechanics& mechanics,
                                           const Eigen::Matrix<T, 5, 1>& x, const Eigen::Matrix<T, 2, 1>& v_s,
                                           const T& T_L);
// Electromagnetic torque 3/2 p (L_m/L_r) (lambda_r x i_s) (N m).
template <class T>
T im_torque(const ImCoefficients& a, const Eigen::Matrix<T, 2, 1>& i_s,
            const Eigen::Matrix<T, 2, 1>& lambda_r);

// ---- inverter ----
// Ideal, except an optional uncompensated dead time (ImDriveOptions::dead_time): each phase
// voltage is off by -U_dc t_d / T_sw sign(i_phase) (phase current sign at the instant).
class ImInverter {
 public:
  explicit ImInverter(const ImDriveOptions& options);
  // The voltage error in the stationary frame (amplitude-invariant Clarke) for stator current i_s.
  Eigen::Vector2d voltage_error(const Eigen::Vector2d& i_s) const;
  // The voltage applied for the commanded v_s at stator current i_s.
  Eigen::Vector2d applied_voltage(const Eigen::Vector2d& v_s, const Eigen::Vector2d& i_s) const {
    return dead_time_voltage_ == 0.0 ? v_s : Eigen::Vector2d(v_s + voltage_error(i_s));
  }

 private:
  double dead_time_voltage_;  // U_dc t_d / T_sw (V)
};

// The continuous plant for sim::SampledDrive, composed of the parts above: machine (1)-(4)
// (im_machine_derivative), mechanics with the load T_L(t) (im_mechanics_derivative) and the
// inverter (ImInverter).
class ImPlant {
 public:
  using State = Eigen::Matrix<double, 5, 1>;  // [i_ds, i_qs, lambda_dr, lambda_qr, omega_m]
  using Input = Eigen::Vector2d;              // commanded stator voltage (stationary frame)
  using Measurement = Eigen::Vector2d;        // stator current i_s (stationary frame)
  ImPlant(const ImDriveOptions& options, StepProfile load_torque);
  State derivative(double t, const State& x, const Input& v_s) const;
  Measurement measure(double /*t*/, const State& x) const { return x.head<2>(); }
  double load_torque(double t) const { return load_(t); }
  double torque(const State& x) const;
  const ImCoefficients& coefficients() const { return a_; }
  Eigen::Vector2d dead_time_voltage(const Eigen::Vector2d& i_s) const { return inverter_.voltage_error(i_s); }
  const ImInverter& inverter() const { return inverter_; }

 private:
  ImCoefficients a_;
  ImMechanics mechanics_;
  ImInverter inverter_;
  StepProfile load_;
};

// ---- template definitions ------------------------------------------------------------------
template <class T>
T im_torque(const ImCoefficients& a, const Eigen::Matrix<T, 2, 1>& i_s,
            const Eigen::Matrix<T, 2, 1>& lambda_r) {
  return a.k_t * (lambda_r(0) * i_s(1) - lambda_r(1) * i_s(0));
}

template <class T>
Eigen::Matrix<T, 4, 1> im_machine_derivative(const ImCoefficients& a, const Eigen::Matrix<T, 4, 1>& x,
                                             const Eigen::Matrix<T, 2, 1>& v_s, const T& omega_r) {
  // a: only the speed-independent entries are used; a_i12, a_i22 follow from omega_r.
  const T a_i12 = a.a_i12_per_speed * omega_r;  // a_i12 = -L_m omega_r / (sigma L_s L_r)
  const Eigen::Matrix<T, 2, 1> i_s = x.template head<2>();
  const Eigen::Matrix<T, 2, 1> lambda_r = x.template tail<2>();
  Eigen::Matrix<T, 4, 1> dx;
  // (1): di/dt = a_r11 i + (a_r12 I + a_i12 J) lambda + b_1 v;  J lambda = [-lambda_q, lambda_d]
  dx(0) = a.a_r11 * i_s(0) + a.a_r12 * lambda_r(0) - a_i12 * lambda_r(1) + a.b_1 * v_s(0);
  dx(1) = a.a_r11 * i_s(1) + a.a_r12 * lambda_r(1) + a_i12 * lambda_r(0) + a.b_1 * v_s(1);
  // (2): dlambda/dt = a_r21 i + (a_r22 I + omega_r J) lambda
  dx(2) = a.a_r21 * i_s(0) + a.a_r22 * lambda_r(0) - omega_r * lambda_r(1);
  dx(3) = a.a_r21 * i_s(1) + a.a_r22 * lambda_r(1) + omega_r * lambda_r(0);
  return dx;
}

template <class T>
Eigen::Matrix<T, 5, 1> im_plant_derivative(const ImCoefficients& a, const ImMechanics& mechanics,
                                           const Eigen::Matrix<T, 5, 1>& x, const Eigen::Matrix<T, 2, 1>& v_s,
                                           const T& T_L) {
  const T omega_r = a.pole_pairs * x(4);
  const Eigen::Matrix<T, 4, 1> electrical = x.template head<4>();
  Eigen::Matrix<T, 5, 1> dx;
  dx.template head<4>() = im_machine_derivative<T>(a, electrical, v_s, omega_r);
  const Eigen::Matrix<T, 2, 1> i_s = x.template head<2>();
  const Eigen::Matrix<T, 2, 1> lambda_r = x.template segment<2>(2);
  dx(4) = im_mechanics_derivative<T>(mechanics, im_torque<T>(a, i_s, lambda_r), T_L, x(4));
  return dx;
}

}  // namespace obstab::sim
