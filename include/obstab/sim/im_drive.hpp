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
// Observer state (estimated current, flux and speed, adaptation integrator) lives in
// ImAdaptiveObserver; the plant's parameters live in ImDriveOptions::plant and are never written
// by the observer, which has its own copy (ImDriveOptions::observer_model).
#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/io/config.hpp"
#include "obstab/sim/profile.hpp"
#include "obstab/sim/scenario.hpp"
#include "obstab/sim/time_series.hpp"

namespace obstab::sim {

// Machine model, gains and operating point come from the im module (one set of formulas):
//   im::MotorParameters (Table I, a_r11 ... b_1), im::ObserverOptions / im::observer_gains
//   ((12), corrected (22)), im::SpeedLoopOptions (K_P, K_I of (8)), im::OperatingPoint,
//   im::steady_state, im::rated_rotor_flux.

// The coefficients of (3) of one motor, evaluated once (the hot loop reads them, the formulas are
// im::MotorParameters'): A11 = a_r11 I, A12 = a_r12 I + a_i12(w) J, A21 = a_r21 I,
// A22 = a_r22 I + w J, B1 = b_1 I; c = sigma L_s L_r / L_m; p pole pairs; torque constant
// k_t = 3/2 p L_m / L_r.
struct ImCoefficients {
  double a_r11, a_r12, a_i12_per_speed, a_r21, a_r22, b_1, c, sigma, tau_r, pole_pairs, k_t;
  // a_i12_per_speed = a_i12(w) / w = -1/c
};
ImCoefficients im_coefficients(const im::MotorParameters& motor);

// Mechanics of the test bench (not in Table I; documented assumption).
struct ImMechanics {
  double J = 0.05;   // total inertia of motor + load machine (kg m^2), > 0 (assumed; Table I has none)
  double B = 0.0;    // viscous friction (N m s), >= 0
  std::string validate() const;
};

// Templated model equations (one function per model: used by the RK4 integrator, by the
// continuous-time validation and by AutoDiff linearization).
// (1)-(4) with mechanics. x = [i_ds, i_qs, lambda_dr, lambda_qr, omega_m] (stationary frame);
// returns dx/dt for stator voltage v_s and load torque T_L (positive = braking at positive speed).
template <class T>
Eigen::Matrix<T, 5, 1> im_plant_derivative(const ImCoefficients& a, const ImMechanics& mechanics,
                                           const Eigen::Matrix<T, 5, 1>& x,
                                           const Eigen::Matrix<T, 2, 1>& v_s, const T& T_L);
// Electromagnetic torque 3/2 p (L_m/L_r) (lambda_r x i_s) (N m).
template <class T>
T im_torque(const ImCoefficients& a, const Eigen::Matrix<T, 2, 1>& i_s,
            const Eigen::Matrix<T, 2, 1>& lambda_r);

// (5): derivative of x_est = [i_ds_est, i_qs_est, lambda_dr_est, lambda_qr_est] with the gains
// and estimated speed given: A(omega_r_est) x_est + B v_s - [H1; H2] e_i, e_i = i_est - i.
template <class T>
Eigen::Matrix<T, 4, 1> im_observer_derivative(const ImCoefficients& a, const im::ObserverGains<double>& gains,
                                              const T& omega_r_est,
                                              const Eigen::Matrix<T, 4, 1>& x_est,
                                              const Eigen::Matrix<T, 2, 1>& v_s,
                                              const Eigen::Matrix<T, 2, 1>& e_i);

// Speed-adaptive full-order observer (5)-(8), discretised once per sampling period:
//   correct(i_s): e_i = i_est - i_s, eps = (J lambda_est)^T e_i,
//                 omega_r_est = K_P eps + I,  I <- I + K_I eps T_s (8);
//   predict(v_s): x_est propagated over T_s by RK4 of (5) with v_s, omega_r_est, the gains and the
//                 correction -H e_i held over the period (so a perfect estimate stays perfect).
// The gains are recomputed from omega_r_est at every correct().
class ImAdaptiveObserver {
 public:
  // Throws InputError when an argument is invalid.
  ImAdaptiveObserver(const im::MotorParameters& model, const im::ObserverOptions& observer,
                     const im::SpeedLoopOptions& speed, double T_s);
  void reset(const Eigen::Vector4d& x_est, double omega_r_est);
  void correct(const Eigen::Vector2d& i_s);
  void predict(const Eigen::Vector2d& v_s);

