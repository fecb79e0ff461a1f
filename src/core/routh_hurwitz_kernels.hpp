#pragma once
// The Routh-Hurwitz kernels and the definitions of the templates of
// include/obstab/core/routh_hurwitz.hpp (method: the comment there). Private to the library: the
// sources that call the verdicts in inner loops (src/pmsm/analysis.cpp) include this header so
// that the kernels are inlined; everything else uses the instantiations of
// src/core/routh_hurwitz.cpp (N = 1 ... 6).
//
// The kernels work on plain row-major arrays with every loop bound a compile-time constant, so
// that the compiler unrolls them completely for the sizes here (N <= 8); about twice as fast as
// the same loops on Eigen matrices (measured on (38) and (39), tests/bench). Two matrices share
// the recurrence and the Routh array in the lanes of one SSE2 register (detail::Pair, a GCC/Clang
// vector extension).
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstring>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "obstab/core/eigen.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/stability.hpp"

namespace obstab::core {

namespace detail {

template <int N>
using Square = double[N][N];

/// Elimination Hessenberg reduction (see elimination_hessenberg) of h in place; the entries below
/// the subdiagonal are left holding the multipliers.
template <int N>
inline void elimination_hessenberg_rows(Square<N>& h) {
#pragma GCC unroll 8
  for (int m = 1; m < N - 1; ++m) {
    int piv = m;
    double x = std::abs(h[m][m - 1]);
#pragma GCC unroll 8
    for (int j = m + 1; j < N; ++j) {
      const double v = std::abs(h[j][m - 1]);
      if (v > x) {
        x = v;
        piv = j;
      }
    }
    if (piv != m) {
#pragma GCC unroll 8
      for (int j = m - 1; j < N; ++j) std::swap(h[piv][j], h[m][j]);
#pragma GCC unroll 8
      for (int j = 0; j < N; ++j) std::swap(h[j][piv], h[j][m]);
    }
    if (x != 0.0) {
      const double inv_x = 1.0 / h[m][m - 1];  // one division per column
#pragma GCC unroll 8
      for (int i = m + 1; i < N; ++i) {
        const double y = h[i][m - 1] * inv_x;  // y = 0: the updates below change nothing
        h[i][m - 1] = y;
#pragma GCC unroll 8
        for (int j = m; j < N; ++j) h[i][j] -= y * h[m][j];
#pragma GCC unroll 8
        for (int j = 0; j < N; ++j) h[j][m] += y * h[j][i];
      }
    }
  }
}

// Lanes: the recurrence and the Routh array below run on one matrix (V = double) or on two at
// once (V = Pair, two doubles in one SSE2 register, a GCC/Clang vector extension): two grid points
// of a scan share every instruction (docs/performance.md has the measured speed).
typedef double Pair __attribute__((vector_size(16)));

template <class V>
struct LaneOps;
template <>
struct LaneOps<double> {
  static constexpr int lanes = 1;
  static double splat(double x) { return x; }
  static double abs(double x) { return std::abs(x); }
  static double get(double x, int) { return x; }
  template <int N>
  static double load(const Square<N>* h, int i, int j) {
    return h[0][i][j];
  }
};
template <>
struct LaneOps<Pair> {
  static constexpr int lanes = 2;
  static Pair splat(double x) { return Pair{x, x}; }
  static Pair abs(Pair x) {  // clear the sign bits
    typedef long long Bits __attribute__((vector_size(16)));
    const Bits mask = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
    return reinterpret_cast<Pair>(reinterpret_cast<Bits>(x) & mask);
  }
  static double get(Pair x, int l) { return x[l]; }
  template <int N>
  static Pair load(const Square<N>* h, int i, int j) {
    return Pair{h[0][i][j], h[1][i][j]};
  }
};

/// The recurrence of routh_hurwitz.hpp's file comment on the upper Hessenberg parts of
/// h[0..lanes): coefficients a[k] and magnitudes mag[k], descending (a[0] = 1).
template <int N, class V>
inline void hessenberg_characteristic_polynomial_lanes(const Square<N>* h, V (&a)[N + 1], V (&mag)[N + 1]) {
  using L = LaneOps<V>;
  // p[k][j]: coefficient of s^j of p_k (ascending, p_k monic); q likewise for |H|. Only the
  // entries j <= k are written and read.
  V p[N + 1][N + 1], q[N + 1][N + 1];
  const V one = L::splat(1.0);
  p[0][0] = one;
  q[0][0] = one;
#pragma GCC unroll 8
  for (int k = 1; k <= N; ++k) {
    // (s - h_kk) p_{k-1}
    const V hkk = L::template load<N>(h, k - 1, k - 1), ahkk = L::abs(hkk);
    p[k][0] = -hkk * p[k - 1][0];
    q[k][0] = ahkk * q[k - 1][0];
#pragma GCC unroll 8
    for (int j = 1; j < k; ++j) {
      p[k][j] = p[k - 1][j - 1] - hkk * p[k - 1][j];
      q[k][j] = q[k - 1][j - 1] + ahkk * q[k - 1][j];
    }
    p[k][k] = one;
    q[k][k] = one;
    // - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}
    V prod = one;
#pragma GCC unroll 8
    for (int i = k - 1; i >= 1; --i) {
      prod *= L::template load<N>(h, i, i - 1);  // h_{i+1,i} in 1-based indices
      const V c = L::template load<N>(h, i - 1, k - 1) * prod, ca = L::abs(c);
#pragma GCC unroll 8
      for (int j = 0; j <= i - 1; ++j) {
        p[k][j] -= c * p[i - 1][j];
        q[k][j] += ca * q[i - 1][j];
      }
    }
  }
#pragma GCC unroll 8
  for (int k = 0; k <= N; ++k) {
    a[k] = p[N][N - k];
    mag[k] = q[N][N - k];
  }
}

/// One matrix: the recurrence into arrays.
template <int N>
inline void hessenberg_characteristic_polynomial_rows(const Square<N>& h, std::array<double, N + 1>& a,
                                                      std::array<double, N + 1>& mag) {
  double av[N + 1], mv[N + 1];
  hessenberg_characteristic_polynomial_lanes<N, double>(&h, av, mv);
  for (int k = 0; k <= N; ++k) {
    a[k] = av[k];
    mag[k] = mv[k];
  }
}

/// 2^-e for |x| in [2^e, 2^(e+1)), x normal (so x 2^-e in [1, 2)): read off the exponent bits, no
/// library call. Zero and subnormal x give 2^1023 (the callers test such entries inconclusive).
inline double inverse_binade(double x) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint64_t biased = (bits >> 52) & 0x7ffu;  // 1..2046 for normal x, 0 for 0/subnormal
  const std::uint64_t out_bits = (2046u - std::min<std::uint64_t>(biased, 2046u)) << 52;
  double out = 0.0;
  std::memcpy(&out, &out_bits, sizeof out);
  return out;
}

/// 2^e for |x| in [2^e, 2^(e+1)), x finite and normal.
inline double binade(double x) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint64_t out_bits = bits & (std::uint64_t{0x7ff} << 52);
  double out = 0.0;
  std::memcpy(&out, &out_bits, sizeof out);
  return out;
}

