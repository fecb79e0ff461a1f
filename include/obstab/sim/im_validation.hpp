#pragma once
// Validation of the IM analysis (im/closed_loop.hpp) against the drive's own equations
// (sim/im_drive.hpp): the observer with speed adaptation running on the motor held at an operating
// point (nonlinear, and its linear model in the same coordinates), the small-signal validation of
// `obstab validate im`, and the search of the most unstable regenerating point of the drive.
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/sim/im_options.hpp"
#include "obstab/sim/im_plant.hpp"

namespace obstab::sim {

// The operating point of scenario unstable-regen, chosen from the IM analysis' stability map
// (im::stability_map of the 5-state closed loop, im/closed_loop.hpp) of the CONVENTIONAL gains
// (pole ratio options.observer.k, whatever options.observer.method is), the drive's motor, speed
// adaptation and rotor-flux reference. The map covers the drive's feasible regenerating points:
// rotor speed 25 ... 400 r/min in steps of 25 r/min x regenerating load 25 ... 175 % of rated
// torque in steps of 25 % (175 %: headroom below the 200 % torque limit for the speed controller;
// at constant flux the slip is linear in the torque, omega_slip = T R_r / (1.5 p |lambda_r|^2),
// so the load steps are an even slip grid). Chosen: the map's most unstable point (largest
// spectral abscissa). Throws InputError when that map has no unstable point.
struct ImMapChoice {
  double speed_rpm = 0;                       // mechanical r/min
  double load_pu = 0;                         // T_L / T_N (< 0: regenerating, the load drives the machine)
  double slip = 0;                            // electrical rad/s
  double max_real_part = 0;                   // spectral abscissa, conventional gains (1/s)
  double max_real_part_proposed = 0;          // the same point with the proposed gains (1/s)
  int unstable_points = 0, total_points = 0;  // of the map searched
};
ImMapChoice im_unstable_regen_point(const ImDriveOptions& options);

// ---- small-signal validation: observer + speed adaptation with the motor held ------------------
// The motor held at the operating point (currents, flux and voltage rotating at omega_e), the
// continuous-time observer (5) with gains(omega_r_est) and adaptation (8) running on it. In the
// actual rotor-flux frame (rotating at omega_e, flux on the d axis) this is autonomous, with state
//   e = [e_id, e_iq, e_lambda_d, e_lambda_q, omega_I - omega_r]   (flux frame, paper-002 sign)
// where omega_I is the integral part of (8), so omega_r_est = K_P (J lambda_est)^T e_i + omega_I.
struct ImHeldObserver {
  // motor (observer model = motor: no parameter error), gains, speed adaptation and the operating
  // point held (omega_r, omega_slip, |lambda_r|): the IM analysis' linearization point
  im::ClosedLoopModel model;
  ImCoefficients a;                 // of model.motor
  double omega_r = 0, omega_e = 0;  // model.omega_r, model.omega_e() (rad/s)
  Eigen::Vector4d x0;               // [i_d, i_q, lambda_d, lambda_q] of the motor (flux frame)
  Eigen::Vector2d v0;               // stator voltage (flux frame)
};
// Throws InputError when an argument is invalid.
ImHeldObserver im_held_observer(const im::MotorParameters& motor, const im::ObserverOptions& observer,
                                const im::SpeedLoopOptions& speed, const im::OperatingPoint& point);
// de/dt of the held error dynamics (nonlinear).
Eigen::Matrix<double, 5, 1> im_held_error_derivative(const ImHeldObserver& held,
                                                     const Eigen::Matrix<double, 5, 1>& e);
// Jacobian of im_held_error_derivative at e = 0 by central differences (step 1e-6 scaled); an
// independent check of im_held_linear_model (tests only: validate uses the closed form).
Eigen::Matrix<double, 5, 5> im_held_jacobian_numeric(const ImHeldObserver& held);

// The IM analysis' linear closed loop (im::closed_loop_linear, include/obstab/im/closed_loop.hpp)
// in the held observer's error coordinates. The two models share the first four states
// (e_id, e_iq, e_lambda_d, e_lambda_q: rotor-flux frame with the flux on d, paper-002 sign) but
// not the fifth:
//   analysis  x_5 = omega_I            (integral part of (8)), equilibrium x_5 = omega_r;
//   held      e_5 = omega_I - omega_r,                          equilibrium e_5 = 0.
// With the actual speed held (input u = omega_r constant) the states are related by the affine
// map x = T e + x_eq, T = I_5, x_eq = [0 0 0 0 omega_r]^T, so the deviations obey
// delta_x = T delta_e and the held linear model is the similarity transform
//   A_held = T^-1 A_analysis T     (= A_analysis: T is the identity in deviation coordinates;
// the offset only moves the equilibrium). The speed-estimate output maps the same way:
// omega_r_est - omega_r = C_analysis T e (C x_eq = omega_r cancels the actual speed).
struct ImHeldStateMap {
  Eigen::Matrix<double, 5, 5> T;       // delta_x (analysis) = T delta_e (held)
  Eigen::Matrix<double, 5, 1> offset;  // x_eq: analysis state at e = 0
};
ImHeldStateMap im_held_state_map(const ImHeldObserver& held);
// im::ClosedLoopModel of the held point (motor, gains, speed adaptation, operating point): held.model.
im::ClosedLoopModel im_held_closed_loop_model(const ImHeldObserver& held);
// T^-1 A T with A = im::closed_loop_linear(im_held_closed_loop_model(held)).A.
Eigen::Matrix<double, 5, 5> im_held_linear_model(const ImHeldObserver& held);
// omega_r_est - omega_r for an error state e (includes the proportional part of (8)).
double im_held_speed_error(const ImHeldObserver& held, const Eigen::Matrix<double, 5, 1>& e);

struct ImHeldTrajectory {
  std::vector<double> t;
  std::vector<Eigen::Matrix<double, 5, 1>> e;
};
// RK4 with step dt from e0 to t_end, recording every record_every steps (and the last).
ImHeldTrajectory simulate_im_held(const ImHeldObserver& held, const Eigen::Matrix<double, 5, 1>& e0,
                                  double t_end, double dt = 1e-5, int record_every = 10);

// Small-signal validation at an operating point (obstab validate im): from a perturbation of each
// of the 5 error states, of two sizes (size and size/2 times the state scales 0.5 A, 0.5 A,
// 0.02 Vs, 0.02 Vs, 5 rad/s), integrate the nonlinear held dynamics and compare with the linear
// prediction exp(A t) e0. The error of a trajectory is max_t |e_nl(t) - e_lin(t)| (scaled
// states); its order in the perturbation size, log2(err(size) / err(size/2)), is 2 when the
// nonlinear dynamics and the linear model agree to first order.
struct ImValidationOptions {
  double speed_rpm = 500.0;  // rotor speed (mechanical r/min), finite
  double slip = 6.0;         // slip frequency (electrical rad/s), finite (< 0: regenerating)
  double rotor_flux = 0.0;   // |lambda_r| (Vs); 0 = im::rated_rotor_flux of the motor
  double size = 0.1;         // perturbation size (times the state scales), > 0
  double t_end = 0.05;       // horizon (s), > 0
  double dt = 1e-5;          // RK4 step (s), > 0, <= t_end
  // At most kMaxSteps RK4 steps per trajectory: t_end / dt <= kMaxSteps (20 s at the default dt).
  static constexpr long kMaxSteps = 2'000'000;
  std::string validate() const;
};
struct ImValidationCase {
  std::string state;        // e_id, e_iq, e_lambda_d, e_lambda_q, omega_I (its deviation:
                            // the same in both coordinates, see im_held_state_map)
  double size;              // perturbation (state units)
  double error;             // max |e_nl - e_lin| (scaled)
  double relative_error;    // error / max |e_lin| (scaled)
  double error_order;       // log2(error(size) / error(size / 2)) of this state (both cases)
  double growth_linear;     // |e_lin(t_end)| / |e0|
  double growth_nonlinear;  // |e_nl(t_end)| / |e0|
};
struct ImValidationResult {
  Eigen::Matrix<double, 5, 5> A;  // linear model used: im_held_linear_model (see linear_model)
  std::string linear_model;       // where A comes from
  std::vector<std::complex<double>> eigenvalues;
  double spectral_abscissa = 0.0;  // 1/s
  bool linear_unstable = false;
  std::vector<ImValidationCase> cases;  // 10: 5 states x 2 sizes
  double min_error_order = 0, max_error_order = 0, max_relative_error = 0;
  bool all_grow_nonlinear = false;   // every nonlinear run ends larger than it started
  bool all_decay_nonlinear = false;  // every nonlinear run ends smaller than it started
};
ImValidationResult validate_im_small_signal(const im::MotorParameters& motor,
                                            const im::ObserverOptions& observer,
                                            const im::SpeedLoopOptions& speed,
                                            const ImValidationOptions& options);

}  // namespace obstab::sim
