// The "no allocation per point" claims of the headers, measured with the counting allocator of
// tests/support/allocation_counter.hpp: a per-point kernel allocates nothing, and a sweep over N
// points allocates as often as one over 10 N (2 N for the long scans, whose chunk count saturates
// at 256 from 2.6e5 points on). Skipped (with a warning) where counting is unavailable (sanitizer builds).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <random>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/linearize.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/scan.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/linear_models.hpp"

#include "../support/allocation_counter.hpp"
#include "../support/motors.hpp"

using namespace obstab;
using obstab::test_support::AllocationCounter;

#define SKIP_WITHOUT_ALLOCATION_COUNTING()           \
  do {                                               \
    if (!AllocationCounter::available()) {           \
      WARN(AllocationCounter::unavailable_reason()); \
      return;                                        \
    }                                                \
  } while (false)

namespace {

// The PMSM setups of the claims: the paper's motor and the small IPMSM, both loops.
std::vector<pmsm::AnalysisSetup> setups() {
  std::vector<pmsm::AnalysisSetup> out;
  for (const pmsm::MotorParameters& m : {pmsm::MotorParameters{}, test_support::small_ipmsm()})
    for (const pmsm::Loop loop : {pmsm::Loop::flux, pmsm::Loop::resistance}) {
      pmsm::AnalysisSetup s;
      s.motor = m;
      s.loop = loop;
      out.push_back(s);
    }
  return out;
}

void* volatile escape = nullptr;

// Allocations of work(n) for n = `points` and for n = factor x points (work stores what it checks
// in variables of the caller: no Catch2 assertion inside the counted scope).
template <class Work>
std::pair<long, long> allocations_at(std::size_t points, std::size_t factor, Work&& work) {
  long a = 0, b = 0;
  {
    const AllocationCounter c;
    work(points);
    a = c.allocations();
  }
  {
    const AllocationCounter c;
    work(factor * points);
    b = c.allocations();
  }
  return {a, b};
}

}  // namespace

TEST_CASE("allocation counter: counts operator new, malloc and Eigen's dynamic matrices",
          "[support][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  volatile std::size_t unknown = 7;  // a size unknown to the optimiser: the allocations cannot be elided
  const std::size_t n = unknown;
  long counts[4] = {0, 0, 0, 0};
  const AllocationCounter c;
  std::vector<double> v(n);
  escape = v.data();  // the pointers escape: the allocations cannot be elided
  counts[0] = c.allocations();
  void* p = std::malloc(n);
  escape = p;
  counts[1] = c.allocations();
  std::free(p);
  Eigen::MatrixXd m(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  escape = m.data();
  counts[2] = c.allocations();
  Eigen::Matrix<double, 6, 6> fixed = Eigen::Matrix<double, 6, 6>::Identity() * static_cast<double>(n);
  counts[3] = c.allocations();
  CHECK(counts[0] == 1);
  CHECK(counts[1] == 2);
  CHECK(counts[2] == 3);
  CHECK(counts[3] == 3);  // fixed size: none
  CHECK(fixed(0, 0) + m.rows() + static_cast<double>(v.size()) == 21.0);
}

TEST_CASE("allocation: the per-point kernels allocate nothing", "[core][pmsm][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  for (const pmsm::AnalysisSetup& s : setups()) {
    const pmsm::ClosedLoopBuilder builder(s);
    double sink = 0.0;
    const AllocationCounter c;
    for (int k = 0; k < 50; ++k) {
      const double speed = -1.0 + 0.04 * k;
      // analysis.hpp: fixed-size closed-loop matrices (38) / (39) / [18]
      const pmsm::FluxLoopMatrix A = builder.flux(speed);
      const pmsm::SpeedLoopMatrix S = builder.speed_only(speed);
      // eigen.hpp: eigenvalues<N>, cold and warm-started
      const Eigen::Matrix<std::complex<double>, 5, 1> lambda = core::eigenvalues<5>(A);
      const Eigen::Matrix<std::complex<double>, 5, 1> warm = core::eigenvalues<5>(A, lambda);
      // stability.hpp: classify_values of a fixed-size vector
      const core::SpectrumVerdict v = core::classify_values(lambda);
      // routh_hurwitz.hpp: characteristic polynomial, Routh-Hurwitz, verdicts (single and pair)
      const core::RouthHurwitzResult rh = core::routh_hurwitz<5>(core::characteristic_polynomial<5>(A), 1e-6);
      const core::FastVerdict fv = core::stability_verdict<5>(A);
      const std::array<core::FastVerdict, 2> pair = core::stability_verdict_pair<4>(S, S);
      sink += warm(0).real() + v.max_real_part + rh.right_half_plane_roots + static_cast<int>(fv.verdict) +
              static_cast<int>(pair[1].verdict);
      if (s.loop == pmsm::Loop::resistance) {
        const pmsm::ResistanceLoopMatrix R = builder.resistance(speed);
        sink += core::eigenvalues<6>(R)(0).real() + static_cast<int>(core::stability_verdict<6>(R).verdict);
      }
    }
    const long allocations = c.allocations();
    CHECK(allocations == 0);
    CHECK(std::isfinite(sink));
  }
}

