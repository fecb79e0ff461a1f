#pragma once
// Objective and constraint builders over operating-point grids, from the analysis layer
// (core::eigenvalues / core::make_pole for the spectra, core::margins for the loop margins).
// They are generic: the caller supplies the state matrix (or the loop transfer function) as a
// function of the tuned parameters and of one operating point; the paper-specific problems
// (tune/pmsm_problems.hpp, tune/im_problems.hpp) are built from these.
//
//   obstab::tune::SpectrumOverGrid spectrum(
//       [](const Values& v, double w) { return my_state_matrix(v.at("k"), w); }, speed_grid);
//   problem.objective = spectrum.worst_spectral_abscissa();      // minimise
//   problem.constraints.push_back(spectrum.damping_at_least(0.3));
//
// The objective and the constraints made from one SpectrumOverGrid share one sweep per
// parameter point (the last result is memoised), so a constrained problem costs one sweep per
// evaluation, not one per function.
#include <complex>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "obstab/tune/tuner.hpp"

namespace obstab::tune {

// State matrix at one operating point p (1-D grid) or (p1, p2) (2-D product grid).
using ParametricMatrix = std::function<Eigen::MatrixXd(const Values& params, double p)>;
using ParametricMatrix2 = std::function<Eigen::MatrixXd(const Values& params, double p1, double p2)>;

// Spectrum statistics of a sweep: the worst point for stability and for damping. A default-
// constructed (empty) SpectrumStats has max_real_part = -inf and min_damping = +inf; add() folds
// in the eigenvalues of one more grid point.
struct SpectrumStats {
  double max_real_part =
      -std::numeric_limits<double>::infinity();  // max over the grid of the spectral abscissa (1/s)
  double p1_at_max_real = 0.0;                   // where it occurs (grid units)
  double p2_at_max_real = 0.0;                   // 0 for a 1-D grid
  double min_damping =
      std::numeric_limits<double>::infinity();  // smallest damping ratio -Re(p)/|p|
                                                // over all poles and points (core::make_pole: 1 for p = 0)
  double p1_at_min_damping = 0.0;
  double p2_at_min_damping = 0.0;
  int points = 0;  // grid points evaluated

  // Folds the eigenvalues of the point (p1, p2) in (fixed-size vectors bind without a copy).
  void add(const Eigen::Ref<const Eigen::VectorXcd>& eigenvalues, double p1, double p2 = 0.0);
};

// One sweep: eigenvalues of A(params, p1, p2) at every point of grid1 x grid2. An empty grid2
// means a 1-D grid (A called with p2 = 0). Throws InputError for an empty grid1 or a matrix that
// is empty, non-square or non-finite (from core::eigenvalues).
SpectrumStats spectrum_stats(const ParametricMatrix2& A, const Values& params,
                             const std::vector<double>& grid1, const std::vector<double>& grid2 = {});

// Shared, memoised sweep for building objectives and constraints. Copies share the cache.
class SpectrumOverGrid {
 public:
  SpectrumOverGrid(ParametricMatrix A, std::vector<double> grid);
  SpectrumOverGrid(ParametricMatrix2 A, std::vector<double> grid1, std::vector<double> grid2);
  // Any sweep the caller writes (e.g. with fixed-size matrices and blocks computed once per
  // parameter point, as tune/pmsm_problems.cpp does), memoised the same way.
  explicit SpectrumOverGrid(std::function<SpectrumStats(const Values& params)> sweep);

  // The statistics at params (recomputed only when params differ from the last call).
  const SpectrumStats& operator()(const Values& params) const;

  // Objective: worst spectral abscissa max_grid max_i Re(lambda_i) (1/s); minimise it.
  Objective worst_spectral_abscissa() const;
  // Objective: smallest damping ratio over the grid (dimensionless); maximise it.
  Objective smallest_damping() const;
  // Constraint "spectral_abscissa": max_grid Re(lambda) + sigma_min <= 0, i.e. every pole at every
  // point left of -sigma_min (1/s; sigma_min = 0 asks for plain stability).
  Constraint abscissa_at_most_minus(double sigma_min, std::string name = "spectral_abscissa") const;
  // Constraint "damping": zeta_min - min_grid zeta <= 0.
  Constraint damping_at_least(double zeta_min, std::string name = "damping") const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// Loop transfer function L(jw) (w in rad/s) for the tuned parameters at operating point p.
using LoopFunction = std::function<std::complex<double>(double w)>;
using ParametricLoop = std::function<LoopFunction(const Values& params, double p)>;

struct MarginStats {
  double worst_phase_margin_deg = 0.0;  // min over the grid; +inf when |L| never crosses 1 anywhere
  double p_at_worst_phase_margin = 0.0;
  double worst_gain_margin_db = 0.0;  // min over the grid; +inf when the phase never crosses -180 deg
  double p_at_worst_gain_margin = 0.0;
  int points = 0;
};

// Margins (core::margins on [w_min, w_max] rad/s with `points` log-spaced frequencies) of the
// loop at every grid point.
MarginStats margin_stats(const ParametricLoop& L, const Values& params, const std::vector<double>& grid,
                         double w_min, double w_max, int points = 2000);

class MarginsOverGrid {
 public:
  MarginsOverGrid(ParametricLoop L, std::vector<double> grid, double w_min, double w_max, int points = 2000);
  const MarginStats& operator()(const Values& params) const;
  // Objective: worst phase margin over the grid (deg); maximise it.
  Objective worst_phase_margin() const;
  // Constraint "phase_margin": pm_min_deg - worst phase margin <= 0.
  Constraint phase_margin_at_least(double pm_min_deg, std::string name = "phase_margin") const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// sum_i weight_i * f_i(params). Throws InputError for an empty list, an empty function or a
// non-finite weight.
Objective weighted_sum(std::vector<std::pair<double, Objective>> terms);

}  // namespace obstab::tune
