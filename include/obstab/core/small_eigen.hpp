#pragma once
// Eigenvalues of small fixed-size real matrices: balancing, Householder reduction to Hessenberg
// form (written out for fixed N) and the Francis double-shift QR iteration
// on the active window only (eigenvalues only: the EISPACK hqr algorithm, Wilkinson & Reinsch,
// "Handbook for Automatic Computation II", contribution II/14; the form of Press et al., "Numerical
// Recipes", 2nd ed., Section 11.6). This is what core::eigenvalues<N>() (eigen.hpp) runs; the
// dynamic-size core::eigenvalues(MatrixXd) runs Eigen::EigenSolver, which keeps the whole Schur
// form T up to date (updates of full rows and columns outside the active window): for N <= 8 and
// eigenvalues only, hqr is measurably faster (tests/bench) and much cheaper to compile (a
// fixed-size Eigen::EigenSolver instantiation costs about 15 s of -O3 compile time per size).
//
// Same backward stability as Eigen::EigenSolver (both are the Francis QR iteration on the same
// Hessenberg matrix); the eigenvalues agree with it to ~eps ||A|| cond(lambda) (tested:
// tests/core/test_small_eigen.cpp).
//
// Warm start (shift hints): along a sweep the eigenvalues at the next point are close to the
// prediction from the previous points. With hints, the first QR step on every new active window
// uses as its double shift the hint(s) nearest to the eigenvalues of the trailing 2x2 block (a
// complex hint with its conjugate, or the two nearest real hints) instead of the trailing block's
// own eigenvalues (the Francis shift); the later steps use the Francis shift as usual. Shifts only
// decide how fast the iteration converges, never what it converges to (every step is an exact
// orthogonal similarity in exact arithmetic, backward stable in floating point), so a bad hint
// costs iterations, not accuracy. On the (38) locus of paper 001 (2001 speeds), counted with an
// instrumented copy of hqr: 7.9 QR steps per point cold, 4.9 with hints linearly extrapolated
// from the two previous points, 4.4 with balancing and quadratic extrapolation from three
// (core/sweep.hpp, pole_locus_impl).
#include <cmath>
#include <complex>

#include <Eigen/Core>

