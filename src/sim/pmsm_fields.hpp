#pragma once
// The configuration fields of the PMSM drive (sim.pmsm.*), described once (private to the library;
// src/io/fields.hpp): control_fields() for sim::PmsmControlOptions (its validate() checks,
// src/sim/pmsm_drive.cpp) and drive_fields() for the keys read into a sim::PmsmSimulation (the
// schema entries and the reader, src/sim/pmsm_config.cpp). The carrier f_c = f_s / carrier_samples
// against pmsm.observer.f_c is a cross-key rule, code in read_pmsm_simulation.
#include "../io/fields.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"
#include "obstab/sim/pmsm_drive.hpp"
#include "sampled_fields.hpp"

namespace obstab::sim::detail {

// validate() messages: "must be <rule> and finite (U)".
inline constexpr io::fields::Style kPmsmFieldStyle = io::fields::Style::trailing;

// The paper drive's DC link and torque limit relative to its motor (Table I: U_N = 370 V,
// T_N = 14 N m): the same ratios for the configured motor (exactly 540 V and 22 N m for Table I).
inline double derived_pmsm_U_dc(const io::Config& c) {
  return 540.0 * (c.get_double("pmsm.U_N") / pmsm::MotorParameters{}.U_N);
}
inline double derived_pmsm_torque_limit(const io::Config& c) {
  return 22.0 * (c.get_double("pmsm.T_N") / pmsm::MotorParameters{}.T_N);
}

inline const io::fields::FieldList<PmsmControlOptions>& pmsm_control_fields() {
  using namespace io::fields;
  using O = PmsmControlOptions;
  static const FieldList<O> list = {
      number("sim.pmsm.U_dc", &O::U_dc, "V", "> 0", "PMSM drive: DC-link voltage; |u_s| <= U_dc / sqrt(3)")
          .derived({"paper drive's 540 V for U_N = 370 V: U_dc = 540 V x (U_N / 370 V) (1.459 U_N)",
                    {"pmsm.U_N"},
                    derived_pmsm_U_dc}),
      number("sim.pmsm.torque_limit", &O::torque_limit, "N m", "> 0", "PMSM drive: torque-reference limit")
          .derived(
              {"paper drive's 22 N m for T_N = 14 N m: torque_limit = 22 N m x (T_N / 14 N m) (1.571 T_N)",
               {"pmsm.T_N"},
               derived_pmsm_torque_limit}),
      number("sim.pmsm.speed_bandwidth_pu", &O::speed_bandwidth_pu, "p.u.", "> 0",
             "PMSM drive: speed PI with active damping, bandwidth (p.u. of omega_B)"),
      number("sim.pmsm.current_bandwidth_pu", &O::current_bandwidth_pu, "p.u.", "> 0",
             "PMSM drive: current PI bandwidth (p.u. of omega_B)"),
      flag("sim.pmsm.injection", &O::injection,
           "PMSM drive: HF injection (11) and PI (15) below omega_Delta"),
      integer("sim.pmsm.carrier_samples", &O::carrier_samples, "", ">= 4 and <= 1000",
              "PMSM drive: samples per carrier period, f_c = f_s / carrier_samples")
          .with_message_unit("samples per carrier period"),
      number("sim.pmsm.bpf_quality", &O::bpf_quality, "", "> 0",
             "PMSM drive: quality factor of the band-pass filter")
          .with_message_unit("1"),
  };
  return list;
}

inline const io::fields::FieldList<PmsmSimulation>& pmsm_drive_fields() {
  using namespace io::fields;
  using S = PmsmSimulation;
  using V = io::Value;
  static const FieldList<S> list = [] {
    FieldList<S> l;
    // The sampling (f_s, substeps, computational_delay) from its own list; the controller runs on
    // the same period and delay as the drive.
    for (const Field<SampledDriveOptions>& f : sampled_drive_fields()) {
      Field<S> g = lift<S>(f, &S::sampling);
      const auto set = g.set;
      g.set = [set](S& s, const V& v) {
        set(s, v);
        s.controller.sampling_period = s.sampling.sampling_period;
        s.controller.computational_delay = s.sampling.computational_delay;
      };
      l.push_back(std::move(g));
    }
    for (const Field<PmsmControlOptions>& f : pmsm_control_fields())
      l.push_back(lift<S>(f, [](S& s) -> PmsmControlOptions& { return s.controller.control; }));
    // The drive's k_psi law: its own key, whose default (scheduled by (35), Section V) is not the
    // analysis' (pmsm.observer.psi_schedule, Fig. 5: constant).
    l.push_back(
        accessor<S>(
            "sim.pmsm.psi_schedule", io::ValueType::choice, "", "",
            "PMSM drive: k_psi of the PM-flux adaptation (18), scheduled by (35) (Section V) or constant "
            "(pmsm.observer.psi_schedule is the analysis' choice, Fig. 5: constant)",
            [](const S& s) -> V { return pmsm::to_string(s.controller.tuning.psi_schedule); },
            [](S& s, const V& v) {
              s.controller.tuning.psi_schedule = pmsm::parse_psi_schedule(std::get<std::string>(v));
            })
            .with_default(std::string("scheduled")));
    l.back().choices = {"constant", "scheduled"};
    return l;
  }();
  return list;
}

}  // namespace obstab::sim::detail
