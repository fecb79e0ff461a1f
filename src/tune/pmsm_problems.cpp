#include "obstab/tune/pmsm_problems.hpp"

#include <fmt/format.h>
#include <stdexcept>

#include <algorithm>
#include <cmath>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"
#include "problem_helpers.hpp"

namespace obstab::tune {
namespace {

using detail::grid_of;
using detail::join;

double* field(pmsm::ObserverTuning& t, const std::string& name) {
  if (name == "alpha_fo_pu") return &t.alpha_fo_pu;
  if (name == "k_psi_pu") return &t.k_psi_pu;
  if (name == "alpha_i_pu") return &t.alpha_i_pu;
  if (name == "alpha_R_pu") return &t.alpha_R_pu;
  return nullptr;
}

std::vector<std::string> tuned_names(const PmsmTuningOptions& o) {
  if (!o.params.empty()) return o.params;
  if (o.loop == pmsm::Loop::flux) return {"alpha_fo_pu", "k_psi_pu"};
  return {"alpha_i_pu", "alpha_R_pu"};
}

}  // namespace

std::map<std::string, std::pair<double, double>> default_pmsm_bounds() {
  return {{"alpha_fo_pu", {0.1, 3.0}},
          {"k_psi_pu", {0.01, 1.0}},
          {"alpha_i_pu", {0.005, 0.5}},
          {"alpha_R_pu", {0.001, 0.1}}};
}

std::vector<std::string> pmsm_parameter_names() {
  return {"alpha_fo_pu", "k_psi_pu", "alpha_i_pu", "alpha_R_pu"};
}

pmsm::ObserverTuning apply_pmsm_values(const pmsm::ObserverTuning& tuning, const Values& values) {
  pmsm::ObserverTuning t = tuning;
  for (const auto& [name, value] : values) {
    double* f = field(t, name);
    if (f == nullptr)
      throw InputError(fmt::format("tune.params = {}: unknown PMSM parameter; valid names: {}", name,
                                   join(pmsm_parameter_names())));
    *f = value;
  }
  return t;
}

Values pmsm_values(const pmsm::ObserverTuning& tuning, const std::vector<std::string>& names) {
  pmsm::ObserverTuning t = tuning;
  Values v;
  for (const auto& name : names) {
    const double* f = field(t, name);
    if (f == nullptr)
      throw InputError(fmt::format("tune.params = {}: unknown PMSM parameter; valid names: {}", name,
                                   join(pmsm_parameter_names())));
    v[name] = *f;
  }
  return v;
}

std::string PmsmTuningOptions::validate() const {
  for (const auto& name : params) {
    pmsm::ObserverTuning t;
    if (field(t, name) == nullptr)
      return fmt::format("tune.params = {}: unknown PMSM parameter; valid names: {}", name,
                         join(pmsm_parameter_names()));
  }
  for (const auto& [name, b] : bounds) {
    pmsm::ObserverTuning t;
    if (field(t, name) == nullptr)
      return fmt::format("tune.bounds.{} = [{}, {}]: unknown PMSM parameter; valid names: {}", name, b.first,
                         b.second, join(pmsm_parameter_names()));
    const std::vector<std::string> tuned = tuned_names(*this);
    if (std::find(tuned.begin(), tuned.end(), name) == tuned.end())
      return fmt::format("tune.bounds.{} = [{}, {}]: not a tuned parameter; tuned: {}{}", name, b.first,
                         b.second, join(tuned),
                         params.empty() ? " (the " + pmsm::to_string(loop) + " loop)" : "");
  }
  if (!std::isfinite(speed_min_pu) || !std::isfinite(speed_max_pu))
    return fmt::format("tune.pmsm.speed = [{}, {}]: must be finite (p.u.)", speed_min_pu, speed_max_pu);
  if (speed_points < 1) return fmt::format("tune.pmsm.speed_points = {}: must be >= 1", speed_points);
  if (speed_points > 1 ? !(speed_min_pu < speed_max_pu) : speed_min_pu > speed_max_pu)
    return fmt::format("tune.pmsm.speed = [{}, {}]: speed_min_pu must be < speed_max_pu (p.u.)", speed_min_pu,
                       speed_max_pu);
  if (current_points != 0 || current_min_pu >= 0 || current_max_pu >= 0) {
    if (!(current_min_pu >= 0) || !std::isfinite(current_max_pu) || current_points < 1 ||
        (current_points > 1 ? !(current_min_pu < current_max_pu) : current_min_pu > current_max_pu))
      return fmt::format(
          "tune.pmsm.current = [{}, {}] x {}: must satisfy 0 <= min < max (min <= max "
          "for one point), points >= 1 (p.u.)",
          current_min_pu, current_max_pu, current_points);
  }
  if (torque_sign != 1 && torque_sign != -1)
    return fmt::format("tune.pmsm.torque_sign = {}: must be +1 or -1", torque_sign);
  if (!std::isnan(zeta_min) && !(zeta_min >= -1.0 && zeta_min <= 1.0))
    return fmt::format("tune.pmsm.zeta_min = {}: must be in [-1, 1] (or NaN to disable)", zeta_min);
  return "";
}

PmsmGrid pmsm_grid(const pmsm::ObserverTuning& tuning, const PmsmTuningOptions& options) {
  throw_if_invalid(options.validate());
  PmsmGrid g;
  // Grid points within 1e-12 of omega_Delta count as on it (linspace round-off): the flux loop
  // keeps them, the resistance loop (open interval) drops them.
  const double wd = tuning.omega_delta_pu, eps = 1e-12;
  for (const double w : grid_of(options.speed_min_pu, options.speed_max_pu, options.speed_points)) {
    const bool flux_active = std::abs(w) >= wd - eps;
    if ((options.loop == pmsm::Loop::flux) == flux_active) g.speeds_pu.push_back(w);
  }
  if (g.speeds_pu.empty()) {
    throw InputError(fmt::format(
        "tune.pmsm.speed = [{}, {}] x {}: no grid speed in the active region of the {} loop ({} omega_Delta "
        "= {} p.u.)",
        options.speed_min_pu, options.speed_max_pu, options.speed_points, pmsm::to_string(options.loop),
        options.loop == pmsm::Loop::flux ? "|w| >=" : "|w| <", wd));
  }
  if (options.current_points > 0) {
    g.currents_pu = grid_of(options.current_min_pu, options.current_max_pu, options.current_points);
  } else if (options.loop == pmsm::Loop::flux) {
    g.currents_pu = {1.0};
  } else {
    g.currents_pu = core::linspace(0.1, 1.5, 15);
  }
  return g;
}

SpectrumStats pmsm_spectrum(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& tuning,
                            const PmsmTuningOptions& options) {
  const PmsmGrid g = pmsm_grid(tuning, options);
  SpectrumStats st;
  // A model that overflowed (parameters out of range) is a failed computation, not bad input.
  const auto finite = [](const auto& A, double w, double current) -> decltype(A) {
    if (!A.allFinite())
      throw std::runtime_error(
          fmt::format("tune pmsm: the linear model at speed {} p.u., current {} p.u. is not "
                      "finite (overflow; are the pmsm.* parameters in range?)",
                      format_value(w), format_value(current)));
    return A;
  };
  for (const double current : g.currents_pu) {
    pmsm::AnalysisSetup setup;
    setup.motor = motor;
    setup.tuning = tuning;
    setup.current_pu = current;
    setup.torque_sign = options.torque_sign;
    setup.loop = options.loop;
    const pmsm::ClosedLoopBuilder builder(setup);
    for (const double w : g.speeds_pu) {
      if (options.loop == pmsm::Loop::flux) {
        const auto A = builder.flux(w);
        st.add(core::eigenvalues<5>(finite(A, w, current)), w, current);  // (38)
      } else {
        const auto A = builder.resistance(w);
        st.add(core::eigenvalues<6>(finite(A, w, current)), w, current);  // (39)
      }
    }
  }
  return st;
}

PmsmProblem make_pmsm_problem(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& base,
                              const PmsmTuningOptions& options) {
  throw_if_invalid(options.validate());
  throw_if_invalid(motor.validate());
  throw_if_invalid(base.validate());
  PmsmGrid grid = pmsm_grid(base, options);
  const auto defaults = default_pmsm_bounds();
  Problem problem;
  for (const auto& name : tuned_names(options)) {
    const auto it = options.bounds.find(name);
    const auto b = it != options.bounds.end() ? it->second : defaults.at(name);
    const double start = pmsm_values(base, {name}).at(name);
    // Both bounds must give a valid tuning (e.g. alpha_fo_pu > 0), so that no evaluation fails.
    for (const double edge : {b.first, b.second}) {
      const std::string why = apply_pmsm_values(base, {{name, edge}}).validate();
      if (!why.empty())
        throw InputError(fmt::format("tune.bounds.{} = [{}, {}]: {}", name, b.first, b.second, why));
    }
    problem.parameters.push_back({name, b.first, b.second, start});
  }
  const PmsmTuningOptions opts = options;
  SpectrumOverGrid spectrum([motor, base, opts](const Values& v) {
    return pmsm_spectrum(motor, apply_pmsm_values(base, v), opts);
  });
  problem.objective = spectrum.worst_spectral_abscissa();
  if (!std::isnan(options.zeta_min))
    problem.constraints.push_back(spectrum.damping_at_least(options.zeta_min));
  throw_if_invalid(problem.validate());  // e.g. the start (the base tuning) outside the bounds
  return {std::move(problem), std::move(spectrum), std::move(grid)};
}

PmsmTuningResult tune_pmsm(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& base,
                           const PmsmTuningOptions& options, const TunerOptions& tuner) {
  PmsmProblem p = make_pmsm_problem(motor, base, options);
  PmsmTuningResult r;
  r.grid = p.grid;
  for (const auto& par : p.problem.parameters) r.baseline[par.name] = par.start;
  r.baseline_spectrum = p.spectrum(r.baseline);
  r.baseline_objective = p.problem.objective(r.baseline);
  r.baseline_feasible = true;
  for (const auto& c : p.problem.constraints) {
    const double value = c.function(r.baseline);
    r.baseline_constraints[c.name] = value;
    if (!(value <= tuner.constraint_tolerance)) r.baseline_feasible = false;
  }
  r.summary = solve(p.problem, tuner);
  r.tuned = apply_pmsm_values(base, r.summary.params);
  r.tuned_spectrum = p.spectrum(r.summary.params);
  return r;
}

}  // namespace obstab::tune