/// First column of the Routh array of a (coefficients) with magnitudes mag (routh_hurwitz.hpp,
/// steps 3-4): r[k] and m[k] for rows k = 0..N, in lanes. Instead of dividing row k+1 by the pivot
/// r_k[0], it is multiplied by the power of two s_k = inverse_binade(r_k[0]), a positive factor in
/// (1/(2|r_k[0]|), 1/|r_k[0]|]: signs and every ratio |r| / m within a row are those of the
/// divided array (the magnitudes carry the same factor), and no division sits on the chain from
/// row to row. A zero pivot makes the later rows meaningless (inf or NaN); such a column is
/// inconclusive for every eta.
template <int N, class V>
inline void routh_first_column_lanes(const V (&a)[N + 1], const V (&mag)[N + 1], V (&r)[N + 1],
                                     V (&m)[N + 1]) {
  using L = LaneOps<V>;
  constexpr int W = N / 2 + 1;  // row width
  const V zero = L::splat(0.0);
  V r0[W], r1[W], m0[W], m1[W];
#pragma GCC unroll 8
  for (int j = 0; j < W; ++j) {
    r0[j] = 2 * j <= N ? a[2 * j] : zero;
    m0[j] = 2 * j <= N ? mag[2 * j] : zero;
    r1[j] = 2 * j + 1 <= N ? a[2 * j + 1] : zero;
    m1[j] = 2 * j + 1 <= N ? mag[2 * j + 1] : zero;
  }
  r[0] = r0[0];
  m[0] = m0[0];
#pragma GCC unroll 8
  for (int k = 1; k <= N; ++k) {
    r[k] = r1[0];
    m[k] = m1[0];
    if (k == N) break;
    // row k+1 from rows k-1 (r0) and k (r1), times s; the magnitude formula of routh_hurwitz.hpp
    // times |r_k[0]| s (its last term keeps the exact 1 / |r_k[0]|: off the critical path)
    const V piv = r1[0], apiv = L::abs(piv), ainv = L::splat(1.0) / apiv;
    V s;
    if constexpr (L::lanes == 1) {
      s = inverse_binade(piv);
    } else {
      s = V{inverse_binade(L::get(piv, 0)), inverse_binade(L::get(piv, 1))};
    }
    V r2[W], m2[W];
#pragma GCC unroll 8
    for (int j = 0; j + 1 < W; ++j) {
      const V num = piv * r0[j + 1] - r0[0] * r1[j + 1];
      r2[j] = num * s;
      m2[j] = s * (apiv * m0[j + 1] + m1[0] * L::abs(r0[j + 1]) + L::abs(r0[0]) * m1[j + 1] +
                   m0[0] * L::abs(r1[j + 1]) + L::abs(num) * ainv * m1[0]);
    }
    r2[W - 1] = zero;
    m2[W - 1] = zero;
#pragma GCC unroll 8
    for (int j = 0; j < W; ++j) {
      r0[j] = r1[j];
      m0[j] = m1[j];
      r1[j] = r2[j];
      m1[j] = m2[j];
    }
  }
}