namespace obstab::core {

namespace detail {
/// The hint nearest to z among those not yet used (-1 when none is left); real_only: real hints only.
template <int N>
int nearest_hint(const std::complex<double>* hint, const bool* used, std::complex<double> z,
                 bool real_only = false, int skip = -1) {
  int best = -1;
  double best_d = INFINITY;
  for (int k = 0; k < N; ++k) {
    if (used[k] || k == skip || (real_only && hint[k].imag() != 0.0)) continue;
    const double d = std::norm(hint[k] - z);  // squared distance: no hypot
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

/// hqr on the upper Hessenberg matrix a (overwritten); false when it did not converge.
/// hint: nullptr, or N shift hints (file comment: warm start); non-finite hints are ignored.
template <int N>
bool hqr_eigenvalues(Eigen::Matrix<double, N, N>& a, Eigen::Matrix<std::complex<double>, N, 1>& out,
                     const std::complex<double>* hint = nullptr) {
  double wr[N], wi[N];
  bool used[N] = {};
  if (hint)
    for (int k = 0; k < N; ++k) used[k] = !(std::isfinite(hint[k].real()) && std::isfinite(hint[k].imag()));
  // a deflated eigenvalue uses up its nearest hint
  const auto use_hint = [&](double re, double im) {
    if (!hint) return;
    const int k = nearest_hint<N>(hint, used, std::complex<double>(re, im));
    if (k >= 0) used[k] = true;
  };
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
        use_hint(wr[nn], 0.0);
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
          use_hint(wr[nn - 1], wi[nn - 1]);
          use_hint(wr[nn], wi[nn]);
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
          if (hint && its == 0) {
            // warm start: snap the Francis shift (eigenvalues mu1, mu2 of the trailing 2x2 block,
            // sum x + y, product x y - w) to the nearest unused hints; hints are in the units of
            // the input, the window is shifted by t (t = 0 unless an exceptional shift was taken).
            const double hp = 0.5 * (y - x), hq = hp * hp + w;
            const double hr = std::sqrt(std::abs(hq));
            const std::complex<double> mu1 =
                hq >= 0.0 ? std::complex<double>(x + hp + hr, 0.0) : std::complex<double>(x + hp, hr);
            const std::complex<double> mu2 =
                hq >= 0.0 ? std::complex<double>(x + hp - hr, 0.0) : std::conj(mu1);
            const int k1 = nearest_hint<N>(hint, used, mu1 + t);
            if (k1 >= 0) {
              double S = 0.0, P = 0.0;  // sum and product of the two shifts
              if (hint[k1].imag() != 0.0) {
                S = 2.0 * hint[k1].real();
                P = std::norm(hint[k1]);
              } else {
                const int k2 = nearest_hint<N>(hint, used, mu2 + t, /*real_only=*/true, k1);
                const double h1 = hint[k1].real(), h2 = k2 >= 0 ? hint[k2].real() : h1;
                S = h1 + h2;
                P = h1 * h2;
              }
              S -= 2.0 * t;      // shifts of the t-shifted window
              P -= t * (S + t);  // (h1 - t)(h2 - t) = P - t (h1 + h2) + t^2
              x = y = 0.5 * S;
              w = 0.25 * S * S - P;  // x + y = S, x y - w = P
            }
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
            const double inv_s = 1.0 / s;  // reciprocals: one division for three quotients
            p *= inv_s;
            q *= inv_s;
            r *= inv_s;
            if (m == l) break;
            const double u = std::abs(a(m, m - 1)) * (std::abs(q) + std::abs(r));
            const double v =
                std::abs(p) * (std::abs(a(m - 1, m - 1)) + std::abs(z) + std::abs(a(m + 1, m + 1)));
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
                const double inv_x = 1.0 / x;
                p *= inv_x;
                q *= inv_x;
                r *= inv_x;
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
              const double inv_s = 1.0 / s, inv_p = 1.0 / p;
              x = p * inv_s;
              y = q * inv_s;
              z = r * inv_s;
              q *= inv_p;
              r *= inv_p;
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
/// Balances a in place (EISPACK balanc without the permutation step; Parlett & Reinsch, Numer.
/// Math. 13 (1969); Press et al., Section 11.5): a diagonal similarity D^-1 a D with powers of 2
/// (exact in floating point) until every row and column have comparable off-diagonal 1-norms.
/// The eigenvalues are unchanged; their rounding errors, ~eps ||D^-1 A D|| cond(lambda), shrink
/// for the badly scaled drive models (entries from 1e-3 to 4e5 in (38)); LAPACK's dgeev (numpy's
/// eigvals) balances the same way. Works for fixed and dynamic sizes. scaling: nullptr, or the n
/// diagonal entries of D (powers of 2, all 1 at first), applied first and updated: along a sweep
/// the previous point's D leaves one confirming sweep instead of several.
template <class Derived>
void balance(Eigen::MatrixBase<Derived>& a, double* scaling = nullptr) {
  const Eigen::Index n = a.rows();
  constexpr double radix = 2.0, radix2 = radix * radix;
  if (scaling) {  // warm start: apply the scaling D of a previous, similar matrix first (exact)
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        if (i != j) a(i, j) *= scaling[j] / scaling[i];
  }
  for (int sweep = 0; sweep < 100; ++sweep) {  // converges in a few sweeps; 100 only bounds it
    bool done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) {
          c += std::abs(a(j, i));
          r += std::abs(a(i, j));
        }
      if (c == 0.0 || r == 0.0 || !std::isfinite(c + r)) continue;
      const double sum = c + r;
      double f = 1.0, g = r / radix;
      while (c < g) {
        f *= radix;
        c *= radix2;
      }
      g = r * radix;
      while (c > g) {
        f /= radix;
        c /= radix2;
      }
      if ((c + r) / f < 0.95 * sum) {
        done = false;
        a.row(i) *= 1.0 / f;
        a.col(i) *= f;
        if (scaling) scaling[i] *= f;
      }
    }
    if (done) break;
  }
}

/// Reduces a to upper Hessenberg form in place by Householder reflections (Golub & Van Loan,
/// "Matrix Computations", 4th ed., Algorithms 5.1.1 and 7.4.2), written out for fixed N: the same
/// orthogonal similarity as Eigen::HessenbergDecomposition without its general blocked machinery
/// (about twice as fast at N = 5). Entries below the subdiagonal are set to zero.
template <int N>
void householder_hessenberg(Eigen::Matrix<double, N, N>& a) {
  for (int k = 0; k + 2 < N; ++k) {
    double sigma = 0.0;
    for (int i = k + 2; i < N; ++i) sigma += a(i, k) * a(i, k);
    if (sigma == 0.0) continue;  // column already reduced
    const double x0 = a(k + 1, k);
    const double mu = std::sqrt(x0 * x0 + sigma);
    const double v0 = x0 <= 0.0 ? x0 - mu : -sigma / (x0 + mu);  // cancellation-free
    const double tau = 2.0 * v0 * v0 / (sigma + v0 * v0);
    double v[N] = {};
    v[k + 1] = 1.0;
    const double inv_v0 = 1.0 / v0;
    for (int i = k + 2; i < N; ++i) v[i] = a(i, k) * inv_v0;
    // P = I - tau v v^T maps column k below the diagonal to mu e_1.
    a(k + 1, k) = mu;
    for (int i = k + 2; i < N; ++i) a(i, k) = 0.0;
    // Loops ordered for the column-major storage (inner loops run down a column).
    for (int j = k + 1; j < N; ++j) {  // from the left: rows k+1.., columns k+1..
      double t = 0.0;
      for (int i = k + 1; i < N; ++i) t += v[i] * a(i, j);
      t *= tau;
      for (int i = k + 1; i < N; ++i) a(i, j) -= t * v[i];
    }
    double w[N] = {};  // from the right: every row, columns k+1..: w = tau a v, a -= w v^T
    for (int j = k + 1; j < N; ++j)
      for (int i = 0; i < N; ++i) w[i] += a(i, j) * v[j];
    for (int j = k + 1; j < N; ++j) {
      const double vj = tau * v[j];
      for (int i = 0; i < N; ++i) a(i, j) -= w[i] * vj;
    }
  }
}

/// Balancing, Householder Hessenberg reduction and hqr of a small real matrix (file comment),
/// unsorted, into out; false when the iteration did not converge in 30 steps per eigenvalue (never
/// seen on the drive models; core::eigenvalues<N>() then falls back to Eigen::EigenSolver).
/// hint: nullptr or N shift hints. No input checks (the caller owns the matrix; a non-finite
/// entry makes it return false).
/// scaling: nullptr or the balancing scaling of a previous, similar matrix (balance()), updated.
template <int N>
bool small_eigenvalues(const Eigen::Matrix<double, N, N>& A, Eigen::Matrix<std::complex<double>, N, 1>& out,
                       const std::complex<double>* hint = nullptr, double* scaling = nullptr) {
  static_assert(N > 0, "small_eigenvalues<N>: N must be a positive compile-time size");
  Eigen::Matrix<double, N, N> H = A;
  if constexpr (N >= 2) balance(H, scaling);
  if constexpr (N >= 3) householder_hessenberg<N>(H);
  return hqr_eigenvalues<N>(H, out, hint);
}

}  // namespace detail

}  // namespace obstab::core
