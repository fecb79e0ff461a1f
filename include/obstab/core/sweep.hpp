#pragma once
// Pole loci against an arbitrary parameter p (speed, load, a gain, a parameter error, ...).
//
// General control libraries offer root loci against a loop gain only; pole_locus() takes any
// builder p -> A(p) and returns the eigenvalues at every grid point, with the columns ("branches")
// matched between neighbouring points so that every column is a continuous curve.
//
// Branch matching (documented algorithm):
//  1. Each point's eigenvalues are assigned to the branches by an exact minimum-total-distance
//     assignment, sum_k |predicted_k - lambda_sigma(k)| -> min over permutations sigma, solved
//     with the Hungarian (Kuhn-Munkres, shortest augmenting path) algorithm in O(n^3). This is
//     exact for every n, not a greedy nearest-neighbour pass.
//  2. predicted_k is the previous point of branch k (LocusOptions::extrapolate = false), or by
//     default its linear extrapolation from the two previous points,
//       predicted_k = lambda_k[i-1] + (lambda_k[i-1] - lambda_k[i-2]) (p_i - p_{i-1})/(p_{i-1} - p_{i-2}),
//     so that two loci crossing at one point pass through each other instead of bouncing off
//     (plain nearest-neighbour matching cannot tell a crossing from a touch). The first step
//     always matches against the previous point.
//  3. Columns of the first grid point are sorted by (Re, Im) ascending; column j is branch id j.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/eigen.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

/// Builds the state matrix at parameter p; must return the same square size for every p.
using MatrixBuilder = std::function<Eigen::MatrixXd(double p)>;
/// Complex-coefficient variant (e.g. complex space-vector models).
using ComplexMatrixBuilder = std::function<Eigen::MatrixXcd(double p)>;

struct PoleLocus {
  std::vector<double> parameter;  ///< the grid (unit of p)
  Eigen::MatrixXcd eigenvalues;   ///< rows = grid points, cols = branch id (1/s)
  Eigen::Index branches() const { return eigenvalues.cols(); }
};

struct LocusOptions {
  /// Match against the linear extrapolation of each branch (true) or its last point (false).
  bool extrapolate = true;
  std::string validate() const { return ""; }
};

/// Eigenvalue loci of A(p) over a strictly increasing, finite grid (at least one point).
/// Throws InputError for a bad grid, a size change of A(p), or a non-finite entry (naming p).
PoleLocus pole_locus(const MatrixBuilder& A_of_p, const std::vector<double>& grid);
PoleLocus pole_locus(const MatrixBuilder& A_of_p, const std::vector<double>& grid,
                     const LocusOptions& options);
PoleLocus pole_locus_complex(const ComplexMatrixBuilder& A_of_p, const std::vector<double>& grid,
                             const LocusOptions& options = {});

/// Exact minimum-cost assignment of an n x n cost matrix (Hungarian algorithm, O(n^3)):
/// returns col[i], the column assigned to row i, minimising sum_i cost(i, col[i]).
/// Costs must be finite. Ties are broken deterministically.
std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost);

/// Reusable buffers for min_cost_assignment (no allocation once sized for n).
struct AssignmentWorkspace {
  std::vector<double> u, v, minv;
  std::vector<int> p, way, col;
  std::vector<char> used;
};
/// As above, writing the result into ws.col (allocation-free after the first call for n).
void min_cost_assignment(const Eigen::MatrixXd& cost, AssignmentWorkspace& ws);

/// "" when grid is non-empty, finite and strictly increasing; otherwise the reason, naming `what`.
std::string validate_grid(const std::vector<double>& grid, const std::string& what = "grid");

