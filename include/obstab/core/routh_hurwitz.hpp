#pragma once
// Stability-only verdicts without eigenvalues: characteristic polynomial + Routh-Hurwitz, with a
// fallback to the eigenvalue verdict (stability.hpp, classify) where that is ill-conditioned.
//
// Method (fixed size N, no heap allocation):
//  1. A is scaled by a power of two, s = 2^k in (max |a_ij|, 2 max |a_ij|] (exact: the verdict and
//     every relative quantity are unchanged), and reduced to upper Hessenberg form H (elimination
//     with pivoting, elimination_hessenberg below; Householder reduction gave the same verdicts at
//     twice the cost).
//  2. det(s I - H) by the Hessenberg recurrence (Wilkinson, "The algebraic eigenvalue problem",
//     Ch. 7; 1-based indices):
//       p_0 = 1,  p_k(s) = (s - h_kk) p_{k-1}(s) - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}(s),
//     together with the same recurrence on |h_ij| with every sign +, q_k, which bounds the size of
//     the terms summed into each coefficient.
//  3. Routh array of a_0 s^N + a_1 s^(N-1) + ... + a_N (a_0 = 1): rows r_0 = [a_0 a_2 ...],
//     r_1 = [a_1 a_3 ...], r_{k+1}[j] = (r_k[0] r_{k-1}[j+1] - r_{k-1}[0] r_k[j+1]) / r_k[0]. The number
//     of sign changes in the first column is the number of roots in the open right half plane
//     (Routh's theorem, regular case: no zero in the first column). Computed with each row
//     multiplied by a power of two instead of divided by the pivot (routh_first_column): the same
//     signs and ratios, and no division on the chain from row to row.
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
//     magnitudes is needed: Cauchy's bound on the reversed polynomial, every root has |lambda| > r
//     when |a_N| > sum_{k=1..N} |a_{N-k}| r^k (a root with |lambda| <= r would give
//     |a_N| = |sum_k a_{N-k} lambda^k| <= sum_k |a_{N-k}| r^k; the sharpest bound from the moduli
//     alone, and implied by Fujiwara's). Tested for
//     r = r_1 f, r_1 = 1e3 tau / 1e-6, f = 1, 1e-1, 1e-2, 1e-3, 1e-4 (first that holds), with
//     eta = 1e3 tau max(1, 1/r) (>= 1e-6; 1e-6 ... 1e-2): a conclusive verdict stays three orders
//     of magnitude away from the band. None holds (a root near zero, a_N ~ 0): eigenvalues. (On
//     the 2001-point default grids, Cauchy and the steps of 10 leave 7 instead of 45 (39) points
//     and 5 instead of 13 (38) points to eigenvalues than Fujiwara with f = 1, 1e-2, 1e-4.)
//  Steps 2-4 run on one matrix or, in stability_verdict_pair, on two at once (same operations per
//  matrix, so the same verdicts as two single calls).
//  Inconclusive -> eigenvalues<N>() and classify() (identical to the eigenvalue verdict). Tested
//  against the eigenvalue verdict on random and on near-marginal matrices with fixed seeds
//  (tests/core/test_routh_hurwitz.cpp).
//
// The templates below are compiled into obstab::core for N = 1 ... 6 (explicit instantiations in
// src/core/routh_hurwitz.cpp); the kernels are private to the library.
#include <array>
#include <cmath>

#include <Eigen/Core>

#include "obstab/core/stability.hpp"

namespace obstab::core {

/// Coefficients of det(s I - A), descending: a[0] s^N + a[1] s^(N-1) + ... + a[N], a[0] = 1, and
/// magnitudes m[k] >= the sum of |terms| of a[k] (a conditioning scale, see file comment).
template <int N>
struct CharacteristicPolynomial {
  std::array<double, N + 1> a{};
  std::array<double, N + 1> m{};
};

struct RouthHurwitzResult {
  bool conclusive = false;          ///< every first-column entry passed |r| > eta m
  int right_half_plane_roots = 0;   ///< sign changes in the first column (when conclusive)
  double min_relative_entry = 0.0;  ///< min over the first column of |r_k[0]| / m_k[0]
};

/// A stability verdict and how it was obtained.
struct FastVerdict {
  Verdict verdict = Verdict::stable;
  bool by_routh_hurwitz = false;  ///< false: eigenvalue fallback (classify of eigenvalues<N>)
  /// From the eigenvalue fallback: classify()'s alpha (largest real part) and band m (the
  /// verdict is unstable for alpha > m, stable for alpha < -m); NaN for a Routh-Hurwitz verdict.
  /// stability_scan steers its boundary search with them.
  double alpha = NAN, band = NAN;
};

/// Characteristic polynomial of an upper Hessenberg matrix H (entries below the subdiagonal are
/// ignored), by the recurrence of the file comment.
template <int N>
CharacteristicPolynomial<N> hessenberg_characteristic_polynomial(const Eigen::Matrix<double, N, N>& H);

/// Reduces a to upper Hessenberg form in place by stabilised elementary similarity transforms
/// (Gaussian elimination with row/column interchanges, EISPACK elmhes; Press et al., "Numerical
/// Recipes", 2nd ed., Section 11.5): about half the work of Householder reduction and stable in
/// practice; the entries below the subdiagonal are left holding the multipliers. Growth of the
/// entries would show in the magnitudes m of the characteristic polynomial (and make the
/// Routh-Hurwitz verdict inconclusive), so the verdict does not rely on it being small.
template <int N>
void elimination_hessenberg(Eigen::Matrix<double, N, N>& a);

/// Characteristic polynomial of scale_inv A via its Hessenberg form (scale_inv a power of two
/// keeps it exact).
template <int N>
CharacteristicPolynomial<N> characteristic_polynomial(const Eigen::Matrix<double, N, N>& A,
                                                      double scale_inv = 1.0);

/// Routh-Hurwitz test of a[0] s^N + ... + a[N] (a[0] > 0) with magnitudes m (file comment), for
/// the conditioning threshold eta (> 0). Allocation-free.
template <int N>
RouthHurwitzResult routh_hurwitz(const CharacteristicPolynomial<N>& poly, double eta);

/// true when every root of poly has |lambda| > r (Cauchy's bound on the reversed polynomial, file
/// comment, step 5); r >= 0. A margin of 1e-12 covers the rounding of the sum.
template <int N>
bool roots_at_least(const CharacteristicPolynomial<N>& poly, double r);

/// The verdict of classify(eigenvalues(A), marginal_tolerance), by Routh-Hurwitz where that is
/// conclusive (file comment) and by eigenvalues otherwise. A must be finite (not checked).
template <int N>
FastVerdict stability_verdict(const Eigen::Matrix<double, N, N>& A, double marginal_tolerance = 1e-9);

/// stability_verdict of A0 and of A1 (identical results), the recurrence and the Routh array of
/// both computed together: for scans over neighbouring points.
template <int N>
std::array<FastVerdict, 2> stability_verdict_pair(const Eigen::Matrix<double, N, N>& A0,
                                                  const Eigen::Matrix<double, N, N>& A1,
                                                  double marginal_tolerance = 1e-9);

}  // namespace obstab::core