TEST_CASE("allocation: FixedStateSpace is built and copied without allocation", "[core][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  const AllocationCounter c;
  core::FixedStateSpace<double, 5, 2, 3> sys;
  sys.A.setIdentity();
  sys.B.setOnes();
  sys.C.setOnes();
  sys.D.setZero();
  const core::FixedStateSpace<double, 5, 2, 3> copy = sys;
  const long fixed_allocations = c.allocations();
  // the general API allocates (and is what the counter would see if the hot path used it)
  const core::RealStateSpace dynamic = copy.to_dynamic();
  const long with_dynamic = c.allocations();
  CHECK(fixed_allocations == 0);
  CHECK(with_dynamic >= 4);  // A, B, C, D
  CHECK(dynamic.A.trace() == 5.0);
}

TEST_CASE("allocation: linearize_fixed allocates nothing per arithmetic operation",
          "[core][linearize][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  // f with `ops` rounds of arithmetic on the states: the fixed-size AutoDiff allocates as often for
  // 10 rounds as for 100 (only the argument and result vectors and the output matrices).
  const auto f_of = [](std::size_t ops) {
    return [ops](const auto& x, const auto& u) {
      using Scalar = typename std::decay_t<decltype(x)>::Scalar;
      auto y = x.eval();
      for (std::size_t k = 0; k < ops; ++k) {
        const Scalar t = y(0) * y(1);  // a named scalar: derivatives of its own
        y(0) = 0.5 * y(0) + 0.1 * t * u(0);
        y(1) = y(1) - 0.01 * t;
      }
      return y;
    };
  };
  Eigen::VectorXd x0(2), u0(1);
  x0 << 0.3, -0.2;
  u0 << 1.1;
  double a00 = 0.0;
  const auto [fixed10, fixed100] = allocations_at(10, 10, [&](std::size_t ops) {
    a00 = core::linearize_fixed<2, 1>(f_of(ops), x0, u0).A(0, 0);
  });
  CHECK(std::isfinite(a00));
  CHECK(fixed10 == fixed100);
  // the dynamic-size AutoDiff of linearize() allocates the derivatives of each named scalar: the
  // counter sees one allocation (at least) per round
  const auto [dyn10, dyn100] =
      allocations_at(10, 10, [&](std::size_t ops) { a00 = core::linearize(f_of(ops), x0, u0).A(0, 0); });
  CHECK(std::isfinite(a00));
  CHECK(dyn100 >= dyn10 + 90);  // 90 more rounds, one named scalar each
}

TEST_CASE("allocation: min_cost_assignment with a workspace allocates only on the first call for n",
          "[core][sweep][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  std::mt19937 rng{5};
  std::uniform_real_distribution<double> u(0.0, 10.0);
  core::AssignmentWorkspace ws;
  for (const int n : {3, 6}) {
    Eigen::MatrixXd cost(n, n);
    for (int t = 0; t < 20; ++t) {
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) cost(i, j) = u(rng);
      const std::vector<int> want = core::min_cost_assignment(cost);  // the allocating overload
      const AllocationCounter c;
      core::min_cost_assignment(cost, ws);
      const long allocations = c.allocations();
      if (t > 0) CHECK(allocations == 0);  // the first call for a new n sizes the buffers
      CHECK(ws.col == want);
    }
  }
}

