// Tests of the fast sweep paths of include/obstab/pmsm/analysis.hpp: fixed-size
// matrices and solver, the Routh-Hurwitz stability-only scan, threads. Each is compared with the
// general dynamic-size core path on the same ClosedLoopBuilder matrices.
#include <catch2/catch.hpp>

#include <cmath>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/pmsm/analysis.hpp"

#include "../support/matrix_compare.hpp"

using namespace obstab;
using namespace obstab::pmsm;
using obstab::test_support::compare_matrices;

namespace {
struct Case {
  Loop loop;
  SweepModel model;
  double lo, hi;
};
const Case kCases[] = {
    {Loop::flux, SweepModel::closed_loop, -1.0, 1.0},
    {Loop::flux, SweepModel::speed_only, -1.0, 1.0},
    {Loop::resistance, SweepModel::closed_loop, -0.13, 0.13},
};
}  // namespace

TEST_CASE("fixed-size pmsm pole loci equal the dynamic-size core pole locus to round-off",
          "[pmsm][analysis][fast]") {
  for (const Case& c : kCases) {
    AnalysisSetup s;
    s.loop = c.loop;
    const std::vector<double> grid = core::linspace(c.lo, c.hi, 401);
    const core::PoleLocus fast = speed_pole_locus(s, grid, c.model);
    const core::PoleLocus ref = core::pole_locus(speed_builder(s, c.model), grid);
    REQUIRE(fast.branches() == ref.branches());
    // Per point, the eigenvalues as sets: at a collision of two branches (two real eigenvalues
    // becoming a complex pair) which one continues which depends on the last bits, so branch ids
    // may differ there between two solvers. Tolerance: 1e-9 of the largest |lambda| at the point,
    // which covers the double zero eigenvalue of (38) at zero speed (accuracy ~ sqrt(eps ||A||)
    // there, see eigen.hpp); elsewhere the two agree to ~1e-13.
    std::size_t same = 0;
    for (Eigen::Index i = 0; i < fast.eigenvalues.rows(); ++i) {
      const double scale = 1.0 + ref.eigenvalues.row(i).cwiseAbs().maxCoeff();
      std::vector<std::complex<double>> rest;
      for (Eigen::Index k = 0; k < ref.branches(); ++k) rest.push_back(ref.eigenvalues(i, k));
      for (Eigen::Index k = 0; k < fast.branches(); ++k) {
        const std::complex<double> x = fast.eigenvalues(i, k);
        same += std::abs(x - ref.eigenvalues(i, k)) <= 1e-9 * scale;
        std::size_t best = 0;
        for (std::size_t j = 1; j < rest.size(); ++j)
          if (std::abs(rest[j] - x) < std::abs(rest[best] - x)) best = j;
        CHECK(std::abs(rest[best] - x) <= 1e-9 * scale);
        rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(best));
      }
    }
    // Away from collisions the branch ids agree (the same matching on nearly equal values).
    CHECK(same >= static_cast<std::size_t>(fast.eigenvalues.size()) / 2);
  }
}

TEST_CASE("fixed-size unstable speed intervals equal the dynamic-size core analysis",
          "[pmsm][analysis][fast]") {
  for (const Case& c : kCases) {
    AnalysisSetup s;
    s.loop = c.loop;
    const core::StabilityReport fast = unstable_speed_intervals(s, c.lo, c.hi, 2001, {}, c.model);
    const core::StabilityReport ref =
        core::stability_intervals(speed_builder(s, c.model), core::linspace(c.lo, c.hi, 2001));
    REQUIRE(fast.unstable.size() == ref.unstable.size());
    REQUIRE(fast.marginal.size() == ref.marginal.size());
    // bisection to 1e-9 p.u. on both sides; a different round-off can flip the last bisection step
    for (std::size_t k = 0; k < ref.unstable.size(); ++k) {
      CHECK(std::abs(fast.unstable[k].lo - ref.unstable[k].lo) <= 2e-9);
      CHECK(std::abs(fast.unstable[k].hi - ref.unstable[k].hi) <= 2e-9);
    }
    CHECK(fast.grid_verdict == ref.grid_verdict);
  }
}

