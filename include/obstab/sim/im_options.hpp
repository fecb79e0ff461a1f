#pragma once
// Options of the IM drive of paper 002 (sim/im_drive.hpp): the test bench's mechanics, the
// rotor-flux-oriented control and the drive as a whole (plant, observer copy, gains, sampling,
// inverter, divergence limit). Keys sim.im.* (sim/im_drive.hpp, configuration).
#include <string>

#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"

namespace obstab::sim {

// Mechanics of the test bench (not in Table I; documented assumption).
struct ImMechanics {
  double J = 0.05;  // total inertia of motor + load machine (kg m^2), > 0 (assumed; Table I has none)
  double B = 0.0;   // viscous friction (N m s), >= 0
  std::string validate() const;
};

// Rotor-flux-oriented speed control (direct vector control on the estimated flux).
struct ImControlOptions {
  double speed_bandwidth_hz = 5.0;      // speed PI: K_p = J w_s, K_i = J w_s^2 / 4 (Hz), > 0
  double current_bandwidth_hz = 250.0;  // current PI in the flux frame: K_p = w_c sigma L_s,
                                        // K_i = w_c (R_s + (L_m/L_r)^2 R_r) (Hz), > 0
  // rotor-flux reference (Vs), > 0; i_ds_ref = lambda_ref / L_m. Default: im::rated_rotor_flux of
  // the Table I motor (0.4333 Vs: rated voltage at the rated point).
  double rotor_flux_ref = im::rated_rotor_flux(im::MotorParameters{});
  double torque_max_pu = 2.0;       // torque-reference limit (per unit of rated torque), > 0
  double current_max = 40.0;        // current-reference magnitude limit (A peak), > 0
  double U_dc = 311.0;              // DC link (V), > 0; |v_s| <= U_dc / sqrt(3), d axis first
  bool computational_delay = true;  // voltage applied one sampling period after it is computed
  std::string validate() const;
};

struct ImDriveOptions {
  im::MotorParameters plant;           // the machine simulated
  im::MotorParameters observer_model;  // the observer's (and controller's) copy of the parameters
  ImMechanics mechanics;
  im::ObserverOptions observer;  // gain method (conventional k / proposed / poles)
  im::SpeedLoopOptions speed;    // K_P, K_I of (8)
  ImControlOptions control;
  double T_s = 100e-6;     // sampling period (s), > 0 (paper: 100 us)
  int plant_substeps = 2;  // RK4 steps of the plant per sampling period, >= 1
  int record_every = 10;   // record every n-th sample, >= 1 (10: 1 kHz, enough for 60 Hz signals)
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

}  // namespace obstab::sim
