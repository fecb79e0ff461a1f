// Tests of include/obstab/core/routh_hurwitz.hpp and core/scan.hpp: the Routh-Hurwitz verdict
// equals the eigenvalue verdict (classify) on random and near-marginal matrices (fixed seeds), the
// characteristic polynomial is that of the eigenvalues, and the streaming scan finds the same
// intervals as stability_intervals().
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/LU>

#include "obstab/constants.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/scan.hpp"
#include "obstab/core/stability.hpp"

using namespace obstab::core;

namespace {

// Coefficients of prod (s - lambda_i), descending (complex arithmetic, real parts kept).
template <int N>
std::array<double, N + 1> poly_from_roots(const Eigen::Matrix<std::complex<double>, N, 1>& l) {
  std::array<std::complex<double>, N + 1> c{};
  c[0] = 1.0;
  for (int k = 0; k < N; ++k)
    for (int j = k + 1; j >= 1; --j) c[j] -= l(k) * c[j - 1];
  std::array<double, N + 1> out{};
  for (int j = 0; j <= N; ++j) out[j] = c[j].real();
  return out;
}

// Random real matrix with prescribed eigenvalues: block diagonal (pairs as [[r, w], [-w, r]])
// under a random similarity T with condition number kept moderate (T = I + 0.5 G / sqrt(N)).
template <int N>
Eigen::Matrix<double, N, N> with_spectrum(std::mt19937& rng,
                                          const std::vector<std::complex<double>>& pairs_and_reals) {
  Eigen::Matrix<double, N, N> D = Eigen::Matrix<double, N, N>::Zero();
  int k = 0;
  for (const auto& l : pairs_and_reals) {
    if (l.imag() != 0.0) {
      D(k, k) = l.real();
      D(k + 1, k + 1) = l.real();
      D(k, k + 1) = l.imag();
      D(k + 1, k) = -l.imag();
      k += 2;
    } else {
      D(k, k) = l.real();
      k += 1;
    }
  }
  REQUIRE(k == N);
  std::normal_distribution<double> g;
  Eigen::Matrix<double, N, N> T = Eigen::Matrix<double, N, N>::Identity();
  for (int i = 0; i < N * N; ++i) T.data()[i] += 0.5 * g(rng) / std::sqrt(double(N));
  return T * D * T.inverse();
}

template <int N>
void check_random_verdicts(std::mt19937& rng, int samples, std::size_t& by_rh, std::size_t& total) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> scale_exp(-3.0, 4.0);
  for (int s = 0; s < samples; ++s) {
    Eigen::Matrix<double, N, N> A;
    for (int i = 0; i < N * N; ++i) A.data()[i] = g(rng);
    A -= Eigen::Matrix<double, N, N>::Identity() * (1.2 * std::sqrt(double(N)) * std::abs(g(rng)));
    A *= std::pow(10.0, scale_exp(rng));  // 1e-3 .. 1e4: the scales of the drive models
    const Verdict expected = classify_values(eigenvalues(Eigen::MatrixXd(A))).verdict;  // Eigen::EigenSolver
    const FastVerdict fast = stability_verdict<N>(A);
    INFO("N = " << N << ", sample " << s << "\n" << A);
    REQUIRE(fast.verdict == expected);
    by_rh += fast.by_routh_hurwitz;
    ++total;
  }
}

