// The exact fast path of branch matching (src/core/sweep.cpp, match_branches: nearest neighbours
// that form a permutation) returns what the Hungarian algorithm returns, on fixed-seed samples
// from well separated (fast path taken) to crowded and tied (fallback) eigenvalue sets.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "obstab/core/sweep.hpp"

using namespace obstab::core;

TEST_CASE("branch matching's nearest-neighbour shortcut equals the Hungarian assignment",
          "[core][sweep][fast]") {
  std::mt19937 rng{11};
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> size(2, 7);
  int shortcut_cases = 0;
  for (int s = 0; s < 3000; ++s) {
    const int n = size(rng);
    const double spread = std::pow(10.0, -3.0 + 4.0 * (s % 5) / 4.0);  // motion 1e-3 .. 10 x spacing
    Eigen::VectorXcd predicted(n), current(n);
    for (int i = 0; i < n; ++i) predicted(i) = {g(rng), g(rng)};
    if (s % 7 == 0) predicted(n - 1) = predicted(0);  // exact tie
    std::vector<int> perm(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) perm[static_cast<std::size_t>(i)] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int i = 0; i < n; ++i)
      current(perm[static_cast<std::size_t>(i)]) =
          predicted(i) + spread * std::complex<double>(g(rng), g(rng));
    Eigen::MatrixXd cost(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) cost(i, j) = std::abs(predicted(i) - current(j));
    const std::vector<int> col = min_cost_assignment(cost);
    Eigen::VectorXcd expected(n);
    for (int i = 0; i < n; ++i) expected(i) = current(col[static_cast<std::size_t>(i)]);
    detail::MatchWorkspace ws;
    Eigen::VectorXcd matched = current;
    detail::match_branches(predicted, matched, ws);
    INFO("sample " << s << ", n = " << n << ", spread " << spread);
    REQUIRE(matched == expected);           // the same permutation, bit for bit
    shortcut_cases += ws.cost.size() == 0;  // the Hungarian path sizes the cost matrix
  }
  // Both paths are exercised by these samples.
  CHECK(shortcut_cases > 300);
  CHECK(shortcut_cases < 2700);
}
