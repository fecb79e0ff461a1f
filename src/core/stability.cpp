#include "obstab/core/stability.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <thread>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "core/parallel_for.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

std::string to_string(Verdict v) {
  switch (v) {
    case Verdict::stable:
      return "stable";
    case Verdict::marginal:
      return "marginal";
    case Verdict::unstable:
      return "unstable";
    case Verdict::undetermined:
      return "undetermined";
  }
  return "unknown";
}

VerdictAccuracy verdict_accuracy(const Eigen::MatrixXd& A) {
  if (A.rows() == 0 || A.rows() != A.cols())
    throw InputError("verdict_accuracy: A = " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()) +
                     ": must be square and not empty");
  if (!A.allFinite()) throw InputError("verdict_accuracy: A: every entry must be finite");
  VerdictAccuracy r;
  r.matrix_norm = A.norm();
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, true);
  if (es.info() != Eigen::Success) {
    r.alpha = std::numeric_limits<double>::quiet_NaN();
    r.eigenvector_condition = r.condition = r.residual = std::numeric_limits<double>::infinity();
    return r;
  }
  const Eigen::VectorXcd lambda = es.eigenvalues();
  Eigen::MatrixXcd V = es.eigenvectors();
  for (Eigen::Index j = 0; j < V.cols(); ++j) {
    const double nv = V.col(j).norm();
    if (nv > 0) V.col(j) /= nv;
  }
  Eigen::Index k = 0;
  r.alpha = lambda.real().maxCoeff(&k);
  const Eigen::MatrixXcd Ac = A.cast<std::complex<double>>();
  const double scale = r.matrix_norm > 0 ? r.matrix_norm : 1.0;
  for (Eigen::Index j = 0; j < V.cols(); ++j)
    r.residual = std::max(r.residual, (Ac * V.col(j) - lambda(j) * V.col(j)).norm() / scale);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXcd>(V).singularValues();
  r.eigenvector_condition =
      sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  // Distance of A to a matrix with an eigenvalue on the imaginary axis at j Im(lambda*).
  const Eigen::MatrixXcd shifted =
      Ac - std::complex<double>(0.0, lambda(k).imag()) * Eigen::MatrixXcd::Identity(A.rows(), A.cols());
  const Eigen::VectorXd sd = Eigen::JacobiSVD<Eigen::MatrixXcd>(shifted).singularValues();
  const double d = sd(sd.size() - 1);
  r.condition =
      r.matrix_norm == 0 ? 0.0 : (d > 0 ? r.matrix_norm / d : std::numeric_limits<double>::infinity());
  return r;
}

SpectrumVerdict classify(const Eigen::VectorXcd& lambda, double marginal_tolerance) {
  if (lambda.size() == 0) throw InputError("classify: no eigenvalues: need at least one");
  return classify_values(lambda, marginal_tolerance);
}

std::string StabilityOptions::validate() const {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    return "stability.tolerance = " + format_value(tolerance) + ": must be > 0 and finite (unit of p)";
  if (!(marginal_tolerance >= 0.0) || !std::isfinite(marginal_tolerance))
    return "stability.marginal_tolerance = " + format_value(marginal_tolerance) +
           ": must be >= 0 and finite (relative)";
  if (max_bisections < 1)
    return "stability.max_bisections = " + std::to_string(max_bisections) + ": must be >= 1";
  return "";
}

std::string StabilityMapOptions::validate() const {
  if (!(marginal_tolerance >= 0.0) || !std::isfinite(marginal_tolerance))
    return "stability_map.marginal_tolerance = " + format_value(marginal_tolerance) +
           ": must be >= 0 and finite (relative)";
  if (threads < 0) return "stability_map.threads = " + std::to_string(threads) + ": must be >= 0";
  return "";
}

std::size_t StabilityMap::count(Verdict v) const {
  return static_cast<std::size_t>(std::count(verdict.begin(), verdict.end(), v));
}

namespace {

// `where()` builds the location text only when an error is thrown (no string per point).
template <class Matrix, class Where>
SpectrumVerdict classify_matrix(const Matrix& A, const Where& where, double marginal_tolerance) {
  if (A.rows() == 0 || A.rows() != A.cols())
    throw InputError("stability: A at " + where() + " is " + std::to_string(A.rows()) + "x" +
                     std::to_string(A.cols()) + ": must be non-empty and square");
  if (!A.allFinite())  // a failed computation of A (overflow), not an input
    throw std::runtime_error("stability: the linear model at " + where() +
                             " is not finite (overflow; are the parameters in range?)");
  return classify(eigenvalues(A), marginal_tolerance);
}

template <class Matrix>
SpectrumVerdict classify_matrix(const Matrix& A, double p, double marginal_tolerance) {
  return classify_matrix(
      A, [p] { return "p = " + format_value(p); }, marginal_tolerance);
}

using detail::VerdictFunction;

class Refiner {
 public:
  Refiner(const VerdictFunction& verdict_of_p, const StabilityOptions& o, StabilityReport& r)
      : verdict_of_p_(verdict_of_p), o_(o), r_(r) {}

