#pragma once
// Speed sweeps of the linearized PMSM models (linear_models.hpp) with the core layer: pole loci,
// unstable speed intervals and speed x current stability maps (paper 001, Section IV-D, Fig. 5).
// Speeds in p.u. of omega_B, currents in p.u. of I_B, eigenvalues in 1/s.
//
// Performance: every sweep below assembles the fixed-size matrices of
// ClosedLoopBuilder (flux / resistance / speed_only: 5x5, 6x6, 4x4; the MTPA current, flux and
// observer constants computed once per sweep): no heap allocation per operating point. Pole loci,
// stability intervals and maps use the small-matrix QR of core/small_eigen.hpp
// (core::eigenvalues<N>; the loci warm-started from the branch predictions), stability-only scans
// Routh-Hurwitz (core/routh_hurwitz.hpp). The eigenvalues agree with
// the dynamic-size solver on the same matrix to round-off (1e-9 of the largest |lambda| at the
// double zero eigenvalue of (38) at zero speed, ~1e-13 elsewhere; tests/pmsm/test_analysis_fast.cpp).
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "obstab/core/scan.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/pmsm/linear_models.hpp"

namespace obstab::pmsm {

/// Which linear model a sweep uses.
enum class SweepModel {
  closed_loop,  ///< (38) or (39) by AnalysisSetup::loop
  speed_only,   ///< the observer of [18] without parameter adaptation (top-left 4x4 of (38))
};

/// (37) as a core::RealStateSpace with named states, inputs and outputs.
core::RealStateSpace open_loop_state_space(const ErrorDynamicsModel& m);

/// Where an adaptation loop is broken (opened) for its loop transfer function.
enum class BrokenLoop {
  speed,       ///< speed adaptation (8) of the observer of [18] (the speed-only model, 4 states)
  flux,        ///< PM-flux adaptation (18) of (38); the speed adaptation stays closed (5 states)
  resistance,  ///< R_s adaptation (19) of (39); speed adaptation and HF injection closed (6 states)
};
std::string to_string(BrokenLoop where);  ///< "speed", "flux", "resistance"
/// The inverse of to_string; else InputError "<key> = <text>: must be speed, flux or resistance".
BrokenLoop parse_broken_loop(const std::string& text, const std::string& key = "--loop");
/// The closed-loop model a broken loop belongs to: Loop::flux for speed and flux, else resistance.
Loop closed_loop_of(BrokenLoop where);

/// The loop broken at one adaptation input, as a single-input single-output state space whose
/// transfer function is the loop transfer function L(s) = C (sI - A)^-1 B + D for unit negative
/// feedback: closing it with u = -y (A - B C, D = 0) gives the closed loop whose eigenvalues are
/// those of speed_loop_matrix() (speed), flux_loop_matrix() (flux) or resistance_loop_matrix()
/// (resistance) at the same operating point. The input is the parameter error the observer sees
/// (actual - estimate, paper 001's sign), the output the deviation of the adapted estimate from
/// its operating-point value; the estimate replaces the error as the adaptation's state:
///   speed:      u = omega_m_err (theta_m_err' = u, (10)), y = omega_m_est = -k_p0 i_q_err - x_w,
///               x_w' = k_i0 i_q_err (8); states psi_d_err, psi_q_err, theta_m_err, x_w.
///   flux:       u = psi_pm_err, y = psi_pm_est, psi_pm_est' = -k_psi0 i_d_err (18); states
///               psi_d_err, psi_q_err, theta_m_err, omega_m_err, psi_pm_est.
///   resistance: u = R_s_err, y = R_s_est, R_s_est' = -k_R0 omega_eps (19); states psi_d_err,
///               psi_q_err, theta_m_err, omega_m_err, omega_eps, R_s_est.
/// For flux and resistance, s L(s) tends to the quasi-steady bandwidth alpha_psi0_dc or
/// alpha_R0_dc as s -> 0 (quasi_steady_bandwidths), and for flux to (27) k_psi0 / L_d as s -> inf.
/// D = 0 in all three. Throws InputError for the resistance loop of a non-salient motor.
/// (ClosedLoopBuilder::model gives m at a speed of a sweep setup.)
core::RealStateSpace broken_loop_state_space(const ErrorDynamicsModel& m, BrokenLoop where);

/// A -> builder over speed_pu for the core sweeps (copies the setup; thread-safe).
core::MatrixBuilder speed_builder(const AnalysisSetup& setup, SweepModel model = SweepModel::closed_loop);

/// Eigenvalue loci against speed_pu (Fig. 5): branches matched by core::pole_locus.
core::PoleLocus speed_pole_locus(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                 SweepModel model = SweepModel::closed_loop);
/// The same loci streamed: speed_pu(i) for i = 0 .. points - 1 (strictly increasing) and
/// on_point(i, speed_pu, eigenvalues) for every point as soon as it is matched, with the
/// branches in the order speed_pole_locus gives; memory independent of points.
using LocusPointSink = std::function<void(std::size_t i, double speed_pu, const Eigen::VectorXcd& poles)>;
void speed_pole_locus_stream(const AnalysisSetup& setup, std::size_t points,
                             const std::function<double(std::size_t)>& speed_pu,
                             const LocusPointSink& on_point, SweepModel model = SweepModel::closed_loop);

/// Unstable (and marginal) speed intervals on [speed_min, speed_max] (p.u.) sampled at `points`
/// grid points, boundaries refined by bisection to options.tolerance (p.u.).
core::StabilityReport unstable_speed_intervals(const AnalysisSetup& setup, double speed_min, double speed_max,
                                               int points, const core::StabilityOptions& options = {},
                                               SweepModel model = SweepModel::closed_loop);

/// Stability-only scan over linspace(speed_min, speed_max, points) (p.u.), points >= 2:
/// Routh-Hurwitz verdicts with eigenvalue fallback (core/routh_hurwitz.hpp), streamed (memory
/// independent of points), threads over chunks (options.threads), unstable / marginal intervals
/// refined by bisection (core/scan.hpp for how they relate to unstable_speed_intervals()).
core::ScanSummary speed_stability_scan(const AnalysisSetup& setup, double speed_min, double speed_max,
                                       std::size_t points, const core::ScanOptions& options = {},
                                       SweepModel model = SweepModel::closed_loop);

/// Spectral abscissa over a speed (rows) x current-magnitude (columns) grid, both in p.u.
/// options.threads threads over speed rows.
core::StabilityMap speed_current_map(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                     const std::vector<double>& currents_pu,
                                     const core::StabilityMapOptions& options = {},
                                     SweepModel model = SweepModel::closed_loop);

/// Number of eigenvalues with |lambda| <= tolerance * max(1, ||A||_inf): the order lost by the
/// closed loop at a speed (two for (39) at |omega_m0| >= omega_Delta, where alpha_i0 = k_R0 = 0).
int zero_eigenvalue_count(const Eigen::MatrixXd& A, double tolerance = 1e-9);

}  // namespace obstab::pmsm
