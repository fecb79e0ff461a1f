#pragma once
// Nonlinear time-domain drive of paper 002 (Yoo et al. 2016, JPE 16-4-11): induction motor
// (1)-(4) with mechanics, sampled rotor-flux-oriented speed control, and the speed-adaptive
// full-order observer (5) with speed adaptation (8), with the conventional gains (12) or the
// proposed pole-placement gains (21)-(22). Used to reproduce the experiments of Section IV in
// simulation and to validate the linearized IM closed loop.
//
// Sign convention of paper 002 (kept in this header): an estimation error is estimate - actual,
// e_i = i_s_est - i_s, e_lambda = lambda_r_est - lambda_r.
// Frames: every vector here is in the stationary frame (alpha-beta, superscript s in the paper)
// unless its name says otherwise (..._flux_frame: estimated rotor-flux frame).
// Speeds: omega_r is the ELECTRICAL rotor speed (rad/s), omega_m the mechanical one;
// speed_rpm is mechanical r/min.
//
// Structure (as in a real drive), from the shared mechanism sim/sampled_drive.hpp: continuous
// plant (ImPlant) integrated with RK4 on sub-steps of the sampling period T_s, zero-order-hold
// stator voltage, optional one-sample computational delay, discrete controller with the observer
// (ImSensorlessController) executed once per sampling period.
//
// Parts (this header includes them all):
//   sim/im_options.hpp     ImMechanics, ImControlOptions, ImDriveOptions
//   sim/im_plant.hpp       machine (1)-(4), mechanics, inverter, and ImPlant composing them
//   sim/im_observer.hpp    the observer (5)-(8): im_observer_derivative, ImAdaptiveObserver
//   sim/im_controller.hpp  ImSensorlessController
//   sim/im_scenarios.hpp   ImScenario, the scenarios of Section IV and scenario files
//   sim/im_validation.hpp  the held observer, `obstab validate im`, the unstable-point search
//   this header            the time series, simulate_im_drive, the sim.im.* configuration
//
// Observer state (estimated current, flux and speed, adaptation integrator) lives in
// ImAdaptiveObserver; the plant's parameters live in ImDriveOptions::plant and are never written
// by the observer, which has its own copy (ImDriveOptions::observer_model).
#include <string>
#include <vector>

#include "obstab/io/config.hpp"
#include "obstab/sim/im_controller.hpp"
#include "obstab/sim/im_observer.hpp"
#include "obstab/sim/im_options.hpp"
#include "obstab/sim/im_plant.hpp"
#include "obstab/sim/im_scenarios.hpp"
#include "obstab/sim/im_validation.hpp"
#include "obstab/sim/profile.hpp"
#include "obstab/sim/scenario.hpp"
#include "obstab/sim/time_series.hpp"

namespace obstab::sim {

// Machine model, gains and operating point come from the im module (one set of formulas):
//   im::MotorParameters (Table I, a_r11 ... b_1), im::ObserverOptions / im::observer_gains
//   ((12), corrected (22)), im::SpeedLoopOptions (K_P, K_I of (8)), im::OperatingPoint,
//   im::steady_state, im::rated_rotor_flux.

// Columns of the recorded time series (public contract, CSV header):
//   t (s), speed_rpm, speed_rpm_est, speed_rpm_ref (mechanical r/min), T_L, T_e (N m),
//   i_ds, i_qs, i_ds_est, i_qs_est (A, stationary frame), rotor_flux, rotor_flux_est (|lambda_r|, Vs),
//   current_error (|e_i| = |i_s_est - i_s|, A).
const std::vector<std::string>& im_time_series_columns();

struct ImSimulationResult {
  TimeSeries series;        // columns im_time_series_columns()
  bool diverged = false;    // speed estimate lost (see ImDriveOptions::divergence_speed_error)
  double t_diverged = 0.0;  // s, when diverged
  std::string message;
  double simulated_seconds = 0.0;
  double wall_seconds = 0.0;
};

// Runs the scenario. The plant starts in the steady state of the scenario's initial speed
// reference and load (flux at the reference), the observer at the plant state and the
// controller's integrators at their steady values, so that a run shows the scenario, not a
// start-up transient. Throws InputError when options or scenario are invalid.
ImSimulationResult simulate_im_drive(const ImDriveOptions& options, const ImScenario& scenario);

// ---- configuration (keys sim.im.*; the motor, gains and speed adaptation come from im.*) ----------
// Adds sim.im.J, B, T_s, plant_substeps, record_every, dead_time, switching_period,
// speed_bandwidth_hz, current_bandwidth_hz, torque_max_pu, current_max, U_dc,
// computational_delay, divergence_speed_error (defaults = ImDriveOptions{}; derived from the motor
// keys unless set: current_max = 40 A x I_N / 14.1 A, U_dc = 311 V x U_N / 220 V,
// divergence_speed_error = 100 rad/s x f_N / 60 Hz, which give the defaults for Table I).
void register_im_drive_config(io::Schema& schema);
// Also registers the im module's keys (im::register_config) when the schema does not have them yet.
// ImDriveOptions from the sim.im.* keys, with the motor (plant and observer model alike:
// im::read_motor), the observer gains (im::read_observer), the speed adaptation
// (im::read_speed_loop) and the rotor-flux reference (im::read_rotor_flux) from the im.* keys.
// Throws InputError.
ImDriveOptions read_im_drive_options(const io::Config& config);

}  // namespace obstab::sim