template <int N>
void check_near_marginal(std::mt19937& rng, std::size_t& fallbacks, std::size_t& total) {
  std::uniform_real_distribution<double> u(0.5, 2.0);
  std::uniform_int_distribution<int> sgn(0, 1);
  for (double delta : {0.0, 1e-15, 1e-13, 1e-11, 1e-10, 2e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3}) {
    for (int s = 0; s < 40; ++s) {
      const double scale = std::pow(10.0, u(rng) * 2.0 - 1.0);  // 0.1 .. 1000
      // rightmost eigenvalue(s): a pair w (+-) j w' or a real root, with Re = +-delta |lambda|
      const bool pair = (s % 2 == 0);
      const double sign = sgn(rng) ? 1.0 : -1.0;
      std::vector<std::complex<double>> spec;
      int used = 0;
      if (pair) {
        const double w = scale * u(rng);
        spec.emplace_back(sign * delta * w, w);
        used = 2;
      } else {
        const double r = scale * u(rng);
        spec.emplace_back(sign * delta * r, 0.0);
        used = 1;
      }
      while (used < N) {
        if (N - used >= 2 && s % 3 != 0) {
          spec.emplace_back(-scale * u(rng), scale * u(rng));
          used += 2;
        } else {
          spec.emplace_back(-scale * u(rng), 0.0);
          used += 1;
        }
      }
      const Eigen::Matrix<double, N, N> A = with_spectrum<N>(rng, spec);
      const Verdict expected =
          classify_values(eigenvalues(Eigen::MatrixXd(A))).verdict;  // Eigen::EigenSolver
      const FastVerdict fast = stability_verdict<N>(A);
      INFO("N = " << N << ", delta = " << delta << ", pair = " << pair << ", sign = " << sign);
      REQUIRE(fast.verdict == expected);
      fallbacks += !fast.by_routh_hurwitz;
      ++total;
    }
  }
}

}  // namespace

TEST_CASE("the Hessenberg characteristic polynomial has the eigenvalues as roots", "[core][routh]") {
  std::mt19937 rng{42};
  std::normal_distribution<double> g;
  for (int s = 0; s < 200; ++s) {
    Eigen::Matrix<double, 6, 6> A;
    for (int i = 0; i < 36; ++i) A.data()[i] = g(rng);
    const CharacteristicPolynomial<6> p = characteristic_polynomial<6>(A);
    const auto ref =
        poly_from_roots<6>(Eigen::Matrix<std::complex<double>, 6, 1>(eigenvalues(Eigen::MatrixXd(A))));
    for (int k = 0; k <= 6; ++k) {
      // 1e-12 of the term magnitude m[k]: backward-stable Hessenberg + eigenvalue errors ~ eps ||A||
      CHECK(std::abs(p.a[k] - ref[k]) <= 1e-12 * p.m[k] + 1e-12);
      CHECK(p.m[k] >= std::abs(p.a[k]) * (1 - 1e-15));
    }
  }
  // 1x1 and 2x2: closed forms s - a, s^2 - tr s + det.
  Eigen::Matrix<double, 1, 1> a1;
  a1 << 3.0;
  CHECK(characteristic_polynomial<1>(a1).a[1] == -3.0);
  Eigen::Matrix2d a2;
  a2 << 1, 2, 3, 4;
  const auto p2 = characteristic_polynomial<2>(a2);
  CHECK(p2.a[1] == -5.0);
  CHECK(p2.a[2] == Approx(-2.0).epsilon(1e-15));
}

TEST_CASE("Cauchy's root bound never claims a bound above the smallest root", "[core][routh]") {
  // (s + 0.5)(s + 2)(s + 3) = s^3 + 5.5 s^2 + 8.5 s + 3: 3 - 8.5 r - 5.5 r^2 - r^3 > 0 up to r ~ 0.29
  CharacteristicPolynomial<3> p;
  p.a = {1.0, 5.5, 8.5, 3.0};
  CHECK(roots_at_least<3>(p, 0.0));
  CHECK(roots_at_least<3>(p, 0.25));
  CHECK_FALSE(roots_at_least<3>(p, 0.3));
  CHECK_FALSE(roots_at_least<3>(p, 0.5));
  p.a[3] = 0.0;  // a zero root
  CHECK_FALSE(roots_at_least<3>(p, 0.0));
  std::mt19937 rng{99};
  std::uniform_real_distribution<double> mag(-4.0, 2.0), ang(0.0, 3.141592653589793);
  int held = 0;
  for (int s = 0; s < 2000; ++s) {
    Eigen::Matrix<std::complex<double>, 6, 1> l;
    for (int k = 0; k < 6; k += 2) {
      l(k) = std::polar(std::pow(10.0, mag(rng)), ang(rng));
      l(k + 1) = std::conj(l(k));
    }
    double rmin = INFINITY;
    for (int k = 0; k < 6; ++k) rmin = std::min(rmin, std::abs(l(k)));
    CharacteristicPolynomial<6> q;
    q.a = poly_from_roots<6>(l);
    INFO("sample " << s << ", smallest root " << rmin);
    CHECK_FALSE(roots_at_least<6>(q, rmin * (1 + 1e-9)));
    held += roots_at_least<6>(q, rmin / 20);
  }
  // and it is useful: a bound within a factor of 20 of the smallest root for most spectra
  CHECK(held >= 1500);
}

