#pragma once
// The configuration fields of im::MotorParameters (with the keys the reader combines into it:
// im.L_sigma, im.leakage_split, and the rotor flux of the operating point), im::ObserverOptions and
// im::SpeedLoopOptions, described once (private to the library; src/io/fields.hpp). Each list
// generates the schema entries (src/im/config.cpp), the readers read_motor / read_observer /
// read_speed_loop and the field checks of MotorParameters::validate() (src/im/motor.cpp),
// ObserverOptions::validate() (src/im/observer_gains.cpp) and SpeedLoopOptions::validate()
// (src/im/transfer.cpp). Cross-field rules (L_m < min(L_s, L_r), poles even, rated speed below
// synchronous, L_s with L_r, L_sigma not with them, K_P + K_I > 0) stay as code there.
#include <complex>

#include "../io/fields.hpp"
#include "obstab/im/config.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"

namespace obstab::im::detail {

// validate() messages: "must be finite and <rule> (U)".
inline constexpr io::fields::Style kFieldStyle = io::fields::Style::joined;

// The derivation rules of the derived keys (src/im/config.cpp; rule texts kRotorFluxRule, ...).
double derived_rotor_flux(const io::Config& c);
double derived_speed_K_P(const io::Config& c);
double derived_speed_K_I(const io::Config& c);
double derived_wn_min(const io::Config& c);

// The embedded default of im.L_sigma: Table I's sigma L_s.
inline constexpr double kTableIL_sigma = 5.9e-3;

inline const io::fields::FieldList<MotorParameters>& motor_fields() {
  using namespace io::fields;
  using M = MotorParameters;
  static const FieldList<M> list = {
      number("im.R_s", &M::R_s, "Ohm", "> 0", "stator resistance"),
      number("im.R_r", &M::R_r, "Ohm", "> 0", "rotor resistance"),
      number("im.L_m", &M::L_m, "H", "> 0", "magnetizing inductance"),
      key_only<M>(
          "im.L_sigma", io::ValueType::real, "H", "> 0",
          "transient inductance sigma L_s; not used (and not to be given) when im.L_s and im.L_r are given",
          kTableIL_sigma),
      number("im.L_s", &M::L_s, "H", "> 0",
             "stator inductance; absent: derived from L_m, L_sigma by im.leakage_split (give with im.L_r, "
             "without im.L_sigma)")
          .optional_key(),
      number("im.L_r", &M::L_r, "H", "> 0",
             "rotor inductance; absent: derived from L_m, L_sigma by im.leakage_split (give with im.L_s, "
             "without im.L_sigma)")
          .optional_key(),
      [] {
        auto f = key_only<M>("im.leakage_split", io::ValueType::choice, "", "",
                             "split of L_sigma when L_s, L_r are absent: equal -> L_s = L_r",
                             std::string("equal"));
        f.choices = {"equal"};
        return f;
      }(),
      integer("im.poles", &M::poles, "", ">= 2", "number of poles (even)"),
      number("im.f_N", &M::f_N, "Hz", "> 0", "rated frequency"),
      number("im.U_N", &M::U_N, "V", "> 0", "rated line-to-line rms voltage"),
      number("im.I_N", &M::I_N, "A", "> 0", "rated rms current"),
      number("im.rated_rpm", &M::rated_rpm, "r/min", "> 0", "rated mechanical speed"),
      number("im.P_N", &M::P_N, "W", "> 0", "rated power"),
      key_only<M>("im.rotor_flux", io::ValueType::real, "Vs", "> 0", "rotor-flux magnitude |lambda_r|", {})
          .with_default_from([]() -> io::Value { return rated_rotor_flux(MotorParameters{}); })
          .derived({kRotorFluxRule,
                    {"im.R_s", "im.R_r", "im.L_m", "im.L_sigma", "im.L_s", "im.L_r", "im.leakage_split",
                     "im.poles", "im.f_N", "im.U_N", "im.rated_rpm"},
                    derived_rotor_flux}),
  };
  return list;
}

inline const io::fields::FieldList<ObserverOptions>& observer_fields() {
  using namespace io::fields;
  using O = ObserverOptions;
  using V = io::Value;
  // The poles of method "poles" as four real keys; their finiteness is checked by code (one
  // message per complex pole).
  const auto pole_part = [](const char* key, std::complex<double> O::*pole, bool imag, const char* doc) {
    return accessor<O>(
               key, io::ValueType::real, "rad/s", "", doc,
               [pole, imag](const O& o) -> V { return imag ? (o.*pole).imag() : (o.*pole).real(); },
               [pole, imag](O& o, const V& v) {
                 if (imag)
                   (o.*pole).imag(std::get<double>(v));
                 else
                   (o.*pole).real(std::get<double>(v));
               })
        .checked_by_code();
  };
  static const FieldList<O> list = {
      choice<O, ObserverMethod>(
          "im.observer.method", &O::method, {"conventional", "proposed", "poles"},
          [](ObserverMethod m) { return to_string(m); },
          [](const std::string& s) { return parse_observer_method(s); },
          "observer gains: conventional (12), proposed (21)-(22), poles (15)-(17)"),
      number("im.observer.k", &O::k, "", "> 0", "conventional (12): observer poles = k x motor poles"),
      number("im.observer.zeta", &O::zeta, "", "> 0", "proposed (21): damping"),
      number("im.observer.wn_min", &O::wn_min, "rad/s", "> 0",
             "proposed: minimum natural frequency, w_n = max(wn_factor |w_r_est|, wn_min)")
          .derived({kWnMinRule, {"im.f_N"}, derived_wn_min}),
      number("im.observer.wn_factor", &O::wn_factor, "", "> 0",
             "proposed: w_n = max(wn_factor |w_r_est|, wn_min) (paper: 1; obstab extension for tuning)"),
      pole_part("im.observer.pole1_re", &O::pole1, false, "poles (15): real part of the first root of (11)"),
      pole_part("im.observer.pole1_im", &O::pole1, true, "poles (15): imaginary part of the first root"),
      pole_part("im.observer.pole2_re", &O::pole2, false, "poles (15): real part of the second root of (11)"),
      pole_part("im.observer.pole2_im", &O::pole2, true, "poles (15): imaginary part of the second root"),
  };
  return list;
}

inline const io::fields::FieldList<SpeedLoopOptions>& speed_loop_fields() {
  using namespace io::fields;
  using P = SpeedLoopOptions;
  static const FieldList<P> list = {
      number("im.speed.K_P", &P::K_P, "rad/s/(Vs A)", ">= 0", "speed adaptation (8) proportional gain")
          .derived(
              {kSpeedKpRule,
               {"im.rotor_flux", "im.L_m", "im.L_sigma", "im.L_s", "im.L_r", "im.leakage_split", "im.f_N"},
               derived_speed_K_P})
          .with_message_unit(""),
      number("im.speed.K_I", &P::K_I, "rad/s^2/(Vs A)", ">= 0", "speed adaptation (8) integral gain")
          .derived({kSpeedKiRule, {"im.speed.K_P", "im.f_N"}, derived_speed_K_I})
          .with_message_unit(""),
  };
  return list;
}

}  // namespace obstab::im::detail
