#pragma once
// The configuration fields of the IM drive (sim.im.*), described once (private to the library;
// src/io/fields.hpp): the keys read into a sim::ImDriveOptions, in the order of
// `obstab config --list`. The list generates the schema entries and the reader
// (src/sim/im_drive_config.cpp); check_fields(im_drive_fields(), options, kImFieldStyle) gives the
// field checks. dead_time < switching_period is a cross-field rule (ImDriveOptions::validate).
#include "../io/fields.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/sim/im_drive.hpp"

namespace obstab::sim::detail {

// Messages: "must be finite and <rule> (U)".
inline constexpr io::fields::Style kImFieldStyle = io::fields::Style::joined;

// The paper drive's current limit and DC link relative to its motor (Table I: I_N = 14.1 A,
// U_N = 220 V): the same ratios for the configured motor (exactly 40 A and 311 V for Table I); the
// divergence threshold 100 rad/s = 0.265 x 2 pi 60 Hz follows f_N.
inline double derived_im_current_max(const io::Config& c) {
  return 40.0 * (c.get_double("im.I_N") / im::MotorParameters{}.I_N);
}
inline double derived_im_U_dc(const io::Config& c) {
  return 311.0 * (c.get_double("im.U_N") / im::MotorParameters{}.U_N);
}
inline double derived_im_divergence_speed_error(const io::Config& c) {
  return 100.0 * (c.get_double("im.f_N") / im::MotorParameters{}.f_N);
}

inline const io::fields::FieldList<ImDriveOptions>& im_drive_fields() {
  using namespace io::fields;
  using D = ImDriveOptions;
  using M = ImMechanics;
  using C = ImControlOptions;
  static const FieldList<D> list = {
      lift<D>(number("sim.im.J", &M::J, "kg m^2", "> 0",
                     "IM drive: total inertia of motor and load machine (not in Table I; assumed)"),
              &D::mechanics),
      lift<D>(number("sim.im.B", &M::B, "N m s", ">= 0", "IM drive: viscous friction"), &D::mechanics),
      number("sim.im.T_s", &D::T_s, "s", "> 0 and <= 0.01", "IM drive: sampling period (paper: 100 us)"),
      integer("sim.im.plant_substeps", &D::plant_substeps, "", ">= 1 and <= 10000",
              "IM drive: RK4 steps of the plant per sampling period"),
      integer("sim.im.record_every", &D::record_every, "", ">= 1", "IM drive: record every n-th sample"),
      number("sim.im.dead_time", &D::dead_time, "s", ">= 0",
             "IM drive: uncompensated inverter dead time (paper: 3 us; default ideal inverter)"),
      number("sim.im.switching_period", &D::switching_period, "s", "> 0",
             "IM drive: switching period for the dead-time error (paper: 200 us)"),
      lift<D>(number("sim.im.speed_bandwidth_hz", &C::speed_bandwidth_hz, "Hz", "> 0",
                     "IM drive: speed PI bandwidth (paper: 5 Hz)"),
              &D::control),
      lift<D>(number("sim.im.current_bandwidth_hz", &C::current_bandwidth_hz, "Hz", "> 0",
                     "IM drive: current PI bandwidth (paper: 250 Hz)"),
              &D::control),
      lift<D>(number("sim.im.torque_max_pu", &C::torque_max_pu, "p.u.", "> 0",
                     "IM drive: torque reference limit (per unit of rated torque)"),
              &D::control),
      lift<D>(number("sim.im.current_max", &C::current_max, "A", "> 0",
                     "IM drive: current reference magnitude limit (peak)")
                  .derived({"paper drive's 40 A for I_N = 14.1 A: current_max = 40 A x (I_N / 14.1 A) (2.0 x "
                            "peak I_N)",
                            {"im.I_N"},
                            derived_im_current_max}),
              &D::control),
      lift<D>(number("sim.im.U_dc", &C::U_dc, "V", "> 0",
                     "IM drive: DC-link voltage; |v_s| <= U_dc / sqrt(3)")
                  .derived({"paper drive's 311 V for U_N = 220 V: U_dc = 311 V x (U_N / 220 V) (1.414 U_N)",
                            {"im.U_N"},
                            derived_im_U_dc}),
              &D::control),
      lift<D>(flag("sim.im.computational_delay", &C::computational_delay,
                   "IM drive: one-sample delay between sampling and actuation"),
              &D::control),
      number("sim.im.divergence_speed_error", &D::divergence_speed_error, "rad/s", "> 0",
             "IM drive: stop when |omega_r_est - omega_r| exceeds this (electrical)")
          .derived({"0.265 x 2 pi f_N as for Table I: 100 rad/s x (f_N / 60 Hz)",
                    {"im.f_N"},
                    derived_im_divergence_speed_error}),
  };
  return list;
}

}  // namespace obstab::sim::detail
