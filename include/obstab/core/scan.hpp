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
#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/stability.hpp"

namespace obstab::core {

struct ScanOptions {
  double tolerance = 1e-9;           ///< bisection tolerance in the parameter (unit of p), > 0
  double marginal_tolerance = 1e-9;  ///< as in StabilityOptions (relative), >= 0
  int max_bisections = 200;          ///< safety cap per boundary, >= 1
  int threads = 1;               ///< >= 0, 0 = hardware_concurrency(); verdict_at must then be thread-safe
  std::string validate() const;  ///< "" when valid
};

struct ScanSummary {
  std::size_t points = 0;                              ///< grid points
  std::size_t stable = 0, marginal = 0, unstable = 0;  ///< grid points per verdict
  std::vector<Interval> unstable_intervals;            ///< refined, see file comment
  std::vector<Interval> marginal_intervals;
  std::size_t routh_hurwitz = 0;  ///< verdicts (grid + refinement) decided by Routh-Hurwitz
  std::size_t evaluations = 0;    ///< verdicts computed (grid + refinement)
};

/// The verdict at one point p (e.g. stability_verdict<N>(A(p))).
using ScanVerdictFunction = std::function<FastVerdict(double p)>;
/// The verdicts at two points p0, p1 (e.g. stability_verdict_pair<N>(A(p0), A(p1))); they must be
/// those of the one-point function.
using ScanPairVerdictFunction = std::function<std::array<FastVerdict, 2>(double p0, double p1)>;

/// Stability-only scan of verdict_at(p) over linspace(lo, hi, points), lo < hi finite,
/// points >= 2 (file comment), in options.threads threads (verdict_at must then be thread-safe).
/// Throws InputError for bad arguments; rethrows the first exception of verdict_at.
ScanSummary stability_scan(const ScanVerdictFunction& verdict_at, double lo, double hi, std::size_t points,
                           const ScanOptions& options = {});
/// The same with the grid handed to pair_at in pairs of neighbouring points (verdict_at for the
/// odd points at chunk ends and for the refinement).
ScanSummary stability_scan(const ScanVerdictFunction& verdict_at, const ScanPairVerdictFunction& pair_at,
                           double lo, double hi, std::size_t points, const ScanOptions& options = {});

}  // namespace obstab::core