  Eigen::Vector2d i_s_est() const { return x_est_.head<2>(); }
  Eigen::Vector2d lambda_r_est() const { return x_est_.tail<2>(); }
  const Eigen::Vector4d& state() const { return x_est_; }
  double omega_r_est() const { return omega_r_est_; }
  const Eigen::Vector2d& e_i() const { return e_i_; }
  const im::ObserverGains<double>& gains() const { return gains_; }
  const im::MotorParameters& model() const { return model_; }

 private:
  im::MotorParameters model_;
  ImCoefficients coefficients_;
  im::ObserverOptions options_;
  im::SpeedLoopOptions speed_;
  double T_s_;
  Eigen::Vector4d x_est_ = Eigen::Vector4d::Zero();
  double integral_ = 0.0;      // integral part of (8) (rad/s, electrical)
  double omega_r_est_ = 0.0;   // (8) (rad/s, electrical)
  Eigen::Vector2d e_i_ = Eigen::Vector2d::Zero();
  im::ObserverGains<double> gains_{};
};

// Rotor-flux-oriented speed control (direct vector control on the estimated flux).
struct ImControlOptions {
  double speed_bandwidth_hz = 5.0;     // speed PI: K_p = J w_s, K_i = J w_s^2 / 4 (Hz), > 0
  double current_bandwidth_hz = 250.0; // current PI in the flux frame: K_p = w_c sigma L_s,
                                       // K_i = w_c (R_s + (L_m/L_r)^2 R_r) (Hz), > 0
  // rotor-flux reference (Vs), > 0; i_ds_ref = lambda_ref / L_m. Default: im::rated_rotor_flux of
  // the Table I motor (0.4333 Vs: rated voltage at the rated point).
  double rotor_flux_ref = im::rated_rotor_flux(im::MotorParameters{});
  double torque_max_pu = 2.0;          // torque-reference limit (per unit of rated torque), > 0
  double current_max = 40.0;           // current-reference magnitude limit (A peak), > 0
  double U_dc = 311.0;                 // DC link (V), > 0; |v_s| <= U_dc / sqrt(3), d axis first
  bool computational_delay = true;     // voltage applied one sampling period after it is computed
  std::string validate() const;
};

struct ImDriveOptions {
  im::MotorParameters plant;           // the machine simulated
  im::MotorParameters observer_model;  // the observer's (and controller's) copy of the parameters
  ImMechanics mechanics;
  im::ObserverOptions observer;        // gain method (conventional k / proposed / poles)
  im::SpeedLoopOptions speed;          // K_P, K_I of (8)
  ImControlOptions control;
  double T_s = 100e-6;       // sampling period (s), > 0 (paper: 100 us)
  int plant_substeps = 2;    // RK4 steps of the plant per sampling period, >= 1
  int record_every = 10;     // record every n-th sample, >= 1 (10: 1 kHz, enough for 60 Hz signals)
  // Inverter: ideal, except an optional uncompensated dead time. Each phase voltage is off by
  // -U_dc t_d / T_sw sign(i_phase) (phase current sign at the sampling instant); the observer
  // and the controller see only the commanded voltage. Paper: t_d = 3 us, T_sw = 200 us.
  double dead_time = 0.0;            // t_d (s), >= 0, < switching_period
  double switching_period = 200e-6;  // T_sw (s), > 0
  // Divergence: the run stops when |omega_r_est - omega_r| exceeds this (rad/s electrical) or
  // anything becomes non-finite. > 0.
  double divergence_speed_error = 100.0;
  std::string validate() const;
};

struct ImScenario {
  std::string name;
  std::string description;
  StepProfile speed_ref_rpm;  // mechanical r/min
  StepProfile load_torque;    // T_L (N m), positive = braking at positive speed (a rate limit
                              // makes a ramp; step times on sampling instants)
  double t_end = 1.0;      // s, > 0
  // Initial observer error: the observer starts with its rotor-flux estimate this many times
  // the actual flux (1 = exact start), > 0. The steady-state scenarios use it to show how fast
  // each gain design removes an estimation error at the operating frequency.
  double initial_flux_estimate_scale = 1.0;
  std::string validate() const;
};

// The continuous plant for sim::SampledDrive: machine (1)-(4), mechanics, load T_L(t), ideal
// inverter with the optional dead-time error (sign of the instantaneous phase currents).
class ImPlant {
 public:
  using State = Eigen::Matrix<double, 5, 1>;  // [i_ds, i_qs, lambda_dr, lambda_qr, omega_m]
  using Input = Eigen::Vector2d;              // commanded stator voltage (stationary frame)
  using Measurement = Eigen::Vector2d;        // stator current i_s (stationary frame)
  ImPlant(const ImDriveOptions& options, StepProfile load_torque);
  State derivative(double t, const State& x, const Input& v_s) const;
  Measurement measure(double /*t*/, const State& x) const { return x.head<2>(); }
  double load_torque(double t) const { return load_(t); }
  double torque(const State& x) const;
  const ImCoefficients& coefficients() const { return a_; }
  Eigen::Vector2d dead_time_voltage(const Eigen::Vector2d& i_s) const;

