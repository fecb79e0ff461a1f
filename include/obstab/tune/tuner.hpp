#pragma once
// General gain tuner: named, bounded parameters; an objective built by the caller (usually from
// the analysis layer, see objectives.hpp); optional inequality constraints c_k(params) <= 0; any
// NLopt algorithm selected by its name. NLopt stays behind this header (src/tune/tuner.cpp), so
// consumers of obstab need neither NLopt's headers nor its library.
//
//   obstab::tune::Problem problem;
//   problem.parameters = {{"alpha_fo_pu", 0.1, 5.0, 1.0}, {"k_psi_pu", 0.01, 2.0, 0.5}};
//   problem.objective = [](const obstab::tune::Values& v) { return ...; };
//   problem.constraints.push_back({"damping", [](const obstab::tune::Values& v) { return ...; }});
//   obstab::tune::Summary summary = obstab::tune::solve(problem);
//   std::cout << summary.BriefReport() << "\n";
//
// The objectives of this project are not smooth (maxima over grids, eigenvalue crossings), so the
// defaults are derivative-free: LN_COBYLA when there are constraints, LN_SBPLX otherwise, and
// optionally a global GN_DIRECT_L (GN_ISRES when constrained) phase followed by a local polish.
// Gradient-based algorithms (LD_*, GD_*) may be selected by name; they receive forward-difference
// gradients (n extra evaluations per gradient).
//
// Robustness: the best feasible point seen is tracked inside the objective wrapper and returned
// even when NLopt stops with an exception (ROUNDOFF_LIMITED, FORCED_STOP, FAILURE); the start point
// is always evaluated first, so the result is never worse than a feasible start.
#include <functional>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace obstab::tune {

// Parameter values by name (the objective's and constraints' argument, and the result).
using Values = std::map<std::string, double>;

// One tuned parameter: lower < upper, both finite; lower <= start <= upper.
struct Parameter {
  std::string name;    // non-empty, unique within a Problem (e.g. "alpha_fo_pu")
  double lower = 0.0;  // lower bound (unit of the parameter)
  double upper = 1.0;  // upper bound (unit of the parameter), > lower
  double start = 0.0;  // start value, within [lower, upper]
};

using Objective = std::function<double(const Values&)>;

// Inequality constraint: feasible where function(values) <= 0.
struct Constraint {
  std::string name;  // non-empty, unique within a Problem
  std::function<double(const Values&)> function;
};

enum class Sense { minimize, maximize };

struct Problem {
  std::vector<Parameter> parameters;    // at least one
  Objective objective;                  // required
  Sense sense = Sense::minimize;        // maximize: Summary::objective is the maximum found
  std::vector<Constraint> constraints;  // optional, c_k(values) <= 0
  // "" when valid; otherwise one line naming the field, its value and the rule.
  std::string validate() const;
};

// Reported to TunerOptions::callback after every evaluation.
struct Progress {
  int evaluations = 0;        // objective evaluations so far (including the start point)
  double best_objective = 0;  // best (feasible if any) objective so far, in the problem's sense
  bool best_feasible = false;
  Values best;  // the parameters of best_objective
  double elapsed_seconds = 0;
};