TEST_CASE("the Routh-Hurwitz verdict equals the eigenvalue verdict on random matrices", "[core][routh]") {
  std::mt19937 rng{7};
  std::size_t by_rh = 0, total = 0;
  check_random_verdicts<2>(rng, 1000, by_rh, total);
  check_random_verdicts<3>(rng, 1000, by_rh, total);
  check_random_verdicts<4>(rng, 1000, by_rh, total);
  check_random_verdicts<5>(rng, 1000, by_rh, total);
  check_random_verdicts<6>(rng, 1000, by_rh, total);
  INFO(by_rh << " of " << total << " by Routh-Hurwitz");
  // The fast path must actually be taken on generic matrices (the fallback is for the rare
  // ill-conditioned ones): measured 95 % with this seed (4773 of 5000; Fujiwara's root bound
  // with f = 1, 1e-2, 1e-4 would give 4536); require 80 %.
  CHECK(by_rh >= total * 8 / 10);
}

namespace {
bool same(const FastVerdict& x, const FastVerdict& y) {
  const auto eq = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  return x.verdict == y.verdict && x.by_routh_hurwitz == y.by_routh_hurwitz && eq(x.alpha, y.alpha) &&
         eq(x.band, y.band);
}
template <int N>
void check_pairs(std::mt19937& rng, int samples, int& fallbacks) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> scale_exp(-3.0, 4.0);
  std::uniform_int_distribution<int> kind(0, 9);
  for (int s = 0; s < samples; ++s) {
    Eigen::Matrix<double, N, N> A[2];
    for (auto& M : A) {
      const int k = kind(rng);
      if (k == 0) {
        M.setZero();        // only eigenvalues decide
      } else if (k == 1) {  // a zero eigenvalue: Routh-Hurwitz falls back
        for (int i = 0; i < N * N; ++i) M.data()[i] = g(rng);
        M.col(0) = M.col(1);
      } else {
        for (int i = 0; i < N * N; ++i) M.data()[i] = g(rng);
        M -= Eigen::Matrix<double, N, N>::Identity() * (1.2 * std::sqrt(double(N)) * std::abs(g(rng)));
        M *= std::pow(10.0, scale_exp(rng));
      }
    }
    const std::array<FastVerdict, 2> p = stability_verdict_pair<N>(A[0], A[1]);
    INFO("N = " << N << ", sample " << s);
    for (int l = 0; l < 2; ++l) {
      const FastVerdict one = stability_verdict<N>(A[l]);
      CHECK(same(p[l], one));
      fallbacks += !one.by_routh_hurwitz;
    }
  }
}
}  // namespace

TEST_CASE("pair verdicts equal the single verdicts, fallbacks included", "[core][routh]") {
  std::mt19937 rng{11};
  int fallbacks = 0;
  check_pairs<2>(rng, 300, fallbacks);
  check_pairs<3>(rng, 300, fallbacks);
  check_pairs<5>(rng, 300, fallbacks);
  check_pairs<6>(rng, 300, fallbacks);
  CHECK(fallbacks > 100);  // the fallback lanes were exercised (a fifth of the matrices are made so)
}

