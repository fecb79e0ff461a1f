#pragma once
// Linearized estimation-error models of paper 001, Appendix: the open-loop model (22) / (37) and
// the closed loops (38) (speed + PM-flux adaptation) and (39) (speed + stator-resistance
// adaptation with HF injection), built in closed form with fixed-size Eigen matrices.
//
// Sign convention of paper 001: x_err = x - x_est (actual - estimate).
//
// The extracted text of (38) and (39) is garbled; every entry below is derived from (22), (26),
// (31), (33), (34) and is cross-checked in tests/pmsm/test_linear_models.cpp against the AutoDiff
// Jacobian of the nonlinear error dynamics (error_dynamics.hpp). With the open-loop blocks of (37)
//   A   = -(R_s I + lambda_0 + omega_m0 J L) L^{-1}
//   b_theta = (R_s I + lambda_0) L^{-1} (J psi_s0 - L J i_s0),  b_psi = (R_s I + lambda_0) L^{-1} [1 0]^T
//   b_R = -i_s0,  b_eps = -J psi_s0
//   C = L^{-1},  d_theta = -L^{-1} (J psi_s0 - L J i_s0),  d_psi = -L^{-1} [1 0]^T
// and k_p0 = [0 k_p0], k_i0 = [0 k_i0] (9), k_psi0 = [k_psi0 0] (26), (35):
//   (38), state [psi_d_err, psi_q_err, theta_m_err, omega_m_err, psi_pm_err]:
//     [ A                      b_theta                         0             b_psi          ]
//     [ 0                      0                               1             0              ]
//     [ k_p0 C A + k_i0 C      k_p0 C b_theta + k_i0 d_theta   k_p0 d_theta  k_p0 C b_psi   ]
//     [ k_psi0 C               k_psi0 d_theta                  0             k_psi0 d_psi   ]
//   (39), state [psi_d_err, psi_q_err, theta_m_err, omega_m_err, omega_eps, R_s_err]:
//     [ A                      b_theta                         0             b_eps          b_R          ]
//     [ 0                      0                               1             0              0            ]
//     [ k_p0 C A + k_i0 C      k_p0 C b_theta + k_i0 d_theta   k_p0 d_theta  k_p0 C b_eps   k_p0 C b_R   ]
//     [ 0                      2 K_eps0 gamma_i0               2 K_eps0 gamma_p0  0         0            ]
//     [ 0                      0                               0             k_R0           0            ]
// Entries missing or illegible in the extraction, and how they are derived: docs/errata.md.
// Gains are evaluated at the operating point (omega_m_est = omega_m0, R_s_est = R_s,
// psi_pm_est = psi_pm). Their dependence on the estimated speed in (7), (17), (35), (36) (and on
// psi_pm_est in (9)) does not contribute: each gain multiplies i_s_err, sin(2 theta_m_err) or
// omega_eps, all zero at the operating point, so d(gain)/dx times that factor vanishes.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/pmsm/error_dynamics.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm {

/// The blocks of (37) at the operating point of m (rotor frame = estimated frame at the point).
struct OpenLoopBlocks {
  Eigen::Matrix2d A, C;
  Eigen::Vector2d b_theta, b_psi, b_R, b_eps;
  Eigen::Vector2d d_theta, d_psi;
  Eigen::Matrix2d lambda_0;  ///< (7) at omega_m0, R_s
};
OpenLoopBlocks open_loop_blocks(const ErrorDynamicsModel& m);

/// Scalar gains at the operating point.
struct OperatingGains {
  double k_p0 = 0, k_i0 = 0;  ///< (9)
  double k_psi0 = 0;          ///< (35) or constant
  double alpha_i0 = 0;        ///< (17): alpha_i at omega_m0
  double K_eps0 = 0;          ///< (13) with u_c of (17) at omega_m0 (0 above omega_Delta)
  double k_R0 = 0;            ///< (36) at omega_m0, i_q0
};
OperatingGains operating_gains(const ErrorDynamicsModel& m);

/// (37) as a state-space model: A (2x2), B = [b_theta b_psi b_R b_eps] (2x4), C = L^{-1},
/// D = [d_theta d_psi 0 0]. States psi_d_err, psi_q_err; inputs theta_m_err, psi_pm_err, R_s_err,
/// omega_eps; outputs i_d_err, i_q_err.
struct OpenLoopModel {
  Eigen::Matrix2d A;
  Eigen::Matrix<double, 2, 4> B;
  Eigen::Matrix2d C;
  Eigen::Matrix<double, 2, 4> D;
  static const std::vector<std::string>& state_names();   ///< psi_d_err, psi_q_err
  static const std::vector<std::string>& input_names();   ///< theta_m_err, psi_pm_err, R_s_err, omega_eps
  static const std::vector<std::string>& output_names();  ///< i_d_err, i_q_err
};
OpenLoopModel open_loop_model(const ErrorDynamicsModel& m);

