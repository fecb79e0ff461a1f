#include "obstab/core/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace obstab::core {

std::string validate_grid(const std::vector<double>& grid, const std::string& what) {
  if (grid.empty()) return what + " size = 0: must have at least 1 point";
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!std::isfinite(grid[i]))
      return what + "[" + std::to_string(i) + "] = " + format_value(grid[i]) + ": must be finite";
    if (i > 0 && !(grid[i] > grid[i - 1]))
      return what + "[" + std::to_string(i) + "] = " + format_value(grid[i]) +
             ": must be strictly increasing (previous " + format_value(grid[i - 1]) + ")";
  }
  return "";
}

void min_cost_assignment(const Eigen::MatrixXd& cost, AssignmentWorkspace& ws) {
  // Hungarian algorithm with potentials (shortest augmenting path), 1-based internal indexing:
  // u, v are the row / column potentials, p[j] the row matched to column j, way[] the path.
  const int n = static_cast<int>(cost.rows());
  if (cost.cols() != cost.rows())
    throw InputError("min_cost_assignment: cost = " + std::to_string(cost.rows()) + "x" +
                     std::to_string(cost.cols()) + ": must be square");
  if (!cost.allFinite()) throw InputError("min_cost_assignment: every cost must be finite");
  const double inf = std::numeric_limits<double>::infinity();
  const auto sz = static_cast<std::size_t>(n) + 1;
  ws.u.assign(sz, 0.0);
  ws.v.assign(sz, 0.0);
  ws.minv.resize(sz);
  ws.p.assign(sz, 0);
  ws.way.assign(sz, 0);
  ws.used.resize(sz);
  auto &u = ws.u, &v = ws.v, &minv = ws.minv;
  auto &p = ws.p, &way = ws.way;
  auto& used = ws.used;
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[static_cast<std::size_t>(j0)] = 1;
      const int i0 = p[static_cast<std::size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        const auto sj = static_cast<std::size_t>(j);
        if (used[sj]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[static_cast<std::size_t>(i0)] - v[sj];
        if (cur < minv[sj]) {
          minv[sj] = cur;
          way[sj] = j0;
        }
        if (minv[sj] < delta) {
          delta = minv[sj];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        const auto sj = static_cast<std::size_t>(j);
        if (used[sj]) {
          u[static_cast<std::size_t>(p[sj])] += delta;
          v[sj] -= delta;
        } else {
          minv[sj] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<std::size_t>(j0)] != 0);
    do {
      const int j1 = way[static_cast<std::size_t>(j0)];
      p[static_cast<std::size_t>(j0)] = p[static_cast<std::size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  ws.col.resize(static_cast<std::size_t>(n));
  for (int j = 1; j <= n; ++j) ws.col[static_cast<std::size_t>(p[static_cast<std::size_t>(j)] - 1)] = j - 1;
}

std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost) {
  AssignmentWorkspace ws;
  min_cost_assignment(cost, ws);
  return ws.col;
}

namespace detail {

void match_branches(const Eigen::VectorXcd& predicted, Eigen::VectorXcd& current, MatchWorkspace& ws) {
  const Eigen::Index n = current.size();
  if (n <= 1) return;
  ws.reordered.resize(n);
  // Exact fast path: when every predicted point has a strictly nearest eigenvalue and these are all
  // different, that permutation is the unique minimum-cost assignment (its cost is the sum of the
  // row minima, a lower bound for every assignment, and any other assignment moves some row off
  // its strict minimum), i.e. what the Hungarian algorithm returns. Squared distances are compared
  // with a relative margin of 1e-6, far above the rounding of |.|, so "strictly nearest" holds for
  // the |.| costs as well. Otherwise (near-ties, crossings): the Hungarian algorithm.
  {
    auto& col = ws.assignment.col;
    auto& taken = ws.assignment.used;
    col.resize(static_cast<std::size_t>(n));
    taken.assign(static_cast<std::size_t>(n), 0);
    bool ok = true;
    for (Eigen::Index i = 0; i < n && ok; ++i) {
      double best = std::numeric_limits<double>::infinity(), second = best;
      Eigen::Index jb = -1;
      for (Eigen::Index j = 0; j < n; ++j) {
        const double d = std::norm(predicted(i) - current(j));
        if (d < best) {
          second = best;
          best = d;
          jb = j;
        } else if (d < second) {
          second = d;
        }
      }
      ok = jb >= 0 && best < (1.0 - 1e-6) * second && !taken[static_cast<std::size_t>(jb)];
      if (ok) {
        taken[static_cast<std::size_t>(jb)] = 1;
        col[static_cast<std::size_t>(i)] = static_cast<int>(jb);
      }
    }
    if (ok) {
      for (Eigen::Index i = 0; i < n; ++i) ws.reordered(i) = current(col[static_cast<std::size_t>(i)]);
      current.swap(ws.reordered);
      return;
    }
  }
  ws.cost.resize(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i) ws.cost(i, j) = std::abs(predicted(i) - current(j));
  min_cost_assignment(ws.cost, ws.assignment);
  for (Eigen::Index i = 0; i < n; ++i)
    ws.reordered(i) = current(ws.assignment.col[static_cast<std::size_t>(i)]);
  current.swap(ws.reordered);
}

}  // namespace detail

namespace {
template <class Matrix, class Builder>
Eigen::VectorXcd checked_eigenvalues(const Builder& A_of_p, double p) {
  const Matrix A = A_of_p(p);
  if (A.rows() == 0 || A.rows() != A.cols())
    throw InputError("pole_locus: A(p) at p = " + format_value(p) + " is " + std::to_string(A.rows()) + "x" +
                     std::to_string(A.cols()) + ": must be non-empty and square");
  if (!A.allFinite())  // a failed computation of A (overflow), not an input
    throw std::runtime_error("pole_locus: the linear model at p = " + format_value(p) +
                             " is not finite (overflow; are the parameters in range?)");
  return eigenvalues(A);
}
}  // namespace

PoleLocus pole_locus(const MatrixBuilder& A_of_p, const std::vector<double>& grid,
                     const LocusOptions& options) {
  return detail::pole_locus_impl(
      [&](double p, const Eigen::VectorXcd*) { return checked_eigenvalues<Eigen::MatrixXd>(A_of_p, p); },
      grid, options);
}

PoleLocus pole_locus(const MatrixBuilder& A_of_p, const std::vector<double>& grid) {
  return pole_locus(A_of_p, grid, LocusOptions{});
}

PoleLocus pole_locus_complex(const ComplexMatrixBuilder& A_of_p, const std::vector<double>& grid,
                             const LocusOptions& options) {
  return detail::pole_locus_impl(
      [&](double p, const Eigen::VectorXcd*) { return checked_eigenvalues<Eigen::MatrixXcd>(A_of_p, p); },
      grid, options);
}

}  // namespace obstab::core