 private:
  ImCoefficients a_;
  ImMechanics mechanics_;
  StepProfile load_;
  double dead_time_voltage_;  // U_dc t_d / T_sw (V)
};

// The discrete controller for sim::SampledDrive, once per sampling period on the measured current:
// observer correction (8), speed PI -> torque -> i_q reference, i_d = lambda_ref / L_m,
// synchronous-frame current PI in the ESTIMATED rotor-flux frame with decoupling feedforward,
// voltage limit U_dc / sqrt(3) with conditional integration, delay-compensated back-rotation,
// then the observer prediction (5) with the voltage that the inverter applies over the period.
class ImSensorlessController {
 public:
  ImSensorlessController(const ImDriveOptions& options, StepProfile speed_ref_rpm);
  Eigen::Vector2d update(double t_k, const Eigen::Vector2d& i_s);
  // Steady-state start: observer state, speed estimate, integrators from the operating point.
  void initialise(const Eigen::Vector4d& x_est, double omega_r_est, double torque_ref,
                  const Eigen::Vector2d& v_dq, const Eigen::Vector2d& i_dq, double lambda,
                  double omega_e, const Eigen::Vector2d& v_applied_initial);
  // Estimates at the last sampling instant t_k (before the prediction to t_k+1).
  struct Sample {
    Eigen::Vector4d x_est = Eigen::Vector4d::Zero();
    double omega_r_est = 0.0;
    Eigen::Vector2d e_i = Eigen::Vector2d::Zero();
    double speed_ref_rpm = 0.0;
  };
  const Sample& last_sample() const { return sample_; }
  const ImAdaptiveObserver& observer() const { return observer_; }

 private:
  Eigen::Vector2d feedforward(const Eigen::Vector2d& i_dq, double lambda, double omega_e,
                              double omega_r) const;
  ImDriveOptions o_;
  ImCoefficients a_;
  ImAdaptiveObserver observer_;
  StepProfile speed_ref_rpm_;
  double K_p_speed_ = 0, K_i_speed_ = 0, K_p_current_ = 0, K_i_current_ = 0;
  double T_max_ = 0, V_max_ = 0;
  double speed_integral_ = 0;                                   // N m
  Eigen::Vector2d current_integral_ = Eigen::Vector2d::Zero();  // V, estimated flux frame
  Eigen::Vector2d v_previous_ = Eigen::Vector2d::Zero();        // last command (for the delay)
  bool voltage_saturated_ = false;
  Sample sample_;
};

// Scenarios of Section IV (t_end defaults shortened to what shows the property), the embedded
// scenario files scenarios/im/NAME.toml:
//   steady-100, steady-1800 (Figs. 8, 9), motoring-30 (Fig. 10), regenerating-110 (Fig. 11),
//   motoring-1800 (Fig. 12), regenerating-1800 (Fig. 13), ramp-110 (Fig. 14), unstable-regen.
// Names sorted.
std::vector<std::string> im_scenario_names();
// The embedded scenario NAME for the drive (see below). Throws InputError for an unknown name.
// unstable-regen: the point im_unstable_regen_point(options) chosen from the stability map
// (Table I drive: 200 r/min, -175 % load, w_e ~ 20.5 rad/s), constant speed reference and load.
ImScenario im_scenario(const std::string& name, const ImDriveOptions& options);
// A scenario (drive = "im") for the drive's motor: speed reference speed_pu x 60 f_N / p
// (mechanical r/min; p.u. of the electrical base 2 pi f_N, so that 1 p.u. is the synchronous
// speed at f_N: 1800 r/min for Table I), load load_pu x the rated torque, flux_est_factor as
// initial_flux_estimate_scale; operating_point = "most-unstable-regenerating" takes the initial
// speed and load from im_unstable_regen_point(options). Throws InputError when the scenario is
// not an IM one.
ImScenario im_scenario(const Scenario& scenario, const ImDriveOptions& options);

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
  double speed_rpm = 0;              // mechanical r/min
  double load_pu = 0;                // T_L / T_N (< 0: regenerating, the load drives the machine)
  double slip = 0;                   // electrical rad/s
  double max_real_part = 0;          // spectral abscissa, conventional gains (1/s)
  double max_real_part_proposed = 0; // the same point with the proposed gains (1/s)
  int unstable_points = 0, total_points = 0;  // of the map searched
};
ImMapChoice im_unstable_regen_point(const ImDriveOptions& options);

