#pragma once
// Stability-only verdicts without eigenvalues: characteristic polynomial + Routh-Hurwitz, with a
// fallback to the eigenvalue verdict (stability.hpp, classify) where that is ill-conditioned.
//
// Method (fixed size N, no heap allocation):
//  1. A is scaled by a power of two, s = 2^k ~ max |a_ij| (exact: the verdict and every relative
//     quantity are unchanged), and reduced to upper Hessenberg form H (elimination with pivoting,
//     elimination_hessenberg below; Householder reduction gave the same verdicts at twice the cost).
//  2. det(s I - H) by the Hessenberg recurrence (Wilkinson, "The algebraic eigenvalue problem",
//     Ch. 7; 1-based indices):
//       p_0 = 1,  p_k(s) = (s - h_kk) p_{k-1}(s) - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}(s),
//     together with the same recurrence on |h_ij| with every sign +, q_k, which bounds the size of
//     the terms summed into each coefficient.
//  3. Routh array of a_0 s^N + a_1 s^(N-1) + ... + a_N (a_0 = 1): rows r_0 = [a_0 a_2 ...],
//     r_1 = [a_1 a_3 ...], r_{k+1}[j] = (r_k[0] r_{k-1}[j+1] - r_{k-1}[0] r_k[j+1]) / r_k[0]. The number
//     of sign changes in the first column is the number of roots in the open right half plane
//     (Routh's theorem, regular case: no zero in the first column).
//  4. Conditioning: alongside each entry a magnitude m (the q_k for rows 0 and 1; then the same
//     formula on magnitudes, m_{k+1}[j] = (|r_k[0]| m_{k-1}[j+1] + m_k[0] |r_{k-1}[j+1]| +
//     |r_{k-1}[0]| m_k[j+1] + m_{k-1}[0] |r_k[j+1]|) / |r_k[0]| + |r_{k+1}[j]| m_k[0] / |r_k[0]|, a
//     first-order bound of how coefficient perturbations propagate). The verdict is *conclusive*
//     when every first-column entry satisfies |r_k[0]| > eta m_k[0]. A root on the imaginary axis
//     makes a Hurwitz determinant (hence a first-column entry) vanish, so a root near the axis
//     shows up as a small |r_k[0]| / m_k[0]; the rounding error of an entry is O(eps m), so with
//     eta >= 1e-6 a conclusive sign cannot be a rounding artefact.
//  5. classify() calls an eigenvalue marginal when |Re| <= tau max(1, |lambda|) (tau the marginal
//     tolerance): a relative band tau for |lambda| >= 1 but an absolute band tau below, i.e. a
//     relative band tau / |lambda| for small eigenvalues. Small roots can be small structurally
//     (products of small gains, no cancellation, so step 4 does not see them: the double zero
//     eigenvalue of (39) at |omega| -> omega_Delta is an example), so a lower bound r on the root
//     magnitudes is needed: Fujiwara's bound on the reversed polynomial, |lambda| >= r holds when
//     |a_{N-k} / a_N| <= (2 r)^-k for k = 1..N-1 and |a_0 / a_N| / 2 <= (2 r)^-N. Tested for
//     r = r_1 = 1e3 tau / 1e-6, r_1 1e-2, r_1 1e-4 (first that holds), with
//     eta = 1e3 tau max(1, 1/r) (>= 1e-6; 1e-6, 1e-4, 1e-2): a conclusive verdict stays three
//     orders of magnitude away from the band. None holds (a root near zero, a_N ~ 0): eigenvalues.
//  Inconclusive -> eigenvalues<N>() and classify() (identical to the eigenvalue verdict). Tested
//  against the eigenvalue verdict on random and on near-marginal matrices with fixed seeds
//  (tests/core/test_routh_hurwitz.cpp).
#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <complex>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "obstab/core/eigen.hpp"
#include "obstab/core/stability.hpp"

