#include "obstab/tune/objectives.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <optional>

#include "obstab/core/eigen.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/error.hpp"

namespace obstab::tune {

SpectrumStats spectrum_stats(const ParametricMatrix2& A, const Values& params,
                             const std::vector<double>& grid1, const std::vector<double>& grid2) {
  if (!A) throw InputError("tune.matrix = <empty>: a state-matrix builder is required");
  if (grid1.empty()) throw InputError("tune.grid = []: the operating-point grid must not be empty");
  const bool two_d = !grid2.empty();
  const std::vector<double> zero{0.0};
  const std::vector<double>& g2 = two_d ? grid2 : zero;
  SpectrumStats s;
  for (const double p1 : grid1) {
    for (const double p2 : g2) s.add(core::eigenvalues(A(params, p1, p2)), p1, two_d ? p2 : 0.0);
  }
  return s;
}

void SpectrumStats::add(const Eigen::Ref<const Eigen::VectorXcd>& eigenvalues, double p1, double p2) {
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i) {
    const core::Pole pole = core::make_pole(eigenvalues(i));
    if (pole.value.real() > max_real_part) {
      max_real_part = pole.value.real();
      p1_at_max_real = p1;
      p2_at_max_real = p2;
    }
    if (pole.damping < min_damping) {
      min_damping = pole.damping;
      p1_at_min_damping = p1;
      p2_at_min_damping = p2;
    }
  }
  ++points;
}

struct SpectrumOverGrid::State {
  std::function<SpectrumStats(const Values&)> sweep;
  std::optional<Values> last_params;
  SpectrumStats last;
};

SpectrumOverGrid::SpectrumOverGrid(std::function<SpectrumStats(const Values&)> sweep)
    : state_(std::make_shared<State>()) {
  if (!sweep) throw InputError("tune.sweep = <empty>: a sweep function is required");
  state_->sweep = std::move(sweep);
}

SpectrumOverGrid::SpectrumOverGrid(ParametricMatrix A, std::vector<double> grid)
    : state_(std::make_shared<State>()) {
  if (!A) throw InputError("tune.matrix = <empty>: a state-matrix builder is required");
  if (grid.empty()) throw InputError("tune.grid = []: the operating-point grid must not be empty");
  state_->sweep = [A = std::move(A), grid = std::move(grid)](const Values& v) {
    return spectrum_stats([&A](const Values& w, double p1, double) { return A(w, p1); }, v, grid);
  };
}

SpectrumOverGrid::SpectrumOverGrid(ParametricMatrix2 A, std::vector<double> grid1, std::vector<double> grid2)
    : state_(std::make_shared<State>()) {
  if (!A) throw InputError("tune.matrix = <empty>: a state-matrix builder is required");
  if (grid1.empty() || grid2.empty())
    throw InputError(fmt::format("tune.grid = {} x {} points: both grids of a 2-D sweep must be non-empty",
                                 grid1.size(), grid2.size()));
  state_->sweep = [A = std::move(A), grid1 = std::move(grid1), grid2 = std::move(grid2)](const Values& v) {
    return spectrum_stats(A, v, grid1, grid2);
  };
}

const SpectrumStats& SpectrumOverGrid::operator()(const Values& params) const {
  State& s = *state_;
  if (!s.last_params || *s.last_params != params) {
    s.last = s.sweep(params);
    s.last_params = params;
  }
  return s.last;
}

Objective SpectrumOverGrid::worst_spectral_abscissa() const {
  SpectrumOverGrid self = *this;
  return [self](const Values& v) { return self(v).max_real_part; };
}

Objective SpectrumOverGrid::smallest_damping() const {
  SpectrumOverGrid self = *this;
  return [self](const Values& v) { return self(v).min_damping; };
}

Constraint SpectrumOverGrid::abscissa_at_most_minus(double sigma_min, std::string name) const {
  if (!std::isfinite(sigma_min))
    throw InputError(fmt::format("tune.sigma_min = {}: must be finite (1/s)", sigma_min));
  SpectrumOverGrid self = *this;
  return {std::move(name), [self, sigma_min](const Values& v) { return self(v).max_real_part + sigma_min; }};
}

