#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "obstab/core/sweep.hpp"

#include "../support/matrix_compare.hpp"

using namespace obstab::core;
using obstab::test_support::compare_matrices;
using cd = std::complex<double>;

namespace {

std::vector<double> uniform(double lo, double hi, int n) {
  std::vector<double> g(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) g[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (n - 1);
  return g;
}

// Real 2x2 block with eigenvalues a +- j b.
void put_pair(Eigen::MatrixXd& A, int k, double a, double b) {
  A(k, k) = a;
  A(k, k + 1) = b;
  A(k + 1, k) = -b;
  A(k + 1, k + 1) = a;
}

Eigen::MatrixXd random_orthogonal(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n * n; ++i) M.data()[i] = g(rng);
  return Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
}

// Largest jump of each branch between neighbouring grid points.
double max_step(const PoleLocus& L) {
  double s = 0.0;
  for (Eigen::Index i = 1; i < L.eigenvalues.rows(); ++i)
    s = std::max(s, (L.eigenvalues.row(i) - L.eigenvalues.row(i - 1)).cwiseAbs().maxCoeff());
  return s;
}

}  // namespace

TEST_CASE("Hungarian assignment equals brute-force permutation search", "[core][sweep]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int n = 1; n <= 6; ++n) {
    for (int trial = 0; trial < 30; ++trial) {
      Eigen::MatrixXd c(n, n);
      for (int i = 0; i < n * n; ++i) c.data()[i] = u(rng);
      const auto col = min_cost_assignment(c);
      double got = 0.0;
      for (int i = 0; i < n; ++i) got += c(i, col[static_cast<std::size_t>(i)]);
      std::vector<int> perm(static_cast<std::size_t>(n));
      std::iota(perm.begin(), perm.end(), 0);
      double best = 1e300;
      do {
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += c(i, perm[static_cast<std::size_t>(i)]);
        best = std::min(best, s);
      } while (std::next_permutation(perm.begin(), perm.end()));
      CHECK(got == Approx(best).epsilon(1e-12));  // exact optimum; sums differ only by rounding
      std::vector<int> sorted = col;
      std::sort(sorted.begin(), sorted.end());
      for (int i = 0; i < n; ++i) CHECK(sorted[static_cast<std::size_t>(i)] == i);  // a permutation
    }
  }
}

TEST_CASE("matched branches stay continuous where sorted order jumps", "[core][sweep]") {
  // Two pairs: (-1 + p) +- j 1 moves right, (-1 - p) +- j 2 moves left; their real parts swap
  // order at p = 0, so the (Re, Im)-sorted eigenvalue list jumps there. Hidden behind a fixed
  // random orthogonal similarity so the solver sees a dense matrix.
  std::mt19937 rng{42};
  const Eigen::MatrixXd Q = random_orthogonal(4, rng);
  const MatrixBuilder build = [&](double p) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(4, 4);
    put_pair(D, 0, -1.0 + p, 1.0);
    put_pair(D, 2, -1.0 - p, 2.0);
    return Eigen::MatrixXd(Q * D * Q.transpose());
  };
  const auto grid = uniform(-0.5, 0.5, 41);
  const PoleLocus L = pole_locus(build, grid);
  REQUIRE(L.branches() == 4);
  REQUIRE(L.eigenvalues.rows() == 41);
  // Each branch has a constant imaginary part (+-1 or +-2) all along: 1e-12 absolute (rounding).
  for (Eigen::Index k = 0; k < 4; ++k) {
    const double im0 = L.eigenvalues(0, k).imag();
    CHECK(std::abs(std::abs(im0) - std::round(std::abs(im0))) < 1e-12);
    for (Eigen::Index i = 0; i < 41; ++i) CHECK(std::abs(L.eigenvalues(i, k).imag() - im0) < 1e-12);
  }
  // Speed of every branch is 1 per unit p: no step exceeds the grid spacing (+ rounding).
  CHECK(max_step(L) < 0.025 + 1e-12);
  // Sorted order would jump: the sorted first element moves by ~ the pair separation at p = 0.
  double sorted_jump = 0.0;
  for (std::size_t i = 1; i < grid.size(); ++i) {
    auto a = poles(build(grid[i - 1])), b = poles(build(grid[i]));
    sorted_jump = std::max(sorted_jump, std::abs(a[0].value - b[0].value));
  }
  CHECK(sorted_jump > 0.5);
}