// Columns of the recorded time series (public contract, CSV header):
//   t (s), speed_rpm, speed_rpm_est, speed_rpm_ref (mechanical r/min), T_L, T_e (N m),
//   i_ds, i_qs, i_ds_est, i_qs_est (A, stationary frame), rotor_flux, rotor_flux_est (|lambda_r|, Vs),
//   current_error (|e_i| = |i_s_est - i_s|, A).
const std::vector<std::string>& im_time_series_columns();

struct ImSimulationResult {
  TimeSeries series;         // columns im_time_series_columns()
  bool diverged = false;     // speed estimate lost (see ImDriveOptions::divergence_speed_error)
  double t_diverged = 0.0;   // s, when diverged
  std::string message;
  double simulated_seconds = 0.0;
  double wall_seconds = 0.0;
};

// Runs the scenario. The plant starts in the steady state of the scenario's initial speed
// reference and load (flux at the reference), the observer at the plant state and the
// controller's integrators at their steady values, so that a run shows the scenario, not a
// start-up transient. Throws InputError when options or scenario are invalid.
ImSimulationResult simulate_im_drive(const ImDriveOptions& options, const ImScenario& scenario);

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
  ImCoefficients a;                // of model.motor
  double omega_r = 0, omega_e = 0;  // model.omega_r, model.omega_e() (rad/s)
  Eigen::Vector4d x0;          // [i_d, i_q, lambda_d, lambda_q] of the motor (flux frame)
  Eigen::Vector2d v0;          // stator voltage (flux frame)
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
  Eigen::Matrix<double, 5, 5> T;        // delta_x (analysis) = T delta_e (held)
  Eigen::Matrix<double, 5, 1> offset;   // x_eq: analysis state at e = 0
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
  double speed_rpm = 500.0;   // rotor speed (mechanical r/min), finite
  double slip = 6.0;          // slip frequency (electrical rad/s), finite (< 0: regenerating)
  double rotor_flux = 0.0;    // |lambda_r| (Vs); 0 = im::rated_rotor_flux of the motor
  double size = 0.1;          // perturbation size (times the state scales), > 0
  double t_end = 0.05;        // horizon (s), > 0
  double dt = 1e-5;           // RK4 step (s), > 0, <= t_end
  // At most kMaxSteps RK4 steps per trajectory: t_end / dt <= kMaxSteps (20 s at the default dt).
  static constexpr long kMaxSteps = 2'000'000;
  std::string validate() const;
};
struct ImValidationCase {
  std::string state;          // e_id, e_iq, e_lambda_d, e_lambda_q, omega_I (its deviation:
                              // the same in both coordinates, see im_held_state_map)
  double size;                // perturbation (state units)
  double error;               // max |e_nl - e_lin| (scaled)
  double relative_error;      // error / max |e_lin| (scaled)
  double error_order;         // log2(error(size) / error(size / 2)) of this state (both cases)
  double growth_linear;       // |e_lin(t_end)| / |e0|
  double growth_nonlinear;    // |e_nl(t_end)| / |e0|
};
struct ImValidationResult {
  Eigen::Matrix<double, 5, 5> A;              // linear model used: im_held_linear_model (see linear_model)
  std::string linear_model;                   // where A comes from
  std::vector<std::complex<double>> eigenvalues;
  double spectral_abscissa = 0.0;             // 1/s
  bool linear_unstable = false;
  std::vector<ImValidationCase> cases;        // 10: 5 states x 2 sizes
  double min_error_order = 0, max_error_order = 0, max_relative_error = 0;
  bool all_grow_nonlinear = false;            // every nonlinear run ends larger than it started
  bool all_decay_nonlinear = false;           // every nonlinear run ends smaller than it started
};
ImValidationResult validate_im_small_signal(const im::MotorParameters& motor,
                                            const im::ObserverOptions& observer,
                                            const im::SpeedLoopOptions& speed,
                                            const ImValidationOptions& options);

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

