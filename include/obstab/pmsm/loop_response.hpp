#pragma once
// Margins and closed-loop verdict of the adaptation loops of paper 001 broken at one adaptation
// input: pmsm::broken_loop_state_space (analysis.hpp) gives the SISO loop L(s) that unity
// negative feedback u = -y closes (speed: the observer of [18] cut at the speed estimate; flux:
// (38) cut at the PM-flux estimate; resistance: (39) cut at the R_s estimate; D = 0), so that
// 1 + L(s) = 0 is the characteristic equation of the closed loop and its poles are eig(A - B C).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/linear_models.hpp"

namespace obstab::pmsm {

/// The closed-loop matrix whose eigenvalues the closed broken loop has: speed_loop_matrix(),
/// flux_loop_matrix() or resistance_loop_matrix() of m.
Eigen::MatrixXd closed_loop_matrix(const ErrorDynamicsModel& m, BrokenLoop loop);

/// The loop broken at the adaptation input of `where`, assembled from a closed-loop matrix M
/// whose last state e is the error the adaptation removes: M in the state order of (38) (flux),
/// (39) (resistance) or of the observer of [18], [psi_d_err psi_q_err theta_m_err omega_m_err]
/// (speed), e.g. LoopLinearization::A of an observer with parameter errors (nonlinear.hpp). With
/// e' = M_lf x + M_ll e and the rest x' = M_ff x + M_fl e, the input u replaces e wherever the
/// rest of the loop uses it, and the estimate p = -e (the deviation of psi_pm_est, R_s_est or
/// omega_m_est from the equilibrium) is the adaptation's state and the output:
///   x' = M_ff x + M_fl u,  p' = -M_lf x - M_ll u,  y = p,  D = 0,
/// so u = -y gives M back up to the sign of the last state (the same eigenvalues). For M of
/// exact parameters L(s) is that of broken_loop_state_space() (analysis.hpp), whose speed loop
/// carries x_w instead of omega_m_est as the last state. Throws InputError when M is not square
/// of the loop's order (4, 5 or 6).
core::RealStateSpace broken_loop_from_matrix(const Eigen::MatrixXd& M, BrokenLoop where);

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
