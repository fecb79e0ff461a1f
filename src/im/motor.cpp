// Induction-motor model of paper 002, (1)-(4). See include/obstab/im/motor.hpp.
#include "obstab/im/motor.hpp"

#include <algorithm>
#include <cmath>

#include "fields.hpp"
#include "obstab/constants.hpp"
#include "obstab/error.hpp"

namespace obstab::im {
namespace {}  // namespace

LeakageSplit parse_leakage_split(const std::string& text, const std::string& key) {
  if (text == "equal") return LeakageSplit::equal;
  throw InputError(key + " = " + text + ": must be \"equal\" (give im.L_s and im.L_r for another split)");
}

std::string to_string(LeakageSplit split) {
  switch (split) {
    case LeakageSplit::equal:
      return "equal";
  }
  return "equal";
}

StatorRotorInductances split_leakage(double L_m, double L_sigma, LeakageSplit split) {
  static const auto* const L_m_field = io::fields::find_field(detail::motor_fields(), "im.L_m");
  static const auto* const L_sigma_field = io::fields::find_field(detail::motor_fields(), "im.L_sigma");
  throw_if_invalid(L_m_field->check(L_m, detail::kFieldStyle));
  throw_if_invalid(L_sigma_field->check(L_sigma, detail::kFieldStyle));
  switch (split) {
    case LeakageSplit::equal: {
      // L - L_m^2/L = L_sigma  ->  L^2 - L_sigma L - L_m^2 = 0 (positive root)
      const double L = 0.5 * (L_sigma + std::sqrt(L_sigma * L_sigma + 4.0 * L_m * L_m));
      return {L, L};
    }
  }
  return {L_m, L_m};
}

MotorParameters MotorParameters::from_transient_inductance(double R_s, double R_r, double L_m, double L_sigma,
                                                           LeakageSplit split) {
  MotorParameters m;
  m.R_s = R_s;
  m.R_r = R_r;
  m.L_m = L_m;
  const StatorRotorInductances l = split_leakage(L_m, L_sigma, split);
  m.L_s = l.L_s;
  m.L_r = l.L_r;
  return m;
}

std::string MotorParameters::validate() const {
  // The field rules of src/im/fields.hpp, then the cross-field rules.
  const std::string why = io::fields::check_fields(detail::motor_fields(), *this, detail::kFieldStyle);
  if (!why.empty()) return why;
  if (!(L_m < std::min(L_s, L_r)))
    return rule_message("im.L_m", L_m,
                        "must be < min(im.L_s, im.L_r) = " + format_value(std::min(L_s, L_r)) +
                            " so that sigma = 1 - L_m^2/(L_s L_r) > 0 (H)");
  if (poles < 2 || poles % 2 != 0)
    return "im.poles = " + std::to_string(poles) + ": must be an even integer >= 2";
  const double sync_rpm = 60.0 * f_N / pole_pairs();
  if (!(rated_rpm < sync_rpm))
    return rule_message("im.rated_rpm", rated_rpm,
                        "must be < the synchronous speed 60 f_N/(poles/2) = " + format_value(sync_rpm) +
                            " (r/min)");
  return "";
}

double MotorParameters::rpm_to_electrical(double rpm) const {
  return rpm * 2.0 * pi<double> / 60.0 * pole_pairs();
}
double MotorParameters::electrical_to_rpm(double omega) const {
  return omega / pole_pairs() * 60.0 / (2.0 * pi<double>);
}
double MotorParameters::rated_omega_e() const { return 2.0 * pi<double> * f_N; }
double MotorParameters::rated_torque() const { return P_N / (rated_rpm * 2.0 * pi<double> / 60.0); }

Eigen::Matrix4d MotorParameters::A(double omega_r) const {
  Eigen::Matrix4d a;
  a.block<2, 2>(0, 0) = complex_block({a_r11(), 0.0});
  a.block<2, 2>(0, 2) = complex_block({a_r12(), a_i12(omega_r)});
  a.block<2, 2>(2, 0) = complex_block({a_r21(), 0.0});
  a.block<2, 2>(2, 2) = complex_block({a_r22(), a_i22(omega_r)});
  return a;
}

Eigen::Matrix<double, 4, 2> MotorParameters::B() const {
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(0, 0) = b(1, 1) = b_1();
  return b;
}

Eigen::Matrix<double, 2, 4> MotorParameters::C() const {
  Eigen::Matrix<double, 2, 4> c = Eigen::Matrix<double, 2, 4>::Zero();
  c(0, 0) = c(1, 1) = 1.0;
  return c;
}

double MotorParameters::torque(const Eigen::Vector2d& i_s, const Eigen::Vector2d& lambda_r) const {
  return 1.5 * pole_pairs() * (L_m / L_r) * (lambda_r(0) * i_s(1) - lambda_r(1) * i_s(0));
}

double rated_rotor_flux(const MotorParameters& m) {
  const double w_e = m.rated_omega_e();
  const double w_slip = m.rated_slip();
  const std::complex<double> j(0.0, 1.0);
  // u_s per unit rotor flux in the rotor-flux frame (see header)
  const std::complex<double> i_per_flux = (1.0 + j * w_slip * m.tau_r()) / m.L_m;
  const std::complex<double> u_per_flux =
      (m.R_s + j * w_e * m.L_sigma()) * i_per_flux + j * w_e * (m.L_m / m.L_r);
  return std::sqrt(2.0 / 3.0) * m.U_N / std::abs(u_per_flux);
}

std::string OperatingPoint::validate() const {
  if (!std::isfinite(omega_r)) return rule_message("omega_r", omega_r, "must be finite (rad/s)");
  if (!std::isfinite(omega_slip)) return rule_message("omega_slip", omega_slip, "must be finite (rad/s)");
  static const auto* const rotor_flux_field = io::fields::find_field(detail::motor_fields(), "im.rotor_flux");
  return rotor_flux_field->check(rotor_flux, detail::kFieldStyle);
}

OperatingPoint operating_point_from_torque(const MotorParameters& m, double omega_r, double torque,
                                           double rotor_flux) {
  OperatingPoint op;
  op.omega_r = omega_r;
  op.rotor_flux = rotor_flux;
  op.omega_slip = 0.0;
  throw_if_invalid(op.validate());
  if (!std::isfinite(torque)) throw InputError(rule_message("torque", torque, "must be finite (N m)"));
  op.omega_slip = torque * m.R_r / (1.5 * m.pole_pairs() * rotor_flux * rotor_flux);
  return op;
}

double torque_at(const MotorParameters& m, const OperatingPoint& op) {
  return 1.5 * m.pole_pairs() * op.rotor_flux * op.rotor_flux * op.omega_slip / m.R_r;
}

SteadyState steady_state(const MotorParameters& m, const OperatingPoint& op) {
  const std::complex<double> j(0.0, 1.0);
  SteadyState s;
  s.lambda_r = op.rotor_flux;
  s.i_s = (op.rotor_flux / m.L_m) * (1.0 + j * op.omega_slip * m.tau_r());
  s.u_s =
      (m.R_s + j * op.omega_e() * m.L_sigma()) * s.i_s + j * op.omega_e() * (m.L_m / m.L_r) * op.rotor_flux;
  return s;
}

core::ComplexPair motor_poles_complex(const MotorParameters& m, double omega_r) {
  const std::complex<double> a11 = m.a_r11(), a12{m.a_r12(), m.a_i12(omega_r)}, a21 = m.a_r21(),
                             a22{m.a_r22(), m.a_i22(omega_r)};
  return core::quadratic_roots(-(a11 + a22), a11 * a22 - a12 * a21);
}

}  // namespace obstab::im
