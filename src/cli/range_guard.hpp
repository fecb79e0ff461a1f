#pragma once
// The range guard of stability verdicts (private to src/cli/). Where the inputs put the
// closed-loop matrix beyond what double precision resolves, the sign of its spectral abscissa is
// rounding noise: such a verdict is "undetermined" (core::verdict_accuracy), and the command says
// so in one warning line naming the inputs.
#include <fmt/format.h>

#include <algorithm>
#include <string>

#include <Eigen/Core>

#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::cli {

struct RangeGuard {
  int checked = 0, undetermined = 0;
  double worst_condition = 0, worst_residual = 0, largest_alpha = 0;
  // Whether the verdict of A is resolved; records the worst case otherwise.
  bool resolved(const Eigen::MatrixXd& A) {
    ++checked;
    const core::VerdictAccuracy a = core::verdict_accuracy(A);
    if (a.determined()) return true;
    ++undetermined;
    worst_condition = std::max(worst_condition, a.condition);
    worst_residual = std::max(worst_residual, a.residual);
    largest_alpha = std::max(largest_alpha, a.alpha);
    return false;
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
