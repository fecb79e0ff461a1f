#include "obstab/tune/tuner.hpp"

#include <fmt/format.h>
#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>

#include "obstab/error.hpp"
#include "problem_helpers.hpp"

namespace obstab::tune {
namespace {

using Clock = std::chrono::steady_clock;

using detail::join;

bool compiled(nlopt_algorithm a) {
  const char* description = nlopt_algorithm_name(a);
  return description != nullptr && std::string(description).find("NOT COMPILED") == std::string::npos;
}

// -1 when the name is unknown (or the algorithm is not compiled into the linked NLopt).
int algorithm_index(const std::string& name) {
  std::string n = name;
  if (n.rfind("NLOPT_", 0) == 0) n = n.substr(6);
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const auto a = static_cast<nlopt_algorithm>(i);
    const char* s = nlopt_algorithm_to_string(a);
    if (s != nullptr && n == s && compiled(a)) return i;
  }
  return -1;
}

bool needs_local_optimizer(const std::string& name) {
  return name.find("AUGLAG") != std::string::npos || name.find("MLSL") != std::string::npos;
}

std::string unknown_algorithm_message(const std::string& key, const std::string& value) {
  return fmt::format("{} = {}: unknown NLopt algorithm; valid names: {}", key, value,
                     join(algorithm_names()));
}

std::string num(double x) { return fmt::format("{:.10g}", x); }

// Ends the run from inside the NLopt callbacks (the evaluation budget, the progress callback);
// private: the objective and the constraints cannot stop a run, only the progress callback can.
struct StopRun {
  std::string reason;
};

// One evaluated point: objective and every constraint at the same x.
struct Point {
  std::vector<double> x;
  double objective = 0.0;           // in the problem's sense (as the user computed it)
  std::vector<double> constraints;  // c_k(x)
  bool finite = false;              // objective and constraints all finite
  double violation = 0.0;           // max(0, max_k c_k), +inf when not finite
};

// State shared by the NLopt callbacks of one solve(): evaluation cache (the objective and the
// constraints are computed together once per x), the best point, progress and stop handling.
class Evaluator {
 public:
  Evaluator(const Problem& problem, const TunerOptions& options)
      : problem_(problem), options_(options), t0_(Clock::now()), limit_(options.max_evaluations) {}

  // Evaluates (or returns from the one-point cache) the objective and the constraints at x.
  const Point& at(const std::vector<double>& x) {
    if (has_last_ && last_.x == x) return last_;
    if (evaluations_ >= limit_) {
      budget_exhausted_ = true;
      throw StopRun{"evaluation budget exhausted"};
    }
    Point p;
    p.x = x;
    const Values v = values(x);
    ++evaluations_;
    p.objective = problem_.objective(v);
    p.finite = std::isfinite(p.objective);
    double violation = 0.0;
    for (const auto& c : problem_.constraints) {
      const double ck = c.function(v);
      p.constraints.push_back(ck);
      // -inf is satisfied by any margin (e.g. an infinite phase margin); NaN and +inf are not.
      if (std::isnan(ck) || ck == HUGE_VAL) p.finite = false;
      violation = std::max(violation, ck);
    }
    p.violation = p.finite ? violation : std::numeric_limits<double>::infinity();
    last_ = std::move(p);
    has_last_ = true;
    consider(last_);
    report();
    return last_;
  }

  // Value handed to NLopt (always minimises): non-finite values become +HUGE_VAL.
  double nlopt_objective(const Point& p) const {
    if (!std::isfinite(p.objective)) return HUGE_VAL;
    return problem_.sense == Sense::maximize ? -p.objective : p.objective;
  }
  static double nlopt_constraint(const Point& p, std::size_t k) {
    const double c = p.constraints[k];
    if (std::isnan(c) || c == HUGE_VAL) return HUGE_VAL;
    return std::max(c, -1e10);  // keep COBYLA's linear models finite for a -inf constraint value
  }