TEST_CASE("allocation: fixed-size pole loci and pmsm sweeps allocate independently of the number of points",
          "[core][pmsm][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  for (const pmsm::AnalysisSetup& s : setups()) {
    const double lo = s.loop == pmsm::Loop::flux ? -1.0 : -0.13, hi = -lo;
    std::vector<double> grid_small = core::linspace(lo, hi, 150), grid_large = core::linspace(lo, hi, 1500);
    const auto grid = [&](std::size_t n) -> const std::vector<double>& {
      return n == 150 ? grid_small : grid_large;
    };
    // sweep.hpp: pole_locus_fixed
    const pmsm::ClosedLoopBuilder builder(s);
    std::vector<std::size_t> rows;  // points each sweep returned (reserved: no allocation when stored)
    rows.reserve(8);
    const auto [locus_n, locus_10n] = allocations_at(150, 10, [&](std::size_t n) {
      const core::PoleLocus l = core::pole_locus_fixed<5>([&](double p) { return builder.flux(p); }, grid(n));
      rows.push_back(static_cast<std::size_t>(l.eigenvalues.rows()));
    });
    CHECK(locus_n == locus_10n);
    // analysis.hpp: the pmsm sweeps
    const auto [pmsm_locus_n, pmsm_locus_10n] = allocations_at(150, 10, [&](std::size_t n) {
      rows.push_back(static_cast<std::size_t>(pmsm::speed_pole_locus(s, grid(n)).eigenvalues.rows()));
    });
    CHECK(pmsm_locus_n == pmsm_locus_10n);
    const auto [intervals_n, intervals_10n] = allocations_at(150, 10, [&](std::size_t n) {
      rows.push_back(pmsm::unstable_speed_intervals(s, lo, hi, static_cast<int>(n)).grid_verdict.size());
    });
    CHECK(intervals_n == intervals_10n);
    const std::vector<double> currents = {0.0, 0.5, 1.0};
    const auto [map_n, map_10n] = allocations_at(150, 10, [&](std::size_t n) {
      rows.push_back(
          static_cast<std::size_t>(pmsm::speed_current_map(s, grid(n), currents).max_real_part.rows()));
    });
    CHECK(map_n == map_10n);
    CHECK(rows == std::vector<std::size_t>{150, 1500, 150, 1500, 150, 1500, 150, 1500});
  }
}

TEST_CASE("allocation: stability-only scans allocate independently of the number of points",
          "[core][pmsm][scan][allocation]") {
  SKIP_WITHOUT_ALLOCATION_COUNTING();
  // scan.hpp: O(verdict runs + chunks) memory; from 256 x 1024 points on the chunk count is 256.
  // A cheap verdict (unstable on (0.2, 0.4), marginal at 0.7 +- 1e-3) over 2.7e5 and 5.4e5 points:
  const auto verdict_at = [](double p) {
    core::FastVerdict v;
    v.verdict = p > 0.2 && p < 0.4
                    ? core::Verdict::unstable
                    : (std::abs(p - 0.7) < 1e-3 ? core::Verdict::marginal : core::Verdict::stable);
    v.by_routh_hurwitz = true;
    return v;
  };
  std::vector<core::ScanSummary> scans;
  scans.reserve(2);
  const auto [core_n, core_2n] = allocations_at(270000, 2, [&](std::size_t n) {
    const core::ScanSummary r = core::stability_scan(verdict_at, 0.0, 1.0, n);
    scans.push_back(r);  // (the copy's allocations count in both runs alike)
  });
  CHECK(core_n == core_2n);
  REQUIRE(scans.size() == 2);
  for (const core::ScanSummary& r : scans) {
    CHECK(r.unstable_intervals.size() == 1);
    CHECK(r.marginal_intervals.size() == 1);
  }
  CHECK(scans[1].points == 540000);
  // analysis.hpp: the pmsm scan (Routh-Hurwitz pair verdicts) over 2.7e5 and 5.4e5 speeds
  pmsm::AnalysisSetup s;
  s.motor = test_support::small_ipmsm();
  std::vector<std::size_t> points;
  points.reserve(2);
  const auto [pmsm_n, pmsm_2n] = allocations_at(270000, 2, [&](std::size_t n) {
    points.push_back(pmsm::speed_stability_scan(s, -1.0, 1.0, n).points);
  });
  // The count depends on how often the verdict changes along the grid (each chunk's run list
  // grows with the runs in it), not on the number of points: one allocation per point would give
  // at least 2.7e5 and 5.4e5.
  INFO("allocations: " << pmsm_n << " for 2.7e5 points, " << pmsm_2n << " for 5.4e5");
  CHECK(pmsm_n < 1000);
  CHECK(pmsm_2n < 1000);
  CHECK(points == std::vector<std::size_t>{270000, 540000});
}
