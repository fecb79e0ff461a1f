#include "obstab/pmsm/loop_response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

Eigen::MatrixXd closed_loop_matrix(const ErrorDynamicsModel& m, BrokenLoop loop) {
  switch (loop) {
    case BrokenLoop::speed:
      return speed_loop_matrix(m);
    case BrokenLoop::flux:
      return flux_loop_matrix(m);
    case BrokenLoop::resistance:
      return resistance_loop_matrix(m);
  }
  return speed_loop_matrix(m);
}

LoopMargins loop_margins(const core::RealStateSpace& L, double w_min, double w_max, int points,
                         double marginal_tolerance) {
  if (!(marginal_tolerance >= 0) || !std::isfinite(marginal_tolerance))
    throw InputError(rule_message("analysis.marginal_tolerance", marginal_tolerance,
                                  "must be >= 0 and finite (relative)"));
  LoopMargins r;
  r.margins = core::margins(L, w_min, w_max, points);
  r.closed_loop_poles = core::closed_loop_poles(L);
  std::sort(r.closed_loop_poles.data(), r.closed_loop_poles.data() + r.closed_loop_poles.size(),
            [](const std::complex<double>& x, const std::complex<double>& y) {
              return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
            });
  const core::SpectrumVerdict v = core::classify(r.closed_loop_poles, marginal_tolerance);
  r.max_real_part = v.max_real_part;
  r.closed_loop_stable = v.verdict == core::Verdict::stable;
  return r;
}

}  // namespace obstab::pmsm
