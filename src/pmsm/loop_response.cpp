#include "obstab/pmsm/loop_response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include <fmt/format.h>

#include "format_rule.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

std::string to_string(BrokenLoop loop) {
  switch (loop) {
    case BrokenLoop::speed:
      return "speed";
    case BrokenLoop::flux:
      return "flux";
    case BrokenLoop::resistance:
      return "resistance";
  }
  return "speed";
}

BrokenLoop parse_broken_loop(const std::string& text, const std::string& key) {
  if (text == "speed") return BrokenLoop::speed;
  if (text == "flux") return BrokenLoop::flux;
  if (text == "resistance") return BrokenLoop::resistance;
  throw InputError(key + " = " + text + ": must be speed, flux or resistance");
}

Loop closed_loop_of(BrokenLoop loop) {
  return loop == BrokenLoop::resistance ? Loop::resistance : Loop::flux;
}

core::RealStateSpace broken_loop_state_space(const ErrorDynamicsModel& m, BrokenLoop loop) {
  if (loop == BrokenLoop::resistance && !m.motor.salient())
    throw InputError(detail::rule("pmsm.L_q", m.motor.L_q,
                                  fmt::format("must differ from pmsm.L_d = {} for the resistance loop "
                                              "(K_eps = 0 in (13): HF signal injection gives no position "
                                              "information on a non-salient motor) (H)",
                                              m.motor.L_d)));
  const OpenLoopBlocks b = open_loop_blocks(m);
  const OperatingGains g = operating_gains(m);
  const int n = loop == BrokenLoop::speed ? 4 : loop == BrokenLoop::flux ? 5 : 6;
  core::RealStateSpace L;
  L.A = Eigen::MatrixXd::Zero(n, n);
  L.B = Eigen::MatrixXd::Zero(n, 1);
  L.C = Eigen::MatrixXd::Zero(1, n);
  L.D = Eigen::MatrixXd::Zero(1, 1);
  L.state_names = {"psi_d_err", "psi_q_err", "theta_m_err", "x_w"};
  // (37a): psi_s_err' = A psi_s_err + b_theta theta_m_err (+ the cut input's column below)
  L.A.block<2, 2>(0, 0) = b.A;
  L.A.block<2, 1>(0, 2) = b.b_theta;
  // i_q_err = C_q psi_s_err + d_theta,q theta_m_err (37b); x_w' = k_i0 i_q_err (8)
  const double c_q0 = b.C(1, 0), c_q1 = b.C(1, 1), d_q = b.d_theta(1);
  L.A(3, 0) = g.k_i0 * c_q0;
  L.A(3, 1) = g.k_i0 * c_q1;
  L.A(3, 2) = g.k_i0 * d_q;
  if (loop == BrokenLoop::speed) {
    // theta_m_err' = u (10); y = omega_m_est - omega_m0 = -(k_p0 i_q_err + x_w) (8)
    L.B(2, 0) = 1.0;
    L.C(0, 0) = -g.k_p0 * c_q0;
    L.C(0, 1) = -g.k_p0 * c_q1;
    L.C(0, 2) = -g.k_p0 * d_q;
    L.C(0, 3) = -1.0;
    L.input_names = {"omega_m_err"};
    L.output_names = {"omega_m_est"};
    return L;
  }
  // speed loop closed: theta_m_err' = omega_m_err = k_p0 i_q_err + x_w
  L.A(2, 0) = g.k_p0 * c_q0;
  L.A(2, 1) = g.k_p0 * c_q1;
  L.A(2, 2) = g.k_p0 * d_q;
  L.A(2, 3) = 1.0;
  L.C(0, n - 1) = 1.0;  // y = the estimate's deviation, the last state
  if (loop == BrokenLoop::flux) {
    // u = psi_pm_err enters (37) through b_psi and d_psi (d_psi,q = 0, kept for the form)
    L.B(0, 0) = b.b_psi(0);
    L.B(1, 0) = b.b_psi(1);
    L.B(2, 0) = g.k_p0 * b.d_psi(1);
    L.B(3, 0) = g.k_i0 * b.d_psi(1);
    // (18): psi_pm_est' = -k_psi0 i_d_err, i_d_err = C_d psi_s_err + d_theta,d theta_m_err + d_psi,d u
    L.A(4, 0) = -g.k_psi0 * b.C(0, 0);
    L.A(4, 1) = -g.k_psi0 * b.C(0, 1);
    L.A(4, 2) = -g.k_psi0 * b.d_theta(0);
    L.B(4, 0) = -g.k_psi0 * b.d_psi(0);
    L.state_names.push_back("psi_pm_est");
    L.input_names = {"psi_pm_err"};
    L.output_names = {"psi_pm_est"};
    return L;
  }
  // resistance: psi_s_err' gets b_eps omega_eps + b_R u (37a)
  L.A.block<2, 1>(0, 4) = b.b_eps;
  L.B(0, 0) = b.b_R(0);
  L.B(1, 0) = b.b_R(1);
  // (15)-(17) linearized: omega_eps' = alpha_i0^2 / 3 theta_m_err + alpha_i0 omega_m_err
  const double a = g.alpha_i0;
  L.A(4, 0) = a * L.A(2, 0);
  L.A(4, 1) = a * L.A(2, 1);
  L.A(4, 2) = a * a / 3.0 + a * L.A(2, 2);
  L.A(4, 3) = a;
  // (19): R_s_est' = -k_R0 omega_eps
  L.A(5, 4) = -g.k_R0;
  L.state_names.push_back("omega_eps");
  L.state_names.push_back("R_s_est");
  L.input_names = {"R_s_err"};
  L.output_names = {"R_s_est"};
  return L;
}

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