using FluxLoopMatrix = Eigen::Matrix<double, 5, 5>;
using ResistanceLoopMatrix = Eigen::Matrix<double, 6, 6>;
using SpeedLoopMatrix = Eigen::Matrix<double, 4, 4>;

/// (38): speed + PM-flux adaptation (any m.loop; injection off, psi_pm adaptation on).
FluxLoopMatrix flux_loop_matrix(const ErrorDynamicsModel& m);
/// (39): speed + stator-resistance adaptation with HF injection. Throws InputError for L_d = L_q.
ResistanceLoopMatrix resistance_loop_matrix(const ErrorDynamicsModel& m);
/// The speed-adaptive observer of [18] without parameter adaptation: (38) with psi_pm_err = 0,
/// state [psi_d_err, psi_q_err, theta_m_err, omega_m_err] (the top-left 4x4 block of (38)).
SpeedLoopMatrix speed_loop_matrix(const ErrorDynamicsModel& m);

/// Indices of the closed-loop states of `loop` in the 7-state vector of error_dynamics():
/// flux {0,1,2,3,4}, resistance {0,1,2,3,5,6}.
std::vector<int> closed_loop_state_indices(Loop loop);
/// Names of the closed-loop states, e.g. {"psi_d_err", ..., "psi_pm_err"} for Loop::flux.
std::vector<std::string> closed_loop_state_names(Loop loop);

/// The inputs of a speed sweep: motor, tuning, current magnitude and torque sign (MTPA), loop.
struct AnalysisSetup {
  MotorParameters motor;
  ObserverTuning tuning;
  double current_pu = 1.0;  ///< |i_s0| / I_B, >= 0 (0: no load)
  int torque_sign = 1;      ///< +1 or -1
  Loop loop = Loop::flux;
  std::string validate() const;  ///< "" when valid (includes L_d != L_q for the resistance loop)
};

/// Builds the closed-loop matrix (38) or (39) at any speed for a fixed setup; the parts that do
/// not change along a speed sweep (observer constants, MTPA current, flux) are computed once.
class ClosedLoopBuilder {
 public:
  explicit ClosedLoopBuilder(const AnalysisSetup& setup);  ///< throws InputError when invalid
  const AnalysisSetup& setup() const { return setup_; }
  int size() const { return setup_.loop == Loop::flux ? 5 : 6; }
  /// The error-dynamics model at speed_pu (p.u. of omega_B).
  ErrorDynamicsModel model(double speed_pu) const;
  FluxLoopMatrix flux(double speed_pu) const;              ///< (38)
  ResistanceLoopMatrix resistance(double speed_pu) const;  ///< (39)
  SpeedLoopMatrix speed_only(double speed_pu) const;       ///< [18]
  Eigen::MatrixXd operator()(double speed_pu) const;       ///< (38) or (39) by setup().loop
  const BaseValues& base() const { return base_; }

 private:
  AnalysisSetup setup_;
  BaseValues base_;
  ObserverConstants observer_;
  Eigen::Vector2d i_s0_, psi_s0_;
  double T_e0_ = 0;  ///< electromagnetic torque at i_s0_ (speed-invariant)
};

/// Quasi-steady-state bandwidths of Section IV-C at the operating point of m (rad/s).
///
/// (27) and (32) rest on the approximations (24) and (28)-(30) of (23). The *_dc values drop those
/// approximations: with the fast part of the loop (the speed-adaptive observer, plus the injection
/// PI for (39)) in steady state for a constant parameter error, the slow adaptation sees the dc
/// gain G0 from the parameter error to its error signal (i_d_err for (18), omega_eps for (19)), so
///   alpha_psi0_dc = -k_psi0 G0,   alpha_R0_dc = -k_R0 G0.
/// This is the singular-perturbation limit of the slow closed-loop eigenvalue as the adaptation gain
/// goes to zero (tested). Empty when the fast part is singular (zero speed for (38), where the
/// position is unobservable; |omega_m0| >= omega_Delta for (39), where alpha_i0 = 0).
struct QuasiSteadyBandwidths {
  double alpha_psi0 = 0;                ///< (27): k_psi0 / L_d
  double alpha_R0 = 0;                  ///< (32): i_q0 k_R0 / psi_pm (0 at no load: R_s unobservable)
  std::optional<double> alpha_psi0_dc;  ///< -k_psi0 G0 of (38)
  std::optional<double> alpha_R0_dc;    ///< -k_R0 G0 of (39) (only for a salient motor)
};
QuasiSteadyBandwidths quasi_steady_bandwidths(const ErrorDynamicsModel& m);

}  // namespace obstab::pmsm
