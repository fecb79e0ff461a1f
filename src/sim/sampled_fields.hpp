#pragma once
// The configuration fields of sim::SampledDriveOptions, described once (private to the library;
// src/io/fields.hpp): the sampling of the PMSM drive (sim.pmsm.f_s, substeps, computational_delay).
// SampledDriveOptions::validate() takes its field checks from this list, the PMSM drive's list
// (src/sim/pmsm_fields.hpp) lifts it into the schema and the reader. The IM drive fills its
// SampledDriveOptions from sim.im.T_s and sim.im.plant_substeps, which its own list checks first
// (src/sim/im_drive_fields.hpp). record_every is not a configuration key (the commands'
// --record-every); validate() checks it next to the list.
#include "../io/fields.hpp"
#include "obstab/sim/sampled_drive.hpp"

namespace obstab::sim::detail {

// validate() messages: "must be <rule> and finite (U)", as the PMSM drive's.
inline constexpr io::fields::Style kSampledFieldStyle = io::fields::Style::trailing;

inline const io::fields::FieldList<SampledDriveOptions>& sampled_drive_fields() {
  using namespace io::fields;
  using O = SampledDriveOptions;
  using V = io::Value;
  static const FieldList<O> list = {
      // f_s = 1 / T_s: the options store the period.
      accessor<O>(
          "sim.pmsm.f_s", io::ValueType::real, "Hz", "> 0",
          "PMSM drive: sampling frequency f_s (Section V: 5 kHz)",
          [](const O& o) -> V { return 1.0 / o.sampling_period; },
          [](O& o, const V& v) { o.sampling_period = 1.0 / std::get<double>(v); })
          .with_default(5000.0),
      integer("sim.pmsm.substeps", &O::substeps, "", ">= 1 and <= 10000",
              "PMSM drive: RK4 steps of the plant per sampling period")
          .with_default(std::int64_t{1}),
      flag("sim.pmsm.computational_delay", &O::computational_delay,
           "PMSM drive: one-sample delay between sampling and actuation"),
  };
  return list;
}

}  // namespace obstab::sim::detail