TEST_CASE("the Routh-Hurwitz speed scan finds the unstable intervals of the eigenvalue analysis",
          "[pmsm][analysis][fast]") {
  for (const Case& c : kCases) {
    for (PsiSchedule sched : {PsiSchedule::constant, PsiSchedule::scheduled}) {
      AnalysisSetup s;
      s.loop = c.loop;
      s.tuning.psi_schedule = sched;
      const int n = 2001;
      const core::StabilityReport ref = unstable_speed_intervals(s, c.lo, c.hi, n, {}, c.model);
      core::ScanOptions o;
      const core::ScanSummary one = speed_stability_scan(s, c.lo, c.hi, n, o, c.model);
      o.threads = 2;
      const core::ScanSummary two = speed_stability_scan(s, c.lo, c.hi, n, o, c.model);
      INFO("loop " << static_cast<int>(c.loop) << " model " << static_cast<int>(c.model) << " schedule "
                   << static_cast<int>(sched));
      std::size_t counts[3] = {0, 0, 0};
      for (core::Verdict v : ref.grid_verdict) ++counts[static_cast<int>(v)];
      CHECK(one.stable == counts[0]);
      CHECK(one.marginal == counts[1]);
      CHECK(one.unstable == counts[2]);
      REQUIRE(one.unstable_intervals.size() == ref.unstable.size());
      REQUIRE(one.marginal_intervals.size() == ref.marginal.size());
      // Verdict edge vs root of alpha (core/scan.hpp): tolerance 1e-9 p.u. each plus the band.
      for (std::size_t k = 0; k < ref.unstable.size(); ++k) {
        CHECK(std::abs(one.unstable_intervals[k].lo - ref.unstable[k].lo) <= 3e-9);
        CHECK(std::abs(one.unstable_intervals[k].hi - ref.unstable[k].hi) <= 3e-9);
      }
      for (std::size_t k = 0; k < ref.marginal.size(); ++k) {
        CHECK(std::abs(one.marginal_intervals[k].lo - ref.marginal[k].lo) <= 3e-9);
        CHECK(std::abs(one.marginal_intervals[k].hi - ref.marginal[k].hi) <= 3e-9);
      }
      // threads change nothing
      CHECK(two.unstable == one.unstable);
      CHECK(two.routh_hurwitz == one.routh_hurwitz);
      REQUIRE(two.unstable_intervals.size() == one.unstable_intervals.size());
      for (std::size_t k = 0; k < one.unstable_intervals.size(); ++k)
        CHECK(two.unstable_intervals[k].lo == one.unstable_intervals[k].lo);
      // the fast path does the work: most grid verdicts come from Routh-Hurwitz (measured 88 % for
      // the scheduled k_psi, whose psi_pm state has a zero eigenvalue for |w| <= w_Delta, where
      // the eigenvalue fallback answers "marginal"; more elsewhere): require 80 %
      CHECK(one.routh_hurwitz >= one.points * 8 / 10);
    }
  }
}

TEST_CASE("the fixed-size speed x current map equals the dynamic-size core map; threads change nothing",
          "[pmsm][analysis][fast]") {
  AnalysisSetup s;
  const std::vector<double> speeds = core::linspace(-1.0, 1.0, 81), currents = core::linspace(0.0, 1.5, 7);
  core::StabilityMapOptions o;
  const core::StabilityMap one = speed_current_map(s, speeds, currents, o);
  o.threads = 2;
  const core::StabilityMap two = speed_current_map(s, speeds, currents, o);
  CHECK(two.verdict == one.verdict);
  CHECK(compare_matrices(two.max_real_part, one.max_real_part, 0.0));
  std::vector<ClosedLoopBuilder> b;
  for (double c : currents) {
    AnalysisSetup sc = s;
    sc.current_pu = c;
    b.emplace_back(sc);
  }
  const core::StabilityMap ref = core::stability_map(
      [&](double w, double c) -> Eigen::MatrixXd {
        for (std::size_t j = 0; j < currents.size(); ++j)
          if (currents[j] == c) return b[j](w);
        throw std::logic_error("not on the grid");
      },
      speeds, currents);
  CHECK(one.verdict == ref.verdict);
  // round-off of the two solver instantiations, relative to the eigenvalue scale (~1e3 1/s)
  CHECK(compare_matrices(one.max_real_part, ref.max_real_part, 1e-9));
}

