#pragma once
// The range guard of stability verdicts (private to src/cli/). Where the inputs put the
// closed-loop matrix beyond what double precision resolves, the sign of its spectral abscissa is
// rounding noise: such a verdict is "undetermined" (core::verdict_accuracy), and the command says
// so in one warning line naming the inputs.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "obstab/core/eigen.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::cli {

// The verdict's sign from first-order eigenvalue perturbation: an eigenvalue lambda_i of A moves
// by at most kappa_i ||E|| under A + E (kappa_i = ||w_i|| ||v_i|| with W = V^-1, w_i its row i),
// so with ||E|| = ||A||_F / kMaxVerdictCondition it keeps the sign of its real part when
// ||A||_F kappa_i <= kMaxVerdictCondition |Re lambda_i|. An unstable verdict needs that of the
// rightmost eigenvalue, a stable one that of every eigenvalue. This resolves a verdict that
// verdict_accuracy's distance sigma_min(A - j Im(lambda*) I) leaves open only because another
// eigenvalue lies on the imaginary axis at the same height (an exact zero eigenvalue of a state
// that is not adapted, beside a clearly unstable one).
inline bool eigenvalues_resolve_verdict(const Eigen::MatrixXd& A, const core::VerdictAccuracy& a) {
  if (!(a.residual <= core::kMaxEigenResidual)) return false;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  if (es.info() != Eigen::Success) return false;
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::FullPivLU<Eigen::MatrixXcd> lu(V);
  if (!lu.isInvertible()) return false;  // defective: no first-order bound
  const Eigen::MatrixXcd W = lu.inverse();
  const Eigen::VectorXcd lambda = es.eigenvalues();
  const double norm = A.norm();
  const auto robust = [&](Eigen::Index i) {
    const double kappa = W.row(i).norm() * V.col(i).norm();
    return std::isfinite(kappa) && norm * kappa <= core::kMaxVerdictCondition * std::abs(lambda(i).real());
  };
  Eigen::Index k = 0;
  lambda.real().maxCoeff(&k);
  if (lambda(k).real() > 0) return robust(k);
  for (Eigen::Index i = 0; i < lambda.size(); ++i)
    if (!robust(i)) return false;
  return true;
}

struct RangeGuard {
  int checked = 0, undetermined = 0;
  int determined_not_stable = 0;  // requirement points: marginal, or unstable and resolved
  double worst_condition = 0, worst_residual = 0, largest_alpha = 0;
  // Whether the verdict of A is resolved; records the worst case otherwise.
  bool resolved(const Eigen::MatrixXd& A) {
    ++checked;
    const core::VerdictAccuracy a = core::verdict_accuracy(A);
    if (a.determined() || eigenvalues_resolve_verdict(A, a)) return true;
    ++undetermined;
    worst_condition = std::max(worst_condition, a.condition);
    worst_residual = std::max(worst_residual, a.residual);
    largest_alpha = std::max(largest_alpha, a.alpha);
    return false;
  }
  // A grid point of a stability requirement: a marginal verdict (an eigenvalue within the marginal
  // band of the axis, e.g. the exact zero eigenvalue of a state that is not adapted) is a verdict of
  // its own that rounding does not change, so only the others are guarded. Counts the points that
  // are determined not stable (marginal, or unstable and resolved): where there is one, a failed
  // requirement fails whatever the undetermined points say.
  bool resolved_requirement_point(const Eigen::MatrixXd& A, double marginal_tolerance) {
    const core::Verdict v = core::classify(core::eigenvalues(A), marginal_tolerance).verdict;
    if (v == core::Verdict::marginal) {
      ++determined_not_stable;
      return true;
    }
    const bool ok = resolved(A);
    if (ok && v == core::Verdict::unstable) ++determined_not_stable;
    return ok;
  }
  void merge(const RangeGuard& g) {
    checked += g.checked;
    undetermined += g.undetermined;
    determined_not_stable += g.determined_not_stable;
    worst_condition = std::max(worst_condition, g.worst_condition);
    worst_residual = std::max(worst_residual, g.worst_residual);
    largest_alpha = std::max(largest_alpha, g.largest_alpha);
  }
  // The warning line: what was undetermined (e.g. "3 of 5 unstable speed intervals") and why.
  std::string warning(const std::string& what, const std::string& inputs) const {
    return fmt::format(
        "{} undetermined: the spectral abscissa there (up to {} 1/s) is within the rounding error of the "
        "eigenvalues (condition ||A||_F / sigma_min(A - j Im(lambda*) I) up to {}, more than {}; eigenpair "
        "residual up to {}): the inputs put the model beyond double precision{}",
        what, format_value(largest_alpha), format_value(worst_condition),
        format_value(core::kMaxVerdictCondition), format_value(worst_residual),
        inputs.empty() ? "" : " (with " + inputs + ")");
  }
};

// Grid points a requirement of `check`, a report section or a tuning result checks with the guard:
// at most this many, evenly spread over the grid (the verdict_accuracy of one point costs a few
// eigenvalue problems).
constexpr std::size_t kMaxGuardedPoints = 1001;

}  // namespace obstab::cli
