#pragma once
// Configuration keys of the induction-motor module (paper 002) and the readers that build the
// module's parameter structs from an io::Config. Keys (docs/configuration.md, im.*):
//   im.R_s, im.R_r (Ohm), im.L_m, im.L_sigma (= sigma L_s), im.L_s, im.L_r (H; optional: when both
//   absent they are derived from im.L_m and im.L_sigma with im.leakage_split = "equal"; give both
//   or neither; when given, im.L_sigma is not used), im.poles, im.f_N (Hz), im.U_N (V), im.I_N (A),
//   im.rated_rpm (r/min), im.P_N (W), im.rotor_flux (Vs), im.observer.method
//   ("conventional" | "proposed" | "poles"), im.observer.k, im.observer.zeta, im.observer.wn_min
//   (rad/s), im.observer.wn_factor, im.observer.pole1_re / pole1_im / pole2_re / pole2_im (rad/s, method
//   "poles"), im.speed.K_P, im.speed.K_I.
// Defaults: Table I motor. Derived keys (their value follows the motor keys unless set; rules in
// src/im/config.cpp and shown by `obstab config --list`): im.rotor_flux = rated_rotor_flux(motor)
// (Table I: 0.43338 Vs), im.speed.K_P and im.speed.K_I (paper's 5 and 6000 scaled with the motor's
// c = sigma L_s L_r / L_m, |lambda_r|^2 and f_N), im.observer.wn_min (2 pi 10 Hz x f_N / 60 Hz).
// im.L_sigma given together with im.L_s / im.L_r is an error.
#include <string>

#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/io/config.hpp"

namespace obstab::im {

// Adds the im.* keys and the cross-key checks (give L_s and L_r both or neither; L_m <
// min(L_s, L_r); poles even) to the schema.
void register_config(io::Schema& schema);

MotorParameters read_motor(const io::Config& config);
ObserverOptions read_observer(const io::Config& config);
SpeedLoopOptions read_speed_loop(const io::Config& config);
double read_rotor_flux(const io::Config& config);

// True when the motor of the configuration (im.R_s, R_r, L_m, the effective L_s and L_r, poles,
// f_N, U_N, I_N, rated_rpm, P_N) equals Table I of paper 002 (the embedded defaults, L_s = L_r
// from the equal split of L_sigma), to 1e-9 relative: the motor of the paper, whose statements
// obstab reproduce grades. The operating and observer keys (rotor_flux, observer.*, speed.*)
// do not enter.
bool is_paper_motor(const io::Config& config);
// The motor in one line, e.g. "R_s = 3 Ohm, R_r = 2.2 Ohm, L_m = 400 mH, L_s = 412 mH,
// L_r = 412 mH, 4 poles, U_N = 400 V, f_N = 50 Hz, I_N = 4.8 A, 1430 r/min, P_N = 2200 W".
std::string motor_summary(const MotorParameters& motor);
// "paper 002, Table I" for the paper's motor, else "your motor (<motor_summary>)".
std::string motor_identity(const io::Config& config);

// The rule texts of the derived keys (one line each, as shown by `obstab config --list`).
extern const char* const kRotorFluxRule;  // im.rotor_flux
extern const char* const kSpeedKpRule;    // im.speed.K_P
extern const char* const kSpeedKiRule;    // im.speed.K_I
extern const char* const kWnMinRule;      // im.observer.wn_min

}  // namespace obstab::im
