#include "obstab/constants.hpp"
#include "obstab/tune/objectives.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <limits>
#include <random>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"

using obstab::tune::MarginsOverGrid;
using obstab::tune::Problem;
using obstab::tune::Sense;
using obstab::tune::SpectrumOverGrid;
using obstab::tune::Summary;
using obstab::tune::TunerOptions;
using obstab::tune::Values;

namespace {

// A(k; p) = [0 1; -p -k]: s^2 + k s + p. Complex poles (k^2 < 4p) at -k/2 +- j..., damping
// k / (2 sqrt(p)); real poles (k^2 >= 4p) with abscissa (-k + sqrt(k^2 - 4p)) / 2.
Eigen::MatrixXd companion(const Values& v, double p) {
  Eigen::MatrixXd A(2, 2);
  A << 0.0, 1.0, -p, -v.at("k");
  return A;
}

double companion_abscissa(double k, double p) {
  const double disc = k * k - 4.0 * p;
  return disc < 0 ? -k / 2.0 : (-k + std::sqrt(disc)) / 2.0;
}

TunerOptions quiet() {
  TunerOptions o;
  o.quiet = true;
  o.xtol_rel = 1e-10;
  return o;
}

}  // namespace

TEST_CASE("spectrum statistics of a rotating-frame matrix equal the closed form", "[tune][objectives]") {
  // A = [-k w; -w -k]: poles -k +- j w, damping k / sqrt(k^2 + w^2).
  const auto A = [](const Values& v, double w) {
    Eigen::MatrixXd m(2, 2);
    m << -v.at("k"), w, -w, -v.at("k");
    return m;
  };
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> kdist(-1.0, 3.0);
  const std::vector<double> grid = {-2.0, -0.5, 0.0, 1.0, 3.0};
  for (int trial = 0; trial < 20; ++trial) {
    const double k = kdist(rng);
    const SpectrumOverGrid s(A, grid);
    const auto& st = s({{"k", k}});
    // 1e-12: eigenvalues of a 2x2 normal matrix are accurate to a few eps.
    CHECK(st.max_real_part == Approx(-k).margin(1e-12));
    CHECK(st.points == 5);
    const double expected_damping = std::min(k / std::sqrt(k * k + 9.0), k >= 0 ? 1.0 : -1.0);
    CHECK(st.min_damping == Approx(expected_damping).margin(1e-12));
    if (k > 0) CHECK(std::abs(st.p1_at_min_damping) == 3.0);
  }
}

TEST_CASE("a 2-D sweep finds the worst point of the product grid", "[tune][objectives]") {
  // A = diag(p1 p2 - k, -1): the abscissa is max(p1 p2 - k, -1), largest at p1 = 2, p2 = 3.
  const auto A = [](const Values& v, double p1, double p2) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, 2);
    m(0, 0) = p1 * p2 - v.at("k");
    m(1, 1) = -1.0;
    return m;
  };
  const SpectrumOverGrid s(A, {0.5, 1.0, 2.0}, {-1.0, 3.0});
  const auto& st = s({{"k", 5.0}});
  CHECK(st.max_real_part == Approx(1.0).margin(1e-12));
  CHECK(st.p1_at_max_real == 2.0);
  CHECK(st.p2_at_max_real == 3.0);
  CHECK(st.points == 6);
}

TEST_CASE("the worst-case abscissa over a grid tunes to its known optimum", "[tune][objectives]") {
  // Worst over p in [1, 4] is p = 1 (the abscissa grows as p falls once the poles are real);
  // min over k of companion_abscissa(k, 1) is at k = 2 (double pole at -1).
  Problem problem;
  problem.parameters = {{"k", 0.5, 6.0, 5.0}};
  const SpectrumOverGrid spectrum(companion, obstab::core::linspace(1.0, 4.0, 31));
  problem.objective = spectrum.worst_spectral_abscissa();
  const Summary s = solve(problem, quiet());
  INFO(s.BriefReport());
  // The double pole makes the objective behave like sqrt(|k - 2|): 1e-4 in the objective.
  CHECK(s.objective == Approx(-1.0).margin(1e-4));
  CHECK(s.params.at("k") == Approx(2.0).margin(1e-4));
  CHECK(s.objective == Approx(companion_abscissa(s.params.at("k"), 1.0)).epsilon(1e-12));
}

TEST_CASE("a damping constraint moves the optimum to the constraint boundary", "[tune][objectives]") {
  // Damping is smallest at p = 4: k / 4 (complex poles). zeta >= 0.6 -> k >= 2.4; the abscissa
  // rises with k beyond 2, so the constrained optimum is k = 2.4.
  Problem problem;
  problem.parameters = {{"k", 0.5, 6.0, 5.0}};
  const SpectrumOverGrid spectrum(companion, obstab::core::linspace(1.0, 4.0, 31));
  problem.objective = spectrum.worst_spectral_abscissa();
  problem.constraints.push_back(spectrum.damping_at_least(0.6));
  const Summary s = solve(problem, quiet());
  INFO(s.BriefReport());
  CHECK(s.feasible);
  // COBYLA lands on the constraint to ~xtol: 1e-6 in k.
  CHECK(s.params.at("k") == Approx(2.4).margin(1e-6));
  CHECK(s.constraints.at("damping") == Approx(0.0).margin(1e-6));
  CHECK(s.objective == Approx(companion_abscissa(2.4, 1.0)).margin(1e-6));
}

