#include "obstab/sim/integrators.hpp"

#include <fmt/format.h>

namespace obstab::sim {

std::string AdaptiveOptions::validate() const {
  if (!(rel_tol > 0) || !std::isfinite(rel_tol))
    return fmt::format("rel_tol = {}: must be > 0 and finite (1)", rel_tol);
  if (!(abs_tol > 0) || !std::isfinite(abs_tol))
    return fmt::format("abs_tol = {}: must be > 0 and finite (state units)", abs_tol);
  if (!(initial_step >= 0) || !std::isfinite(initial_step))
    return fmt::format("initial_step = {}: must be >= 0 and finite, 0 = automatic (s)", initial_step);
  if (!(max_step > 0)) return fmt::format("max_step = {}: must be > 0 (s)", max_step);
  if (!(min_step >= 0) || !std::isfinite(min_step))
    return fmt::format("min_step = {}: must be >= 0 and finite (s)", min_step);
  if (max_steps < 1) return fmt::format("max_steps = {}: must be >= 1 (1)", max_steps);
  return "";
}

}  // namespace obstab::sim