  SpectrumVerdict eval(double p) {
    const SpectrumVerdict s = verdict_of_p_(p);
    ++r_.evaluations;
    if (s.max_real_part > r_.max_real_part) {
      r_.max_real_part = s.max_real_part;
      r_.parameter_at_max = p;
    }
    return s;
  }

  // Bisection between a (pred true) and b (pred false), in either order on the axis, until the
  // bracket is within the tolerance; returns the bracket midpoint (error <= tolerance / 2).
  template <class Pred>
  double bisect(double a, double b, Pred pred) {
    for (int it = 0; it < o_.max_bisections && std::abs(b - a) > o_.tolerance; ++it) {
      const double mid = 0.5 * (a + b);
      if (mid == a || mid == b) break;  // floating-point resolution reached
      if (pred(eval(mid)))
        a = mid;
      else
        b = mid;
    }
    return 0.5 * (a + b);
  }

  // Root of alpha between a stable-side point s and an unstable-side point u.
  double root(double s, double u) {
    return bisect(u, s, [](const SpectrumVerdict& v) { return v.max_real_part > 0.0; });
  }
  // Edge of the set {verdict == inside} between a point with that verdict and one without.
  double edge(double in, double out, Verdict inside) {
    return bisect(in, out, [inside](const SpectrumVerdict& v) { return v.verdict == inside; });
  }

 private:
  const VerdictFunction& verdict_of_p_;
  const StabilityOptions& o_;
  StabilityReport& r_;
};

StabilityReport intervals(const VerdictFunction& verdict_of_p, const std::vector<double>& grid,
                          const StabilityOptions& options) {
  throw_if_invalid(validate_grid(grid, "stability grid"));
  throw_if_invalid(options.validate());
  StabilityReport r;
  r.max_real_part = -std::numeric_limits<double>::infinity();
  r.parameter_at_max = grid.front();
  Refiner ref(verdict_of_p, options, r);
  const std::size_t n = grid.size();
  r.grid_max_real_part.resize(n);
  r.grid_verdict.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const SpectrumVerdict s = ref.eval(grid[i]);
    r.grid_max_real_part[i] = s.max_real_part;
    r.grid_verdict[i] = s.verdict;
  }
  const auto& v = r.grid_verdict;
  const auto V = [&](std::size_t i) { return v[i]; };
  // A single marginal grid point with a stable neighbour on one side and an unstable one on the
  // other: the grid landed inside the band of a transversal crossing.
  const auto transversal = [&](std::size_t i) {
    if (V(i) != Verdict::marginal || i == 0 || i + 1 >= n) return false;
    return (V(i - 1) == Verdict::stable && V(i + 1) == Verdict::unstable) ||
           (V(i - 1) == Verdict::unstable && V(i + 1) == Verdict::stable);
  };
  // Refined left end of a run starting at grid index a with verdict `inside`.
  const auto left_end = [&](std::size_t a, Verdict inside) -> double {
    if (a == 0) return grid.front();
    const std::size_t q = a - 1;
    if (inside == Verdict::unstable) {
      if (V(q) == Verdict::stable) return ref.root(grid[q], grid[a]);
      if (transversal(q)) return ref.root(grid[q - 1], grid[a]);
    }
    return ref.edge(grid[a], grid[q], inside);
  };
  const auto right_end = [&](std::size_t b, Verdict inside) -> double {
    if (b + 1 == n) return grid.back();
    const std::size_t q = b + 1;
    if (inside == Verdict::unstable) {
      if (V(q) == Verdict::stable) return ref.root(grid[q], grid[b]);
      if (transversal(q)) return ref.root(grid[q + 1], grid[b]);
    }
    return ref.edge(grid[b], grid[q], inside);
  };
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && V(j + 1) == V(i)) ++j;
    if (V(i) == Verdict::unstable) {
      r.unstable.push_back(Interval{left_end(i, Verdict::unstable), right_end(j, Verdict::unstable)});
    } else if (V(i) == Verdict::marginal && !(i == j && transversal(i))) {
      r.marginal.push_back(Interval{left_end(i, Verdict::marginal), right_end(j, Verdict::marginal)});
    }
    i = j + 1;
  }
  return r;
}

}  // namespace