TEST_CASE("loci that cross at a point pass through each other", "[core][sweep]") {
  // Pair 1: (-1 + p) +- j (horizontal), pair 2: -1 +- j (1 + p) (vertical); both are -1 +- j at
  // p = 0. Nearest-neighbour matching would turn each branch by 90 degrees at the crossing;
  // the extrapolated prediction keeps both straight.
  std::mt19937 rng{42};
  const Eigen::MatrixXd Q = random_orthogonal(4, rng);
  const MatrixBuilder build = [&](double p) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(4, 4);
    put_pair(D, 0, -1.0 + p, 1.0);
    put_pair(D, 2, -1.0, 1.0 + p);
    return Eigen::MatrixXd(Q * D * Q.transpose());
  };
  const auto grid = uniform(-0.3, 0.3, 31);  // contains p = 0 (index 15)
  const PoleLocus L = pole_locus(build, grid);
  int horizontal = 0, vertical = 0;
  for (Eigen::Index k = 0; k < 4; ++k) {
    const cd first = L.eigenvalues(0, k), last = L.eigenvalues(30, k);
    // Straight line check: each branch keeps either its imaginary or its real part.
    // Tolerance 1e-6: at the crossing the 2x2 eigenvalue pair is double (not defective) and
    // conditioned by the orthogonal Q, so rounding stays ~1e-15; 1e-6 leaves room without
    // admitting a 90-degree turn (which would move a coordinate by 0.3).
    bool h = true, v = true;
    for (Eigen::Index i = 0; i < 31; ++i) {
      h = h && std::abs(L.eigenvalues(i, k).imag() - first.imag()) < 1e-6;
      v = v && std::abs(L.eigenvalues(i, k).real() - first.real()) < 1e-6;
    }
    horizontal += h;
    vertical += v;
    CHECK((h || v));
    CHECK(std::abs(last - first) == Approx(0.6).epsilon(1e-9));
  }
  CHECK(horizontal == 2);
  CHECK(vertical == 2);
  // Without extrapolation the pure minimum-distance matching turns at the crossing.
  const PoleLocus N = pole_locus(build, grid, LocusOptions{false});
  int straight = 0;
  for (Eigen::Index k = 0; k < 4; ++k)
    straight += std::abs(N.eigenvalues(30, k) - N.eigenvalues(0, k)) > 0.59;
  CHECK(straight < 4);
}

TEST_CASE("repeated eigenvalues give finite, continuous loci", "[core][sweep]") {
  // Jordan block [[p, 1], [0, p]] (defective double eigenvalue p) and p I_2 (semisimple).
  const MatrixBuilder jordan = [](double p) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
    A(0, 0) = p;
    A(0, 1) = 1.0;
    A(1, 1) = p;
    A(2, 2) = -p;
    A(3, 3) = -p;
    return A;
  };
  const auto grid = uniform(-1.0, 1.0, 21);
  const PoleLocus L = pole_locus(jordan, grid);
  REQUIRE(L.eigenvalues.allFinite());
  for (Eigen::Index i = 0; i < 21; ++i) {
    const double p = grid[static_cast<std::size_t>(i)];
    int near_p = 0, near_mp = 0;
    for (Eigen::Index k = 0; k < 4; ++k) {
      // Triangular input: the QR iteration returns the diagonal exactly (1e-12 absolute).
      near_p += std::abs(L.eigenvalues(i, k) - p) < 1e-12;
      near_mp += std::abs(L.eigenvalues(i, k) + p) < 1e-12;
    }
    CHECK(near_p >= 2);
    CHECK(near_mp >= 2);
  }
  CHECK(max_step(L) < 0.1 + 1e-12);  // speed 1, spacing 0.1
}

TEST_CASE("fixed-size and complex sweeps agree with the dynamic one", "[core][sweep]") {
  const auto grid = uniform(0.0, 2.0, 11);
  const auto fixed = pole_locus_fixed<2>(
      [](double p) {
        Eigen::Matrix2d A;
        A << 0, 1, -1 - p, -0.4;
        return A;
      },
      grid);
  const PoleLocus dyn = pole_locus(
      [](double p) {
        Eigen::MatrixXd A(2, 2);
        A << 0, 1, -1 - p, -0.4;
        return A;
      },
      grid);
  CHECK(compare_matrices(fixed.eigenvalues, dyn.eigenvalues, 1e-12));
  // Complex builder j p - 1 (scalar): the locus is the vertical line -1 + j p.
  const PoleLocus c =
      pole_locus_complex([](double p) { return Eigen::MatrixXcd::Constant(1, 1, cd(-1.0, p)); }, grid);
  for (std::size_t i = 0; i < grid.size(); ++i)
    CHECK(c.eigenvalues(static_cast<Eigen::Index>(i), 0) == cd(-1.0, grid[i]));
}

TEST_CASE("pole_locus rejects bad grids and size changes", "[core][sweep]") {
  const MatrixBuilder ok = [](double p) { return Eigen::MatrixXd::Constant(1, 1, p); };
  CHECK_THROWS_AS(pole_locus(ok, {}), obstab::InputError);
  CHECK_THROWS_WITH(pole_locus(ok, {0.0, 0.0}),
                    "pole_locus grid[1] = 0: must be strictly increasing (previous 0)");
  // Values are quoted as given (shortest round-trip), so neighbours that differ only beyond the
  // sixth decimal are told apart: 1 + 2^-52 = 1.0000000000000002 is the double after 1.
  CHECK_THROWS_WITH(pole_locus(ok, {1.0000000000000002, 1.0}),
                    "pole_locus grid[1] = 1: must be strictly increasing (previous 1.0000000000000002)");
  // A builder whose matrix overflows is a failed computation (exit 1 in the CLI), not bad input.
  const MatrixBuilder overflows = [](double p) { return Eigen::MatrixXd::Constant(1, 1, p * 1e308 * 10); };
  CHECK_THROWS_WITH(
      pole_locus(overflows, {0.5, 1.0}),
      "pole_locus: the linear model at p = 0.5 is not finite (overflow; are the parameters in range?)");
  try {
    pole_locus(overflows, {0.5, 1.0});
  } catch (const obstab::InputError&) {
    FAIL("an overflow inside the computation must not be an InputError");
  } catch (const std::runtime_error&) {
  }
  const MatrixBuilder grows = [](double p) {
    return Eigen::MatrixXd::Identity(p > 0.5 ? 3 : 2, p > 0.5 ? 3 : 2);
  };
  CHECK_THROWS_AS(pole_locus(grows, {0.0, 1.0}), obstab::InputError);
}
