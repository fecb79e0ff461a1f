#pragma once
// Streaming stability-only scans of long one-parameter grids: verdicts only (no eigenvalues kept,
// no per-point storage), threads over contiguous chunks, boundaries refined by a bracketing search.
//
// Memory: O(number of verdict runs + chunks), independent of the number of grid points (a
// 10^7-point scan keeps a few kB when the verdict changes a few times).
//
// Semantics (compared with stability_intervals(), which stores alpha and the verdict per point):
//  - the grid is linspace(lo, hi, points) (same formula as core::linspace), generated on the fly;
//  - unstable / marginal intervals are the maximal runs of that verdict; an end strictly inside
//    the grid is refined on the predicate "verdict == run's verdict" between the run's end point
//    and its neighbour, to a bracket of width options.tolerance (bisection with secant steps on
//    alpha -+ m where the eigenvalue fallback supplies them, src/core/scan.cpp); a single marginal
//    point between a stable and an unstable neighbour is a transversal crossing (not reported;
//    the unstable end is searched across it), exactly as in stability_intervals();
//  - difference: where stability_intervals() bisects on alpha > 0 (the root of alpha), the scan
//    searches on the verdict, whose edge is the edge of the marginal band |alpha| <= tau
//    max(1, |lambda|). The two ends differ by at most the tolerance plus the width of
//    that band in p (tau max(1,|lambda|) / |d alpha / dp|, ~1e-12 p.u. for the PMSM loops).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

struct ScanOptions {
  double tolerance = 1e-9;           ///< bisection tolerance in the parameter (unit of p), > 0
  double marginal_tolerance = 1e-9;  ///< as in StabilityOptions (relative), >= 0
  int max_bisections = 200;          ///< safety cap per boundary, >= 1
  int threads = 1;                   ///< >= 0, 0 = hardware_concurrency(); verdict_at must then be thread-safe
  std::string validate() const;      ///< "" when valid
};

struct ScanSummary {
  std::size_t points = 0;                              ///< grid points
  std::size_t stable = 0, marginal = 0, unstable = 0;  ///< grid points per verdict
  std::vector<Interval> unstable_intervals;            ///< refined, see file comment
  std::vector<Interval> marginal_intervals;
  std::size_t routh_hurwitz = 0;  ///< verdicts (grid + refinement) decided by Routh-Hurwitz
  std::size_t evaluations = 0;    ///< verdicts computed (grid + refinement)
};

namespace detail {

struct VerdictRun {
  Verdict verdict;
  std::size_t first, last;  ///< grid indices, inclusive
};

/// Grid point i of linspace(lo, hi, n) (identical to core::linspace).
inline double linspace_point(double lo, double hi, std::size_t n, std::size_t i) {
  if (n == 1) return lo;
  if (i + 1 == n) return hi;
  return static_cast<double>(i) * ((hi - lo) / static_cast<double>(n - 1)) + lo;
}

/// true when verdict_at(p0, p1) gives the verdicts of two points at once (as stability_verdict_pair;
/// the scan then hands out neighbouring grid points in pairs).
template <class F, class = void>
struct PairVerdicts : std::false_type {};
template <class F>
struct PairVerdicts<F, std::enable_if_t<std::is_invocable_v<F&, double, double>>>
    : std::is_convertible<std::invoke_result_t<F&, double, double>, std::array<FastVerdict, 2>> {};
template <class VerdictAt>
constexpr bool verdicts_in_pairs = PairVerdicts<std::remove_reference_t<VerdictAt>>::value;

/// Refinement and interval assembly from the merged runs (serial; implemented in scan.cpp).
using ScanVerdictFunction = std::function<FastVerdict(double)>;
void finish_scan(const ScanVerdictFunction& verdict_at, double lo, double hi, std::size_t n,
                 const std::vector<VerdictRun>& runs, const ScanOptions& options, ScanSummary& out);

}  // namespace detail

/// Stability-only scan of verdict_at(p) -> FastVerdict (e.g. stability_verdict<N>(A(p))) over
/// linspace(lo, hi, points), lo < hi finite, points >= 2 (file comment). A verdict_at that also
/// takes two points, verdict_at(p0, p1) -> std::array<FastVerdict, 2> (e.g. stability_verdict_pair
/// of A(p0), A(p1)), gets the grid in pairs; its verdicts must be those of the one-point call.
/// Throws InputError for bad arguments; rethrows the first exception of verdict_at.
template <class VerdictAt>
ScanSummary stability_scan(VerdictAt&& verdict_at, double lo, double hi, std::size_t points,
                           const ScanOptions& options = {}) {
  throw_if_invalid(options.validate());
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi) || points < 2)
    throw InputError("stability_scan: [" + std::to_string(lo) + ", " + std::to_string(hi) + "] with " +
                     std::to_string(points) + " points: need finite lo < hi and >= 2 points");
  ScanSummary out;
  out.points = points;
  // Contiguous chunks handed out dynamically (the cost per point varies where the fallback
  // to eigenvalues kicks in); each chunk records its runs and counts.
  const std::size_t chunk = std::max<std::size_t>(1024, points / 256 + 1);
  const std::size_t chunks = (points + chunk - 1) / chunk;
  struct ChunkResult {
    std::vector<detail::VerdictRun> runs;
    std::size_t count[3] = {0, 0, 0};
    std::size_t rh = 0;
  };
  std::vector<ChunkResult> results(chunks);
  detail::parallel_for(chunks, options.threads, [&](std::size_t c) {
    // accumulated locally, stored once: the results of neighbouring chunks share cache lines
    ChunkResult r;
    const auto record = [&r](const FastVerdict& v, std::size_t i) {
      ++r.count[static_cast<int>(v.verdict)];
      r.rh += v.by_routh_hurwitz;
      if (!r.runs.empty() && r.runs.back().verdict == v.verdict)
        r.runs.back().last = i;
      else
        r.runs.push_back(detail::VerdictRun{v.verdict, i, i});
    };
    const std::size_t a = c * chunk, b = std::min(points, a + chunk);
    std::size_t i = a;
    if constexpr (detail::verdicts_in_pairs<VerdictAt>) {
      for (; i + 1 < b; i += 2) {
        const std::array<FastVerdict, 2> v =
            verdict_at(detail::linspace_point(lo, hi, points, i), detail::linspace_point(lo, hi, points, i + 1));
        record(v[0], i);
        record(v[1], i + 1);
      }
    }
    for (; i < b; ++i) record(verdict_at(detail::linspace_point(lo, hi, points, i)), i);
    results[c] = std::move(r);
  });
  std::vector<detail::VerdictRun> runs;
  for (const ChunkResult& r : results) {
    out.stable += r.count[0];
    out.marginal += r.count[1];
    out.unstable += r.count[2];
    out.routh_hurwitz += r.rh;
    for (const detail::VerdictRun& run : r.runs) {
      if (!runs.empty() && runs.back().verdict == run.verdict)
        runs.back().last = run.last;
      else
        runs.push_back(run);
    }
  }
  out.evaluations = points;
  detail::finish_scan([&](double p) { return FastVerdict(verdict_at(p)); }, lo, hi, points, runs,
                      options, out);
  return out;
}

}  // namespace obstab::core