TEST_CASE("objective and constraints of one sweep share one evaluation per point", "[tune][objectives]") {
  int builds = 0;
  const SpectrumOverGrid spectrum(
      [&](const Values& v, double p) {
        ++builds;
        return companion(v, p);
      },
      {1.0, 2.0, 4.0});
  const auto f = spectrum.worst_spectral_abscissa();
  const auto c1 = spectrum.damping_at_least(0.5);
  const auto c2 = spectrum.abscissa_at_most_minus(0.2);
  const Values v{{"k", 3.0}};
  const double a = f(v), d = c1.function(v), e = c2.function(v);
  CHECK(builds == 3);  // one sweep of 3 points for all three functions
  CHECK(e == Approx(a + 0.2));
  CHECK(d == Approx(0.5 - 0.75));  // damping 3 / (2 sqrt(4))
  CHECK(c1.name == "damping");
  CHECK(c2.name == "spectral_abscissa");
  f({{"k", 2.5}});
  CHECK(builds == 6);
}

TEST_CASE("worst phase margin over a gain grid equals the closed form", "[tune][objectives]") {
  // L(s) = K p / (s (s + 1)): |L(j wc)| = 1 at K p = wc sqrt(wc^2 + 1), PM = 90 - atan(wc) deg.
  const auto L = [](const Values& v, double p) {
    const double gain = v.at("K") * p;
    return obstab::tune::LoopFunction([gain](double w) {
      const std::complex<double> s(0.0, w);
      return gain / (s * (s + 1.0));
    });
  };
  const std::vector<double> grid = {0.5, 1.0, 2.0};
  const MarginsOverGrid margins(L, grid, 1e-3, 1e3);
  const double K = 0.8, kp = K * 2.0;
  const double wc = std::sqrt((-1.0 + std::sqrt(1.0 + 4.0 * kp * kp)) / 2.0);
  const auto& st = margins({{"K", K}});
  // core::margins refines the crossover by bisection: 1e-6 deg is well above its tolerance.
  CHECK(st.worst_phase_margin_deg == Approx(90.0 - std::atan(wc) * 180.0 / obstab::pi<double>).margin(1e-6));
  CHECK(st.p_at_worst_phase_margin == 2.0);
  CHECK(std::isinf(st.worst_gain_margin_db));  // the phase never reaches -180 deg

  // Maximise K subject to PM >= 45 deg everywhere: binding at p = 2, wc = 1, K = sqrt(2) / 2.
  Problem problem;
  problem.parameters = {{"K", 0.1, 3.0, 0.2}};
  problem.sense = Sense::maximize;
  problem.objective = [](const Values& v) { return v.at("K"); };
  problem.constraints.push_back(margins.phase_margin_at_least(45.0));
  const Summary s = solve(problem, quiet());
  INFO(s.BriefReport());
  CHECK(s.feasible);
  CHECK(s.params.at("K") == Approx(std::sqrt(2.0) / 2.0).margin(1e-5));
  CHECK(s.constraints.at("phase_margin") == Approx(0.0).margin(1e-4));
}

TEST_CASE("weighted sums combine objectives linearly", "[tune][objectives]") {
  const auto f = obstab::tune::weighted_sum({{2.0, [](const Values& v) { return v.at("x"); }},
                                             {-0.5, [](const Values& v) { return v.at("x") * v.at("x"); }}});
  CHECK(f({{"x", 3.0}}) == Approx(2.0 * 3.0 - 0.5 * 9.0));
  CHECK_THROWS_WITH(obstab::tune::weighted_sum({}), "tune.weighted_sum = []: at least one term is required");
  CHECK_THROWS_WITH(obstab::tune::weighted_sum({{NAN, [](const Values&) { return 0.0; }}}),
                    "tune.weighted_sum[0].weight = nan: must be finite");
}

TEST_CASE("objective builders reject empty grids and out-of-range limits", "[tune][objectives]") {
  CHECK_THROWS_AS(SpectrumOverGrid(companion, {}), obstab::InputError);
  const SpectrumOverGrid s(companion, {1.0});
  CHECK_THROWS_WITH(s.damping_at_least(1.5), "tune.zeta_min = 1.5: must be in [-1, 1]");
  CHECK_THROWS_WITH(obstab::tune::margin_stats(
                        [](const Values&, double) {
                          return obstab::tune::LoopFunction([](double) { return std::complex<double>(1.0); });
                        },
                        {}, {1.0}, 10.0, 1.0),
                    "tune.frequency_range = [10, 1]: must satisfy 0 < w_min < w_max (rad/s)");
}

TEST_CASE("a custom sweep with fixed-size matrices gives the same statistics as the generic one",
          "[tune][objectives]") {
  const std::vector<double> grid = obstab::core::linspace(1.0, 4.0, 7);
  const SpectrumOverGrid generic(companion, grid);
  const SpectrumOverGrid custom([&grid](const Values& v) {
    obstab::tune::SpectrumStats st;
    for (const double p : grid) {
      Eigen::Matrix2d A;
      A << 0.0, 1.0, -p, -v.at("k");
      st.add(obstab::core::eigenvalues<2>(A), p);
    }
    return st;
  });
  for (const double k : {0.3, 2.0, 3.7}) {
    const auto& a = generic({{"k", k}});
    const auto& b = custom({{"k", k}});
    // different eigen solvers (Eigen::EigenSolver on the dynamic matrix, hqr on the fixed-size
    // one): the same to rounding
    CHECK(a.max_real_part == Approx(b.max_real_part).epsilon(1e-13).margin(1e-14));
    CHECK(a.min_damping == Approx(b.min_damping).epsilon(1e-13).margin(1e-14));
    CHECK(a.p1_at_max_real == b.p1_at_max_real);
    CHECK(a.points == b.points);
  }
  const obstab::tune::SpectrumStats empty;
  CHECK(empty.max_real_part == -std::numeric_limits<double>::infinity());
  CHECK(empty.points == 0);
}
