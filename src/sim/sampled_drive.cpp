#include "obstab/sim/sampled_drive.hpp"

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::sim {

std::string SampledDriveOptions::validate() const {
  if (!(sampling_period > 0) || !std::isfinite(sampling_period))
    return fmt::format("sampling_period = {}: must be > 0 and finite (s)", sampling_period);
  if (substeps < 1 || substeps > 10000)
    return fmt::format("substeps = {}: must be in 1..10000 (1)", substeps);
  if (record_every < 1) return fmt::format("record_every = {}: must be >= 1 (1)", record_every);
  return "";
}

void throw_if_invalid_sampled_drive_options(const SampledDriveOptions& options) {
  throw_if_invalid(options.validate());
}

}  // namespace obstab::sim
