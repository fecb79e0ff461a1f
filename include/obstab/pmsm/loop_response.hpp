#pragma once
// The adaptation loops of paper 001 broken at one adaptation input: SISO state spaces L(s) that
// unity negative feedback (u = -y) closes, their frequency responses and stability margins.
//
// Signals are small-signal deviations from the operating point of the model; states, units and the
// sign convention (x_err = x - x_est) as in error_dynamics.hpp and linear_models.hpp. The loops are
// assembled from the open-loop blocks (37) and the operating-point gains, not from the matrices
// (38) / (39): closing a loop gives back the eigenvalues of its closed-loop matrix (tested).
// With i_s_err = C psi_s_err + d_theta theta_m_err + d_psi psi_pm_err of (37) and the algebraic
// speed error omega = k_p0 i_q_err + x_w of (8) (x_w' = k_i0 i_q_err: the integral state):
//
//  BrokenLoop::speed — the speed-adaptive observer of [18] without parameter adaptation, cut at the
//    speed estimate. u = omega_m_err, the speed error that drives the position error (10)
//    (theta_m_err' = u); y = omega_m_est - omega_m0 = -(k_p0 i_q_err + x_w) from (8). Since
//    omega_m_err = omega_m0 - omega_m_est, u = -y closes it. States psi_d_err, psi_q_err,
//    theta_m_err, x_w; closes to speed_loop_matrix() (the top-left 4x4 block of (38)).
//  BrokenLoop::flux — (38) cut at the PM-flux estimate. u = psi_pm_err as the observer uses it
//    ((5), (20a): the b_psi, d_psi terms of (37)); y = psi_pm_est - psi_pm, y' = -k_psi0 i_d_err
//    from (18). The speed loop is closed inside (theta_m_err' = omega). States psi_d_err,
//    psi_q_err, theta_m_err, x_w, psi_pm_est; closes to (38).
//  BrokenLoop::resistance — (39) cut at the stator-resistance estimate. u = R_s_err as the observer
//    uses it (the b_R term of (37)); y = R_s_est - R_s, y' = -k_R0 omega_eps from (19). The speed
//    loop and the injection PI (15)-(17) (omega_eps' = alpha_i0^2 / 3 theta_m_err
//    + alpha_i0 omega) are closed inside. States psi_d_err, psi_q_err, theta_m_err, x_w,
//    omega_eps, R_s_est; closes to (39). Needs a salient motor (K_eps != 0).
//
// D = 0 for all three: 1 + L(j w) = 0 is the characteristic equation of the closed loop, and
// closed_loop_poles(L) = eig(A - B C).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/pmsm/linear_models.hpp"

namespace obstab::pmsm {

/// Where the loop is broken.
enum class BrokenLoop { speed, flux, resistance };
/// "speed", "flux" or "resistance".
std::string to_string(BrokenLoop loop);
/// The inverse of to_string; else InputError "<key> = <text>: must be speed, flux or resistance".
BrokenLoop parse_broken_loop(const std::string& text, const std::string& key = "--loop");
/// The closed loop a broken loop belongs to: Loop::resistance for BrokenLoop::resistance, else
/// Loop::flux (the speed loop is the top-left block of (38)).
Loop closed_loop_of(BrokenLoop loop);

/// L at the operating point of m, with named states, input and output (see the file comment).
/// Throws InputError for BrokenLoop::resistance on a non-salient motor.
core::RealStateSpace broken_loop_state_space(const ErrorDynamicsModel& m, BrokenLoop loop);

/// The closed-loop matrix whose eigenvalues the closed broken loop has: speed_loop_matrix(),
/// flux_loop_matrix() or resistance_loop_matrix() of m.
Eigen::MatrixXd closed_loop_matrix(const ErrorDynamicsModel& m, BrokenLoop loop);

/// Margins and closed-loop verdict of a broken loop over [w_min, w_max] (rad/s).
struct LoopMargins {
  core::Margins margins;               ///< core::margins of L (see margins.hpp for the definitions)
  Eigen::VectorXcd closed_loop_poles;  ///< eig(A - B C), sorted by (re, im) (1/s)
  double max_real_part = 0;            ///< largest real part of closed_loop_poles (1/s)
  bool closed_loop_stable = false;     ///< core::classify(closed_loop_poles) is Verdict::stable
};
/// core::margins(L, w_min, w_max, points) and the closed-loop poles; marginal_tolerance as for
/// core::classify (CLI: analysis.marginal_tolerance). Throws InputError on bad arguments.
LoopMargins loop_margins(const core::RealStateSpace& L, double w_min, double w_max, int points = 2000,
                         double marginal_tolerance = 1e-9);

}  // namespace obstab::pmsm
