#include "obstab/core/scan.hpp"

#include <algorithm>
#include <cmath>

#include "core/scan_stream.hpp"

namespace obstab::core {

std::string ScanOptions::validate() const {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    return "scan.tolerance = " + format_value(tolerance) + ": must be > 0 and finite (unit of p)";
  if (!(marginal_tolerance >= 0.0) || !std::isfinite(marginal_tolerance))
    return "scan.marginal_tolerance = " + format_value(marginal_tolerance) +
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
    return v;
  };
  // Boundary search between a (verdict == inside) and b (verdict outside != inside), either order
  // on the axis; the bracket [a, b] keeps that property and shrinks to o.tolerance. Bisection,
  // with secant steps on f = alpha - m (edge of an unstable run, or of a marginal run next to an
  // unstable point) or f = alpha + m (the other edges) once both ends carry alpha and m, i.e. were
  // decided by eigenvalues, which is what happens near an edge, where Routh-Hurwitz is
  // inconclusive. A secant point is kept at least min(w/4, tolerance/2) inside the bracket of
  // width w, so that a good estimate closes the bracket on the next step; after two secant steps
  // in a row that did not halve the bracket, one bisection step follows (Dekker's safeguard). A
  // smooth crossing takes a few evaluations instead of log2(grid step / tolerance) bisections.
  const auto edge = [&](double a, double b, Verdict inside, Verdict outside) {
    double alpha_a = NAN, band_a = NAN, alpha_b = NAN, band_b = NAN;
    int slow_secants = 0;
    for (int it = 0; it < o.max_bisections && std::abs(b - a) > o.tolerance; ++it) {
      const double w = std::abs(b - a);
      double x = 0.5 * (a + b);
      bool secant = false;
      if (slow_secants < 2 && std::isfinite(alpha_a + band_a + alpha_b + band_b)) {
        const bool upper =
            inside == Verdict::unstable || (inside == Verdict::marginal && outside == Verdict::unstable);
        const double fa = upper ? alpha_a - band_a : alpha_a + band_a;
        const double fb = upper ? alpha_b - band_b : alpha_b + band_b;
        if ((fa > 0.0 && fb <= 0.0) || (fa < 0.0 && fb >= 0.0) || (fa == 0.0 && fb != 0.0)) {
          const double d = std::min(0.25 * w, 0.5 * o.tolerance);
          x = std::clamp(a + (b - a) * (fa / (fa - fb)), std::min(a, b) + d, std::max(a, b) - d);
          secant = true;
        }
      }
      if (x == a || x == b) break;
      const FastVerdict v = eval(x);
      if (v.verdict == inside) {
        a = x;
        alpha_a = v.alpha;
        band_a = v.band;
      } else {
        b = x;
        outside = v.verdict;
        alpha_b = v.alpha;
        band_b = v.band;
      }
      slow_secants = secant && std::abs(b - a) > 0.5 * w ? slow_secants + 1 : 0;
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
    return (a == Verdict::stable && b == Verdict::unstable) ||
           (a == Verdict::unstable && b == Verdict::stable);
  };
  const auto left_end = [&](std::size_t r) {
    const VerdictRun& x = runs[r];
    if (x.first == 0) return lo;
    if (x.verdict == Verdict::unstable && transversal(r - 1))
      return edge(grid(x.first), grid(x.first - 2), x.verdict, runs[r - 2].verdict);
    return edge(grid(x.first), grid(x.first - 1), x.verdict, runs[r - 1].verdict);
  };
  const auto right_end = [&](std::size_t r) {
    const VerdictRun& x = runs[r];
    if (x.last + 1 == n) return hi;
    if (x.verdict == Verdict::unstable && transversal(r + 1))
      return edge(grid(x.last), grid(x.last + 2), x.verdict, runs[r + 2].verdict);
    return edge(grid(x.last), grid(x.last + 1), x.verdict, runs[r + 1].verdict);
  };
  for (std::size_t r = 0; r < R; ++r) {
    if (runs[r].verdict == Verdict::unstable)
      out.unstable_intervals.push_back(Interval{left_end(r), right_end(r)});
    else if (runs[r].verdict == Verdict::marginal && !transversal(r))
      out.marginal_intervals.push_back(Interval{left_end(r), right_end(r)});
  }
}

}  // namespace detail

ScanSummary stability_scan(const ScanVerdictFunction& verdict_at, double lo, double hi, std::size_t points,
                           const ScanOptions& options) {
  return detail::stream_scan(verdict_at, lo, hi, points, options);
}

ScanSummary stability_scan(const ScanVerdictFunction& verdict_at, const ScanPairVerdictFunction& pair_at,
                           double lo, double hi, std::size_t points, const ScanOptions& options) {
  struct Both {
    const ScanVerdictFunction& one;
    const ScanPairVerdictFunction& two;
    FastVerdict operator()(double p) const { return one(p); }
    std::array<FastVerdict, 2> operator()(double p0, double p1) const { return two(p0, p1); }
  };
  return detail::stream_scan(Both{verdict_at, pair_at}, lo, hi, points, options);
}

}  // namespace obstab::core
