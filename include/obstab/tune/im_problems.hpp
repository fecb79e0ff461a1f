#pragma once
// The IM tuning problem of paper 002, built on the im module (observer gains (12),
// (21)-(22), the speed loop (10), the 5-state closed loop (6)+(8)) and the generic tuner.
//
// Maximise the worst phase margin of the speed-estimation loop L(s) = |lambda_r|^2 G'22(s)
// (K_P + K_I/s) of (10) over a speed grid at one slip frequency, subject to no unstable point of
// the speed x slip map of the 5-state closed loop (im::closed_loop_matrix): every eigenvalue at
// every map point has Re <= -sigma_min.
//
//  - method proposed (21)-(22): tune any of zeta, wn_min (rad/s) and wn_factor, with
//    w_n = max(wn_factor |omega_r_est|, wn_min) (im::ObserverOptions; the paper has wn_factor = 1);
//  - method conventional (12): tune k (observer poles = k x motor poles).
//
// Points with omega_e = omega_r + omega_slip = 0 are left out of both grids (within 1e-9 rad/s):
// there the rotor-flux-frame quantities are at dc and no observer sees the speed (the map is
// marginal there for any gains; `obstab reproduce` excludes them the same way).
//
// The phase margin at one speed is core::margins(L, w_min, w_max, frequency_points).phase_margin_deg,
// the same number as `obstab im bode --loop --speed-rpm R --slip S --w-min W1 --w-max W2` reports
// (margins.phase_margin_deg; the defaults here are that command's band). A speed without gain
// crossover in the band has an infinite phase margin and does not set the worst one; when no
// speed has a crossover the objective is +inf, which the tuner treats as a failed evaluation.
//
// Note: the phase margin at the gain crossover does not prove closed-loop stability (docs/cli.md,
// "obstab im": where (13) fails, L has a pole at 0 whose residue changes sign); the map constraint is
// what guarantees it.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/tune/objectives.hpp"
#include "obstab/tune/tuner.hpp"

namespace obstab::tune {

struct ImTuningOptions {
  // proposed or conventional (poles: not a tuning family; InputError).
  im::ObserverMethod method = im::ObserverMethod::proposed;
  // Tuned fields of im::ObserverOptions. proposed: any of zeta, wn_min, wn_factor; conventional: k.
  // Empty = all of the method's: proposed {zeta, wn_min, wn_factor}, conventional {k}.
  std::vector<std::string> params;
  // Bounds by parameter name, overriding default_im_bounds(); 0 < lower < upper.
  std::map<std::string, std::pair<double, double>> bounds;
  // Speed grid (mechanical r/min), shared by the phase margins and the map:
  // linspace(speed_rpm_min, speed_rpm_max, speed_points).
  double speed_rpm_min = -1800.0;  // finite
  double speed_rpm_max = 1800.0;   // finite, > speed_rpm_min (== with speed_points = 1)
  int speed_points = 25;           // >= 1
  // Slip frequency of the phase-margin grid (electrical rad/s), finite.
  double slip = 0.0;
  // Slip grid of the map (electrical rad/s): linspace(slip_min, slip_max, slip_points).
  double slip_min = -30.0;  // finite
  double slip_max = 30.0;   // finite, > slip_min (== with slip_points = 1)
  int slip_points = 13;     // >= 1
  // Frequency band of the margins (rad/s), log-spaced: 0 < w_min < w_max, points >= 2.
  double w_min = 0.1;
  double w_max = 1e4;
  int frequency_points = 2000;
  // Map constraint: max Re(lambda) + sigma_min <= 0 over the map (1/s), finite >= 0; NaN disables
  // it. The default 1e-3 1/s keeps a feasible point strictly inside the map's own verdict
  // (stable iff max Re < -1e-9 max(1, |lambda*|)) for |lambda*| < 1e6 1/s.
  double sigma_min = 1e-3;
  std::string validate() const;  // "" when valid; keys named tune.im.<field>
};

// Default bounds: zeta [0.3, 3], wn_min [5, 500] rad/s, wn_factor [0.2, 5], k [0.5, 3] (around the
// paper's zeta = 1, wn_factor = 1, obstab's wn_min = 62.83 rad/s and the paper's k = 1.3).
std::map<std::string, std::pair<double, double>> default_im_bounds();
// The parameter names of a method: proposed {zeta, wn_min, wn_factor}, conventional {k}.
std::vector<std::string> im_parameter_names(im::ObserverMethod method);

// observer with the named fields replaced by values (InputError for an unknown name).
im::ObserverOptions apply_im_values(const im::ObserverOptions& observer, const Values& values);
// The named fields of observer (InputError for an unknown name).
Values im_values(const im::ObserverOptions& observer, const std::vector<std::string>& names);

// The grids actually swept (omega_e = 0 points left out). Throws InputError when a grid is empty.
struct ImGrid {
  std::vector<double> margin_speeds_rpm;                    // speeds of the phase-margin grid
  std::vector<std::pair<double, double>> map_points;        // (speed_rpm, slip) of the map
  int excluded_margin_points = 0, excluded_map_points = 0;  // omega_e = 0 points left out
};
ImGrid im_grid(const im::MotorParameters& motor, const ImTuningOptions& options);

// Phase and gain margins of (10) over the margin grid for the observer design setup.observer.
MarginStats im_margins(const im::AnalysisSetup& setup, const ImTuningOptions& options);
// Spectrum of the 5-state closed loop over the map grid (p1 = speed_rpm, p2 = slip) for setup.observer.
SpectrumStats im_map_spectrum(const im::AnalysisSetup& setup, const ImTuningOptions& options);

struct ImProblem {
  Problem problem;          // objective "worst phase margin (deg)", maximise; constraint "map_stability"
  MarginsOverGrid margins;  // memoised sweeps behind the objective and the constraint
  SpectrumOverGrid map;
  ImGrid grid;
};
// The setup's motor, speed adaptation and rotor flux are fixed; its observer is the base design.
// Start point = the base observer's values (must lie within the bounds); the base's method is
// replaced by options.method.
ImProblem make_im_problem(const im::AnalysisSetup& setup, const ImTuningOptions& options);

struct ImTuningResult {
  Summary summary;                  // the tuned point (summary.params) and the run
  im::ObserverOptions tuned;        // setup.observer (with options.method) and the tuned values
  Values baseline;                  // the base observer's values of the tuned parameters
  double baseline_objective = 0.0;  // worst phase margin with the base observer (deg)
  std::map<std::string, double> baseline_constraints;
  bool baseline_feasible = false;
  MarginStats tuned_margins, baseline_margins;
  SpectrumStats tuned_map, baseline_map;
  ImGrid grid;
};
ImTuningResult tune_im(const im::AnalysisSetup& setup, const ImTuningOptions& options,
                       const TunerOptions& tuner = {});

}  // namespace obstab::tune
