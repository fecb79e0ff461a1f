#pragma once
// Exogenous signals of a simulation scenario (speed reference, load torque, parameter steps):
// piecewise-constant in time, with optional rate limits (one for the whole profile and/or one per
// step) that turn steps into ramps.
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace obstab::sim {

struct StepProfile {
  double initial = 0;                            // value before the first step (signal unit)
  std::vector<std::pair<double, double>> steps;  // (time (s), new value), times strictly increasing
  // Largest slope (signal unit / s), > 0; +inf = ideal steps. A step then becomes a ramp that
  // starts at the step time and ends when the new value is reached (or at the next step, which
  // starts from the value reached so far).
  double rate_limit = std::numeric_limits<double>::infinity();
  // Per-step slopes (signal unit / s): empty, or one per step, each > 0 (+inf = an ideal step).
  // Step i ramps at min(rate_limit, step_rates[i]).
  std::vector<double> step_rates;

  StepProfile() = default;
  explicit StepProfile(double value) : initial(value) {}
  StepProfile(double value, std::vector<std::pair<double, double>> s) : initial(value), steps(std::move(s)) {}

  // Value at time t (the value of the last step with time <= t; ramped when rate-limited).
  double operator()(double t) const;
  // "" when valid, else "<name>: <rule>" (finite values, increasing times, rates > 0).
  std::string validate(const std::string& name) const;
};

}  // namespace obstab::sim