/// One polynomial: the first column into arrays.
template <int N>
inline void routh_first_column(const CharacteristicPolynomial<N>& poly, std::array<double, N + 1>& r,
                               std::array<double, N + 1>& m) {
  double a[N + 1], mag[N + 1], rv[N + 1], mv[N + 1];
  for (int k = 0; k <= N; ++k) {
    a[k] = poly.a[k];
    mag[k] = poly.m[k];
  }
  routh_first_column_lanes<N, double>(a, mag, rv, mv);
  for (int k = 0; k <= N; ++k) {
    r[k] = rv[k];
    m[k] = mv[k];
  }
}

/// Sign changes of a first column r (magnitudes m) when every entry passes |r| > eta m (and
/// r_0 > 0), else -1.
template <int N>
inline int column_sign_changes(const double* r, const double* m, double eta) {
  bool conclusive = r[0] > 0.0;
  int changes = 0;
#pragma GCC unroll 8
  for (int k = 0; k <= N; ++k) {
    conclusive &= std::abs(r[k]) > eta * m[k];  // false for NaN
    if (k > 0) changes += (r[k] > 0.0) != (r[k - 1] > 0.0);
  }
  return conclusive ? changes : -1;
}

/// Sign changes of the first column of poly when conclusive for eta, else -1.
template <int N>
inline int routh_sign_changes(const CharacteristicPolynomial<N>& poly, double eta) {
  std::array<double, N + 1> r, m;
  routh_first_column<N>(poly, r, m);
  return column_sign_changes<N>(r.data(), m.data(), eta);
}

}  // namespace detail

