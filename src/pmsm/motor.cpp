#include "obstab/pmsm/motor.hpp"

#include <cmath>

#include "fields.hpp"
#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

std::string MotorParameters::validate() const {
  return io::fields::check_fields(detail::motor_fields(), *this, detail::kFieldStyle);  // src/pmsm/fields.hpp
}

bool MotorParameters::salient() const { return std::abs(L_d - L_q) > 1e-12 * std::max(L_d, L_q); }

BaseValues base_values(const MotorParameters& motor) {
  throw_if_invalid(motor.validate());
  BaseValues b;
  b.U_B = std::sqrt(2.0 / 3.0) * motor.U_N;
  b.I_B = std::sqrt(2.0) * motor.I_N;
  b.omega_B = 2.0 * pi<double> * motor.f_N;
  b.psi_B = b.U_B / b.omega_B;
  b.Z_B = b.U_B / b.I_B;
  b.L_B = b.Z_B / b.omega_B;
  b.T_B = 1.5 * motor.pole_pairs * b.psi_B * b.I_B;
  return b;
}

Eigen::Vector2d stator_flux(const MotorParameters& motor, const Eigen::Vector2d& i_s) {
  return {motor.L_d * i_s(0) + motor.psi_pm, motor.L_q * i_s(1)};  // (2)
}

double electromagnetic_torque(const MotorParameters& motor, const Eigen::Vector2d& psi_s,
                              const Eigen::Vector2d& i_s) {
  return 1.5 * motor.pole_pairs * (psi_s(0) * i_s(1) - psi_s(1) * i_s(0));  // (3)
}

Eigen::Vector2d mtpa_current(const MotorParameters& motor, double current, int torque_sign) {
  if (!std::isfinite(current) || current < 0)
    throw InputError(detail::rule("current", current, "must be finite and >= 0 (A)"));
  if (torque_sign != 1 && torque_sign != -1)
    throw InputError(detail::rule("torque_sign", torque_sign, "must be 1 or -1"));
  const double dL = motor.L_d - motor.L_q;
  const double I2 = current * current;
  const double i_d =
      2.0 * dL * I2 / (motor.psi_pm + std::sqrt(motor.psi_pm * motor.psi_pm + 8.0 * dL * dL * I2));
  const double i_q = torque_sign * std::sqrt(std::max(0.0, I2 - i_d * i_d));
  return {i_d, i_q};
}

OperatingPoint operating_point(const MotorParameters& motor, double omega_m0, const Eigen::Vector2d& i_s0) {
  throw_if_invalid(motor.validate());
  if (!std::isfinite(omega_m0))
    throw InputError(detail::rule("omega_m0", omega_m0, "must be finite (rad/s)"));
  if (!i_s0.allFinite()) throw InputError("i_s0: every component must be finite (A)");
  const BaseValues b = base_values(motor);
  OperatingPoint op;
  op.omega_m0 = omega_m0;
  op.i_s0 = i_s0;
  op.psi_s0 = stator_flux(motor, i_s0);
  op.T_e0 = electromagnetic_torque(motor, op.psi_s0, i_s0);
  op.speed_pu = omega_m0 / b.omega_B;
  op.current_pu = i_s0.norm() / b.I_B;
  return op;
}

OperatingPoint mtpa_operating_point(const MotorParameters& motor, double speed_pu, double current_pu,
                                    int torque_sign) {
  throw_if_invalid(motor.validate());
  if (!std::isfinite(speed_pu)) throw InputError(detail::rule("speed_pu", speed_pu, "must be finite (p.u.)"));
  if (!std::isfinite(current_pu) || current_pu < 0)
    throw InputError(detail::rule("current_pu", current_pu, "must be finite and >= 0 (p.u.)"));
  const BaseValues b = base_values(motor);
  OperatingPoint op =
      operating_point(motor, speed_pu * b.omega_B, mtpa_current(motor, current_pu * b.I_B, torque_sign));
  op.speed_pu = speed_pu;  // exact input values, not recomputed
  op.current_pu = current_pu;
  return op;
}

OperatingPoint mtpa_operating_point_for_torque(const MotorParameters& motor, double speed_pu, double torque) {
  throw_if_invalid(motor.validate());
  if (!std::isfinite(torque)) throw InputError(detail::rule("torque", torque, "must be finite (N m)"));
  const int sign = torque < 0 ? -1 : 1;
  if (torque == 0) return mtpa_operating_point(motor, speed_pu, 0.0, 1);
  const double target = std::abs(torque);
  const auto torque_at = [&](double current) {
    const Eigen::Vector2d i = mtpa_current(motor, current, 1);
    return electromagnetic_torque(motor, stator_flux(motor, i), i);
  };
  // The MTPA torque grows monotonically with the current: bracket, then bisect.
  const BaseValues b = base_values(motor);
  double lo = 0, hi = b.I_B;
  for (int k = 0; torque_at(hi) < target; ++k) {
    if (k > 200) throw InputError(detail::rule("torque", torque, "not reachable on the MTPA locus (N m)"));
    lo = hi;
    hi *= 2;
  }
  for (int k = 0; k < 200 && hi - lo > 1e-13 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (torque_at(mid) < target ? lo : hi) = mid;
  }
  const double current = 0.5 * (lo + hi);
  return mtpa_operating_point(motor, speed_pu, current / b.I_B, sign);
}

}  // namespace obstab::pmsm