struct TunerOptions {
  // NLopt algorithm name without the "NLOPT_" prefix, e.g. "LN_COBYLA", "LN_SBPLX", "GN_DIRECT_L".
  // "" selects the default: LN_COBYLA with constraints, LN_SBPLX without.
  std::string algorithm;
  // Run a global phase first (GN_DIRECT_L, or GN_ISRES when there are constraints, unless
  // global_algorithm names another) with global_fraction of max_evaluations, then polish the best
  // point with `algorithm` (or its default) with the rest.
  bool global_search = false;
  std::string global_algorithm;  // "" -> default above
  double global_fraction = 0.5;  // share of max_evaluations for the global phase, (0, 1)
  // Local optimizer for the algorithms that need one (AUGLAG*, *MLSL*): "" -> LN_COBYLA / LN_SBPLX.
  std::string local_algorithm;
  int max_evaluations = 1000;       // >= 2; total over all phases (start point included)
  double max_seconds = 0.0;         // wall-clock limit (s); 0 = none
  double xtol_rel = 1e-6;           // NLopt relative x tolerance, >= 0
  double xtol_abs_fraction = 1e-9;  // absolute x tolerance as a fraction of (upper - lower), >= 0
  double ftol_rel = 0.0;            // NLopt relative f tolerance, >= 0 (0 = off)
  double ftol_abs = 0.0;            // NLopt absolute f tolerance, >= 0 (0 = off)
  double initial_step_fraction =
      0.1;  // local algorithms' first step as a fraction of (upper - lower), (0, 1]
  double constraint_tolerance = 1e-9;       // a point is feasible when every c_k <= this, >= 0
  unsigned long seed = 42;                  // nlopt::srand(seed) before each run (stochastic algorithms)
  bool quiet = false;                       // no progress lines
  double progress_after_seconds = 1.0;      // first progress line after this long (s), >= 0
  double progress_interval_seconds = 1.0;   // then one per interval (s), > 0
  std::ostream* progress_stream = nullptr;  // nullptr = std::cerr
  // Called after every evaluation; returning false stops the run (Termination::user_stop, NLopt
  // result "FORCED_STOP"). The one way to stop a run early: the objective and the constraints
  // return values, and any exception they throw is a failure (see solve).
  std::function<bool(const Progress&)> callback;
  std::string validate() const;  // also checks the algorithm names (message lists the valid ones)
};

// How a run ended (as Ceres' TerminationType). The NLopt result names behind each are listed.
enum class Termination {
  converged,         // NLopt's stopping criteria met: SUCCESS, STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED
  evaluation_limit,  // max_evaluations used up: MAXEVAL_REACHED
  time_limit,        // max_seconds passed: MAXTIME_REACHED
  roundoff_limited,  // rounding errors stopped the progress: ROUNDOFF_LIMITED
  user_stop,         // the progress callback returned false: FORCED_STOP
  failure,           // NLopt failed (FAILURE, INVALID_ARGS, OUT_OF_MEMORY) or the objective or a
                     // constraint threw (FAILURE)
};
// "converged", "evaluation_limit", "time_limit", "roundoff_limited", "user_stop", "failure".
std::string to_string(Termination termination);

struct Summary {
  Values params;                              // best point (feasible if any feasible point was seen)
  double objective = 0.0;                     // objective at params, in the problem's sense
  std::map<std::string, double> constraints;  // c_k(params), feasible when <= constraint_tolerance
  bool feasible = false;         // every constraint satisfied at params (true without constraints)
  double max_violation = 0.0;    // max(0, max_k c_k(params))
  Values start;                  // the start point
  double start_objective = 0.0;  // objective at the start point
  bool start_feasible = false;
  std::string algorithm;                           // what ran, e.g. "LN_SBPLX" or "GN_DIRECT_L+LN_SBPLX"
  Termination termination = Termination::failure;  // how the last phase ended
  std::string nlopt_result;                        // NLopt result name of the last phase, e.g. "XTOL_REACHED"
  std::string message;                             // how it ended, in words
  int evaluations = 0;   // objective evaluations (start point and gradient steps included)
  double seconds = 0.0;  // wall-clock time of solve()
  // params can be used: feasible, and the run converged or stopped at a limit (evaluations or
  // time); not after a failure, a roundoff-limited or a stopped run.
  bool usable() const;
  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // several lines: parameters, constraints, start vs best
};

// Minimises (or maximises) problem.objective subject to the constraints. Throws InputError for an
// invalid problem or options, and rethrows an InputError raised by the objective or a constraint.
// Any other exception from the objective ends the run with nlopt_result "FAILURE" and its
// message (Termination::failure), returning the best point seen. Not thread-safe (nlopt::srand is
// global state).
Summary solve(const Problem& problem, const TunerOptions& options = {});

// All NLopt algorithm names known to the linked NLopt, e.g. "GN_DIRECT_L", "LN_COBYLA".
std::vector<std::string> algorithm_names();
// The subset that accepts nonlinear inequality constraints.
std::vector<std::string> constrained_algorithm_names();

}  // namespace obstab::tune