  // Forward-difference gradient of the NLopt objective (k = npos) or of constraint k.
  void gradient(const std::vector<double>& x, std::size_t k, double* grad) {
    const Point base = at(x);
    const double f0 = k == npos ? nlopt_objective(base) : nlopt_constraint(base, k);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const Parameter& par = problem_.parameters[i];
      double h = 1e-7 * std::max(std::abs(x[i]), par.upper - par.lower);
      std::vector<double> xi = x;
      if (xi[i] + h > par.upper) h = -h;
      xi[i] += h;
      const Point& pi = at(xi);
      const double fi = k == npos ? nlopt_objective(pi) : nlopt_constraint(pi, k);
      grad[i] = (fi - f0) / h;
    }
    at(x);  // leave x in the cache for the callbacks that follow
  }

  Values values(const std::vector<double>& x) const {
    Values v;
    for (std::size_t i = 0; i < x.size(); ++i) v[problem_.parameters[i].name] = x[i];
    return v;
  }

  bool better(const Point& a, const Point& b) const {
    const double tol = options_.constraint_tolerance;
    const bool fa = a.finite && a.violation <= tol, fb = b.finite && b.violation <= tol;
    if (fa != fb) return fa;
    if (fa) {
      return problem_.sense == Sense::maximize ? a.objective > b.objective : a.objective < b.objective;
    }
    if (a.finite != b.finite) return a.finite;
    return a.violation < b.violation;
  }

  void consider(const Point& p) {
    if (!has_best_ || better(p, best_)) {
      best_ = p;
      has_best_ = true;
    }
  }

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

  Progress progress() const {
    Progress pr;
    pr.evaluations = evaluations_;
    pr.best_objective = best_.objective;
    pr.best_feasible = best_.finite && best_.violation <= options_.constraint_tolerance;
    pr.best = values(best_.x);
    pr.elapsed_seconds = elapsed();
    return pr;
  }

  void report() {
    const double t = elapsed();
    if (!options_.quiet && t >= options_.progress_after_seconds &&
        (printed_ == 0 || t - last_print_ >= options_.progress_interval_seconds)) {
      print_progress(t);
    }
    if (options_.callback && !options_.callback(progress())) {
      throw StopRun{"stopped by the progress callback"};
    }
  }

  void print_progress(double t) {
    std::ostream& os = options_.progress_stream ? *options_.progress_stream : std::cerr;
    const bool feasible = best_.finite && best_.violation <= options_.constraint_tolerance;
    os << fmt::format("tune: {} evaluations, best {:.6g}{}, {:.1f} s\n", evaluations_, best_.objective,
                      feasible ? "" : " (infeasible)", t);
    os.flush();
    last_print_ = t;
    ++printed_;
  }
  void final_progress() {
    if (printed_ > 0 && !options_.quiet) print_progress(elapsed());
  }

  static constexpr std::size_t npos = static_cast<std::size_t>(-1);

  const Problem& problem_;
  const TunerOptions& options_;
  Clock::time_point t0_;
  Point last_, best_;
  bool has_last_ = false, has_best_ = false, budget_exhausted_ = false;
  int evaluations_ = 0;
  int limit_ = 0;  // cumulative evaluation budget of the current phase
  int printed_ = 0;
  double last_print_ = 0.0;
  // Exceptions raised by user code inside NLopt callbacks, rethrown or reported after the run.
  std::exception_ptr user_error;
  std::string stop_reason;
};

struct CallbackData {
  Evaluator* evaluator;
  nlopt::opt* opt;
  std::size_t constraint;  // Evaluator::npos for the objective
};

// The NLopt callback for the objective and every constraint. User exceptions never cross NLopt:
// they are stored and the run is stopped with force_stop().
double callback(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  Evaluator& e = *d->evaluator;
  try {
    const std::vector<double> xv(x, x + n);
    const Point& p = e.at(xv);
    const double value = d->constraint == Evaluator::npos ? e.nlopt_objective(p)
                                                          : Evaluator::nlopt_constraint(p, d->constraint);
    if (grad != nullptr) e.gradient(xv, d->constraint, grad);
    return value;
  } catch (const StopRun& s) {
    e.stop_reason = s.reason;
  } catch (...) {
    e.user_error = std::current_exception();
  }
  d->opt->force_stop();
  return HUGE_VAL;
}

