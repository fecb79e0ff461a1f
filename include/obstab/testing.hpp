#pragma once
// Stability requirements for users' own test suites: plain predicates that return a
// CheckResult {ok, message}, usable from any test framework, and (when Catch2 v2 is included
// before this header, or via obstab/testing_catch2.hpp) Catch2 matchers around the same checks.
//
//   #include <obstab/testing.hpp>
//   obstab::pmsm::AnalysisSetup setup;                     // motor, tuning, load, loop
//   auto r = obstab::testing::pmsm_loop_stable(setup, {0.05, 1.0}, 1.0);
//   if (!r) std::cerr << r.message << "\n";               // names the unstable intervals
//
// Every predicate samples a grid (Range::points, evenly spaced, ends included) and, where a
// boundary exists, refines it by bisection (core::stability_intervals). What "holds" means:
//   pmsm_loop_stable     every eigenvalue of (38) / (39) (by setup.loop) has Re <= -sigma_min
//                        at every speed of the range (sigma_min >= 0, 1/s = rad/s);
//   pmsm_damping_at_least  every eigenvalue has damping -Re/|p| >= zeta_min (p = 0 counts as 1,
//                        core::make_pole), at every grid speed;
//   pmsm_phase_margin_at_least, pmsm_gain_margin_at_least  the PMSM loop broken at an adaptation
//                        input (pmsm/loop_response.hpp: speed, flux or resistance) has phase margin
//                        >= pm_min_deg (gain margin >= gm_min_db; the smallest over all crossovers
//                        in the band) and its closed loop is stable (core::classify, not marginal)
//                        at every grid speed: a margin of an unstable closed loop is no margin;
//   im_phase_margin_at_least  the speed-estimation loop L(s) of paper 002 (10) has phase margin
//                        >= pm_min_deg (the smallest over all gain crossovers in [w_min, w_max])
//                        at every grid speed, for a fixed slip;
//   im_critical_frequency_zero  |w_c| of (14) <= tolerance (rad/s) at every grid speed;
//   im_map_stable        the closed speed loop (10) (its 5 poles) is stable (core::classify,
//                        not marginal) at every point of the speed x slip grid.
// Units: PMSM speeds in p.u. of omega_B; IM speeds in mechanical r/min (converted with the
// motor's pole count), IM slip in electrical rad/s, frequencies and eigenvalues in rad/s.
// Bad arguments (an invalid setup, an empty or reversed range) throw obstab::InputError: a
// predicate never reports a typo as a failed requirement.
#include <ostream>
#include <string>
#include <vector>

#include "obstab/core/stability.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/pmsm/loop_response.hpp"

