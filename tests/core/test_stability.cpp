#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <vector>

#include "core/parallel_for.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

#include "../support/matrix_compare.hpp"

using namespace obstab::core;
using obstab::test_support::compare_matrices;

namespace {

std::vector<double> uniform(double lo, double hi, int n) {
  std::vector<double> g(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) g[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (n - 1);
  return g;
}

// 3x3 matrix with eigenvalues {r, -1, -2}, hidden by a fixed well-conditioned similarity.
Eigen::MatrixXd hidden(double r) {
  Eigen::Matrix3d T;
  T << 2, 1, 0, 0.5, 3, 1, 0, 1, 2;
  return T * Eigen::Vector3d(r, -1.0, -2.0).asDiagonal() * T.inverse();
}

// Oscillatory pair r +- j w (2x2 real block).
Eigen::MatrixXd pair(double r, double w) {
  Eigen::MatrixXd A(2, 2);
  A << r, w, -w, r;
  return A;
}

}  // namespace

TEST_CASE("unstable intervals of p^2 - 0.25 end at +-0.5 to 1e-9", "[core][stability]") {
  const MatrixBuilder build = [](double p) { return hidden(p * p - 0.25); };
  // 40 points: the grid does not contain +-0.5, so both ends are found by bisection.
  const StabilityReport r = stability_intervals(build, uniform(-1.0, 1.0, 40));
  REQUIRE(r.unstable.size() == 2);
  CHECK(r.marginal.empty());
  // Left interval touches the grid start: closed there. Boundaries: the bisection returns the
  // bracket midpoint (error <= tolerance/2 = 5e-10) of the root of alpha; alpha has slope 1 and
  // eigenvalue errors ~1e-16, so 1e-9 is the documented accuracy.
  CHECK(r.unstable[0].lo == -1.0);
  CHECK(std::abs(r.unstable[0].hi - (-0.5)) < 1e-9);
  CHECK(std::abs(r.unstable[1].lo - 0.5) < 1e-9);
  CHECK(r.unstable[1].hi == 1.0);
  CHECK(r.max_real_part == Approx(0.75).epsilon(1e-12));
  CHECK(std::abs(r.parameter_at_max) == 1.0);
  CHECK(r.grid_verdict.front() == Verdict::unstable);
  CHECK(r.grid_verdict[20] == Verdict::stable);
}

TEST_CASE("a grid point on the boundary is a crossing, not a marginal interval", "[core][stability]") {
  const MatrixBuilder build = [](double p) { return hidden(p * p - 0.25); };
  const auto grid = uniform(-1.0, 1.0, 41);  // contains +-0.5 exactly
  const StabilityReport r = stability_intervals(build, grid);
  CHECK(r.grid_verdict[10] == Verdict::marginal);  // p = -0.5
  CHECK(r.grid_verdict[30] == Verdict::marginal);  // p = +0.5
  CHECK(r.marginal.empty());
  REQUIRE(r.unstable.size() == 2);
  CHECK(std::abs(r.unstable[0].hi + 0.5) < 1e-9);
  CHECK(std::abs(r.unstable[1].lo - 0.5) < 1e-9);
}

TEST_CASE("a tighter tolerance gives a tighter boundary", "[core][stability]") {
  // Boundary sqrt(0.3) is irrational, so it is never a grid or bisection point.
  const MatrixBuilder build = [](double p) { return hidden(p * p - 0.3); };
  StabilityOptions o;
  o.tolerance = 1e-4;
  const auto coarse = stability_intervals(build, uniform(0.0, 1.0, 11), o);
  o.tolerance = 1e-12;
  const auto fine = stability_intervals(build, uniform(0.0, 1.0, 11), o);
  REQUIRE(coarse.unstable.size() == 1);
  REQUIRE(fine.unstable.size() == 1);
  CHECK(std::abs(coarse.unstable[0].lo - std::sqrt(0.3)) < 0.5e-4);
  CHECK(std::abs(fine.unstable[0].lo - std::sqrt(0.3)) < 1e-12);
  CHECK(fine.evaluations > coarse.evaluations);
}

TEST_CASE("lossless oscillation is marginal, band relative to |lambda|", "[core][stability]") {
  // r(p) = -max(p, 0), pair r +- j 1000: on the axis for p <= 0, stable for p > 0. The band is
  // |Re| <= 1e-9 * |lambda| ~ 1e-6, so the marginal interval ends at p ~ 1e-6 (not 1e-9).
  const double w = 1000.0;
  const MatrixBuilder build = [w](double p) { return pair(-std::max(p, 0.0), w); };
  const StabilityReport r = stability_intervals(build, uniform(-1.0, 1.0, 30));
  CHECK(r.unstable.empty());
  REQUIRE(r.marginal.size() == 1);
  CHECK(r.marginal[0].lo == -1.0);
  // Band edge p* solves p = 1e-9 sqrt(p^2 + w^2), p* = 1e-6 (1 + O(1e-12)); bisection 5e-10.
  CHECK(std::abs(r.marginal[0].hi - 1e-6) < 1e-9);
}

TEST_CASE("stable, marginal and unstable stretches are told apart", "[core][stability]") {
  // r(p) = p + 0.3 (p < -0.3), 0 (|p| <= 0.3), p - 0.3 (p > 0.3); eigenvalues r +- j.
  const MatrixBuilder build = [](double p) {
    const double r = p < -0.3 ? p + 0.3 : (p > 0.3 ? p - 0.3 : 0.0);
    return pair(r, 1.0);
  };
  const StabilityReport r = stability_intervals(build, uniform(-1.0, 1.0, 26));
  REQUIRE(r.marginal.size() == 1);
  REQUIRE(r.unstable.size() == 1);
  // Band edges at |r| = 1e-9 |lambda| ~ 1e-9: -0.3 - 1e-9 and 0.3 + 1e-9; bisection +- 5e-10.
  CHECK(std::abs(r.marginal[0].lo - (-0.3 - 1e-9)) < 1e-9);
  CHECK(std::abs(r.marginal[0].hi - (0.3 + 1e-9)) < 1e-9);
  CHECK(std::abs(r.unstable[0].lo - (0.3 + 1e-9)) < 1e-9);
  CHECK(r.unstable[0].hi == 1.0);
  CHECK(r.max_real_part == Approx(0.7).epsilon(1e-12));
  CHECK(r.parameter_at_max == 1.0);
}

TEST_CASE("an eigenvalue touching the axis at one point gives a thin marginal interval",
          "[core][stability]") {
  // alpha(p) = -p^2 touches 0 at p = 0: marginal where p^2 <= 1e-9, |p| <= 3.16e-5.
  const MatrixBuilder build = [](double p) { return hidden(-p * p); };
  const StabilityReport r = stability_intervals(build, uniform(-1.0, 1.0, 21));
  CHECK(r.unstable.empty());
  REQUIRE(r.marginal.size() == 1);
  CHECK(std::abs(r.marginal[0].lo + std::sqrt(1e-9)) < 1e-9);
  CHECK(std::abs(r.marginal[0].hi - std::sqrt(1e-9)) < 1e-9);
}

TEST_CASE("classify uses the documented relative band", "[core][stability]") {
  Eigen::VectorXcd l(2);
  l << std::complex<double>(0.5e-9, 0.0), std::complex<double>(-3.0, 0.0);
  CHECK(classify(l).verdict == Verdict::marginal);
  l(0) = std::complex<double>(2e-9, 0.0);
  CHECK(classify(l).verdict == Verdict::unstable);
  l(0) = std::complex<double>(2e-9, 1e4);  // band 1e-5 at |lambda| = 1e4
  CHECK(classify(l).verdict == Verdict::marginal);
  CHECK(classify(l).threshold == Approx(1e-5).epsilon(1e-12));
  l(0) = std::complex<double>(-2e-9, 0.0);
  CHECK(classify(l).verdict == Verdict::stable);
  CHECK(to_string(Verdict::unstable) == "unstable");
}

TEST_CASE("stability_intervals rejects bad grids and options", "[core][stability]") {
  const MatrixBuilder build = [](double p) { return hidden(p); };
  CHECK_THROWS_AS(stability_intervals(build, {}), obstab::InputError);
  CHECK_THROWS_AS(stability_intervals(build, {1.0, 0.0}), obstab::InputError);
  StabilityOptions o;
  o.tolerance = 0.0;
  CHECK(o.validate() == "stability.tolerance = 0: must be > 0 and finite (unit of p)");
  CHECK_THROWS_AS(stability_intervals(build, {0.0, 1.0}, o), obstab::InputError);
  // A non-finite A is a failed computation of the model (exit 1 in the CLI), not bad input.
  const MatrixBuilder nan = [](double) { return Eigen::MatrixXd::Constant(2, 2, std::nan("")); };
  CHECK_THROWS_WITH(
      stability_intervals(nan, {0.0, 1.0}),
      "stability: the linear model at p = 0 is not finite (overflow; are the parameters in range?)");
  bool input_error = false;
  try {
    stability_intervals(nan, {0.0, 1.0});
  } catch (const obstab::InputError&) {
    input_error = true;
  } catch (const std::runtime_error&) {
  }
  CHECK_FALSE(input_error);
}

TEST_CASE("stability map matches the analytic disc and is thread-count independent", "[core][stability]") {
  // Eigenvalue p1^2 + p2^2 - 0.25: unstable outside the disc of radius 0.5.
  const auto f = [](double p1, double p2) { return hidden(p1 * p1 + p2 * p2 - 0.25); };
  // Even point counts: 0 is not a grid point, and no point lies on the circle (checked below).
  const auto g1 = uniform(-1.0, 1.0, 22), g2 = uniform(-1.0, 1.0, 16);
  const StabilityMap m1 = stability_map(f, g1, g2);
  StabilityMapOptions o;
  o.threads = 2;
  const StabilityMap m2 = stability_map(f, g1, g2, o);
  REQUIRE(m1.max_real_part.rows() == 22);
  REQUIRE(m1.max_real_part.cols() == 16);
  Eigen::MatrixXd want(22, 16);
  for (std::size_t i = 0; i < g1.size(); ++i)
    for (std::size_t j = 0; j < g2.size(); ++j) {
      const double a = g1[i] * g1[i] + g2[j] * g2[j] - 0.25;
      REQUIRE(std::abs(a) > 1e-6);  // grid chosen off the boundary
      want(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = a;
      CHECK(m1.at(i, j) == (a > 0 ? Verdict::unstable : Verdict::stable));
      CHECK(m2.at(i, j) == m1.at(i, j));
    }
  CHECK(compare_matrices(m1.max_real_part, want, 1e-12));            // similarity rounding
  CHECK(compare_matrices(m2.max_real_part, m1.max_real_part, 0.0));  // same arithmetic per point
  CHECK(m1.count(Verdict::stable) + m1.count(Verdict::unstable) == 22u * 16u);
  CHECK(m1.count(Verdict::stable) > 0u);
}

TEST_CASE("stability map propagates a worker's InputError", "[core][stability]") {
  const auto f = [](double p1, double p2) {
    if (p1 > 0.5) throw obstab::InputError("p1 = " + obstab::format_value(p1) + ": must be <= 0.5");
    return hidden(p2);
  };
  StabilityMapOptions o;
  o.threads = 2;
  CHECK_THROWS_AS(stability_map(f, uniform(0.0, 1.0, 5), uniform(0.0, 1.0, 3), o), obstab::InputError);
  o.threads = -1;
  CHECK_THROWS_AS(stability_map(f, uniform(0.0, 1.0, 5), uniform(0.0, 1.0, 3), o), obstab::InputError);
}

TEST_CASE("stability map from the caller's verdicts: each point once, in place, any thread count",
          "[core][stability]") {
  // The caller's verdict: alpha = p1^2 + p2^2 - 0.25 in closed form, marginal within its own band
  // |alpha| <= 0.05 (not options.marginal_tolerance, which stays 1e-9).
  std::atomic<int> calls{0};
  const MapVerdictFunction v = [&calls](double p1, double p2) {
    ++calls;
    const double a = p1 * p1 + p2 * p2 - 0.25;
    return SpectrumVerdict{a, 0.05,
                           a > 0.05 ? Verdict::unstable : (a < -0.05 ? Verdict::stable : Verdict::marginal)};
  };
  const auto g1 = uniform(-1.0, 1.0, 21), g2 = uniform(-1.0, 1.0, 9);
  const StabilityMap m1 = stability_map_verdicts(v, g1, g2);
  CHECK(calls == 21 * 9);
  StabilityMapOptions o;
  o.threads = 3;
  const StabilityMap m3 = stability_map_verdicts(v, g1, g2, o);
  CHECK(calls == 2 * 21 * 9);
  CHECK(m1.p1 == g1);
  CHECK(m1.p2 == g2);
  std::size_t marginal = 0;
  for (std::size_t i = 0; i < g1.size(); ++i)
    for (std::size_t j = 0; j < g2.size(); ++j) {
      const double a = g1[i] * g1[i] + g2[j] * g2[j] - 0.25;
      const auto k = static_cast<Eigen::Index>(i), l = static_cast<Eigen::Index>(j);
      CHECK(m1.max_real_part(k, l) == a);  // stored as given: row i = p1, column j = p2
      CHECK(m3.max_real_part(k, l) == a);
      CHECK(m3.at(i, j) == m1.at(i, j));
      if (std::abs(a) <= 0.05) ++marginal;
    }
  // (p1, p2) = (0, +-0.5): 0 + 0.25 - 0.25 = 0 and (+-0.5, 0) are grid points (steps 0.1 and
  // 0.25): at least these four are marginal.
  CHECK(m1.count(Verdict::marginal) == marginal);
  CHECK(marginal >= 4u);
  CHECK(m1.count(Verdict::stable) + m1.count(Verdict::unstable) + marginal == 21u * 9u);
  // The grids are checked as for the matrix form.
  CHECK_THROWS_AS(stability_map_verdicts(v, {0.0, 0.0}, g2), obstab::InputError);
  o.threads = -1;
  CHECK_THROWS_AS(stability_map_verdicts(v, g1, g2, o), obstab::InputError);
}

TEST_CASE("complex and spectrum variants find the same boundaries", "[core][stability]") {
  // Complex 1x1: eigenvalue (p^2 - 0.25) + 3j; spectrum variant from the closed form.
  const ComplexMatrixBuilder cb = [](double p) {
    return Eigen::MatrixXcd::Constant(1, 1, std::complex<double>(p * p - 0.25, 3.0));
  };
  const SpectrumFunction sf = [](double p) {
    return Eigen::VectorXcd::Constant(1, std::complex<double>(p * p - 0.25, 3.0));
  };
  const auto grid = uniform(-1.0, 1.0, 40);
  const auto rc = stability_intervals_complex(cb, grid);
  const auto rs = stability_intervals_spectrum(sf, grid);
  REQUIRE(rc.unstable.size() == 2);
  REQUIRE(rs.unstable.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(rc.unstable[i].lo == rs.unstable[i].lo);  // same arithmetic on the same spectrum
    CHECK(rc.unstable[i].hi == rs.unstable[i].hi);
  }
  CHECK(std::abs(rc.unstable[1].lo - 0.5) < 1e-9);
  const SpectrumFunction empty = [](double) { return Eigen::VectorXcd(); };
  CHECK_THROWS_AS(stability_intervals_spectrum(empty, grid), obstab::InputError);
}

TEST_CASE("parallel_for runs every index exactly once in blocks and rethrows a body exception",
          "[core][stability]") {
  for (const std::size_t n :
       {std::size_t{1}, std::size_t{5}, std::size_t{33}, std::size_t{1000}, std::size_t{100003}}) {
    for (const int threads : {1, 2, 3, 0}) {
      std::vector<int> visits(n, 0);  // each index written by exactly one worker
      obstab::core::detail::parallel_for(n, threads, [&](std::size_t i) { ++visits[i]; });
      INFO("n = " << n << ", threads = " << threads);
      CHECK(std::count(visits.begin(), visits.end(), 1) == static_cast<std::ptrdiff_t>(n));
    }
  }
  CHECK_THROWS_AS(obstab::core::detail::parallel_for(1000, 2,
                                                     [](std::size_t i) {
                                                       if (i == 777) throw obstab::InputError("at 777");
                                                     }),
                  obstab::InputError);
}

TEST_CASE("verdict_accuracy: normal, scaled and non-normal matrices", "[core][stability]") {
  using obstab::core::verdict_accuracy;
  // Normal matrix diag(-1, -2): the rightmost eigenvalue -1 is real, so d = sigma_min(A) = 1;
  // ||A||_F = sqrt(1 + 4): condition = sqrt(5) / 1. Orthonormal eigenvectors: kappa(V) = 1.
  Eigen::MatrixXd A(2, 2);
  A << -1, 0, 0, -2;
  auto a = verdict_accuracy(A);
  CHECK(a.alpha == Approx(-1.0).margin(1e-14));
  CHECK(a.eigenvector_condition == Approx(1.0).epsilon(1e-12));
  CHECK(a.matrix_norm == Approx(std::sqrt(5.0)).epsilon(1e-15));
  CHECK(a.condition == Approx(std::sqrt(5.0)).epsilon(1e-12));
  CHECK(a.residual < 1e-15);
  CHECK(a.determined());

  // diag(1e-6, -1e8): alpha = 1e-6 next to an eigenvalue of -1e8; d = sigma_min(A) = 1e-6 and
  // ||A||_F = sqrt(1e-12 + 1e16) = 1e8 (to 1e-28 relative): condition = 1e8 / 1e-6 = 1e14 > 1e12,
  // undetermined (a change of A by 1e-6, relative 1e-14, makes it singular).
  A << 1e-6, 0, 0, -1e8;
  a = verdict_accuracy(A);
  CHECK(a.condition == Approx(1e14).epsilon(1e-6));
  CHECK_FALSE(a.determined());

  // Upper triangular [[-1, M], [0, -2]]: eigenvalues -1, -2 (real, so d = sigma_min(A)).
  // sigma_1 sigma_2 = |det A| = 2 and sigma_1^2 + sigma_2^2 = ||A||_F^2 = M^2 + 5, so for large M
  // sigma_1 = M (1 + 2.5 / M^2), sigma_2 = 2 / sigma_1 and condition = ||A||_F / sigma_2 = M^2 / 2
  // to 1e-11 relative at M = 1e6: 5e11, determined; at M = 1e7: 5e13, undetermined.
  // Eigenvectors (1, 0) and (M, -1) / sqrt(M^2 + 1): with unit columns V = [[1, c], [0, -e]],
  // c = M / s, e = 1 / s, s = sqrt(M^2 + 1): |det V| = e and ||V||_F^2 = 2, so sigma_1 sigma_2 = e,
  // sigma_1^2 + sigma_2^2 = 2 and kappa(V) = sigma_1^2 / e = 2 s (to 1e-12) = 2e6 at M = 1e6.
  A << -1, 1e6, 0, -2;
  a = verdict_accuracy(A);
  CHECK(a.alpha == Approx(-1.0).epsilon(1e-9));
  CHECK(a.eigenvector_condition == Approx(2e6).epsilon(1e-6));
  // (sigma_2 = 2e-6 from an SVD of a matrix of norm 1e6: absolute error about eps * 1e6, 1e-4 relative)
  CHECK(a.condition == Approx(5e11).epsilon(1e-3));
  CHECK(a.determined());
  A << -1, 1e7, 0, -2;
  a = verdict_accuracy(A);
  CHECK(a.condition == Approx(5e13).epsilon(2e-2));
  CHECK_FALSE(a.determined());
  // A complex pair: [[1e-3, 1e3], [-1e3, 1e-3]] is normal, eigenvalues 1e-3 +- 1e3 j; A - 1e3 j I has
  // singular values |1e-3 + 1e3 j - 1e3 j| = 1e-3 and |1e-3 - 2e3 j| (normal: the moduli of its eigenvalues);
  // ||A||_F = sqrt(2 (1e-6 + 1e6)) = 1414.2...: condition = 1.4142e6, determined.
  A << 1e-3, 1e3, -1e3, 1e-3;
  a = verdict_accuracy(A);
  CHECK(a.alpha == Approx(1e-3).epsilon(1e-6));
  CHECK(a.condition == Approx(std::sqrt(2.0 * (1e-6 + 1e6)) / 1e-3).epsilon(1e-6));
  CHECK(a.determined());

  // A zero eigenvalue: alpha = 0 has no sign to resolve; condition = inf.
  A << 0, 0, 0, -1;
  CHECK(std::isinf(verdict_accuracy(A).condition));
  CHECK(obstab::core::to_string(obstab::core::Verdict::undetermined) == "undetermined");
  Eigen::MatrixXd bad(2, 3);
  bad.setZero();
  CHECK_THROWS_AS(verdict_accuracy(bad), obstab::InputError);
}