namespace detail {

/// Buffers for match_branches (sized on first use, then reused along the sweep).
struct MatchWorkspace {
  Eigen::MatrixXd cost;
  Eigen::VectorXcd reordered;
  AssignmentWorkspace assignment;
};
/// Reorders `current` in place so that current(k) continues the branch predicted at predicted(k)
/// (minimum total distance).
void match_branches(const Eigen::VectorXcd& predicted, Eigen::VectorXcd& current, MatchWorkspace& ws);

/// Shared implementation: eig_at(p, hint) returns the eigenvalues at p as a VectorXcd-compatible
/// vector; hint is nullptr at the first point, otherwise a prediction of every branch at p (the
/// previous point, then the linear and from the fourth point on the quadratic extrapolation of
/// the previous points), which a fixed-size eig_at passes on as shift hints (eigen.hpp, warm
/// start) and a dynamic one ignores. Hints only save QR steps; matching uses `predicted` above.
/// Streaming form of pole_locus_impl: the grid is point(i) for i = 0 .. m - 1 (finite and strictly
/// increasing, checked point by point: InputError naming `what`), and every matched point is
/// handed to on_point(i, p, lambda) as soon as it is computed; only the three previous points
/// are kept, so the memory does not grow with m. The matching and the hints are those of
/// pole_locus_impl (which is this function storing every point).
template <class EigAt, class PointAt, class OnPoint>
void pole_locus_stream(EigAt&& eig_at, std::size_t m, PointAt&& point, const LocusOptions& options,
                       OnPoint&& on_point, const std::string& what = "pole_locus grid") {
  if (m == 0) throw InputError(what + " size = 0: must have at least 1 point");
  const auto checked = [&](std::size_t i, double previous) {
    const double p = point(i);
    if (!std::isfinite(p))
      throw InputError(what + "[" + std::to_string(i) + "] = " + format_value(p) + ": must be finite");
    if (i > 0 && !(p > previous))
      throw InputError(what + "[" + std::to_string(i) + "] = " + format_value(p) +
                       ": must be strictly increasing (previous " + format_value(previous) + ")");
    return p;
  };
  double p1 = checked(0, 0.0), p2 = 0.0, p3 = 0.0;  // grid points i-1, i-2, i-3
  Eigen::VectorXcd current = eig_at(p1, static_cast<const Eigen::VectorXcd*>(nullptr));
  const Eigen::Index n = current.size();
  // Sort the first point by (Re, Im) so branch ids are reproducible.
  std::sort(current.data(), current.data() + n,
            [](const std::complex<double>& a, const std::complex<double>& b) {
              return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
            });
  on_point(std::size_t{0}, p1, static_cast<const Eigen::VectorXcd&>(current));
  Eigen::VectorXcd l1 = current, l2(n), l3(n);  // eigenvalues at i-1, i-2, i-3
  Eigen::VectorXcd predicted(n), hint(n);
  MatchWorkspace ws;
  for (std::size_t i = 1; i < m; ++i) {
    const double p = checked(i, p1);
    if (options.extrapolate && i >= 2) {
      const double r = (p - p1) / (p1 - p2);
      predicted = l1 + r * (l1 - l2);
    } else {
      predicted = l1;
    }
    if (i >= 3) {  // quadratic (Lagrange) extrapolation from the three previous points
      const double c1 = (p - p2) * (p - p3) / ((p1 - p2) * (p1 - p3));
      const double c2 = (p - p1) * (p - p3) / ((p2 - p1) * (p2 - p3));
      const double c3 = (p - p1) * (p - p2) / ((p3 - p1) * (p3 - p2));
      hint = c1 * l1 + c2 * l2 + c3 * l3;
    } else {
      hint = predicted;
    }
    current = eig_at(p, static_cast<const Eigen::VectorXcd*>(&hint));
    if (current.size() != n)
      throw InputError("pole_locus: A(p) at p = " + format_value(p) + " has " +
                       std::to_string(current.size()) + " eigenvalues: must have " + std::to_string(n) +
                       " at every grid point (same size)");
    match_branches(predicted, current, ws);
    on_point(i, p, static_cast<const Eigen::VectorXcd&>(current));
    l3.swap(l2);
    l2.swap(l1);
    l1 = current;
    p3 = p2;
    p2 = p1;
    p1 = p;
  }
}

template <class EigAt>
PoleLocus pole_locus_impl(EigAt&& eig_at, const std::vector<double>& grid, const LocusOptions& options) {
  throw_if_invalid(validate_grid(grid, "pole_locus grid"));
  PoleLocus out;
  out.parameter = grid;
  pole_locus_stream(
      eig_at, grid.size(), [&grid](std::size_t i) { return grid[i]; }, options,
      [&out, &grid](std::size_t i, double, const Eigen::VectorXcd& lambda) {
        if (i == 0) out.eigenvalues.resize(static_cast<Eigen::Index>(grid.size()), lambda.size());
        out.eigenvalues.row(static_cast<Eigen::Index>(i)) = lambda.transpose();
      });
  return out;
}

/// Warm-start state of a fixed-size locus: the balancing scaling of the previous point.
template <int N>
struct LocusWarmStart {
  std::array<double, N> scaling;
  LocusWarmStart() { scaling.fill(1.0); }
};

/// Eigenvalues of the fixed-size A at p for pole_locus_impl: checks A is finite (naming p) and
/// warm-starts from the branch predictions (shift hints) and the previous balancing.
template <int N>
void locus_eigenvalues(const Eigen::Matrix<double, N, N>& A, double p, const Eigen::VectorXcd* hint,
                       LocusWarmStart<N>& warm, Eigen::VectorXcd& lambda) {
  if (!A.allFinite())  // a failed computation of A (overflow), not an input
    throw std::runtime_error("pole_locus: the linear model at p = " + format_value(p) +
                             " is not finite (overflow; are the parameters in range?)");
  Eigen::Matrix<std::complex<double>, N, 1> out;
  const bool use_hint = hint && hint->size() == N;
  if (detail::small_eigenvalues<N>(A, out, use_hint ? hint->data() : nullptr, warm.scaling.data()))
    lambda = out;
  else
    lambda = eigenvalues(Eigen::MatrixXd(A));  // eigen.hpp: the fallback of eigenvalues<N>
}

}  // namespace detail

/// Fixed-size fast path: builder returns Eigen::Matrix<double, N, N> (no per-point allocation of
/// the matrix or the eigen solver workspace). Same matching as pole_locus().
template <int N, class Builder>
PoleLocus pole_locus_fixed(Builder&& A_of_p, const std::vector<double>& grid,
                           const LocusOptions& options = {}) {
  Eigen::VectorXcd lambda(N);
  detail::LocusWarmStart<N> warm;
  return detail::pole_locus_impl(
      [&](double p, const Eigen::VectorXcd* hint) -> const Eigen::VectorXcd& {
        detail::locus_eigenvalues<N>(A_of_p(p), p, hint, warm, lambda);
        return lambda;
      },
      grid, options);
}

}  // namespace obstab::core