namespace obstab::testing {

/// The outcome of one requirement: ok, and a message that says what was required and, when it
/// does not hold, where and by how much it fails. Converts to bool.
struct CheckResult {
  bool ok = true;
  std::string message;
  explicit operator bool() const { return ok; }
};
std::ostream& operator<<(std::ostream& out, const CheckResult& result);

/// A closed range [lo, hi] sampled at `points` evenly spaced values (lo and hi included).
struct Range {
  double lo = 0;
  double hi = 1;
  int points = 101;              ///< >= 2 when lo < hi, >= 1 when lo == hi; <= 1000000
  std::string validate() const;  ///< "" when valid (finite ends, lo <= hi, points as above)
  std::vector<double> grid() const;
};

// ---- PMSM (paper 001) -------------------------------------------------------------------------

/// The bisection / marginal-band options of pmsm_loop_stable by default: core::StabilityOptions
/// with the boundary tolerance 1e-6 p.u. (the CLI's `check` passes the analysis.* keys instead).
core::StabilityOptions default_check_stability_options();

/// Every eigenvalue of (38) (setup.loop = flux) or (39) (resistance) has Re <= -sigma_min (1/s)
/// over speeds_pu. Failure message: the speed intervals where the spectral abscissa exceeds
/// -sigma_min (ends refined to options.tolerance p.u.; eigenvalues within the relative band
/// options.marginal_tolerance of -sigma_min are marginal, which also fails), and the worst
/// eigenvalue with its speed.
CheckResult pmsm_loop_stable(const pmsm::AnalysisSetup& setup, const Range& speeds_pu, double sigma_min = 0.0,
                             const core::StabilityOptions& options = default_check_stability_options());
/// Same as pmsm_loop_stable with setup.loop forced to Loop::flux: "the flux loop (38) is stable".
CheckResult flux_loop_stable(pmsm::AnalysisSetup setup, const Range& speeds_pu, double sigma_min = 0.0,
                             const core::StabilityOptions& options = default_check_stability_options());
/// Every eigenvalue of (38)/(39) has damping >= zeta_min at every grid speed. Failure message:
/// the grid speed intervals where it does not, and the least damped eigenvalue.
CheckResult pmsm_damping_at_least(const pmsm::AnalysisSetup& setup, const Range& speeds_pu, double zeta_min);

// ---- induction motor (paper 002) --------------------------------------------------------------

/// What the IM checks need: motor, observer gain design, speed-adaptation PI and |lambda_r|
/// (im::AnalysisSetup, im/closed_loop.hpp).
using ImSetup = im::AnalysisSetup;

/// Frequency band searched for crossovers (rad/s), 0 < w_min < w_max.
struct FrequencyBand {
  double w_min = 1e-1;
  double w_max = 1e5;
  int points = 2000;
};

/// The speed loop L(s) of (10) keeps a phase margin >= pm_min_deg at every grid speed (r/min)
/// for slip omega_slip (electrical rad/s). A speed without gain crossover in the band has an
/// infinite phase margin. Failure message: the speeds where it fails and the smallest margin.
CheckResult im_phase_margin_at_least(const ImSetup& setup, const Range& speeds_rpm, double pm_min_deg,
                                     double omega_slip = 0.0, const FrequencyBand& band = {});
/// The critical frequency w_c of (14) (rad/s) is zero within tolerance at every grid speed.
CheckResult im_critical_frequency_zero(const ImSetup& setup, const Range& speeds_rpm,
                                       double tolerance = 1e-9);
/// No point of the speed (r/min) x slip (electrical rad/s) grid where the closed speed loop (10)
/// is unstable or marginal. Failure message: the number of such points, the range of speeds and
/// slips they cover, the speed intervals per slip sign, and the worst point.
/// A pole with |Re| <= marginal_tolerance max(1, |p|) is marginal (core::classify), which fails.
CheckResult im_map_stable(const ImSetup& setup, const Range& speeds_rpm, const Range& slips,
                          double marginal_tolerance = 1e-9);

// ---- PMSM loop margins (paper 001) -------------------------------------------------------------

/// The loop broken at `loop` (pmsm/loop_response.hpp; setup.loop is replaced by the closed loop it
/// belongs to, pmsm::closed_loop_of) has a phase margin >= pm_min_deg (deg, in [-180, 180]) at
/// every grid speed (p.u.), the smallest over all gain crossovers in the band (none: infinite), and
/// a stable closed loop there. Failure message: the grid speeds where the margin is too small and
/// where the closed loop is not stable, the smallest margin with its speed and crossover.
CheckResult pmsm_phase_margin_at_least(const pmsm::AnalysisSetup& setup, pmsm::BrokenLoop loop,
                                       const Range& speeds_pu, double pm_min_deg,
                                       const FrequencyBand& band = {}, double marginal_tolerance = 1e-9);
/// Same for the gain margin (dB): the smallest over all phase crossovers in the band (none:
/// infinite) is >= gm_min_db, and the closed loop is stable.
CheckResult pmsm_gain_margin_at_least(const pmsm::AnalysisSetup& setup, pmsm::BrokenLoop loop,
                                      const Range& speeds_pu, double gm_min_db,
                                      const FrequencyBand& band = {}, double marginal_tolerance = 1e-9);

/// Short one-line descriptions of the setups (for failure output).
std::string describe(const pmsm::AnalysisSetup& setup);
std::string describe(const ImSetup& setup);

}  // namespace obstab::testing

#ifdef CATCH_VERSION_MAJOR
#include "obstab/testing_catch2.hpp"
#endif