struct PhaseResult {
  nlopt_result result = NLOPT_FAILURE;
  std::string message;  // NLopt's own words when it threw
};

// Runs one NLopt phase from x (in/out) with the given evaluation budget end (cumulative).
PhaseResult run_phase(Evaluator& e, const std::string& algorithm, const std::string& local_name,
                      std::vector<double>& x, int evaluation_limit, const TunerOptions& options) {
  const Problem& problem = e.problem_;
  e.limit_ = evaluation_limit;
  e.budget_exhausted_ = false;
  const std::size_t n = problem.parameters.size();
  nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm_index(algorithm)), static_cast<unsigned>(n));
  std::vector<double> lb(n), ub(n), step(n), xtol(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Parameter& p = problem.parameters[i];
    lb[i] = p.lower;
    ub[i] = p.upper;
    step[i] = options.initial_step_fraction * (p.upper - p.lower);
    xtol[i] = options.xtol_abs_fraction * (p.upper - p.lower);
  }
  auto configure = [&](nlopt::opt& o) {
    o.set_lower_bounds(lb);
    o.set_upper_bounds(ub);
    o.set_xtol_rel(options.xtol_rel);
    o.set_xtol_abs(xtol);
    if (options.ftol_rel > 0) o.set_ftol_rel(options.ftol_rel);
    if (options.ftol_abs > 0) o.set_ftol_abs(options.ftol_abs);
    o.set_initial_step(step);
  };
  configure(opt);
  // The budget is enforced by the Evaluator (the cache means NLopt's count can differ); NLopt's
  // own maxeval is a backstop with the same number.
  opt.set_maxeval(std::max(1, evaluation_limit - e.evaluations_ + 1));
  if (options.max_seconds > 0) opt.set_maxtime(std::max(1e-3, options.max_seconds - e.elapsed()));

  if (needs_local_optimizer(algorithm)) {
    std::string local = local_name;
    if (local.empty()) local = problem.constraints.empty() ? "LN_SBPLX" : "LN_COBYLA";
    nlopt::opt sub(static_cast<nlopt::algorithm>(algorithm_index(local)), static_cast<unsigned>(n));
    configure(sub);
    opt.set_local_optimizer(sub);
  }

  std::vector<CallbackData> data(problem.constraints.size() + 1);
  data[0] = {&e, &opt, Evaluator::npos};
  opt.set_min_objective(callback, &data[0]);
  for (std::size_t k = 0; k < problem.constraints.size(); ++k) {
    data[k + 1] = {&e, &opt, k};
    try {
      opt.add_inequality_constraint(callback, &data[k + 1], 0.0);
    } catch (const std::invalid_argument&) {
      throw InputError(
          fmt::format("tune.algorithm = {}: does not accept inequality constraints ({} given); use one of {}",
                      algorithm, problem.constraints.size(), join(constrained_algorithm_names())));
    }
  }

  double f = 0.0;
  PhaseResult r;
  try {
    r.result = static_cast<nlopt_result>(opt.optimize(x, f));
  } catch (const nlopt::roundoff_limited&) {
    r.result = NLOPT_ROUNDOFF_LIMITED;
    r.message = "NLopt stopped: roundoff limited the progress";
  } catch (const nlopt::forced_stop&) {
    r.result = NLOPT_FORCED_STOP;
  } catch (const std::bad_alloc&) {
    r.result = NLOPT_OUT_OF_MEMORY;
    r.message = "NLopt ran out of memory";
  } catch (const std::invalid_argument& ex) {
    r.result = NLOPT_INVALID_ARGS;
    r.message = std::string("NLopt rejected the arguments: ") + ex.what();
  } catch (const std::runtime_error& ex) {
    r.result = NLOPT_FAILURE;
    r.message = std::string("NLopt failed: ") + ex.what();
  }
  if (r.result == NLOPT_FORCED_STOP && e.budget_exhausted_) {
    r.result = NLOPT_MAXEVAL_REACHED;  // our budget, enforced in the wrapper
    e.stop_reason.clear();
  }
  return r;
}

