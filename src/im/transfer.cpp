// Transfer functions of paper 002, (7), (9), (10), (13)-(14). See include/obstab/im/transfer.hpp.
#include "obstab/im/transfer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>

#include "fields.hpp"
#include "obstab/core/polynomial.hpp"
#include "obstab/error.hpp"

namespace obstab::im {
namespace {

using cd = std::complex<double>;

cd eval_real(const std::vector<double>& p, cd s) {
  cd acc = 0.0;
  for (double c : p) acc = acc * s + c;
  return acc;
}

std::vector<double> poly_mul(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}

std::vector<double> poly_add(std::vector<double> a, std::vector<double> b) {
  if (a.size() < b.size()) std::swap(a, b);
  const std::size_t off = a.size() - b.size();
  for (std::size_t i = 0; i < b.size(); ++i) a[off + i] += b[i];
  return a;
}

// Numerator N(s) and denominator D(s) of (9) without the 1/c factor.
void g22_polynomials(const TransferCoefficients& t, double we, std::vector<double>& N,
                     std::vector<double>& D) {
  N = {1.0, t.x, we * we + t.m, t.x * we * we + t.n * we};
  const std::vector<double> R = {1.0, t.x, t.m - we * we - we * t.y};
  const std::vector<double> I = {2.0 * we + t.y, we * t.x + t.n};
  D = poly_add(poly_mul(R, R), poly_mul(I, I));
}

}  // namespace

TransferCoefficients transfer_coefficients(const MotorParameters& mo, double omega_r,
                                           const ObserverGains<double>& g) {
  const double c = mo.c(), tr = mo.tau_r();
  const double P = g.h1 + mo.R_s / (mo.sigma() * mo.L_s) + g.h3 / c;  // h1 + R_s/(sigma L_s) + h3/c
  const double Q = g.h2 + g.h4 / c;                                   // h2 + h4/c
  TransferCoefficients t;
  t.x = g.h1 - mo.a_r11() - mo.a_r22();  // = h1 + R_s/(sigma L_s) + R_r/(sigma L_r), (7) (see erratum)
  t.y = g.h2 - omega_r;                  // (7)
  t.m = P / tr + omega_r * Q;            // (7)
  t.n = Q / tr - omega_r * P;            // (7)
  return t;
}

cd RealRational::operator()(cd s) const { return eval_real(num, s) / eval_real(den, s); }

core::ComplexRational transfer_G(const MotorParameters& mo, const TransferCoefficients& t) {
  return {{1.0 / mo.c(), 0.0}, {1.0, cd(t.x, t.y), cd(t.m, t.n)}};
}

core::ComplexRational conjugated_coefficients(const core::ComplexRational& G) {
  core::ComplexRational r = G;
  for (cd& c : r.num) c = std::conj(c);
  for (cd& c : r.den) c = std::conj(c);
  return r;
}

RealRational transfer_G22(const MotorParameters& mo, const TransferCoefficients& t, double omega_e) {
  RealRational r;
  g22_polynomials(t, omega_e, r.num, r.den);
  for (double& c : r.num) c /= mo.c();
  return r;
}

cd G22_by_rotation(const core::ComplexRational& G, double omega_e, cd s) {
  const cd j(0.0, 1.0);
  return 0.5 * (G(s + j * omega_e) + conjugated_coefficients(G)(s - j * omega_e));
}

core::FrequencyResponse G22_response_by_rotation(const core::ComplexRational& G, double omega_e,
                                                 const std::vector<double>& w) {
  std::vector<double> up(w), down(w);
  for (double& v : up) v += omega_e;
  for (double& v : down) v -= omega_e;
  const core::FrequencyResponse a = core::frequency_response(G, up);
  const core::FrequencyResponse b = core::frequency_response(conjugated_coefficients(G), down);
  std::vector<cd> value(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) value[i] = 0.5 * (a.value[i] + b.value[i]);
  return core::make_frequency_response(w, std::move(value));
}

core::FrequencyResponse bode_G22(const MotorParameters& mo, const ObserverOptions& observer,
                                 const OperatingPoint& op, const std::vector<double>& w) {
  throw_if_invalid(mo.validate());
  throw_if_invalid(observer.validate());
  throw_if_invalid(op.validate());
  const auto t = transfer_coefficients(mo, op.omega_r, observer_gains(mo, op.omega_r, observer));
  const RealRational G22 = transfer_G22(mo, t, op.omega_e());
  std::vector<cd> value(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) value[i] = G22(cd(0.0, w[i]));
  return core::make_frequency_response(w, std::move(value));
}

std::vector<BodeCurve> bode_G22_speeds(const MotorParameters& mo, const ObserverOptions& observer,
                                       const std::vector<double>& speeds_rpm, double omega_slip,
                                       double rotor_flux, const std::vector<double>& w) {
  std::vector<BodeCurve> out;
  for (double rpm : speeds_rpm) {
    OperatingPoint op;
    op.omega_r = mo.rpm_to_electrical(rpm);
    op.omega_slip = omega_slip;
    op.rotor_flux = rotor_flux;
    out.push_back({rpm, op.omega_r, op.omega_e(), bode_G22(mo, observer, op, w)});
  }
  return out;
}

NumeratorRouthHurwitz numerator_routh_hurwitz(const TransferCoefficients& t, double we) {
  NumeratorRouthHurwitz r;
  r.a2 = t.x;
  r.a1 = we * we + t.m;
  r.a0 = t.x * we * we + t.n * we;
  core::CharacteristicPolynomial<3> poly;
  poly.a = {1.0, r.a2, r.a1, r.a0};
  poly.m = {1.0, std::abs(r.a2), std::abs(r.a1), std::abs(r.a0)};
  r.routh = core::routh_hurwitz<3>(poly, 0.0);
  return r;
}

std::vector<cd> zeros_G22(const TransferCoefficients& t, double omega_e) {
  std::vector<double> N, D;
  g22_polynomials(t, omega_e, N, D);
  return core::polynomial_roots(N);
}

double critical_frequency(const TransferCoefficients& t) { return -t.n / t.x; }  // (14)

double critical_frequency(const MotorParameters& mo, double omega_r, const ObserverOptions& o) {
  return critical_frequency(transfer_coefficients(mo, omega_r, observer_gains(mo, omega_r, o)));
}

bool condition_13(double omega_e, double omega_c) { return omega_e * (omega_e - omega_c) > 0.0; }  // (13)

std::string SpeedLoopOptions::validate() const {
  // The field rules of src/im/fields.hpp, then the cross-field rule.
  const std::string why = io::fields::check_fields(detail::speed_loop_fields(), *this, detail::kFieldStyle);
  if (!why.empty()) return why;
  if (!(K_P + K_I > 0.0)) return "im.speed.K_P = " + format_value(K_P) + ": K_P and K_I must not both be 0";
  return "";
}

RealRational speed_loop(const MotorParameters& mo, const TransferCoefficients& t, double omega_e,
                        double rotor_flux, const SpeedLoopOptions& pi) {
  std::vector<double> N, D;
  g22_polynomials(t, omega_e, N, D);
  RealRational L;
  const double l2 = rotor_flux * rotor_flux;
  L.num = poly_mul(N, {l2 * pi.K_P, l2 * pi.K_I});  // |lambda|^2 N (K_P s + K_I)
  L.den = poly_mul(D, {mo.c(), 0.0});               // c s D
  return L;
}

std::vector<cd> speed_loop_closed_loop_poles(const MotorParameters& mo, const TransferCoefficients& t,
                                             double omega_e, double rotor_flux, const SpeedLoopOptions& pi) {
  const RealRational L = speed_loop(mo, t, omega_e, rotor_flux, pi);
  return core::polynomial_roots(poly_add(L.den, L.num));
}

SpeedLoopAnalysis analyze_speed_loop(const MotorParameters& mo, const ObserverOptions& observer,
                                     const SpeedLoopOptions& pi, const OperatingPoint& op,
                                     const std::vector<double>& w, double marginal_tolerance) {
  throw_if_invalid(mo.validate());
  if (!(marginal_tolerance >= 0) || !std::isfinite(marginal_tolerance))
    throw InputError("im::analyze_speed_loop::marginal_tolerance = " + format_value(marginal_tolerance) +
                     ": must be >= 0 and finite (relative)");
  throw_if_invalid(observer.validate());
  throw_if_invalid(pi.validate());
  throw_if_invalid(op.validate());
  if (w.size() < 2) throw InputError("frequency grid: must have >= 2 points");
  const auto t = transfer_coefficients(mo, op.omega_r, observer_gains(mo, op.omega_r, observer));
  const RealRational L = speed_loop(mo, t, op.omega_e(), op.rotor_flux, pi);
  SpeedLoopAnalysis a;
  std::vector<cd> value(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) value[i] = L(cd(0.0, w[i]));
  a.loop = core::make_frequency_response(w, std::move(value));
  a.margins = core::margins([&L](double wi) { return L(cd(0.0, wi)); }, w.front(), w.back(),
                            std::max<int>(2000, static_cast<int>(w.size())));
  a.closed_loop_poles = speed_loop_closed_loop_poles(mo, t, op.omega_e(), op.rotor_flux, pi);
  const cd* worst = &a.closed_loop_poles.front();
  for (const cd& p : a.closed_loop_poles)
    if (p.real() > worst->real()) worst = &p;
  a.closed_loop_stable = worst->real() < -marginal_tolerance * std::max(1.0, std::abs(*worst));
  return a;
}

std::vector<CriticalPoint> critical_frequency_over_speed(const MotorParameters& mo,
                                                         const ObserverOptions& observer,
                                                         const std::vector<double>& speeds_rpm) {
  throw_if_invalid(mo.validate());
  throw_if_invalid(observer.validate());
  std::vector<CriticalPoint> out;
  for (double rpm : speeds_rpm) {
    const double w = mo.rpm_to_electrical(rpm);
    out.push_back({rpm, w, critical_frequency(mo, w, observer)});
  }
  return out;
}

}  // namespace obstab::im
