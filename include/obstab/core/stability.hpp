#pragma once
// Stability verdicts, stability boundaries along a one-parameter sweep, two-parameter maps.
//
// Verdict of a matrix A with eigenvalues lambda_i, spectral abscissa alpha = max_i Re(lambda_i)
// attained by lambda* (1/s), and threshold m = marginal_tolerance * max(1, |lambda*|):
//   stable    alpha < -m
//   marginal  |alpha| <= m     (an eigenvalue on the imaginary axis within the tolerance)
//   unstable  alpha > m
// The threshold is relative to |lambda*| (absolute below 1 rad/s) because the eigenvalue solver's
// error grows like eps*||A||: a lossless oscillator at 1e4 rad/s gets Re = O(1e-12), which must
// not be reported as unstable.
//   undetermined  the sign of alpha is below what double precision resolves for this A (see
//                 verdict_accuracy); set by the callers that check it, never by classify()
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/sweep.hpp"

namespace obstab::core {

enum class Verdict { stable = 0, marginal = 1, unstable = 2, undetermined = 3 };
/// "stable", "marginal", "unstable" or "undetermined".
std::string to_string(Verdict v);

/// How far the sign of the spectral abscissa alpha of A can be trusted in double precision. The
/// computed eigenvalues are exact for A + E with ||E|| of the order of eps ||A||_F. With lambda* the
/// rightmost eigenvalue, d = sigma_min(A - j Im(lambda*) I) is the smallest ||E||_2 that puts an
/// eigenvalue of A + E on the imaginary axis at j Im(lambda*), so condition = ||A||_F / d. The verdict
/// is determined when condition <= kMaxVerdictCondition (a relative change of A of 1e-12 cannot
/// flip it) and every eigenpair has a residual ||A v - lambda v|| / (||A||_F ||v||) <= kMaxEigenResidual.
inline constexpr double kMaxVerdictCondition = 1e12;
inline constexpr double kMaxEigenResidual = 1e-8;
struct VerdictAccuracy {
  double alpha = 0;                  ///< spectral abscissa (1/s), from a general eigensolver
  double matrix_norm = 0;            ///< ||A||_F (1/s)
  double eigenvector_condition = 0;  ///< kappa_2(V), unit columns; inf for a defective A (information)
  double condition = 0;              ///< ||A||_F / sigma_min(A - j Im(lambda*) I); inf at alpha = 0
  double residual = 0;               ///< largest relative eigenpair residual
  bool determined() const { return condition <= kMaxVerdictCondition && residual <= kMaxEigenResidual; }
};
/// For a finite square A (at least 1x1); eigenpairs by Eigen::EigenSolver, sigma_min by SVD.
VerdictAccuracy verdict_accuracy(const Eigen::MatrixXd& A);

struct SpectrumVerdict {
  double max_real_part;  ///< spectral abscissa alpha (1/s)
  double threshold;      ///< m = marginal_tolerance * max(1, |lambda*|) (1/s)
  Verdict verdict;
};
/// Verdict of a set of eigenvalues (non-empty) for a marginal tolerance >= 0 (see file comment).
SpectrumVerdict classify(const Eigen::VectorXcd& lambda, double marginal_tolerance = 1e-9);
/// Same for any Eigen vector of complex eigenvalues (fixed size: no allocation); the caller
/// guarantees a non-empty vector. classify() is this function plus the emptiness check.
template <class Derived>
SpectrumVerdict classify_values(const Eigen::MatrixBase<Derived>& lambda, double marginal_tolerance = 1e-9) {
  Eigen::Index k = 0;
  lambda.real().maxCoeff(&k);
  const double alpha = lambda(k).real();
  const double m = marginal_tolerance * std::max(1.0, std::abs(lambda(k)));
  const Verdict v = alpha > m ? Verdict::unstable : (alpha < -m ? Verdict::stable : Verdict::marginal);
  return SpectrumVerdict{alpha, m, v};
}

struct Interval {
  double lo, hi;  ///< closed interval [lo, hi] in the unit of the parameter; lo <= hi
};

struct StabilityOptions {
  double tolerance = 1e-9;           ///< bisection tolerance in the parameter (unit of p), > 0
  double marginal_tolerance = 1e-9;  ///< relative imaginary-axis band, see file comment, >= 0
  int max_bisections = 200;          ///< safety cap per boundary, >= 1
  std::string validate() const;
};

struct StabilityReport {
  /// Maximal intervals with verdict unstable. An end strictly inside the grid is refined by
  /// bisection to within options.tolerance: to the root of alpha(p) when the neighbouring grid
  /// point is stable, to the edge of the marginal band when it is marginal. An interval that
  /// touches a grid end is closed at that end (lo = grid.front() or hi = grid.back()).
  std::vector<Interval> unstable;
  /// Maximal intervals with verdict marginal, ends refined the same way. A single marginal grid
  /// point between a stable and an unstable neighbour is a transversal crossing (the grid landed
  /// in the band): it is not reported here and the unstable end is the root of alpha.
  std::vector<Interval> marginal;
  double max_real_part;                    ///< max of alpha over the grid and the refinement points (1/s)
  double parameter_at_max;                 ///< where it is attained
  std::vector<double> grid_max_real_part;  ///< alpha at each grid point (1/s)
  std::vector<Verdict> grid_verdict;       ///< verdict at each grid point
  int evaluations = 0;                     ///< number of eigenvalue solves
};

/// Stability boundaries of x' = A(p) x along a strictly increasing grid (>= 1 point).
/// Resolution: a pair of sign changes between two neighbouring grid points is not seen; refine
/// the grid where that matters. Throws InputError for a bad grid or options or a bad A(p).
StabilityReport stability_intervals(const MatrixBuilder& A_of_p, const std::vector<double>& grid,
                                    const StabilityOptions& options = {});
/// Same for complex-coefficient state matrices.
StabilityReport stability_intervals_complex(const ComplexMatrixBuilder& A_of_p,
                                            const std::vector<double>& grid,
                                            const StabilityOptions& options = {});
/// Returns the eigenvalues at p (non-empty, finite), e.g. from eigenvalues<N>() on a fixed-size
/// matrix or from a closed form.
using SpectrumFunction = std::function<Eigen::VectorXcd(double p)>;
/// Same analysis from eigenvalues supplied by the caller.
StabilityReport stability_intervals_spectrum(const SpectrumFunction& eigenvalues_of_p,
                                             const std::vector<double>& grid,
                                             const StabilityOptions& options = {});

struct StabilityMapOptions {
  double marginal_tolerance = 1e-9;  ///< as in StabilityOptions, >= 0
  /// worker threads over rows of p1 (std::thread), >= 0; 0 = std::thread::hardware_concurrency().
  /// With more than one thread the builder is called concurrently and must be thread-safe.
  int threads = 1;
  std::string validate() const;
};

struct StabilityMap {
  std::vector<double> p1, p2;
  Eigen::MatrixXd max_real_part;  ///< rows p1, cols p2: spectral abscissa (1/s)
  std::vector<Verdict> verdict;   ///< row-major, index i * p2.size() + j
  Verdict at(std::size_t i, std::size_t j) const { return verdict[i * p2.size() + j]; }
  std::size_t count(Verdict v) const;
};

/// Spectral abscissa and verdict of A(p1_i, p2_j) on the full grid (strictly increasing grids).
StabilityMap stability_map(const std::function<Eigen::MatrixXd(double, double)>& A_of_p1p2,
                           const std::vector<double>& grid1, const std::vector<double>& grid2,
                           const StabilityMapOptions& options = {});
/// The spectral abscissa and verdict at (p1, p2), computed by the caller (e.g. classify_values of
/// the eigenvalues of a fixed-size matrix, a closed form or a Routh-Hurwitz test).
using MapVerdictFunction = std::function<SpectrumVerdict(double p1, double p2)>;
/// The same map from verdicts supplied by the caller (options.marginal_tolerance is not used: the
/// verdicts carry their own band). With more than one thread the function is called concurrently
/// and must be thread-safe.
StabilityMap stability_map_verdicts(const MapVerdictFunction& verdict_of_p1p2,
                                    const std::vector<double>& grid1, const std::vector<double>& grid2,
                                    const StabilityMapOptions& options = {});

namespace detail {
/// The analysis of stability_intervals() on verdicts supplied by the caller (e.g. classify_values
/// of eigenvalues<N>() of a fixed-size matrix); verdict_of_p must not return NaN.
using VerdictFunction = std::function<SpectrumVerdict(double p)>;
StabilityReport stability_intervals_verdicts(const VerdictFunction& verdict_of_p,
                                             const std::vector<double>& grid,
                                             const StabilityOptions& options);
}  // namespace detail

}  // namespace obstab::core