std::string result_name(nlopt_result result) {
  const char* name = nlopt_result_to_string(result);
  return name != nullptr ? name : fmt::format("NLOPT_RESULT_{}", static_cast<int>(result));
}

Termination termination_of(nlopt_result result) {
  switch (result) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
      return Termination::converged;
    case NLOPT_MAXEVAL_REACHED:
      return Termination::evaluation_limit;
    case NLOPT_MAXTIME_REACHED:
      return Termination::time_limit;
    case NLOPT_ROUNDOFF_LIMITED:
      return Termination::roundoff_limited;
    case NLOPT_FORCED_STOP:
      return Termination::user_stop;
    default:
      return Termination::failure;
  }
}

std::string describe(nlopt_result result) {
  switch (result) {
    case NLOPT_SUCCESS:
      return "NLopt reported success";
    case NLOPT_STOPVAL_REACHED:
      return "the objective reached the stop value";
    case NLOPT_FTOL_REACHED:
      return "converged: objective change below ftol";
    case NLOPT_XTOL_REACHED:
      return "converged: parameter change below xtol";
    case NLOPT_MAXEVAL_REACHED:
      return "stopped at the evaluation limit (max_evaluations)";
    case NLOPT_MAXTIME_REACHED:
      return "stopped at the time limit (max_seconds)";
    case NLOPT_ROUNDOFF_LIMITED:
      return "NLopt stopped: roundoff limited the progress";
    case NLOPT_FORCED_STOP:
      return "stopped on request";
    default:
      return "NLopt failed (" + result_name(result) + ")";
  }
}

}  // namespace

std::string to_string(Termination termination) {
  switch (termination) {
    case Termination::converged:
      return "converged";
    case Termination::evaluation_limit:
      return "evaluation_limit";
    case Termination::time_limit:
      return "time_limit";
    case Termination::roundoff_limited:
      return "roundoff_limited";
    case Termination::user_stop:
      return "user_stop";
    case Termination::failure:
      return "failure";
  }
  return "failure";
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const auto a = static_cast<nlopt_algorithm>(i);
    if (compiled(a)) names.emplace_back(nlopt_algorithm_to_string(a));
  }
  return names;
}

std::vector<std::string> constrained_algorithm_names() {
  // Probed from the linked NLopt: the algorithms whose add_inequality_constraint succeeds.
  std::vector<std::string> names;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const auto a = static_cast<nlopt_algorithm>(i);
    if (!compiled(a)) continue;
    nlopt_opt o = nlopt_create(a, 1);
    if (o == nullptr) continue;
    const nlopt_result r = nlopt_add_inequality_constraint(
        o, [](unsigned, const double*, double*, void*) { return 0.0; }, nullptr, 0.0);
    if (r > 0) names.emplace_back(nlopt_algorithm_to_string(a));
    nlopt_destroy(o);
  }
  return names;
}

std::string Problem::validate() const {
  if (parameters.empty()) return "tune.params = []: at least one parameter must be tuned";
  std::set<std::string> seen;
  for (const auto& p : parameters) {
    if (p.name.empty()) return "tune.params = \"\": parameter names must be non-empty";
    if (!seen.insert(p.name).second) return fmt::format("tune.params = {}: parameter listed twice", p.name);
    if (!std::isfinite(p.lower) || !std::isfinite(p.upper))
      return fmt::format("tune.bounds.{} = [{}, {}]: bounds must be finite", p.name, num(p.lower),
                         num(p.upper));
    if (!(p.lower < p.upper))
      return fmt::format("tune.bounds.{} = [{}, {}]: lower bound must be < upper bound", p.name, num(p.lower),
                         num(p.upper));
    if (!std::isfinite(p.start))
      return fmt::format("tune.start.{} = {}: start value must be finite", p.name, num(p.start));
    if (p.start < p.lower || p.start > p.upper)
      return fmt::format("tune.start.{} = {}: must lie within the bounds [{}, {}]", p.name, num(p.start),
                         num(p.lower), num(p.upper));
  }
  if (!objective) return "tune.objective = <empty>: an objective function is required";
  std::set<std::string> cseen;
  for (const auto& c : constraints) {
    if (c.name.empty()) return "tune.constraints = \"\": constraint names must be non-empty";
    if (!cseen.insert(c.name).second)
      return fmt::format("tune.constraints = {}: constraint listed twice", c.name);
    if (!c.function) return fmt::format("tune.constraints.{} = <empty>: function is required", c.name);
  }
  return "";
}