template <int N>
CharacteristicPolynomial<N> hessenberg_characteristic_polynomial(const Eigen::Matrix<double, N, N>& H) {
  double h[N][N];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) h[i][j] = H(i, j);
  CharacteristicPolynomial<N> out;
  detail::hessenberg_characteristic_polynomial_rows<N>(h, out.a, out.m);
  return out;
}

template <int N>
void elimination_hessenberg(Eigen::Matrix<double, N, N>& a) {
  double h[N][N];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) h[i][j] = a(i, j);
  detail::elimination_hessenberg_rows<N>(h);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) a(i, j) = h[i][j];
}

template <int N>
CharacteristicPolynomial<N> characteristic_polynomial(const Eigen::Matrix<double, N, N>& A,
                                                      double scale_inv) {
  double h[N][N];
#pragma GCC unroll 8
  for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) h[i][j] = A(i, j) * scale_inv;
  if constexpr (N > 2) detail::elimination_hessenberg_rows<N>(h);
  CharacteristicPolynomial<N> out;
  detail::hessenberg_characteristic_polynomial_rows<N>(h, out.a, out.m);
  return out;
}

template <int N>
RouthHurwitzResult routh_hurwitz(const CharacteristicPolynomial<N>& poly, double eta) {
  std::array<double, N + 1> r, m;
  detail::routh_first_column<N>(poly, r, m);
  RouthHurwitzResult res;
  res.min_relative_entry = INFINITY;
  bool conclusive = r[0] > 0.0;
  for (int k = 0; k <= N; ++k) {
    const double rel = m[k] > 0.0 ? std::abs(r[k]) / m[k] : 0.0;
    res.min_relative_entry = std::isnan(rel) ? 0.0 : std::min(res.min_relative_entry, rel);
    conclusive = conclusive && rel > eta;
    if (k > 0) res.right_half_plane_roots += (r[k] > 0.0) != (r[k - 1] > 0.0);
  }
  res.conclusive = conclusive;
  if (!conclusive) res.right_half_plane_roots = 0;
  return res;
}

template <int N>
bool roots_at_least(const CharacteristicPolynomial<N>& poly, double r) {
  double sum = 0.0, rk = 1.0;
#pragma GCC unroll 8
  for (int k = 1; k <= N; ++k) {
    rk *= r;
    sum += std::abs(poly.a[N - k]) * rk;
  }
  return std::abs(poly.a[N]) > (1.0 + 1e-12) * sum;  // false for NaN
}

namespace detail {

/// The power of two 2^(e+1) > max |a_ij| >= 2^e by which A is scaled (routh_hurwitz.hpp, step 1), or 0
/// when max |a_ij| is 0, tiny, huge or not finite (then only eigenvalues decide).
template <int N>
double verdict_scale(const Eigen::Matrix<double, N, N>& A) {
  const double amax = A.cwiseAbs().maxCoeff();  // vectorised; a serial max chain costs ~10 % here
  return amax >= 0x1p-1000 && amax <= 0x1p+1000 ? 2.0 * binade(amax) : 0.0;
}

/// The conditioning threshold eta of routh_hurwitz.hpp (step 5) for poly, the characteristic
/// polynomial of A / scale; 0 when no root bound of the ladder holds.
template <int N>
double conditioning_threshold(const CharacteristicPolynomial<N>& poly, double scale,
                              double marginal_tolerance) {
  const double r1 = 1e3 * marginal_tolerance / 1e-6;  // original units
  const double scale_inv = 1.0 / scale;               // a power of two: r1 f / scale exactly
  for (const double f : {1.0, 1e-1, 1e-2, 1e-3, 1e-4})
    if (roots_at_least<N>(poly, r1 * f * scale_inv))
      return r1 > 0.0 ? std::max(1e-6, 1e3 * marginal_tolerance * std::max(1.0, 1.0 / (r1 * f))) : 1e-6;
  return 0.0;
}

/// The verdict from a conclusive Routh column (sign changes >= 0).
inline FastVerdict routh_hurwitz_verdict(int changes) {
  FastVerdict out;
  out.verdict = changes > 0 ? Verdict::unstable : Verdict::stable;
  out.by_routh_hurwitz = true;
  return out;
}

/// The eigenvalue verdict (classify of eigenvalues<N>) with its alpha and band.
template <int N>
FastVerdict eigenvalue_verdict(const Eigen::Matrix<double, N, N>& A, double marginal_tolerance) {
  const SpectrumVerdict sv = classify_values(eigenvalues<N>(A), marginal_tolerance);
  FastVerdict out;
  out.verdict = sv.verdict;
  out.alpha = sv.max_real_part;
  out.band = sv.threshold;
  return out;
}

}  // namespace detail

