#include "obstab/sim/sampled_drive.hpp"

#include <fmt/format.h>

#include "obstab/error.hpp"
#include "sampled_fields.hpp"

namespace obstab::sim {

std::string SampledDriveOptions::validate() const {
  // f_s and substeps: the rules of their field list (src/sim/sampled_fields.hpp).
  std::string why =
      io::fields::check_fields(detail::sampled_drive_fields(), *this, detail::kSampledFieldStyle);
  if (!why.empty()) return why;
  if (record_every < 1) return fmt::format("record_every = {}: must be >= 1 (1)", record_every);
  return "";
}

void throw_if_invalid_sampled_drive_options(const SampledDriveOptions& options) {
  throw_if_invalid(options.validate());
}

}  // namespace obstab::sim