StabilityReport stability_intervals(const MatrixBuilder& A_of_p, const std::vector<double>& grid,
                                    const StabilityOptions& options) {
  const double mt = options.marginal_tolerance;
  return intervals([&](double p) { return classify_matrix(A_of_p(p), p, mt); }, grid, options);
}

StabilityReport stability_intervals_complex(const ComplexMatrixBuilder& A_of_p,
                                            const std::vector<double>& grid,
                                            const StabilityOptions& options) {
  const double mt = options.marginal_tolerance;
  return intervals([&](double p) { return classify_matrix(A_of_p(p), p, mt); }, grid, options);
}

StabilityReport stability_intervals_spectrum(const SpectrumFunction& eigenvalues_of_p,
                                             const std::vector<double>& grid,
                                             const StabilityOptions& options) {
  const double mt = options.marginal_tolerance;
  return intervals(
      [&](double p) {
        const Eigen::VectorXcd l = eigenvalues_of_p(p);
        if (l.size() == 0)
          throw InputError("stability: eigenvalues at p = " + format_value(p) + ": must be a non-empty list");
        if (!l.allFinite())
          throw std::runtime_error("stability: the eigenvalues at p = " + format_value(p) +
                                   " are not finite (overflow; are the parameters in range?)");
        return classify(l, mt);
      },
      grid, options);
}

StabilityMap stability_map_verdicts(const MapVerdictFunction& verdict_of_p1p2,
                                    const std::vector<double>& grid1, const std::vector<double>& grid2,
                                    const StabilityMapOptions& options) {
  throw_if_invalid(validate_grid(grid1, "stability_map grid1"));
  throw_if_invalid(validate_grid(grid2, "stability_map grid2"));
  throw_if_invalid(options.validate());
  StabilityMap map;
  map.p1 = grid1;
  map.p2 = grid2;
  const std::size_t n1 = grid1.size(), n2 = grid2.size();
  map.max_real_part.resize(static_cast<Eigen::Index>(n1), static_cast<Eigen::Index>(n2));
  map.verdict.assign(n1 * n2, Verdict::stable);
  // One row of p1 per task; each writes only its own points.
  const auto row = [&](std::size_t i) {
    for (std::size_t j = 0; j < n2; ++j) {
      const SpectrumVerdict s = verdict_of_p1p2(grid1[i], grid2[j]);
      map.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = s.max_real_part;
      map.verdict[i * n2 + j] = s.verdict;
    }
  };
  detail::parallel_for(n1, options.threads, row);
  return map;
}

StabilityMap stability_map(const std::function<Eigen::MatrixXd(double, double)>& A_of_p1p2,
                           const std::vector<double>& grid1, const std::vector<double>& grid2,
                           const StabilityMapOptions& options) {
  const double mt = options.marginal_tolerance;
  return stability_map_verdicts(
      [&](double p1, double p2) {
        return classify_matrix(
            A_of_p1p2(p1, p2),
            [p1, p2] { return "(p1, p2) = (" + format_value(p1) + ", " + format_value(p2) + ")"; }, mt);
      },
      grid1, grid2, options);
}

namespace detail {

StabilityReport stability_intervals_verdicts(const VerdictFunction& verdict_of_p,
                                             const std::vector<double>& grid,
                                             const StabilityOptions& options) {
  return intervals(verdict_of_p, grid, options);
}

void parallel_for(std::size_t n, int threads_requested, const std::function<void(std::size_t)>& body) {
  std::size_t threads = threads_requested <= 0 ? std::max(1u, std::thread::hardware_concurrency())
                                               : static_cast<std::size_t>(threads_requested);
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  // Guided self-scheduling: each grab takes 1/16 of the remaining items per thread, at least
  // min_block. Neighbouring items stay with one thread (blocks of single items let two threads
  // write neighbouring results on the same cache lines: 2 threads gave 1.50x instead of 1.88x on
  // the long scan), no block is larger than n / (16 threads) (a
  // thread preempted while it holds a block delays the end by up to that block, and these VMs do
  // preempt), and the last blocks are small, so no thread waits long for the other at the end.
  const std::size_t min_block = std::max<std::size_t>(1, n / (64 * threads));
  std::atomic<std::size_t> next{0};
  std::vector<std::exception_ptr> errors(threads);
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (std::size_t t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      try {
        std::size_t a = next.load();
        while (a < n) {
          const std::size_t size = std::max(min_block, (n - a) / (16 * threads));
          if (!next.compare_exchange_weak(a, a + size)) continue;  // a reloaded: retry
          const std::size_t b = std::min(n, a + size);
          for (std::size_t i = a; i < b; ++i) body(i);
          a = next.load();
        }
      } catch (...) {
        errors[t] = std::current_exception();
        next = n;  // stop the other workers early
      }
    });
  }
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace detail

}  // namespace obstab::core
