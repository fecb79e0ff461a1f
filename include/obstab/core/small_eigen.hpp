#pragma once
// Eigenvalues of small fixed-size real matrices, specialised: Householder reduction to Hessenberg
// form (Eigen::HessenbergDecomposition, fixed size) followed by the Francis double-shift QR
// iteration on the active window only (eigenvalues only: the EISPACK hqr algorithm, Wilkinson &
// Reinsch, "Handbook for Automatic Computation II", contribution II/14; the form of Press et al.,
// "Numerical Recipes", 2nd ed., Section 11.6). Eigen::EigenSolver (eigen.hpp) runs the same
// iteration but keeps the whole Schur form T up to date (updates of full rows and columns outside
// the active window); for N <= 8 and eigenvalues only, hqr is measurably faster
// (tests/bench, BM_EigenvaluesOnly38 vs BM_EigenvaluesHqr38).
//
// Same backward stability (both are the Francis QR iteration on the same Hessenberg matrix); the
// eigenvalues agree with eigenvalues<N>() to ~eps ||A|| cond(lambda) (tested:
// tests/core/test_small_eigen.cpp). When the iteration does not converge in 30 iterations per
// eigenvalue (never seen on the drive models), the result of eigenvalues<N>() is returned.
#include <cmath>
#include <complex>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "obstab/core/eigen.hpp"

namespace obstab::core {

namespace detail {
/// hqr on the upper Hessenberg matrix h (overwritten); false when it did not converge.
template <int N>
bool hqr_eigenvalues(Eigen::Matrix<double, N, N>& a, Eigen::Matrix<std::complex<double>, N, 1>& out) {
  double wr[N], wi[N];
  double anorm = 0.0;
  for (int i = 0; i < N; ++i)
    for (int j = std::max(i - 1, 0); j < N; ++j) anorm += std::abs(a(i, j));
  int nn = N - 1;
  double t = 0.0;
  while (nn >= 0) {
    int its = 0, l = 0;
    do {
      for (l = nn; l >= 1; --l) {
        double s = std::abs(a(l - 1, l - 1)) + std::abs(a(l, l));
        if (s == 0.0) s = anorm;
        if (std::abs(a(l, l - 1)) + s == s) {
          a(l, l - 1) = 0.0;
          break;
        }
      }
      double x = a(nn, nn);
      if (l == nn) {  // one root found
        wr[nn] = x + t;
        wi[nn] = 0.0;
        --nn;
      } else {
        double y = a(nn - 1, nn - 1);
        double w = a(nn, nn - 1) * a(nn - 1, nn);
        if (l == nn - 1) {  // two roots found
          const double p = 0.5 * (y - x);
          const double q = p * p + w;
          double z = std::sqrt(std::abs(q));
          x += t;
          if (q >= 0.0) {
            z = p + std::copysign(z, p);
            wr[nn - 1] = wr[nn] = x + z;
            if (z != 0.0) wr[nn] = x - w / z;
            wi[nn - 1] = wi[nn] = 0.0;
          } else {
            wr[nn - 1] = wr[nn] = x + p;
            wi[nn - 1] = -z;
            wi[nn] = z;
          }
          nn -= 2;
        } else {  // no roots found yet: a double-shift QR step on rows/columns l..nn
          if (its == 30) return false;
          if (its == 10 || its == 20) {  // exceptional shift
            t += x;
            for (int i = 0; i <= nn; ++i) a(i, i) -= x;
            const double s = std::abs(a(nn, nn - 1)) + std::abs(a(nn - 1, nn - 2));
            y = x = 0.75 * s;
            w = -0.4375 * s * s;
          }
          ++its;
          int m = nn - 2;
          double p = 0, q = 0, r = 0, z = 0;
          for (; m >= l; --m) {  // two consecutive small subdiagonal elements
            z = a(m, m);
            r = x - z;
            double s = y - z;
            p = (r * s - w) / a(m + 1, m) + a(m, m + 1);
            q = a(m + 1, m + 1) - z - r - s;
            r = a(m + 2, m + 1);
            s = std::abs(p) + std::abs(q) + std::abs(r);
            p /= s;
            q /= s;
            r /= s;
            if (m == l) break;
            const double u = std::abs(a(m, m - 1)) * (std::abs(q) + std::abs(r));
            const double v = std::abs(p) * (std::abs(a(m - 1, m - 1)) + std::abs(z) + std::abs(a(m + 1, m + 1)));
            if (u + v == v) break;
          }
          for (int i = m + 2; i <= nn; ++i) {
            a(i, i - 2) = 0.0;
            if (i != m + 2) a(i, i - 3) = 0.0;
          }
          for (int k = m; k <= nn - 1; ++k) {
            if (k != m) {
              p = a(k, k - 1);
              q = a(k + 1, k - 1);
              r = k != nn - 1 ? a(k + 2, k - 1) : 0.0;
              x = std::abs(p) + std::abs(q) + std::abs(r);
              if (x != 0.0) {
                p /= x;
                q /= x;
                r /= x;
              }
            }
            const double s = std::copysign(std::sqrt(p * p + q * q + r * r), p);
            if (s != 0.0) {
              if (k == m) {
                if (l != m) a(k, k - 1) = -a(k, k - 1);
              } else {
                a(k, k - 1) = -s * x;
              }
              p += s;
              x = p / s;
              y = q / s;
              z = r / s;
              q /= p;
              r /= p;
              for (int j = k; j <= nn; ++j) {  // row modification
                p = a(k, j) + q * a(k + 1, j);
                if (k != nn - 1) {
                  p += r * a(k + 2, j);
                  a(k + 2, j) -= p * z;
                }
                a(k + 1, j) -= p * y;
                a(k, j) -= p * x;
              }
              const int mmin = nn < k + 3 ? nn : k + 3;
              for (int i = l; i <= mmin; ++i) {  // column modification
                p = x * a(i, k) + y * a(i, k + 1);
                if (k != nn - 1) {
                  p += z * a(i, k + 2);
                  a(i, k + 2) -= p * r;
                }
                a(i, k + 1) -= p * q;
                a(i, k) -= p;
              }
            }
          }
        }
      }
    } while (l < nn - 1);
  }
  for (int i = 0; i < N; ++i) out(i) = std::complex<double>(wr[i], wi[i]);
  return true;
}
}  // namespace detail

/// Eigenvalues of a small real matrix by Hessenberg reduction + hqr (file comment), unsorted.
/// No input checks beyond Eigen's own (the caller owns the matrix; it must be finite).
template <int N>
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues_hqr(const Eigen::Matrix<double, N, N>& A) {
  static_assert(N > 0, "eigenvalues_hqr<N>: N must be a positive compile-time size");
  if constexpr (N <= 2) {
    return eigenvalues<N>(A);
  } else {
    Eigen::HessenbergDecomposition<Eigen::Matrix<double, N, N>> hd(A);
    Eigen::Matrix<double, N, N> H = hd.matrixH();
    Eigen::Matrix<std::complex<double>, N, 1> out;
    if (detail::hqr_eigenvalues<N>(H, out)) return out;
    return eigenvalues<N>(A);
  }
}

}  // namespace obstab::core
