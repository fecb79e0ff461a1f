#pragma once
// The four non-paper motors of the tests (a small interior-magnet and a large surface-magnet PMSM,
// a 2.2 kW and a 30 kW induction motor), their configuration lines (--set key=value) and the
// configuration helpers the tests of both motor families share.
#include <string>
#include <vector>

#include "obstab/core/plausibility.hpp"
#include "obstab/error.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/motor.hpp"

namespace obstab::test_support {

/// Small IPMSM: 400 V, 5 A, 100 Hz, 4 pole pairs; T_N = 16 N m (3/2 x 4 x 0.38 x 5 sqrt2 = 16.1).
inline pmsm::MotorParameters small_ipmsm() {
  pmsm::MotorParameters m;
  m.R_s = 1.2;
  m.L_d = 20e-3;
  m.L_q = 45e-3;
  m.psi_pm = 0.38;
  m.pole_pairs = 4;
  m.J = 0.005;
  m.U_N = 400;
  m.I_N = 5;
  m.f_N = 100;
  m.T_N = 16;
  return m;
}

/// Large surface PMSM: 400 V, 90 A, 50 Hz, 5 pole pairs, L_d = L_q; T_N = 300 N m.
inline pmsm::MotorParameters large_spmsm() {
  pmsm::MotorParameters m;
  m.R_s = 0.05;
  m.L_d = m.L_q = 2.0e-3;
  m.psi_pm = 0.9;
  m.pole_pairs = 5;
  m.J = 0.5;
  m.U_N = 400;
  m.I_N = 90;
  m.f_N = 50;
  m.T_N = 300;
  return m;
}

/// 2.2 kW induction motor: 400 V, 50 Hz, 4 poles, 1430 r/min, 4.8 A.
inline im::MotorParameters im_2k2() {
  im::MotorParameters m;
  m.R_s = 3.0;
  m.R_r = 2.2;
  m.L_m = 0.40;
  m.L_s = m.L_r = 0.412;
  m.poles = 4;
  m.f_N = 50;
  m.U_N = 400;
  m.I_N = 4.8;
  m.rated_rpm = 1430;
  m.P_N = 2200;
  return m;
}

/// 30 kW induction motor: 400 V, 50 Hz, 4 poles, 1475 r/min, 55 A.
inline im::MotorParameters im_30k() {
  im::MotorParameters m;
  m.R_s = 0.10;
  m.R_r = 0.07;
  m.L_m = 0.030;
  m.L_s = m.L_r = 0.0312;
  m.poles = 4;
  m.f_N = 50;
  m.U_N = 400;
  m.I_N = 55;
  m.rated_rpm = 1475;
  m.P_N = 30000;
  return m;
}

/// The configuration lines giving a PMSM (pmsm.T_N left out when with_T_N is false).
inline std::vector<std::string> sets_of(const pmsm::MotorParameters& m, bool with_T_N = true) {
  std::vector<std::string> s = {"pmsm.R_s=" + format_value(m.R_s),
                                "pmsm.L_d=" + format_value(m.L_d),
                                "pmsm.L_q=" + format_value(m.L_q),
                                "pmsm.psi_pm=" + format_value(m.psi_pm),
                                "pmsm.pole_pairs=" + std::to_string(m.pole_pairs),
                                "pmsm.J=" + format_value(m.J),
                                "pmsm.U_N=" + format_value(m.U_N),
                                "pmsm.I_N=" + format_value(m.I_N),
                                "pmsm.f_N=" + format_value(m.f_N)};
  if (with_T_N) s.push_back("pmsm.T_N=" + format_value(m.T_N));
  return s;
}

/// The configuration lines giving an IM with explicit L_s, L_r (im.P_N left out when with_P_N is
/// false).
inline std::vector<std::string> sets_of(const im::MotorParameters& m, bool with_P_N = true) {
  std::vector<std::string> s = {"im.R_s=" + format_value(m.R_s), "im.R_r=" + format_value(m.R_r),
                                "im.L_m=" + format_value(m.L_m), "im.L_s=" + format_value(m.L_s),
                                "im.L_r=" + format_value(m.L_r), "im.poles=" + std::to_string(m.poles),
                                "im.f_N=" + format_value(m.f_N), "im.U_N=" + format_value(m.U_N),
                                "im.I_N=" + format_value(m.I_N), "im.rated_rpm=" + format_value(m.rated_rpm)};
  if (with_P_N) s.push_back("im.P_N=" + format_value(m.P_N));
  return s;
}

/// A ChangedKeys that counts exactly the listed keys as set.
inline core::ChangedKeys only(std::vector<std::string> keys) {
  return [keys](const std::string& k) {
    for (const auto& key : keys)
      if (key == k) return true;
    return false;
  };
}

/// A configuration of the schema that Register (e.g. pmsm::register_config) builds, with the
/// lines `sets` over the embedded defaults.
template <void (*Register)(io::Schema&)>
io::Config load_config(const std::vector<std::string>& sets) {
  static const io::Schema schema = [] {
    io::Schema s;
    Register(s);
    return s;
  }();
  return io::Config::load(schema, "", sets);
}

}  // namespace obstab::test_support