TEST_CASE("near-marginal matrices get the eigenvalue verdict (Routh-Hurwitz falls back)", "[core][routh]") {
  std::mt19937 rng{2024};
  std::size_t fallbacks = 0, total = 0;
  check_near_marginal<3>(rng, fallbacks, total);
  check_near_marginal<4>(rng, fallbacks, total);
  check_near_marginal<5>(rng, fallbacks, total);
  check_near_marginal<6>(rng, fallbacks, total);
  INFO(fallbacks << " fallbacks of " << total);
  // Every |Re| <= 1e-7 |lambda| case is inside the conditioning threshold and must fall back:
  // 7 of the 12 deltas, so at least 7/12 of the cases.
  CHECK(fallbacks >= total * 7 / 12);
  // Exactly marginal structures: a zero matrix, a lossless oscillator, a zero eigenvalue.
  CHECK(stability_verdict<3>(Eigen::Matrix3d::Zero()).verdict == Verdict::marginal);
  Eigen::Matrix3d osc;
  osc << 0, 500, 0, -500, 0, 0, 0, 0, -3;
  CHECK(stability_verdict<3>(osc).verdict == Verdict::marginal);
  CHECK_FALSE(stability_verdict<3>(osc).by_routh_hurwitz);
  Eigen::Matrix3d clear;
  clear << -1, 500, 0, -500, -1, 0, 0, 0, -3;
  CHECK(stability_verdict<3>(clear).verdict == Verdict::stable);
  CHECK(stability_verdict<3>(clear).by_routh_hurwitz);
  CHECK(stability_verdict<3>(Eigen::Matrix3d(-clear)).verdict == Verdict::unstable);
}

namespace {
// 3x3 family with a pair sin(5p) +- 2j and a real eigenvalue -1 - p^2 (hidden by a similarity):
// unstable where sin(5p) > 0.
Eigen::Matrix3d family(double p) {
  Eigen::Matrix3d D;
  D << std::sin(5 * p), 2, 0, -2, std::sin(5 * p), 0, 0, 0, -1 - p * p;
  Eigen::Matrix3d T;
  T << 2, 1, 0, 0.5, 3, 1, 0, 1, 2;
  return T * D * T.inverse();
}
}  // namespace

