#include "obstab/tune/im_problems.hpp"

#include <fmt/format.h>
#include <stdexcept>

#include <algorithm>
#include <cmath>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"
#include "problem_helpers.hpp"

namespace obstab::tune {
namespace {

using detail::grid_of;
using detail::join;

double* field(im::ObserverOptions& o, const std::string& name) {
  if (name == "zeta") return &o.zeta;
  if (name == "wn_min") return &o.wn_min;
  if (name == "wn_factor") return &o.wn_factor;
  if (name == "k") return &o.k;
  return nullptr;
}

std::vector<std::string> all_names() { return {"zeta", "wn_min", "wn_factor", "k"}; }

std::vector<std::string> tuned_names(const ImTuningOptions& o) {
  return o.params.empty() ? im_parameter_names(o.method) : o.params;
}

// omega_e = 0 within round-off of the grids (rad/s): unobservable, left out.
bool unobservable(double omega_e) { return std::abs(omega_e) <= 1e-9; }

std::string check_grid(const char* name, const char* unit, double lo, double hi, int n) {
  if (!std::isfinite(lo) || !std::isfinite(hi))
    return fmt::format("tune.im.{} = [{}, {}]: must be finite ({})", name, lo, hi, unit);
  if (n < 1) return fmt::format("tune.im.{}_points = {}: must be >= 1", name, n);
  if (n > 1 ? !(lo < hi) : lo > hi)
    return fmt::format("tune.im.{} = [{}, {}]: min must be < max ({})", name, lo, hi, unit);
  return "";
}

}  // namespace

std::map<std::string, std::pair<double, double>> default_im_bounds() {
  return {{"zeta", {0.3, 3.0}}, {"wn_min", {5.0, 500.0}}, {"wn_factor", {0.2, 5.0}}, {"k", {0.5, 3.0}}};
}

std::vector<std::string> im_parameter_names(im::ObserverMethod method) {
  if (method == im::ObserverMethod::conventional) return {"k"};
  return {"zeta", "wn_min", "wn_factor"};
}

im::ObserverOptions apply_im_values(const im::ObserverOptions& observer, const Values& values) {
  im::ObserverOptions o = observer;
  for (const auto& [name, value] : values) {
    double* f = field(o, name);
    if (f == nullptr)
      throw InputError(
          fmt::format("tune.params = {}: unknown IM parameter; valid names: {}", name, join(all_names())));
    *f = value;
  }
  return o;
}

Values im_values(const im::ObserverOptions& observer, const std::vector<std::string>& names) {
  im::ObserverOptions o = observer;
  Values v;
  for (const auto& name : names) {
    const double* f = field(o, name);
    if (f == nullptr)
      throw InputError(
          fmt::format("tune.params = {}: unknown IM parameter; valid names: {}", name, join(all_names())));
    v[name] = *f;
  }
  return v;
}

std::string ImTuningOptions::validate() const {
  if (method != im::ObserverMethod::proposed && method != im::ObserverMethod::conventional)
    return fmt::format("tune.im.method = {}: must be proposed or conventional", im::to_string(method));
  const auto valid = im_parameter_names(method);
  for (const auto& name : params) {
    if (std::find(valid.begin(), valid.end(), name) == valid.end())
      return fmt::format("tune.params = {}: not a parameter of the {} gains; valid names: {}", name,
                         im::to_string(method), join(valid));
  }
  for (std::size_t i = 0; i < params.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (params[i] == params[j]) return fmt::format("tune.params = {}: given twice", params[i]);
  for (const auto& [name, b] : bounds) {
    const auto tuned = params.empty() ? valid : params;
    if (std::find(tuned.begin(), tuned.end(), name) == tuned.end())
      return fmt::format("tune.bounds.{} = [{}, {}]: not a tuned parameter; tuned: {}", name, b.first,
                         b.second, join(tuned));
    if (!std::isfinite(b.first) || !std::isfinite(b.second) || !(b.first < b.second))
      return fmt::format("tune.bounds.{} = [{}, {}]: must be finite with lower < upper", name, b.first,
                         b.second);
  }
  for (const std::string& s : {check_grid("speed_rpm", "r/min", speed_rpm_min, speed_rpm_max, speed_points),
                               check_grid("slip", "rad/s", slip_min, slip_max, slip_points)})
    if (!s.empty()) return s;
  if (!std::isfinite(slip)) return fmt::format("tune.im.slip = {}: must be finite (rad/s)", slip);
  if (!(w_min > 0) || !(w_max > w_min) || !std::isfinite(w_max))
    return fmt::format("tune.im.frequency_range = [{}, {}]: must satisfy 0 < w_min < w_max, finite (rad/s)",
                       w_min, w_max);
  if (frequency_points < 2)
    return fmt::format("tune.im.frequency_points = {}: must be >= 2", frequency_points);
  if (!std::isnan(sigma_min) && !(sigma_min >= 0 && std::isfinite(sigma_min)))
    return fmt::format("tune.im.sigma_min = {}: must be finite and >= 0 (1/s), or NaN to disable", sigma_min);
  return "";
}

ImGrid im_grid(const im::MotorParameters& motor, const ImTuningOptions& options) {
  throw_if_invalid(options.validate());
  ImGrid g;
  const auto speeds = grid_of(options.speed_rpm_min, options.speed_rpm_max, options.speed_points);
  const auto slips = grid_of(options.slip_min, options.slip_max, options.slip_points);
  for (const double rpm : speeds) {
    const double w_r = motor.rpm_to_electrical(rpm);
    if (unobservable(w_r + options.slip)) {
      ++g.excluded_margin_points;
    } else {
      g.margin_speeds_rpm.push_back(rpm);
    }
    for (const double slip : slips) {
      if (unobservable(w_r + slip)) {
        ++g.excluded_map_points;
      } else {
        g.map_points.emplace_back(rpm, slip);
      }
    }
  }
  if (g.margin_speeds_rpm.empty())
    throw InputError(
        fmt::format("tune.im.speed_rpm = [{}, {}] x {}: every speed has omega_e = 0 at slip {} rad/s",
                    options.speed_rpm_min, options.speed_rpm_max, options.speed_points, options.slip));
  if (g.map_points.empty())
    throw InputError(fmt::format("tune.im.slip = [{}, {}] x {}: every map point has omega_e = 0",
                                 options.slip_min, options.slip_max, options.slip_points));
  return g;
}

namespace {

// L(jw) of (10) at one speed for one observer design (the im module's gains and transfer functions,
// as im::analyze_speed_loop builds it).
LoopFunction speed_loop_at(const im::AnalysisSetup& plant, const im::ObserverOptions& observer, double rpm,
                           double slip) {
  const double w_r = plant.motor.rpm_to_electrical(rpm);
  const auto t = im::transfer_coefficients(plant.motor, w_r, im::observer_gains(plant.motor, w_r, observer));
  const im::RealRational L = im::speed_loop(plant.motor, t, w_r + slip, plant.rotor_flux, plant.speed);
  return [L](double w) { return L(std::complex<double>(0.0, w)); };
}

SpectrumStats map_spectrum(const im::AnalysisSetup& plant, const im::ObserverOptions& observer,
                           const ImGrid& grid) {
  im::ClosedLoopModel model;
  static_cast<im::AnalysisSetup&>(model) = plant;
  model.observer = observer;
  SpectrumStats st;
  for (const auto& [rpm, slip] : grid.map_points) {
    model.omega_r = plant.motor.rpm_to_electrical(rpm);
    model.omega_slip = slip;
    const auto A = im::closed_loop_matrix(model);
    if (!A.allFinite())  // overflow (parameters out of range): a failed computation, not bad input
      throw std::runtime_error(
          fmt::format("tune im: the linear model at {} r/min, slip {} rad/s is not finite "
                      "(overflow; are the im.* parameters in range?)",
                      format_value(rpm), format_value(slip)));
    st.add(core::eigenvalues<5>(A), rpm, slip);
  }
  return st;
}

}  // namespace

MarginStats im_margins(const im::AnalysisSetup& setup, const ImTuningOptions& options) {
  throw_if_invalid(setup.validate());
  const ImGrid g = im_grid(setup.motor, options);
  const double slip = options.slip;
  return margin_stats([&](const Values&,
                          double rpm) { return speed_loop_at(setup, setup.observer, rpm, slip); },
                      {}, g.margin_speeds_rpm, options.w_min, options.w_max, options.frequency_points);
}

SpectrumStats im_map_spectrum(const im::AnalysisSetup& setup, const ImTuningOptions& options) {
  throw_if_invalid(setup.validate());
  return map_spectrum(setup, setup.observer, im_grid(setup.motor, options));
}

ImProblem make_im_problem(const im::AnalysisSetup& setup, const ImTuningOptions& options) {
  throw_if_invalid(options.validate());
  im::AnalysisSetup plant = setup;
  plant.observer.method = options.method;
  throw_if_invalid(plant.validate());
  const im::ObserverOptions base = plant.observer;
  ImGrid grid = im_grid(plant.motor, options);
  const auto defaults = default_im_bounds();
  Problem problem;
  problem.sense = Sense::maximize;
  for (const auto& name : tuned_names(options)) {
    const auto it = options.bounds.find(name);
    const auto b = it != options.bounds.end() ? it->second : defaults.at(name);
    // Both bounds must give a valid design (e.g. zeta > 0), so that no evaluation fails.
    for (const double edge : {b.first, b.second}) {
      const std::string why = apply_im_values(base, {{name, edge}}).validate();
      if (!why.empty())
        throw InputError(fmt::format("tune.bounds.{} = [{}, {}]: {}", name, b.first, b.second, why));
    }
    problem.parameters.push_back({name, b.first, b.second, im_values(base, {name}).at(name)});
  }
  const double slip = options.slip;
  MarginsOverGrid margins(
      [plant, base, slip](const Values& v, double rpm) {
        return speed_loop_at(plant, apply_im_values(base, v), rpm, slip);
      },
      grid.margin_speeds_rpm, options.w_min, options.w_max, options.frequency_points);
  SpectrumOverGrid map(
      [plant, base, grid](const Values& v) { return map_spectrum(plant, apply_im_values(base, v), grid); });
  problem.objective = margins.worst_phase_margin();
  if (!std::isnan(options.sigma_min))
    problem.constraints.push_back(map.abscissa_at_most_minus(options.sigma_min, "map_stability"));
  throw_if_invalid(problem.validate());  // e.g. the start (the base design) outside the bounds
  return {std::move(problem), std::move(margins), std::move(map), std::move(grid)};
}

ImTuningResult tune_im(const im::AnalysisSetup& setup, const ImTuningOptions& options,
                       const TunerOptions& tuner) {
  ImProblem p = make_im_problem(setup, options);
  ImTuningResult r;
  r.grid = p.grid;
  for (const auto& par : p.problem.parameters) r.baseline[par.name] = par.start;
  r.baseline_margins = p.margins(r.baseline);
  r.baseline_map = p.map(r.baseline);
  r.baseline_objective = p.problem.objective(r.baseline);
  r.baseline_feasible = true;
  for (const auto& c : p.problem.constraints) {
    const double value = c.function(r.baseline);
    r.baseline_constraints[c.name] = value;
    if (!(value <= tuner.constraint_tolerance)) r.baseline_feasible = false;
  }
  r.summary = solve(p.problem, tuner);
  im::ObserverOptions b = setup.observer;
  b.method = options.method;
  r.tuned = apply_im_values(b, r.summary.params);
  r.tuned_margins = p.margins(r.summary.params);
  r.tuned_map = p.map(r.summary.params);
  return r;
}

}  // namespace obstab::tune
