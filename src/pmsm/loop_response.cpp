#include "obstab/pmsm/loop_response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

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

core::RealStateSpace broken_loop_from_matrix(const Eigen::MatrixXd& M, BrokenLoop where) {
  const Eigen::Index order = where == BrokenLoop::speed ? 4 : where == BrokenLoop::flux ? 5 : 6;
  if (M.rows() != order || M.cols() != order)
    throw InputError("pmsm::broken_loop_from_matrix: the closed-loop matrix of the " + to_string(where) +
                     " loop must be " + std::to_string(order) + "x" + std::to_string(order) + ", not " +
                     std::to_string(M.rows()) + "x" + std::to_string(M.cols()));
  const Eigen::Index f = order - 1;
  core::RealStateSpace s;
  s.A = Eigen::MatrixXd::Zero(order, order);
  s.A.topLeftCorner(f, f) = M.topLeftCorner(f, f);
  s.A.bottomLeftCorner(1, f) = -M.bottomLeftCorner(1, f);
  s.B.resize(order, 1);
  s.B.topRows(f) = M.topRightCorner(f, 1);
  s.B(f, 0) = -M(f, f);
  s.C = Eigen::MatrixXd::Zero(1, order);
  s.C(0, f) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  if (where == BrokenLoop::speed) {
    s.state_names = {"psi_d_err", "psi_q_err", "theta_m_err", "omega_m_est"};
    s.input_names = {"omega_m_err"};
    s.output_names = {"omega_m_est"};
    return s;
  }
  const bool flux = where == BrokenLoop::flux;
  s.state_names = closed_loop_state_names(closed_loop_of(where));
  s.state_names.back() = flux ? "psi_pm_est" : "R_s_est";
  s.input_names = {flux ? "psi_pm_err" : "R_s_err"};
  s.output_names = {flux ? "psi_pm_est" : "R_s_est"};
  return s;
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
