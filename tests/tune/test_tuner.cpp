#include "obstab/tune/tuner.hpp"

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "obstab/error.hpp"

using obstab::InputError;
using obstab::tune::Constraint;
using obstab::tune::Problem;
using obstab::tune::Sense;
using obstab::tune::solve;
using obstab::tune::Summary;
using obstab::tune::Termination;
using obstab::tune::TunerOptions;
using obstab::tune::Values;

namespace {

Problem rosenbrock() {
  Problem p;
  p.parameters = {{"x", -2.0, 2.0, -1.2}, {"y", -2.0, 2.0, 1.0}};
  p.objective = [](const Values& v) {
    const double x = v.at("x"), y = v.at("y");
    return 100.0 * (y - x * x) * (y - x * x) + (1.0 - x) * (1.0 - x);
  };
  return p;
}

// Minimum at (0.3, -0.7), value 2.
Problem quadratic() {
  Problem p;
  p.parameters = {{"a", -1.0, 1.0, 0.9}, {"b", -1.0, 1.0, 0.9}};
  p.objective = [](const Values& v) {
    const double da = v.at("a") - 0.3, db = v.at("b") + 0.7;
    return 2.0 + da * da + 3.0 * db * db + da * db;
  };
  return p;
}

// min x^2 + y^2 subject to x + y >= 1: solution (0.5, 0.5), value 0.5.
Problem constrained() {
  Problem p;
  p.parameters = {{"x", -2.0, 2.0, 2.0}, {"y", -2.0, 2.0, 1.5}};
  p.objective = [](const Values& v) { return v.at("x") * v.at("x") + v.at("y") * v.at("y"); };
  p.constraints.push_back(
      {"x_plus_y_at_least_1", [](const Values& v) { return 1.0 - v.at("x") - v.at("y"); }});
  return p;
}

TunerOptions quiet_options() {
  TunerOptions o;
  o.quiet = true;
  return o;
}

std::string error_of(const Problem& p, const TunerOptions& o) {
  try {
    solve(p, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST_CASE("the default local search finds the Rosenbrock minimum", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.max_evaluations = 5000;
  o.xtol_rel = 1e-10;
  const Summary s = solve(rosenbrock(), o);
  CHECK(s.algorithm == "LN_SBPLX");
  CHECK(s.usable());
  // Subplex on Rosenbrock with xtol 1e-10 reaches the valley floor to ~1e-6 in x (the function
  // is flat along the valley: f ~ 1e-12 there), so 1e-4 leaves a wide margin.
  CHECK(s.params.at("x") == Approx(1.0).margin(1e-4));
  CHECK(s.params.at("y") == Approx(1.0).margin(1e-4));
  CHECK(s.objective < 1e-8);
  CHECK(s.objective <= s.start_objective);
  CHECK(s.evaluations > 10);
  CHECK(s.evaluations <= o.max_evaluations);
}

TEST_CASE("every algorithm family reaches a quadratic's known minimum", "[tune][tuner]") {
  // Derivative-free local, derivative-based (forward-difference gradients), global + polish.
  for (const std::string algorithm : {"LN_SBPLX", "LN_COBYLA", "LN_BOBYQA", "LN_NELDERMEAD", "LN_PRAXIS",
                                      "LD_LBFGS", "LD_SLSQP", "LD_MMA"}) {
    TunerOptions o = quiet_options();
    o.algorithm = algorithm;
    o.max_evaluations = 3000;
    o.xtol_rel = 1e-10;
    const Summary s = solve(quadratic(), o);
    INFO(s.BriefReport());
    CHECK(s.algorithm == algorithm);
    CHECK(s.feasible);
    // 1e-4: forward differences limit the gradient methods to ~sqrt(eps)-level accuracy in x.
    CHECK(s.params.at("a") == Approx(0.3).margin(1e-4));
    CHECK(s.params.at("b") == Approx(-0.7).margin(1e-4));
    CHECK(s.objective == Approx(2.0).margin(1e-7));
  }
  TunerOptions o = quiet_options();
  o.global_search = true;
  o.max_evaluations = 2000;
  const Summary s = solve(quadratic(), o);
  INFO(s.BriefReport());
  CHECK(s.algorithm == "GN_DIRECT_L+LN_SBPLX");
  CHECK(s.params.at("a") == Approx(0.3).margin(1e-4));
  CHECK(s.params.at("b") == Approx(-0.7).margin(1e-4));
}

TEST_CASE("a maximisation problem returns the maximum in the user's sign", "[tune][tuner]") {
  Problem p;
  p.parameters = {{"k", 0.0, 3.0, 0.2}};
  p.sense = Sense::maximize;
  p.objective = [](const Values& v) { return 5.0 - (v.at("k") - 2.0) * (v.at("k") - 2.0); };
  const Summary s = solve(p, quiet_options());
  CHECK(s.objective == Approx(5.0).margin(1e-9));
  CHECK(s.params.at("k") == Approx(2.0).margin(1e-4));
  CHECK(s.start_objective == Approx(5.0 - 1.8 * 1.8));
}

TEST_CASE("the constrained problem reaches its known solution with COBYLA by default", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.xtol_rel = 1e-10;
  const Summary s = solve(constrained(), o);
  INFO(s.BriefReport());
  CHECK(s.algorithm == "LN_COBYLA");
  CHECK(s.feasible);
  CHECK(s.usable());
  // COBYLA converges linearly near the constraint; 1e-5 in x is what xtol 1e-10 delivers here
  // with room to spare.
  CHECK(s.params.at("x") == Approx(0.5).margin(1e-5));
  CHECK(s.params.at("y") == Approx(0.5).margin(1e-5));
  CHECK(s.objective == Approx(0.5).margin(1e-5));
  REQUIRE(s.constraints.count("x_plus_y_at_least_1") == 1);
  CHECK(s.constraints.at("x_plus_y_at_least_1") <= o.constraint_tolerance);
  CHECK(s.constraints.at("x_plus_y_at_least_1") == Approx(0.0).margin(1e-5));

  for (const std::string algorithm : {"LD_SLSQP", "LN_AUGLAG", "GN_ISRES"}) {
    TunerOptions oa = o;
    oa.algorithm = algorithm;
    oa.max_evaluations = 4000;
    const Summary sa = solve(constrained(), oa);
    INFO(sa.BriefReport());
    CHECK(sa.feasible);
    // ISRES is a stochastic global method without a local end phase: in 4000 evaluations it gets
    // to within a few 1e-2 of (0.5, 0.5) along the flat constraint line (objective within 1e-2).
    const bool isres = algorithm == "GN_ISRES";
    CHECK(sa.params.at("x") == Approx(0.5).margin(isres ? 5e-2 : 1e-4));
    CHECK(sa.objective == Approx(0.5).margin(isres ? 1e-2 : 1e-4));
  }
}

TEST_CASE("an infeasible problem returns the least infeasible point and says so", "[tune][tuner]") {
  Problem p = constrained();
  p.constraints.push_back({"x_at_most_minus_3", [](const Values& v) { return v.at("x") + 3.0; }});
  const Summary s = solve(p, quiet_options());
  CHECK_FALSE(s.feasible);
  CHECK_FALSE(s.usable());
  CHECK(s.max_violation > 0.9);  // x >= -2 by the bounds: the violation is at least 1
  CHECK(s.message.find("no feasible point found") != std::string::npos);
}

TEST_CASE("a stop from the progress callback still returns the best point seen", "[tune][tuner]") {
  Problem p = rosenbrock();
  std::vector<double> seen;
  const auto f = p.objective;
  p.objective = [&](const Values& v) {
    seen.push_back(f(v));
    return seen.back();
  };
  TunerOptions o = quiet_options();
  o.callback = [](const obstab::tune::Progress& pr) { return pr.evaluations < 25; };
  const Summary s = solve(p, o);
  CHECK(s.nlopt_result == "FORCED_STOP");
  CHECK(s.termination == Termination::user_stop);
  CHECK(s.message == "stopped: stopped by the progress callback");
  CHECK(s.evaluations == 25);
  REQUIRE(seen.size() == 25);
  CHECK(s.objective == *std::min_element(seen.begin(), seen.end()));
  CHECK(f(s.params) == s.objective);  // the returned parameters reproduce the reported value
}

TEST_CASE("the termination says how the run ended and whether the result is usable", "[tune][tuner]") {
  // converged: the quadratic's minimum found well within the default budget
  const Summary c = solve(quadratic(), quiet_options());
  CHECK(c.termination == Termination::converged);
  CHECK(c.nlopt_result == "XTOL_REACHED");
  CHECK(c.usable());
  // the evaluation budget: the start point and one more
  TunerOptions o = quiet_options();
  o.max_evaluations = 2;
  const Summary b = solve(quadratic(), o);
  CHECK(b.termination == Termination::evaluation_limit);
  CHECK(b.nlopt_result == "MAXEVAL_REACHED");
  CHECK(b.usable());
  // the time limit: every evaluation takes 2 ms, the limit is 1 ms
  Problem slow = quadratic();
  const auto f = slow.objective;
  slow.objective = [f](const Values& v) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return f(v);
  };
  TunerOptions t = quiet_options();
  t.max_seconds = 1e-3;
  const Summary ts = solve(slow, t);
  CHECK(ts.termination == Termination::time_limit);
  CHECK(ts.nlopt_result == "MAXTIME_REACHED");
  CHECK(ts.usable());
  // the progress callback: feasible, but stopped early, so not usable
  TunerOptions u = quiet_options();
  u.callback = [](const obstab::tune::Progress& pr) { return pr.evaluations < 5; };
  const Summary us = solve(quadratic(), u);
  CHECK(us.termination == Termination::user_stop);
  CHECK(us.nlopt_result == "FORCED_STOP");
  CHECK(us.feasible);
  CHECK_FALSE(us.usable());
  // an exception from the objective (other than InputError) is a failure, never a stop
  Problem bad = quadratic();
  int calls = 0;
  bad.objective = [&calls, f](const Values& v) {
    if (++calls == 3) throw std::runtime_error("no convergence");
    return f(v);
  };
  const Summary fs = solve(bad, quiet_options());
  CHECK(fs.termination == Termination::failure);
  CHECK(fs.nlopt_result == "FAILURE");
  CHECK_FALSE(fs.usable());
  CHECK(obstab::tune::to_string(Termination::converged) == "converged");
  CHECK(obstab::tune::to_string(Termination::user_stop) == "user_stop");
  CHECK(obstab::tune::to_string(Termination::roundoff_limited) == "roundoff_limited");
}

TEST_CASE("an objective failure is reported as FAILURE, an InputError is rethrown", "[tune][tuner]") {
  Problem p = quadratic();
  int calls = 0;
  const auto f = p.objective;
  p.objective = [&](const Values& v) {
    if (++calls == 10) throw std::runtime_error("eigen solver did not converge");
    return f(v);
  };
  const Summary s = solve(p, quiet_options());
  CHECK(s.nlopt_result == "FAILURE");
  CHECK(s.message == "the objective or a constraint threw: eigen solver did not converge");
  CHECK(s.objective <= s.start_objective);

  Problem q = quadratic();
  q.objective = [](const Values&) -> double { throw InputError("pmsm.L_d = -1: must be > 0 (H)"); };
  CHECK(error_of(q, quiet_options()) == "pmsm.L_d = -1: must be > 0 (H)");
}

TEST_CASE("non-finite objective values are never returned as the best point", "[tune][tuner]") {
  Problem p = quadratic();
  const auto f = p.objective;
  // NaN in a band that the search crosses from the start point (0.9, 0.9).
  p.objective = [f](const Values& v) {
    return (v.at("a") > 0.5 && v.at("a") < 0.6) ? std::numeric_limits<double>::quiet_NaN() : f(v);
  };
  const Summary s = solve(p, quiet_options());
  CHECK(std::isfinite(s.objective));
  CHECK(s.objective <= s.start_objective);
}

TEST_CASE("invalid bounds and start points give messages naming the parameter", "[tune][tuner]") {
  const TunerOptions o = quiet_options();
  Problem p = quadratic();
  p.parameters[1] = {"b", 1.0, 1.0, 1.0};
  CHECK(error_of(p, o) == "tune.bounds.b = [1, 1]: lower bound must be < upper bound");
  p.parameters[1] = {"b", 2.0, -1.0, 0.0};
  CHECK(error_of(p, o) == "tune.bounds.b = [2, -1]: lower bound must be < upper bound");
  p.parameters[1] = {"b", -std::numeric_limits<double>::infinity(), 1.0, 0.0};
  CHECK(error_of(p, o) == "tune.bounds.b = [-inf, 1]: bounds must be finite");
  p.parameters[1] = {"b", std::nan(""), 1.0, 0.0};
  CHECK(error_of(p, o) == "tune.bounds.b = [nan, 1]: bounds must be finite");
  p.parameters[1] = {"b", -1.0, 1.0, 1.5};
  CHECK(error_of(p, o) == "tune.start.b = 1.5: must lie within the bounds [-1, 1]");
  p.parameters[1] = {"a", -1.0, 1.0, 0.0};
  CHECK(error_of(p, o) == "tune.params = a: parameter listed twice");
  p.parameters.clear();
  CHECK(error_of(p, o) == "tune.params = []: at least one parameter must be tuned");
  Problem q = quadratic();
  q.objective = nullptr;
  CHECK(error_of(q, o) == "tune.objective = <empty>: an objective function is required");
}

TEST_CASE("an unknown algorithm name lists the valid ones", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.algorithm = "LN_COBYLAA";
  const std::string msg = error_of(quadratic(), o);
  CHECK(msg.rfind("tune.algorithm = LN_COBYLAA: unknown NLopt algorithm; valid names: ", 0) == 0);
  for (const auto& name : obstab::tune::algorithm_names()) CHECK(msg.find(name) != std::string::npos);
  CHECK(msg.find("LN_SBPLX") != std::string::npos);
  CHECK(msg.find("GN_DIRECT_L") != std::string::npos);
  o.algorithm = "NLOPT_LN_COBYLA";  // the C prefix is accepted
  CHECK_NOTHROW(solve(quadratic(), o));
}

TEST_CASE("an algorithm without constraint support is rejected for a constrained problem", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.algorithm = "LN_SBPLX";
  const std::string msg = error_of(constrained(), o);
  CHECK(msg.rfind("tune.algorithm = LN_SBPLX: does not accept inequality constraints (1 given); use one of ",
                  0) == 0);
  CHECK(msg.find("LN_COBYLA") != std::string::npos);
  const auto names = obstab::tune::constrained_algorithm_names();
  CHECK(std::find(names.begin(), names.end(), "LN_COBYLA") != names.end());
  CHECK(std::find(names.begin(), names.end(), "LN_SBPLX") == names.end());
}

TEST_CASE("options validation names the field and the rule", "[tune][tuner]") {
  TunerOptions o;
  CHECK(o.validate().empty());
  o.max_evaluations = 1;
  CHECK(o.validate() == "tune.max_evaluations = 1: must be >= 2");
  o = TunerOptions{};
  o.xtol_rel = -1;
  CHECK(o.validate() == "tune.xtol_rel = -1: must be >= 0");
  o = TunerOptions{};
  o.global_fraction = 1.0;
  CHECK(o.validate() == "tune.global_fraction = 1: must be in (0, 1)");
}

TEST_CASE("a stochastic run is reproducible for a given seed", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.algorithm = "GN_CRS2_LM";
  o.max_evaluations = 300;
  o.seed = 7;
  const Summary a = solve(rosenbrock(), o);
  const Summary b = solve(rosenbrock(), o);
  CHECK(a.params == b.params);  // bit-identical
  CHECK(a.objective == b.objective);
  CHECK(a.evaluations == b.evaluations);
  o.seed = 8;
  const Summary c = solve(rosenbrock(), o);
  CHECK(c.params != a.params);
}

TEST_CASE("the evaluation budget is respected and the start point is never lost", "[tune][tuner]") {
  TunerOptions o = quiet_options();
  o.max_evaluations = 2;
  const Summary s = solve(quadratic(), o);
  CHECK(s.evaluations == 2);
  CHECK(s.nlopt_result == "MAXEVAL_REACHED");
  CHECK(s.objective <= s.start_objective);
  CHECK(s.start.at("a") == 0.9);
  o.max_evaluations = 40;
  o.global_search = true;  // the two phases share the budget
  CHECK(solve(quadratic(), o).evaluations <= 40);
}

TEST_CASE("progress lines go to the given stream unless quiet", "[tune][tuner]") {
  std::ostringstream os;
  TunerOptions o;
  o.progress_stream = &os;
  o.progress_after_seconds = 0.0;  // print from the first evaluation on
  o.progress_interval_seconds = 1e-9;
  const Summary s = solve(quadratic(), o);
  const std::string text = os.str();
  CHECK(text.rfind("tune: 1 evaluations, best ", 0) == 0);
  CHECK(text.find(std::to_string(s.evaluations) + " evaluations") != std::string::npos);
  std::ostringstream silent;
  o.progress_stream = &silent;
  o.quiet = true;
  solve(quadratic(), o);
  CHECK(silent.str().empty());
  // Default: nothing for runs shorter than progress_after_seconds (1 s).
  std::ostringstream fast;
  TunerOptions d;
  d.progress_stream = &fast;
  solve(quadratic(), d);
  CHECK(fast.str().empty());
}

TEST_CASE("the summary reports print the result, parameters and constraints", "[tune][tuner]") {
  const Summary s = solve(constrained(), quiet_options());
  const std::string brief = s.BriefReport();
  CHECK(brief.find("LN_COBYLA: " + s.nlopt_result) == 0);
  CHECK(brief.find("x=0.5") != std::string::npos);
  const std::string full = s.FullReport();
  CHECK(full.find("x_plus_y_at_least_1") != std::string::npos);
  CHECK(full.find("feasible:    yes") != std::string::npos);
}

TEST_CASE("minimising the spectral abscissa of a 2x2 companion matrix finds the double pole",
          "[tune][tuner]") {
  // A = [0 1; -k1 -k2]: s^2 + k2 s + k1. For fixed k1 the abscissa is smallest at k2 = 2 sqrt(k1)
  // (double pole at -sqrt(k1)), so over k1 in [1, 4], k2 in [0.5, 5] the optimum is k1 = 4,
  // k2 = 4, abscissa -2. The minimum sits on a kink (non-smooth): the derivative-free default.
  Problem p;
  p.parameters = {{"k1", 1.0, 4.0, 1.5}, {"k2", 0.5, 5.0, 1.0}};
  p.objective = [](const Values& v) {
    Eigen::Matrix2d A;
    A << 0.0, 1.0, -v.at("k1"), -v.at("k2");
    return Eigen::EigenSolver<Eigen::Matrix2d>(A, false).eigenvalues().real().maxCoeff();
  };
  TunerOptions o = quiet_options();
  o.global_search = true;
  o.max_evaluations = 3000;
  o.xtol_rel = 1e-12;
  const Summary s = solve(p, o);
  INFO(s.FullReport());
  // Near the double pole the abscissa moves like sqrt(delta k): 1e-3 in the objective
  // corresponds to ~1e-6 in k, which the search resolves.
  CHECK(s.objective == Approx(-2.0).margin(1e-3));
  CHECK(s.params.at("k1") == Approx(4.0).margin(1e-3));
  CHECK(s.params.at("k2") == Approx(4.0).margin(1e-2));
}

TEST_CASE("a constraint value of -inf counts as satisfied, NaN as violated", "[tune][tuner]") {
  Problem p = quadratic();
  p.constraints.push_back(
      {"always_met", [](const Values&) { return -std::numeric_limits<double>::infinity(); }});
  const Summary s = solve(p, quiet_options());
  CHECK(s.feasible);
  CHECK(s.objective == Approx(2.0).margin(1e-6));  // COBYLA: 1e-6 with the default xtol 1e-6
  Problem q = quadratic();
  q.constraints.push_back({"undefined", [](const Values&) { return std::nan(""); }});
  const Summary t = solve(q, quiet_options());
  CHECK_FALSE(t.feasible);
}
