#include "obstab/core/scan.hpp"

#include <cmath>

namespace obstab::core {

std::string ScanOptions::validate() const {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    return "scan.tolerance = " + std::to_string(tolerance) + ": must be > 0 and finite (unit of p)";
  if (!(marginal_tolerance >= 0.0) || !std::isfinite(marginal_tolerance))
    return "scan.marginal_tolerance = " + std::to_string(marginal_tolerance) +
           ": must be >= 0 and finite (relative)";
  if (max_bisections < 1) return "scan.max_bisections = " + std::to_string(max_bisections) + ": must be >= 1";
  if (threads < 0) return "scan.threads = " + std::to_string(threads) + ": must be >= 0";
  return "";
}

namespace detail {

void finish_scan(const ScanVerdictFunction& verdict_at, double lo, double hi, std::size_t n,
                 const std::vector<VerdictRun>& runs, const ScanOptions& o, ScanSummary& out) {
  const auto grid = [&](std::size_t i) { return linspace_point(lo, hi, n, i); };
  const auto eval = [&](double p) {
    const FastVerdict v = verdict_at(p);
    ++out.evaluations;
    out.routh_hurwitz += v.by_routh_hurwitz;
    return v.verdict;
  };
  // Bisection between a (verdict == inside) and b (verdict != inside), either order on the axis.
  const auto edge = [&](double a, double b, Verdict inside) {
    for (int it = 0; it < o.max_bisections && std::abs(b - a) > o.tolerance; ++it) {
      const double mid = 0.5 * (a + b);
      if (mid == a || mid == b) break;
      if (eval(mid) == inside) a = mid; else b = mid;
    }
    return 0.5 * (a + b);
  };
  const std::size_t R = runs.size();
  // Run r is a single marginal point between a stable and an unstable run (transversal crossing).
  const auto transversal = [&](std::size_t r) {
    if (r == 0 || r + 1 >= R) return false;
    const VerdictRun& x = runs[r];
    if (x.verdict != Verdict::marginal || x.first != x.last) return false;
    const Verdict a = runs[r - 1].verdict, b = runs[r + 1].verdict;
    return (a == Verdict::stable && b == Verdict::unstable) || (a == Verdict::unstable && b == Verdict::stable);
  };
  const auto left_end = [&](std::size_t r) {
    const VerdictRun& x = runs[r];
    if (x.first == 0) return lo;
    if (x.verdict == Verdict::unstable && transversal(r - 1))
      return edge(grid(x.first), grid(x.first - 2), x.verdict);
    return edge(grid(x.first), grid(x.first - 1), x.verdict);
  };
  const auto right_end = [&](std::size_t r) {
    const VerdictRun& x = runs[r];
    if (x.last + 1 == n) return hi;
    if (x.verdict == Verdict::unstable && transversal(r + 1))
      return edge(grid(x.last), grid(x.last + 2), x.verdict);
    return edge(grid(x.last), grid(x.last + 1), x.verdict);
  };
  for (std::size_t r = 0; r < R; ++r) {
    if (runs[r].verdict == Verdict::unstable)
      out.unstable_intervals.push_back(Interval{left_end(r), right_end(r)});
    else if (runs[r].verdict == Verdict::marginal && !transversal(r))
      out.marginal_intervals.push_back(Interval{left_end(r), right_end(r)});
  }
}

}  // namespace detail

}  // namespace obstab::core
