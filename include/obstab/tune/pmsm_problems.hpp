#pragma once
// The PMSM tuning problems of paper 001, built on the closed-loop matrices (38), (39) of
// pmsm/linear_models.hpp and the generic tuner.
//
//  - Flux loop (38): tune alpha_fo_pu and k_psi_pu to minimise the worst spectral abscissa over the
//    speeds where the PM-flux adaptation is active (|w| >= omega_Delta, both signs), subject to a
//    smallest damping ratio zeta_min.
//  - Resistance loop (39): tune alpha_i_pu and alpha_R_pu over the speeds where the HF injection is
//    active (|w| < omega_Delta) x current magnitudes (default 0.1..1.5 p.u.), same objective and
//    constraint. Note: alpha_i0 = f(w) alpha'_i and k_R0 vanish as |w| -> omega_Delta (17), (36), so
//    two poles approach the origin there whatever the gains; the grid point nearest to omega_Delta
//    sets the worst abscissa.
//
// The grid options are those of the analysis commands: speeds linspace(speed_min_pu, speed_max_pu,
// speed_points) filtered to the loop's active region, currents linspace(current_min_pu,
// current_max_pu, current_points), MTPA operating points with torque_sign. The objective is in 1/s
// (the eigenvalues of (38), (39)); the parameters are the p.u. fields of pmsm::ObserverTuning.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "obstab/pmsm/linear_models.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"
#include "obstab/tune/objectives.hpp"
#include "obstab/tune/tuner.hpp"

namespace obstab::tune {

struct PmsmTuningOptions {
  pmsm::Loop loop = pmsm::Loop::flux;
  // Tuned fields of pmsm::ObserverTuning (p.u.): any of alpha_fo_pu, k_psi_pu, alpha_i_pu,
  // alpha_R_pu. Empty = the loop's pair: flux {alpha_fo_pu, k_psi_pu}, resistance {alpha_i_pu, alpha_R_pu}.
  std::vector<std::string> params;
  // Bounds by parameter name (p.u.), overriding default_pmsm_bounds(); lower < upper.
  std::map<std::string, std::pair<double, double>> bounds;
  // Speed grid (p.u. of omega_B): linspace(speed_min_pu, speed_max_pu, speed_points), then the
  // points with |w| >= omega_Delta (flux) or |w| < omega_Delta (resistance) are kept.
  double speed_min_pu = -1.0;  // finite
  double speed_max_pu = 1.0;   // finite, > speed_min_pu (or == with speed_points = 1)
  int speed_points = 201;      // >= 1
  // Current magnitudes (p.u. of I_B, MTPA): linspace(current_min_pu, current_max_pu, current_points).
  // Negative values select the loop's default: flux 1.0 (nominal, one point, as Fig. 5(a));
  // resistance 0.1..1.5 with 15 points.
  double current_min_pu = -1.0;  // >= 0 when given
  double current_max_pu = -1.0;  // >= current_min_pu when given
  int current_points = 0;        // >= 1 when given, 0 = default
  int torque_sign = 1;           // +1 or -1 (MTPA torque direction)
  // Damping constraint min zeta >= zeta_min over the grid; NaN disables it.
  double zeta_min = 0.2;         // in [-1, 1] or NaN
  std::string validate() const;  // "" when valid; keys named tune.pmsm.<field>
};

// Default bounds (p.u.): alpha_fo_pu [0.1, 3], k_psi_pu [0.01, 1], alpha_i_pu [0.005, 0.5],
// alpha_R_pu [0.001, 0.1] (around the paper's 0.667, 0.2, 0.067, 0.01).
std::map<std::string, std::pair<double, double>> default_pmsm_bounds();
// The parameter names tune_pmsm accepts.
std::vector<std::string> pmsm_parameter_names();

// tuning with the named fields replaced by values (InputError for an unknown name).
pmsm::ObserverTuning apply_pmsm_values(const pmsm::ObserverTuning& tuning, const Values& values);
// The named fields of tuning (InputError for an unknown name).
Values pmsm_values(const pmsm::ObserverTuning& tuning, const std::vector<std::string>& names);

// The grids actually swept (after the loop's filter and defaults). Throws InputError when no
// speed of the grid lies in the loop's active region.
struct PmsmGrid {
  std::vector<double> speeds_pu, currents_pu;
};
PmsmGrid pmsm_grid(const pmsm::ObserverTuning& tuning, const PmsmTuningOptions& options);

// Spectrum of (38) or (39) over the grid for one tuning (p1 = speed_pu, p2 = current_pu).
// Fixed-size matrices; the speed-independent parts are built once per current.
SpectrumStats pmsm_spectrum(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& tuning,
                            const PmsmTuningOptions& options);

struct PmsmProblem {
  Problem problem;            // objective "worst spectral abscissa (1/s)", constraint "damping"
  SpectrumOverGrid spectrum;  // shared, memoised sweep behind the objective and the constraint
  PmsmGrid grid;
};
// Start point = the base tuning's values (must lie within the bounds).
PmsmProblem make_pmsm_problem(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& base,
                              const PmsmTuningOptions& options);

struct PmsmTuningResult {
  Summary summary;                  // the tuned point (summary.params) and the run
  pmsm::ObserverTuning tuned;       // base with the tuned values
  Values baseline;                  // the base tuning's values of the tuned parameters
  double baseline_objective = 0.0;  // worst spectral abscissa with the base tuning (1/s)
  std::map<std::string, double> baseline_constraints;
  bool baseline_feasible = false;
  SpectrumStats tuned_spectrum, baseline_spectrum;
  PmsmGrid grid;
};
PmsmTuningResult tune_pmsm(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& base,
                           const PmsmTuningOptions& options, const TunerOptions& tuner = {});

}  // namespace obstab::tune