TEST_CASE("the streaming scan finds the intervals of stability_intervals, with any thread count",
          "[core][scan]") {
  const double lo = -2.0, hi = 2.0;
  const std::size_t n = 4001;
  StabilityOptions so;
  const StabilityReport ref = stability_intervals([](double p) -> Eigen::MatrixXd { return family(p); },
                                                  linspace(lo, hi, static_cast<int>(n)), so);
  const auto verdict = [](double p) { return stability_verdict<3>(family(p)); };
  ScanOptions o;
  const ScanSummary s1 = stability_scan(verdict, lo, hi, n, o);
  o.threads = 2;
  const ScanSummary s2 = stability_scan(verdict, lo, hi, n, o);
  REQUIRE(s1.unstable_intervals.size() == ref.unstable.size());
  REQUIRE(s1.unstable_intervals.size() == 4);  // sin(5p) > 0 on four pieces of [-2, 2]
  for (std::size_t k = 0; k < ref.unstable.size(); ++k) {
    // the scan bisects on the verdict, stability_intervals on alpha: tolerance 1e-9 each, plus the
    // 1e-9 marginal band (|d alpha/dp| = 5 here): 3e-9
    CHECK(std::abs(s1.unstable_intervals[k].lo - ref.unstable[k].lo) <= 3e-9);
    CHECK(std::abs(s1.unstable_intervals[k].hi - ref.unstable[k].hi) <= 3e-9);
    CHECK(s2.unstable_intervals[k].lo == s1.unstable_intervals[k].lo);
    CHECK(s2.unstable_intervals[k].hi == s1.unstable_intervals[k].hi);
  }
  // sin(5p) > 0 on [-2, -3 pi/5], [-2 pi/5, -pi/5], [0, pi/5], [2 pi/5, 3 pi/5]
  CHECK(s1.unstable_intervals[0].lo == lo);
  CHECK(std::abs(s1.unstable_intervals[0].hi + 3 * obstab::pi<double> / 5) <= 2e-9);
  CHECK(std::abs(s1.unstable_intervals[1].lo + 2 * obstab::pi<double> / 5) <= 2e-9);
  CHECK(std::abs(s1.unstable_intervals[2].lo - 0.0) <= 2e-9);
  CHECK(std::abs(s1.unstable_intervals[2].hi - obstab::pi<double> / 5) <= 2e-9);
  CHECK(std::abs(s1.unstable_intervals[3].hi - 3 * obstab::pi<double> / 5) <= 2e-9);
  std::size_t unstable_points = 0;
  for (Verdict v : ref.grid_verdict) unstable_points += v == Verdict::unstable;
  CHECK(s1.unstable == unstable_points);
  CHECK(s1.stable + s1.marginal + s1.unstable == n);
  CHECK(s2.unstable == s1.unstable);
  CHECK(s1.marginal_intervals.empty());
  CHECK(s1.routh_hurwitz > s1.evaluations / 2);
  // The 7 ends inside the grid, each from one grid step (1e-3) to 1e-9: bisection alone takes
  // 20 evaluations per end; the secant steps on alpha -+ m of the eigenvalue verdicts near the
  // edge take a few (measured: INFO below).
  INFO("refinement evaluations: " << s1.evaluations - n);
  CHECK(s1.evaluations - n <= 7 * 10);
  CHECK(s2.evaluations == s1.evaluations);
  // with a pair function the grid goes to it in pairs, with the same summary
  struct Pairs {
    int* pair_calls;
    FastVerdict operator()(double p) const { return stability_verdict<3>(family(p)); }
    std::array<FastVerdict, 2> operator()(double p0, double p1) const {
      ++*pair_calls;
      return stability_verdict_pair<3>(family(p0), family(p1));
    }
  };
  int pair_calls = 0;
  const Pairs pairs{&pair_calls};
  const ScanSummary sp = stability_scan(pairs, pairs, lo, hi, n, ScanOptions{});
  CHECK(pair_calls >= static_cast<int>(n / 2) - 16);  // odd-sized chunk ends go one by one
  REQUIRE(sp.unstable_intervals.size() == s1.unstable_intervals.size());
  for (std::size_t k = 0; k < sp.unstable_intervals.size(); ++k) {
    CHECK(sp.unstable_intervals[k].lo == s1.unstable_intervals[k].lo);
    CHECK(sp.unstable_intervals[k].hi == s1.unstable_intervals[k].hi);
  }
  CHECK(sp.stable == s1.stable);
  CHECK(sp.unstable == s1.unstable);
  CHECK(sp.marginal == s1.marginal);
  CHECK(sp.routh_hurwitz == s1.routh_hurwitz);
  CHECK(sp.evaluations == s1.evaluations);
}

TEST_CASE(
    "the streaming scan treats a marginal grid point on a transversal crossing like stability_intervals",
    "[core][scan]") {
  // alpha(p) = p exactly: the grid -1, 0, 1 lands on the crossing.
  const auto A = [](double p) {
    Eigen::Matrix2d m;
    m << p, 1, -1, p;
    return m;
  };
  const ScanSummary s = stability_scan([&](double p) { return stability_verdict<2>(A(p)); }, -1.0, 1.0, 3);
  CHECK(s.marginal == 1);
  CHECK(s.marginal_intervals.empty());
  REQUIRE(s.unstable_intervals.size() == 1);
  CHECK(std::abs(s.unstable_intervals[0].lo) <= 2e-9);
  CHECK(s.unstable_intervals[0].hi == 1.0);
  CHECK_THROWS_AS(stability_scan([&](double p) { return stability_verdict<2>(A(p)); }, 1.0, -1.0, 3),
                  obstab::InputError);
  // the range as given (shortest round-trip decimals), not six fixed decimals ("0.000000")
  CHECK_THROWS_WITH(stability_scan([&](double p) { return stability_verdict<2>(A(p)); }, 1e-7, -1.0, 3),
                    "stability_scan: [1e-07, -1] with 3 points: need finite lo < hi and >= 2 points");
  ScanOptions bad;
  bad.threads = -1;
  CHECK_THROWS_WITH(stability_scan([&](double p) { return stability_verdict<2>(A(p)); }, -1.0, 1.0, 3, bad),
                    Catch::StartsWith("scan.threads = -1"));
}
