// Roots of polynomials. See include/obstab/core/polynomial.hpp.
#include "obstab/core/polynomial.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "obstab/error.hpp"

namespace obstab::core {

using cd = std::complex<double>;

std::vector<cd> polynomial_roots(const std::vector<double>& p) {
  if (p.empty() || p.front() == 0.0 || !std::isfinite(p.front()))
    throw InputError("polynomial_roots: leading coefficient must be finite and non-zero");
  // strip trailing zero coefficients (roots at s = 0)
  std::size_t n_zero = 0;
  std::vector<double> q = p;
  while (q.size() > 1 && q.back() == 0.0) {
    q.pop_back();
    ++n_zero;
  }
  const int n = static_cast<int>(q.size()) - 1;
  std::vector<cd> r(n_zero, cd(0.0, 0.0));
  if (n > 0) {
    // scale s = alpha t so that the monic polynomial in t has |constant| = 1 (balances the
    // companion matrix when the coefficients span many decades)
    const double alpha = std::pow(std::abs(q.back() / q.front()), 1.0 / n);
    Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      comp(0, i) = -q[static_cast<std::size_t>(i + 1)] / q[0] / std::pow(alpha, i + 1);
    for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
    Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
    for (int i = 0; i < n; ++i) {
      cd z = alpha * es.eigenvalues()(i);
      // two Newton steps on the unscaled polynomial, kept only when they reduce the residual
      for (int it = 0; it < 2; ++it) {
        cd f = 0.0, df = 0.0;
        for (double c : q) {
          df = df * z + f;
          f = f * z + c;
        }
        if (df == cd(0.0, 0.0)) break;
        const cd z_new = z - f / df;
        cd f_new = 0.0;
        for (double c : q) f_new = f_new * z_new + c;
        if (!(std::abs(f_new) < std::abs(f))) break;
        z = z_new;
      }
      r.push_back(z);
    }
  }
  std::sort(r.begin(), r.end(), less_by_re_im);
  return r;
}

ComplexPair quadratic_roots(cd p, cd q) {
  // s = (-p -+ sqrt(p^2 - 4q))/2, computed as r1 = (-p - sign * sqrt)/2, r2 = q / r1 (no cancellation)
  const cd disc = std::sqrt(p * p - 4.0 * q);
  const cd big = (std::real(std::conj(p) * disc) >= 0.0) ? -0.5 * (p + disc) : -0.5 * (p - disc);
  cd r1 = big, r2;
  if (std::abs(big) == 0.0) {
    r1 = r2 = 0.0;
  } else {
    r2 = q / big;
  }
  if (less_by_re_im(r2, r1)) std::swap(r1, r2);
  return {r1, r2};
}

}  // namespace obstab::core