// ---- template definitions ------------------------------------------------------------------
template <class T>
T im_torque(const ImCoefficients& a, const Eigen::Matrix<T, 2, 1>& i_s,
            const Eigen::Matrix<T, 2, 1>& lambda_r) {
  return a.k_t * (lambda_r(0) * i_s(1) - lambda_r(1) * i_s(0));
}

template <class T>
Eigen::Matrix<T, 5, 1> im_plant_derivative(const ImCoefficients& a, const ImMechanics& mechanics,
                                           const Eigen::Matrix<T, 5, 1>& x,
                                           const Eigen::Matrix<T, 2, 1>& v_s, const T& T_L) {
  // a: only the speed-independent entries are used; a_i12, a_i22 follow from x(4).
  const T omega_r = a.pole_pairs * x(4);
  const T a_i12 = a.a_i12_per_speed * omega_r;  // a_i12 = -L_m omega_r / (sigma L_s L_r)
  const Eigen::Matrix<T, 2, 1> i_s = x.template head<2>();
  const Eigen::Matrix<T, 2, 1> lambda_r = x.template segment<2>(2);
  Eigen::Matrix<T, 5, 1> dx;
  // (1): di/dt = a_r11 i + (a_r12 I + a_i12 J) lambda + b_1 v;  J lambda = [-lambda_q, lambda_d]
  dx(0) = a.a_r11 * i_s(0) + a.a_r12 * lambda_r(0) - a_i12 * lambda_r(1) + a.b_1 * v_s(0);
  dx(1) = a.a_r11 * i_s(1) + a.a_r12 * lambda_r(1) + a_i12 * lambda_r(0) + a.b_1 * v_s(1);
  // (2): dlambda/dt = a_r21 i + (a_r22 I + omega_r J) lambda
  dx(2) = a.a_r21 * i_s(0) + a.a_r22 * lambda_r(0) - omega_r * lambda_r(1);
  dx(3) = a.a_r21 * i_s(1) + a.a_r22 * lambda_r(1) + omega_r * lambda_r(0);
  // mechanics: J domega_m/dt = T_e - T_L - B omega_m
  dx(4) = (im_torque<T>(a, i_s, lambda_r) - T_L - mechanics.B * x(4)) / mechanics.J;
  return dx;
}

template <class T>
Eigen::Matrix<T, 4, 1> im_observer_derivative(const ImCoefficients& a, const im::ObserverGains<double>& gains,
                                              const T& omega_r_est,
                                              const Eigen::Matrix<T, 4, 1>& x_est,
                                              const Eigen::Matrix<T, 2, 1>& v_s,
                                              const Eigen::Matrix<T, 2, 1>& e_i) {
  // a: the observer's model coefficients (speed-independent entries); omega_r_est gives the rest.
  const T a_i12 = a.a_i12_per_speed * omega_r_est;  // hat a_i12 of (5)
  Eigen::Matrix<T, 4, 1> dx;
  // (5): A(omega_r_est) x_est + B v_s - H e_i;  H1 e = h1 e + h2 J e, H2 e = h3 e + h4 J e
  dx(0) = a.a_r11 * x_est(0) + a.a_r12 * x_est(2) - a_i12 * x_est(3) + a.b_1 * v_s(0) -
          (gains.h1 * e_i(0) - gains.h2 * e_i(1));
  dx(1) = a.a_r11 * x_est(1) + a.a_r12 * x_est(3) + a_i12 * x_est(2) + a.b_1 * v_s(1) -
          (gains.h1 * e_i(1) + gains.h2 * e_i(0));
  dx(2) = a.a_r21 * x_est(0) + a.a_r22 * x_est(2) - omega_r_est * x_est(3) -
          (gains.h3 * e_i(0) - gains.h4 * e_i(1));
  dx(3) = a.a_r21 * x_est(1) + a.a_r22 * x_est(3) + omega_r_est * x_est(2) -
          (gains.h3 * e_i(1) + gains.h4 * e_i(0));
  return dx;
}

}  // namespace obstab::sim