std::string TunerOptions::validate() const {
  const std::initializer_list<std::pair<const char*, const std::string*>> names =
      {{"tune.algorithm", &algorithm},
       {"tune.global_algorithm", &global_algorithm},
       {"tune.local_algorithm", &local_algorithm}};
  for (const auto& [key, value] : names) {
    if (!value->empty() && algorithm_index(*value) < 0) return unknown_algorithm_message(key, *value);
  }
  if (max_evaluations < 2) return fmt::format("tune.max_evaluations = {}: must be >= 2", max_evaluations);
  if (!(global_fraction > 0 && global_fraction < 1))
    return fmt::format("tune.global_fraction = {}: must be in (0, 1)", num(global_fraction));
  if (!(max_seconds >= 0) || !std::isfinite(max_seconds))
    return fmt::format("tune.max_seconds = {}: must be >= 0 (s)", num(max_seconds));
  const std::initializer_list<std::pair<const char*, double>> nonnegative =
      {{"tune.xtol_rel", xtol_rel},
       {"tune.xtol_abs_fraction", xtol_abs_fraction},
       {"tune.ftol_rel", ftol_rel},
       {"tune.ftol_abs", ftol_abs},
       {"tune.constraint_tolerance", constraint_tolerance},
       {"tune.progress_after_seconds", progress_after_seconds}};
  for (const auto& [key, value] : nonnegative) {
    if (!(value >= 0) || !std::isfinite(value)) return fmt::format("{} = {}: must be >= 0", key, num(value));
  }
  if (!(initial_step_fraction > 0 && initial_step_fraction <= 1))
    return fmt::format("tune.initial_step_fraction = {}: must be in (0, 1]", num(initial_step_fraction));
  if (!(progress_interval_seconds > 0) || !std::isfinite(progress_interval_seconds))
    return fmt::format("tune.progress_interval_seconds = {}: must be > 0 (s)",
                       num(progress_interval_seconds));
  return "";
}

bool Summary::usable() const {
  return feasible && (termination == Termination::converged || termination == Termination::evaluation_limit ||
                      termination == Termination::time_limit);
}

std::string Summary::BriefReport() const {
  std::string p;
  for (const auto& [name, value] : params)
    p += fmt::format("{}{}={:.6g}", p.empty() ? "" : ", ", name, value);
  return fmt::format("{}: {}, objective {:.6g} (start {:.6g}){}, {} evaluations, {:.3f} s, {}: {}", algorithm,
                     nlopt_result, objective, start_objective,
                     feasible ? "" : fmt::format(", INFEASIBLE (max violation {:.3g})", max_violation),
                     evaluations, seconds, p, message);
}

std::string Summary::FullReport() const {
  std::ostringstream os;
  os << "algorithm:   " << algorithm << "\n";
  os << "result:      " << nlopt_result << " (" << message << ")\n";
  os << fmt::format("evaluations: {}\nseconds:     {:.3f}\n", evaluations, seconds);
  os << fmt::format("objective:   {:.10g} (start {:.10g}{})\n", objective, start_objective,
                    start_feasible ? "" : ", infeasible");
  os << fmt::format("feasible:    {}\n",
                    feasible ? "yes" : fmt::format("no (max violation {:.3g})", max_violation));
  os << "parameters:\n";
  for (const auto& [name, value] : params) {
    const auto s = start.find(name);
    os << fmt::format("  {} = {:.10g} (start {:.10g})\n", name, value, s == start.end() ? NAN : s->second);
  }
  if (!constraints.empty()) {
    os << "constraints (feasible when <= 0):\n";
    for (const auto& [name, value] : constraints) os << fmt::format("  {} = {:.6g}\n", name, value);
  }
  return os.str();
}

