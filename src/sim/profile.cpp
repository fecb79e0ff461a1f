#include "obstab/sim/profile.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace obstab::sim {

double StepProfile::operator()(double t) const {
  if (!std::isfinite(rate_limit) && step_rates.empty()) {
    double v = initial;
    for (const auto& s : steps) {
      if (s.first > t) break;
      v = s.second;
    }
    return v;
  }
  // Rate-limited: walk the steps, ramping from the value reached at each step time.
  double v = initial;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const double t_i = steps[i].first;
    if (t_i > t) break;
    const double t_next = i + 1 < steps.size() ? std::min(t, steps[i + 1].first) : t;
    const double target = steps[i].second;
    const double rate = step_rates.empty() ? rate_limit : std::min(rate_limit, step_rates[i]);
    if (!std::isfinite(rate)) {  // an ideal step among ramps
      v = target;
      continue;
    }
    const double max_change = rate * (t_next - t_i);
    v = v + std::clamp(target - v, -max_change, max_change);
  }
  return v;
}

std::string StepProfile::validate(const std::string& name) const {
  if (!std::isfinite(initial)) return fmt::format("{}.initial = {}: must be finite", name, initial);
  if (!(rate_limit > 0))
    return fmt::format("{}.rate_limit = {}: must be > 0 (unit/s; inf = steps)", name, rate_limit);
  if (!step_rates.empty() && step_rates.size() != steps.size())
    return fmt::format("{}.step_rates: {} rates for {} steps: must be empty or one per step", name,
                       step_rates.size(), steps.size());
  for (std::size_t i = 0; i < step_rates.size(); ++i)
    if (!(step_rates[i] > 0))
      return fmt::format("{}.step_rates[{}] = {}: must be > 0 (unit/s; inf = a step)", name, i,
                         step_rates[i]);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (!std::isfinite(steps[i].first) || !std::isfinite(steps[i].second))
      return fmt::format("{}.steps[{}] = ({}, {}): must be finite", name, i, steps[i].first, steps[i].second);
    if (i > 0 && !(steps[i].first > steps[i - 1].first))
      return fmt::format("{}.steps[{}].time = {}: must be > the previous step time {} (s)", name, i,
                         steps[i].first, steps[i - 1].first);
  }
  return "";
}

}  // namespace obstab::sim
