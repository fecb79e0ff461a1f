// Observer gains of paper 002, (11)-(22). See include/obstab/im/observer_gains.hpp.
#include "obstab/im/observer_gains.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "fields.hpp"
#include "obstab/error.hpp"

namespace obstab::im {
namespace {

std::string fmt_complex(std::complex<double> z) {
  return format_value(z.real()) + (z.imag() < 0 ? " - j" : " + j") + format_value(std::abs(z.imag()));
}

}  // namespace

ObserverMethod parse_observer_method(const std::string& text, const std::string& key) {
  if (text == "conventional") return ObserverMethod::conventional;
  if (text == "proposed") return ObserverMethod::proposed;
  if (text == "poles") return ObserverMethod::poles;
  throw InputError(key + " = " + text + ": must be one of conventional, proposed, poles");
}

std::string to_string(ObserverMethod method) {
  switch (method) {
    case ObserverMethod::conventional:
      return "conventional";
    case ObserverMethod::proposed:
      return "proposed";
    case ObserverMethod::poles:
      return "poles";
  }
  return "proposed";
}

std::string ObserverOptions::validate() const {
  // The field rules of src/im/fields.hpp, then the poles (one message per complex pole).
  const std::string why = io::fields::check_fields(detail::observer_fields(), *this, detail::kFieldStyle);
  if (!why.empty()) return why;
  if (!(std::isfinite(pole1.real()) && std::isfinite(pole1.imag())))
    return "im.observer.pole1 = " + fmt_complex(pole1) + ": must be finite (rad/s)";
  if (!(std::isfinite(pole2.real()) && std::isfinite(pole2.imag())))
    return "im.observer.pole2 = " + fmt_complex(pole2) + ": must be finite (rad/s)";
  return "";
}

std::string ObserverOptions::warnings() const {
  if (method != ObserverMethod::poles) return "";
  std::string w;
  if (pole1.real() >= 0.0)
    w +=
        "im.observer.pole1 = " + fmt_complex(pole1) + ": not in the open left half-plane (observer unstable)";
  if (pole2.real() >= 0.0) {
    if (!w.empty()) w += "; ";
    w +=
        "im.observer.pole2 = " + fmt_complex(pole2) + ": not in the open left half-plane (observer unstable)";
  }
  return w;
}

core::ComplexPair requested_poles_complex(const MotorParameters& m, double omega_r_est,
                                          const ObserverOptions& o) {
  switch (o.method) {
    case ObserverMethod::conventional: {
      const core::ComplexPair mp = motor_poles_complex(m, omega_r_est);
      return {o.k * mp.first, o.k * mp.second};
    }
    case ObserverMethod::proposed: {
      const double wn = proposed_natural_frequency(omega_r_est, o.wn_min, o.wn_factor);
      return core::quadratic_roots(2.0 * o.zeta * wn, wn * wn);  // (21)
    }
    case ObserverMethod::poles:
      break;
  }
  core::ComplexPair p{o.pole1, o.pole2};
  if (core::less_by_re_im(p.second, p.first)) std::swap(p.first, p.second);
  return p;
}

std::array<std::complex<double>, 4> requested_poles(const MotorParameters& m, double omega_r_est,
                                                    const ObserverOptions& o) {
  const core::ComplexPair p = requested_poles_complex(m, omega_r_est, o);
  std::array<std::complex<double>, 4> r{p.first, p.second, std::conj(p.first), std::conj(p.second)};
  std::sort(r.begin(), r.end(), core::less_by_re_im);
  return r;
}

ComplexQuadratic observer_characteristic(const MotorParameters& m, double omega_r,
                                         const ObserverGains<double>& g) {
  const std::complex<double> a11 = m.a_r11(), a12{m.a_r12(), m.a_i12(omega_r)}, a21 = m.a_r21(),
                             a22{m.a_r22(), m.a_i22(omega_r)};
  const std::complex<double> H1{g.h1, g.h2}, H2{g.h3, g.h4};
  return {-(a11 - H1 + a22), (a11 - H1) * a22 - a12 * (a21 - H2)};
}

std::array<std::complex<double>, 4> observer_poles(const MotorParameters& m, double omega_r,
                                                   const ObserverGains<double>& g) {
  const Eigen::Matrix4d a = observer_error_matrix(m, omega_r, g);
  Eigen::EigenSolver<Eigen::Matrix4d> es(a, false);
  std::array<std::complex<double>, 4> r;
  for (int i = 0; i < 4; ++i) r[static_cast<std::size_t>(i)] = es.eigenvalues()(i);
  std::sort(r.begin(), r.end(), core::less_by_re_im);
  return r;
}

}  // namespace obstab::im