namespace obstab::core {

/// Coefficients of det(s I - A), descending: a[0] s^N + a[1] s^(N-1) + ... + a[N], a[0] = 1, and
/// magnitudes m[k] >= the sum of |terms| of a[k] (a conditioning scale, see file comment).
template <int N>
struct CharacteristicPolynomial {
  std::array<double, N + 1> a{};
  std::array<double, N + 1> m{};
};

/// Characteristic polynomial of an upper Hessenberg matrix H (entries below the subdiagonal are
/// ignored), by the recurrence of the file comment.
template <int N>
CharacteristicPolynomial<N> hessenberg_characteristic_polynomial(const Eigen::Matrix<double, N, N>& H) {
  // p[k][j]: coefficient of s^j of p_k (ascending); q likewise for |H|.
  std::array<std::array<double, N + 1>, N + 1> p{}, q{};
  p[0][0] = 1.0;
  q[0][0] = 1.0;
  for (int k = 1; k <= N; ++k) {
    const double hkk = H(k - 1, k - 1);
    // (s - h_kk) p_{k-1}
    for (int j = 0; j <= k; ++j) {
      const double shift = j >= 1 ? p[k - 1][j - 1] : 0.0;
      const double own = j <= k - 1 ? p[k - 1][j] : 0.0;
      p[k][j] = shift - hkk * own;
      const double qs = j >= 1 ? q[k - 1][j - 1] : 0.0;
      const double qo = j <= k - 1 ? q[k - 1][j] : 0.0;
      q[k][j] = qs + std::abs(hkk) * qo;
    }
    // - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}
    double prod = 1.0;
    for (int i = k - 1; i >= 1; --i) {
      prod *= H(i, i - 1);  // h_{i+1,i} in 1-based indices
      const double c = H(i - 1, k - 1) * prod;
      const double ca = std::abs(c);
      for (int j = 0; j <= i - 1; ++j) {
        p[k][j] -= c * p[i - 1][j];
        q[k][j] += ca * q[i - 1][j];
      }
    }
  }
  CharacteristicPolynomial<N> out;
  for (int k = 0; k <= N; ++k) {
    out.a[k] = p[N][N - k];
    out.m[k] = q[N][N - k];
  }
  return out;
}

/// Reduces a to upper Hessenberg form in place by stabilised elementary similarity transforms
/// (Gaussian elimination with row/column interchanges, EISPACK elmhes; Press et al., "Numerical
/// Recipes", 2nd ed., Section 11.5): about half the work of Householder reduction and stable in
/// practice; the entries below the subdiagonal are left holding the multipliers. Growth of the
/// entries would show in the magnitudes m of the characteristic polynomial (and make the
/// Routh-Hurwitz verdict inconclusive), so the verdict does not rely on it being small.
template <int N>
void elimination_hessenberg(Eigen::Matrix<double, N, N>& a) {
  for (int m = 1; m < N - 1; ++m) {
    double x = 0.0;
    int piv = m;
    for (int j = m; j < N; ++j)
      if (std::abs(a(j, m - 1)) > std::abs(x)) {
        x = a(j, m - 1);
        piv = j;
      }
    if (piv != m) {
      for (int j = m - 1; j < N; ++j) std::swap(a(piv, j), a(m, j));
      for (int j = 0; j < N; ++j) std::swap(a(j, piv), a(j, m));
    }
    if (x != 0.0) {
      const double inv_x = 1.0 / x;  // one division per column
      for (int i = m + 1; i < N; ++i) {
        double y = a(i, m - 1);
        if (y != 0.0) {
          y *= inv_x;
          a(i, m - 1) = y;
          for (int j = m; j < N; ++j) a(i, j) -= y * a(m, j);
          for (int j = 0; j < N; ++j) a(j, m) += y * a(j, i);
        }
      }
    }
  }
}

/// Characteristic polynomial of a general real matrix via its Hessenberg form (no scaling).
template <int N>
CharacteristicPolynomial<N> characteristic_polynomial(const Eigen::Matrix<double, N, N>& A) {
  if constexpr (N <= 2) {
    return hessenberg_characteristic_polynomial<N>(A);
  } else {
    Eigen::Matrix<double, N, N> H = A;
    elimination_hessenberg<N>(H);
    return hessenberg_characteristic_polynomial<N>(H);
  }
}

struct RouthHurwitzResult {
  bool conclusive = false;          ///< every first-column entry passed |r| > eta m
  int right_half_plane_roots = 0;   ///< sign changes in the first column (when conclusive)
  double min_relative_entry = 0.0;  ///< min over the first column of |r_k[0]| / m_k[0]
};

/// Routh-Hurwitz test of a[0] s^N + ... + a[N] (a[0] > 0) with magnitudes m (file comment), for
/// the conditioning threshold eta (> 0). Allocation-free.
template <int N>
RouthHurwitzResult routh_hurwitz(const CharacteristicPolynomial<N>& poly, double eta) {
  constexpr int W = N / 2 + 1;  // row width
  std::array<double, W> r0{}, r1{}, m0{}, m1{};
  for (int j = 0; j < W; ++j) {
    if (2 * j <= N) {
      r0[j] = poly.a[2 * j];
      m0[j] = poly.m[2 * j];
    }
    if (2 * j + 1 <= N) {
      r1[j] = poly.a[2 * j + 1];
      m1[j] = poly.m[2 * j + 1];
    }
  }
  RouthHurwitzResult res;
  res.min_relative_entry = INFINITY;
  const auto check = [&](double r, double m) {
    const double rel = m > 0.0 ? std::abs(r) / m : 0.0;
    res.min_relative_entry = std::min(res.min_relative_entry, rel);
    return rel > eta;
  };
  if (!(r0[0] > 0.0) || !check(r0[0], m0[0])) return res;
  int changes = 0;
  double prev_sign = 1.0;
  for (int k = 1; k <= N; ++k) {
    // r1 is row k; check its first entry
    if (!check(r1[0], m1[0])) return res;
    const double sgn = r1[0] > 0.0 ? 1.0 : -1.0;
    if (sgn != prev_sign) ++changes;
    prev_sign = sgn;
    if (k == N) break;
    // next row from r0 (row k-1) and r1 (row k)
    std::array<double, W> r2{}, m2{};
    const double piv = r1[0], inv = 1.0 / piv, ainv = std::abs(inv);  // one division per row
    for (int j = 0; j + 1 < W; ++j) {
      const double v = (piv * r0[j + 1] - r0[0] * r1[j + 1]) * inv;
      r2[j] = v;
      m2[j] = (std::abs(piv) * m0[j + 1] + m1[0] * std::abs(r0[j + 1]) + std::abs(r0[0]) * m1[j + 1] +
               m0[0] * std::abs(r1[j + 1]) + std::abs(v) * m1[0]) * ainv;
    }
    r0 = r1;
    m0 = m1;
    r1 = r2;
    m1 = m2;
  }
  res.conclusive = true;
  res.right_half_plane_roots = changes;
  return res;
}

/// A stability verdict and how it was obtained.
struct FastVerdict {
  Verdict verdict = Verdict::stable;
  bool by_routh_hurwitz = false;  ///< false: eigenvalue fallback (classify of eigenvalues<N>)
};

/// true when every root of poly has |lambda| >= r (Fujiwara's bound on the reversed polynomial,
/// file comment, step 5); r >= 0.
template <int N>
bool roots_at_least(const CharacteristicPolynomial<N>& poly, double r) {
  const double aN = std::abs(poly.a[N]);
  if (!(aN > 0.0)) return false;
  const double q = 1.0 / (2.0 * r);  // (2 r)^-1, inf for r = 0
  double bound = aN;
  for (int k = 1; k <= N; ++k) {
    bound *= q;
    const double c = k < N ? std::abs(poly.a[N - k]) : 0.5 * std::abs(poly.a[0]);
    if (!(c <= bound)) return false;
  }
  return true;
}

/// The verdict of classify(eigenvalues(A), marginal_tolerance), by Routh-Hurwitz where that is
/// conclusive (file comment) and by eigenvalues otherwise. A must be finite (not checked).
template <int N>
FastVerdict stability_verdict(const Eigen::Matrix<double, N, N>& A, double marginal_tolerance = 1e-9) {
  FastVerdict out;
  const double amax = A.cwiseAbs().maxCoeff();
  if (amax > 0.0) {
    int e = 0;
    std::frexp(amax, &e);
    const double scale = std::ldexp(1.0, e);
    const Eigen::Matrix<double, N, N> As = A * (1.0 / scale);  // exact power-of-two scaling
    const CharacteristicPolynomial<N> poly = characteristic_polynomial<N>(As);
    // Root-magnitude bound r (original units) -> conditioning threshold eta (file comment, 5).
    const double r1 = 1e3 * marginal_tolerance / 1e-6;
    double eta = 0.0;
    for (const double f : {1.0, 1e-2, 1e-4}) {
      if (roots_at_least<N>(poly, r1 * f / scale)) {
        eta = r1 > 0.0 ? std::max(1e-6, 1e3 * marginal_tolerance * std::max(1.0, 1.0 / (r1 * f))) : 1e-6;
        break;
      }
    }
    if (eta > 0.0) {
      const RouthHurwitzResult rh = routh_hurwitz<N>(poly, eta);
      if (rh.conclusive) {
        out.verdict = rh.right_half_plane_roots > 0 ? Verdict::unstable : Verdict::stable;
        out.by_routh_hurwitz = true;
        return out;
      }
    }
  }
  out.verdict = classify_values(eigenvalues<N>(A), marginal_tolerance).verdict;
  return out;
}

}  // namespace obstab::core