Constraint SpectrumOverGrid::damping_at_least(double zeta_min, std::string name) const {
  if (!std::isfinite(zeta_min) || zeta_min < -1.0 || zeta_min > 1.0)
    throw InputError(fmt::format("tune.zeta_min = {}: must be in [-1, 1]", zeta_min));
  SpectrumOverGrid self = *this;
  return {std::move(name), [self, zeta_min](const Values& v) { return zeta_min - self(v).min_damping; }};
}

MarginStats margin_stats(const ParametricLoop& L, const Values& params, const std::vector<double>& grid,
                         double w_min, double w_max, int points) {
  if (!L) throw InputError("tune.loop = <empty>: a loop-function builder is required");
  if (grid.empty()) throw InputError("tune.grid = []: the operating-point grid must not be empty");
  if (!(w_min > 0) || !(w_max > w_min) || !std::isfinite(w_max))
    throw InputError(
        fmt::format("tune.frequency_range = [{}, {}]: must satisfy 0 < w_min < w_max (rad/s)", w_min, w_max));
  MarginStats s;
  s.worst_phase_margin_deg = std::numeric_limits<double>::infinity();
  s.worst_gain_margin_db = std::numeric_limits<double>::infinity();
  s.p_at_worst_phase_margin = grid.front();
  s.p_at_worst_gain_margin = grid.front();
  for (const double p : grid) {
    const core::Margins m = core::margins(L(params, p), w_min, w_max, points);
    // NaN (never expected from core::margins) counts as the worst possible margin.
    const double pm =
        std::isnan(m.phase_margin_deg) ? -std::numeric_limits<double>::infinity() : m.phase_margin_deg;
    const double gm =
        std::isnan(m.gain_margin_db) ? -std::numeric_limits<double>::infinity() : m.gain_margin_db;
    if (pm < s.worst_phase_margin_deg) {
      s.worst_phase_margin_deg = pm;
      s.p_at_worst_phase_margin = p;
    }
    if (gm < s.worst_gain_margin_db) {
      s.worst_gain_margin_db = gm;
      s.p_at_worst_gain_margin = p;
    }
    ++s.points;
  }
  return s;
}

struct MarginsOverGrid::State {
  ParametricLoop L;
  std::vector<double> grid;
  double w_min, w_max;
  int points;
  std::optional<Values> last_params;
  MarginStats last;
};

MarginsOverGrid::MarginsOverGrid(ParametricLoop L, std::vector<double> grid, double w_min, double w_max,
                                 int points)
    : state_(std::make_shared<State>()) {
  if (!L) throw InputError("tune.loop = <empty>: a loop-function builder is required");
  if (grid.empty()) throw InputError("tune.grid = []: the operating-point grid must not be empty");
  state_->L = std::move(L);
  state_->grid = std::move(grid);
  state_->w_min = w_min;
  state_->w_max = w_max;
  state_->points = points;
}

const MarginStats& MarginsOverGrid::operator()(const Values& params) const {
  State& s = *state_;
  if (!s.last_params || *s.last_params != params) {
    s.last = margin_stats(s.L, params, s.grid, s.w_min, s.w_max, s.points);
    s.last_params = params;
  }
  return s.last;
}

Objective MarginsOverGrid::worst_phase_margin() const {
  MarginsOverGrid self = *this;
  return [self](const Values& v) { return self(v).worst_phase_margin_deg; };
}

Constraint MarginsOverGrid::phase_margin_at_least(double pm_min_deg, std::string name) const {
  if (!std::isfinite(pm_min_deg))
    throw InputError(fmt::format("tune.phase_margin_min_deg = {}: must be finite (deg)", pm_min_deg));
  MarginsOverGrid self = *this;
  return {std::move(name),
          [self, pm_min_deg](const Values& v) { return pm_min_deg - self(v).worst_phase_margin_deg; }};
}

Objective weighted_sum(std::vector<std::pair<double, Objective>> terms) {
  if (terms.empty()) throw InputError("tune.weighted_sum = []: at least one term is required");
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (!std::isfinite(terms[i].first))
      throw InputError(fmt::format("tune.weighted_sum[{}].weight = {}: must be finite", i, terms[i].first));
    if (!terms[i].second)
      throw InputError(fmt::format("tune.weighted_sum[{}].objective = <empty>: function is required", i));
  }
  return [terms = std::move(terms)](const Values& v) {
    double sum = 0.0;
    for (const auto& [w, f] : terms) sum += w * f(v);
    return sum;
  };
}

}  // namespace obstab::tune