template <int N>
FastVerdict stability_verdict(const Eigen::Matrix<double, N, N>& A, double marginal_tolerance) {
  const double scale = detail::verdict_scale<N>(A);
  if (scale > 0.0) {
    const CharacteristicPolynomial<N> poly = characteristic_polynomial<N>(A, 1.0 / scale);
    const double eta = detail::conditioning_threshold<N>(poly, scale, marginal_tolerance);
    if (eta > 0.0) {
      const int changes = detail::routh_sign_changes<N>(poly, eta);
      if (changes >= 0) return detail::routh_hurwitz_verdict(changes);
    }
  }
  return detail::eigenvalue_verdict<N>(A, marginal_tolerance);
}

// The recurrence and the Routh array of both matrices in the two lanes of detail::Pair.
template <int N>
std::array<FastVerdict, 2> stability_verdict_pair(const Eigen::Matrix<double, N, N>& A0,
                                                  const Eigen::Matrix<double, N, N>& A1,
                                                  double marginal_tolerance) {
  const Eigen::Matrix<double, N, N>* A[2] = {&A0, &A1};
  const double scale[2] = {detail::verdict_scale<N>(A0), detail::verdict_scale<N>(A1)};
  if (!(scale[0] > 0.0 && scale[1] > 0.0))
    return {stability_verdict<N>(A0, marginal_tolerance), stability_verdict<N>(A1, marginal_tolerance)};
  double h[2][N][N];
  for (int l = 0; l < 2; ++l) {  // as characteristic_polynomial, per matrix
    const double scale_inv = 1.0 / scale[l];
#pragma GCC unroll 8
    for (int i = 0; i < N; ++i)
#pragma GCC unroll 8
      for (int j = 0; j < N; ++j) h[l][i][j] = (*A[l])(i, j) * scale_inv;
    if constexpr (N > 2) detail::elimination_hessenberg_rows<N>(h[l]);
  }
  using detail::Pair;
  Pair a[N + 1], mag[N + 1], r[N + 1], m[N + 1];
  detail::hessenberg_characteristic_polynomial_lanes<N, Pair>(h, a, mag);
  detail::routh_first_column_lanes<N, Pair>(a, mag, r, m);
  std::array<FastVerdict, 2> out;
  for (int l = 0; l < 2; ++l) {
    CharacteristicPolynomial<N> poly;
    double rl[N + 1], ml[N + 1];
    for (int k = 0; k <= N; ++k) {
      poly.a[k] = a[k][l];
      poly.m[k] = mag[k][l];
      rl[k] = r[k][l];
      ml[k] = m[k][l];
    }
    const double eta = detail::conditioning_threshold<N>(poly, scale[l], marginal_tolerance);
    const int changes = eta > 0.0 ? detail::column_sign_changes<N>(rl, ml, eta) : -1;
    out[l] = changes >= 0 ? detail::routh_hurwitz_verdict(changes)
                          : detail::eigenvalue_verdict<N>(*A[l], marginal_tolerance);
  }
  return out;
}

}  // namespace obstab::core
