#pragma once
// The streaming scan of include/obstab/core/scan.hpp as a template on the verdict function:
// private to the library. src/core/scan.cpp instantiates it for the std::function interface;
// src/pmsm/analysis.cpp for its fixed-size verdicts, inlined into the loop over the grid.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/parallel_for.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/scan.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

namespace detail {

struct VerdictRun {
  Verdict verdict;
  std::size_t first, last;  ///< grid indices, inclusive
};

using core::linspace_point;  // obstab/core/frequency_response.hpp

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
void finish_scan(const ScanVerdictFunction& verdict_at, double lo, double hi, std::size_t n,
                 const std::vector<VerdictRun>& runs, const ScanOptions& options, ScanSummary& out);

/// stability_scan (include/obstab/core/scan.hpp) of any callable verdict_at(p) -> FastVerdict,
/// inlined into the loop over the grid. A verdict_at that also takes two points,
/// verdict_at(p0, p1) -> std::array<FastVerdict, 2>, gets the grid in pairs.
template <class VerdictAt>
ScanSummary stream_scan(VerdictAt&& verdict_at, double lo, double hi, std::size_t points,
                        const ScanOptions& options) {
  throw_if_invalid(options.validate());
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi) || points < 2)
    throw InputError("stability_scan: [" + format_value(lo) + ", " + format_value(hi) + "] with " +
                     std::to_string(points) + " points: need finite lo < hi and >= 2 points");
  ScanSummary out;
  out.points = points;
  // Contiguous chunks handed out dynamically (the cost per point varies where the fallback
  // to eigenvalues kicks in); each chunk records its runs and counts.
  const std::size_t chunk = std::max<std::size_t>(1024, points / 256 + 1);
  const std::size_t chunks = (points + chunk - 1) / chunk;
  struct ChunkResult {
    std::vector<VerdictRun> runs;
    std::size_t count[3] = {0, 0, 0};
    std::size_t rh = 0;
  };
  std::vector<ChunkResult> results(chunks);
  parallel_for(chunks, options.threads, [&](std::size_t c) {
    // accumulated locally, stored once: the results of neighbouring chunks share cache lines
    ChunkResult r;
    const auto record = [&r](const FastVerdict& v, std::size_t i) {
      ++r.count[static_cast<int>(v.verdict)];
      r.rh += v.by_routh_hurwitz;
      if (!r.runs.empty() && r.runs.back().verdict == v.verdict)
        r.runs.back().last = i;
      else
        r.runs.push_back(VerdictRun{v.verdict, i, i});
    };
    const std::size_t a = c * chunk, b = std::min(points, a + chunk);
    std::size_t i = a;
    if constexpr (verdicts_in_pairs<VerdictAt>) {
      for (; i + 1 < b; i += 2) {
        const std::array<FastVerdict, 2> v =
            verdict_at(linspace_point(lo, hi, points, i), linspace_point(lo, hi, points, i + 1));
        record(v[0], i);
        record(v[1], i + 1);
      }
    }
    for (; i < b; ++i) record(verdict_at(linspace_point(lo, hi, points, i)), i);
    results[c] = std::move(r);
  });
  std::vector<VerdictRun> runs;
  for (const ChunkResult& r : results) {
    out.stable += r.count[0];
    out.marginal += r.count[1];
    out.unstable += r.count[2];
    out.routh_hurwitz += r.rh;
    for (const VerdictRun& run : r.runs) {
      if (!runs.empty() && runs.back().verdict == run.verdict)
        runs.back().last = run.last;
      else
        runs.push_back(run);
    }
  }
  out.evaluations = points;
  finish_scan([&](double p) { return FastVerdict(verdict_at(p)); }, lo, hi, points, runs, options, out);
  return out;
}

}  // namespace detail

}  // namespace obstab::core
