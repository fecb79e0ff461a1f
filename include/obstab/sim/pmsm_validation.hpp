#pragma once
// Small-signal validation of the linearized closed loops (38), (39) of paper 001 against the
// nonlinear estimation-error dynamics (20)-(21) with the adaptation laws (pmsm/error_dynamics.hpp).
//
// The actual motor is held at the operating point (speed and MTPA current of the options). From a
// small perturbation x0 = size * scale_i * e_i of each closed-loop state i, the nonlinear dynamics
// are integrated with the error-controlled Dormand-Prince integrator (tolerance far below the
// effect measured) and compared with the linear prediction exp(A t) x0, A from
// pmsm/linear_models.hpp. For a correct linearization the trajectory error is O(size^2) (relative
// error O(size)): two sizes, size and size / 2, give its order, expected 2. At an operating point
// that A calls unstable, both trajectories grow.
//
// States are compared in a scaled norm ||x||_s = sqrt(sum (x_i / scale_i)^2) with the scales
// psi_pm (Vs) for psi_d_err, psi_q_err, psi_pm_err; 1 rad for theta_m_err; omega_B (rad/s) for
// omega_m_err and omega_eps; R_s (Ohm) for R_s_err. So `size` is per unit.
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/pmsm/error_dynamics.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::sim {

struct PmsmValidationOptions {
  pmsm::Loop loop = pmsm::Loop::flux;  // (38) or (39)
  double speed_pu = 0.5;               // operating-point speed (p.u. of omega_B), |speed_pu| <= kMaxSpeedPu
  double current_pu = 1.0;  // stator-current magnitude on the MTPA locus (p.u. of I_B), 0..kMaxCurrentPu
  int torque_sign = 1;      // +1 or -1
  double size = 1e-3;       // perturbation size (p.u. of the state scales), in [1e-6, 0.1]
  double t_end = 0;         // horizon (s), >= 0; 0 = automatic: 5 / |max Re(eig A)| for a
                            // stable A (3 / max Re for an unstable one), within [5 ms, 5 s]
  int points = 201;         // output times on [0, t_end], 2..100000
  double rel_tol = 1e-11;   // integrator tolerance (relative; absolute = 1e-3 of it per scale)
  // Work bounds: a given t_end is at most kMaxTimeConstants / |lambda|max (the fastest eigenvalue
  // of A; InputError otherwise), and all trajectories together take at most kMaxSteps integrator
  // steps (integration_ok = false otherwise).
  static constexpr double kMaxTimeConstants = 1e4;
  static constexpr long kMaxSteps = 5'000'000;  // about 1-2 s of CPU
  // Range of the operating point: beyond it the models lose their precision or overflow.
  static constexpr double kMaxSpeedPu = 1000;
  static constexpr double kMaxCurrentPu = 1000;
  std::string validate() const;  // "" when valid
};

// One perturbed state at one size.
struct PmsmValidationCase {
  std::string state;            // name of the perturbed state
  double size = 0;              // perturbation size (p.u.)
  double error = 0;             // max_t ||x_nonlinear - x_linear||_s (p.u.)
  double relative_error = 0;    // error / max_t ||x_linear||_s
  double growth_nonlinear = 0;  // ln(||x(T)|| / ||x(T/2)||) / (T/2) (1/s), nonlinear trajectory
  double growth_linear = 0;     // the same for exp(A t) x0
  double final_norm_nonlinear = 0, final_norm_linear = 0;  // ||x(T)||_s / ||x0||_s
  // log2(error(size) / error(size / 2)) of this state (same in both of its cases); NaN when the
  // error is at the integration floor (< 1e-8 size: the trajectories agree to roundoff).
  double error_order = 0;
};

struct PmsmValidationResult {
  PmsmValidationOptions options;
  std::vector<std::string> state_names;  // closed-loop states of (38) or (39)
  std::vector<double> state_scales;
  Eigen::MatrixXd A;                              // (38) or (39)
  std::vector<std::complex<double>> eigenvalues;  // of A, sorted by real part descending
  double spectral_abscissa = 0;                   // max Re (1/s)
  double t_end = 0;                               // horizon used (s)
  std::vector<PmsmValidationCase> cases;          // per state: size, then size / 2
  // Order p of the trajectory error, e(size) / e(size / 2) = 2^p, over the states whose error is
  // above the integration floor (expected 2).
  double min_error_order = 0, max_error_order = 0;
  double max_relative_error = 0;    // over the cases at the larger size
  bool linear_unstable = false;     // spectral_abscissa > 0
  bool all_grow_linear = false;     // every linear trajectory ends larger than it started
  bool all_grow_nonlinear = false;  // the same for the nonlinear ones
  bool integration_ok = true;       // false if the integrator failed (message says why)
  std::string message;
};

// Throws InputError for invalid motor, tuning or options.
PmsmValidationResult validate_pmsm_small_signal(const pmsm::MotorParameters& motor,
                                                const pmsm::ObserverTuning& tuning,
                                                const PmsmValidationOptions& options);

}  // namespace obstab::sim