Summary solve(const Problem& problem, const TunerOptions& options) {
  throw_if_invalid(problem.validate());
  throw_if_invalid(options.validate());
  const bool constrained = !problem.constraints.empty();
  const std::string local =
      !options.algorithm.empty() ? options.algorithm : (constrained ? "LN_COBYLA" : "LN_SBPLX");
  const std::string global = !options.global_algorithm.empty() ? options.global_algorithm
                                                               : (constrained ? "GN_ISRES" : "GN_DIRECT_L");
  for (const auto& name : {local, global}) {
    if (algorithm_index(name) < 0) throw InputError(unknown_algorithm_message("tune.algorithm", name));
  }

  Evaluator e(problem, options);
  std::vector<double> x;
  for (const auto& p : problem.parameters) x.push_back(p.start);

  Summary s;
  s.start = e.values(x);
  std::vector<PhaseResult> phases;
  std::vector<std::string> ran;
  try {
    const Point& p0 = e.at(x);  // the start point, always evaluated first
    s.start_objective = p0.objective;
    s.start_feasible = p0.finite && p0.violation <= options.constraint_tolerance;
  } catch (const StopRun& stop) {
    e.stop_reason = stop.reason;
  } catch (...) {
    e.user_error = std::current_exception();
  }

  auto run = [&](const std::string& algorithm, int limit) {
    if (e.user_error || !e.stop_reason.empty() || e.evaluations_ >= options.max_evaluations) return;
    nlopt::srand(options.seed);
    ran.push_back(algorithm);
    phases.push_back(run_phase(e, algorithm, options.local_algorithm, x, limit, options));
  };
  if (options.global_search) {
    const int global_limit =
        std::max(2, static_cast<int>(std::lround(options.global_fraction * options.max_evaluations)));
    run(global, std::min(global_limit, options.max_evaluations));
    if (e.has_best_) x = e.best_.x;  // polish from the best point of the global phase
    run(local, options.max_evaluations);
  } else {
    run(local, options.max_evaluations);
  }
  e.final_progress();

  if (e.user_error) {
    try {
      std::rethrow_exception(e.user_error);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& ex) {
      phases.push_back({NLOPT_FAILURE, std::string("the objective or a constraint threw: ") + ex.what()});
    } catch (...) {
      phases.push_back({NLOPT_FAILURE, "the objective or a constraint threw a non-standard exception"});
    }
  }
  if (!e.has_best_) {
    throw InputError("tune: the start point could not be evaluated: " +
                     (phases.empty() ? std::string("no evaluation") : phases.back().message));
  }

  const Point& best = e.best_;
  s.params = e.values(best.x);
  s.objective = best.objective;
  for (std::size_t k = 0; k < problem.constraints.size(); ++k)
    s.constraints[problem.constraints[k].name] = best.constraints[k];
  s.max_violation = best.finite ? std::max(0.0, best.violation) : std::numeric_limits<double>::infinity();
  s.feasible = best.finite && best.violation <= options.constraint_tolerance;
  s.algorithm = ran.empty() ? "none" : ran.front();
  for (std::size_t i = 1; i < ran.size(); ++i) s.algorithm += "+" + ran[i];
  const PhaseResult last = phases.empty() ? PhaseResult{NLOPT_MAXEVAL_REACHED, ""} : phases.back();
  s.termination = termination_of(last.result);
  s.nlopt_result = result_name(last.result);
  s.message = !last.message.empty() ? last.message : describe(last.result);
  if (last.result == NLOPT_FORCED_STOP && !e.stop_reason.empty()) s.message = "stopped: " + e.stop_reason;
  if (!s.feasible) {
    s.message += fmt::format(
        "; no feasible point found, returning the least infeasible one "
        "(max violation {})",
        format_value(s.max_violation));
  }
  s.evaluations = e.evaluations_;
  s.seconds = e.elapsed();
  return s;
}

}  // namespace obstab::tune