TEST_CASE("streamed pmsm pole loci equal the stored loci bit for bit, for non-paper motors",
          "[pmsm][analysis][fast]") {
  // The stream hands out every point as it is matched and keeps three; the stored locus keeps all.
  // Both must give the same branches and the same bits; the stream's grid is a function of the
  // index (core::linspace_point), the stored one the vector core::linspace.
  MotorParameters small_ipmsm;  // R_s 1.2 Ohm, L_d 20 mH, L_q 45 mH, psi_pm 0.38 Vs, p = 4
  small_ipmsm.R_s = 1.2, small_ipmsm.L_d = 0.020, small_ipmsm.L_q = 0.045, small_ipmsm.psi_pm = 0.38;
  small_ipmsm.pole_pairs = 4, small_ipmsm.J = 0.005, small_ipmsm.U_N = 400, small_ipmsm.I_N = 5,
  small_ipmsm.f_N = 100;
  small_ipmsm.T_N = 16;
  MotorParameters large_spmsm;  // R_s 0.05 Ohm, L_d = L_q 2 mH, psi_pm 0.9 Vs, p = 5
  large_spmsm.R_s = 0.05, large_spmsm.L_d = large_spmsm.L_q = 2.0e-3, large_spmsm.psi_pm = 0.9;
  large_spmsm.pole_pairs = 5, large_spmsm.J = 0.5, large_spmsm.U_N = 400, large_spmsm.I_N = 90,
  large_spmsm.f_N = 50;
  large_spmsm.T_N = 300;
  struct Run {
    MotorParameters motor;
    Loop loop;
    SweepModel model;
  };
  for (const Run& run : {Run{small_ipmsm, Loop::flux, SweepModel::closed_loop},
                         Run{small_ipmsm, Loop::resistance, SweepModel::closed_loop},
                         Run{large_spmsm, Loop::flux, SweepModel::closed_loop},
                         Run{large_spmsm, Loop::flux, SweepModel::speed_only}}) {
    AnalysisSetup s;
    s.motor = run.motor;
    s.loop = run.loop;
    const double lo = -0.8, hi = 0.9;
    const std::size_t n = 1001;
    const std::vector<double> grid = core::linspace(lo, hi, static_cast<int>(n));
    const core::PoleLocus stored = speed_pole_locus(s, grid, run.model);
    std::size_t seen = 0;
    speed_pole_locus_stream(
        s, n, [&](std::size_t i) { return core::linspace_point(lo, hi, n, i); },
        [&](std::size_t i, double speed, const Eigen::VectorXcd& poles) {
          REQUIRE(i == seen);
          CHECK(speed == grid[i]);
          REQUIRE(poles.size() == stored.branches());
          for (Eigen::Index k = 0; k < poles.size(); ++k)
            CHECK(poles(k) == stored.eigenvalues(static_cast<Eigen::Index>(i), k));
          ++seen;
        },
        run.model);
    CHECK(seen == n);
  }
  // A grid that does not increase is refused at the point where it stops.
  AnalysisSetup s;
  CHECK_THROWS_WITH(speed_pole_locus_stream(
                        s, 5, [](std::size_t i) { return i == 3 ? 0.1 : 0.1 * static_cast<double>(i); },
                        [](std::size_t, double, const Eigen::VectorXcd&) {}),
                    Catch::Matchers::Contains("speed grid[3]") &&
                        Catch::Matchers::Contains("strictly increasing"));
}
