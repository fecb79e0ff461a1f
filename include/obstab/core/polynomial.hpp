#pragma once
// Roots of polynomials: real coefficients of any degree (companion matrix), complex monic
// quadratics (closed form). The Hurwitz test of a real polynomial is core::routh_hurwitz
// (routh_hurwitz.hpp).
#include <complex>
#include <vector>

namespace obstab::core {

/// Order of roots: by real part, then imaginary part (ascending).
inline bool less_by_re_im(const std::complex<double>& a, const std::complex<double>& b) {
  if (a.real() != b.real()) return a.real() < b.real();
  return a.imag() < b.imag();
}

/// Roots of a real polynomial, coefficients in DESCENDING powers (the leading one finite and
/// non-zero; throws InputError otherwise), sorted by less_by_re_im. Trailing zero coefficients give
/// roots at s = 0; the others are the eigenvalues of the companion matrix of the polynomial in
/// t = s / alpha, alpha = |a_n / a_0|^(1/n) (so that the monic polynomial in t has |constant| = 1,
/// which balances coefficients spanning many decades), each polished by up to two Newton steps on
/// the unscaled polynomial, kept only when they reduce the residual.
std::vector<std::complex<double>> polynomial_roots(const std::vector<double>& descending);

/// The two roots of s^2 + p s + q = 0 for complex p, q, sorted by less_by_re_im.
struct ComplexPair {
  std::complex<double> first, second;
};
/// Numerically stable form: r1 = -(p + sign sqrt(p^2 - 4 q))/2 with the sign that avoids
/// cancellation, r2 = q / r1 (both 0 when r1 = 0).
ComplexPair quadratic_roots(std::complex<double> p, std::complex<double> q);

}  // namespace obstab::core
