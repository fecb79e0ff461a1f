#include "obstab/tune/im_problems.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"

using obstab::im::ObserverMethod;
using obstab::im::ObserverOptions;
using ImPlant =
    obstab::im::AnalysisSetup;  // motor, speed adaptation, rotor flux (the observer is set per test)
using Catch::Matchers::Contains;
using obstab::tune::ImTuningOptions;
using obstab::tune::TunerOptions;

namespace {

// The setup with the observer design o.
ImPlant with(ImPlant plant, const ObserverOptions& o) {
  plant.observer = o;
  return plant;
}

// Independent of tune::im_margins / im_map_spectrum: the im module's own analyses, as the
// `obstab im bode --loop` and `obstab im map` commands run them.
//  - worst phase margin: im::analyze_speed_loop at every grid speed with w_e != 0 (its margins
//    use max(2000, w.size()) log-spaced points over [w.front(), w.back()]);
//  - map: im::stability_map over the speed x slip grid, points with w_e = 0 left out.
struct Analysis {
  double worst_pm = std::numeric_limits<double>::infinity();
  double worst_pm_speed = 0;
  double map_max_real = -std::numeric_limits<double>::infinity();
  int map_unstable = 0, map_points = 0;
};

Analysis analyse(const ImPlant& plant, const ObserverOptions& obs, const ImTuningOptions& o) {
  Analysis a;
  const auto w = obstab::core::logspace(o.w_min, o.w_max, o.frequency_points);
  for (const double rpm : obstab::core::linspace(o.speed_rpm_min, o.speed_rpm_max, o.speed_points)) {
    obstab::im::OperatingPoint op;
    op.omega_r = plant.motor.rpm_to_electrical(rpm);
    op.omega_slip = o.slip;
    op.rotor_flux = plant.rotor_flux;
    if (std::abs(op.omega_e()) <= 1e-9) continue;
    const auto s = obstab::im::analyze_speed_loop(plant.motor, obs, plant.speed, op, w);
    if (s.margins.phase_margin_deg < a.worst_pm) {
      a.worst_pm = s.margins.phase_margin_deg;
      a.worst_pm_speed = rpm;
    }
  }
  obstab::im::MapOptions grid;
  grid.speed_rpm_min = o.speed_rpm_min;
  grid.speed_rpm_max = o.speed_rpm_max;
  grid.speed_points = o.speed_points;
  grid.slip_min = o.slip_min;
  grid.slip_max = o.slip_max;
  grid.slip_points = o.slip_points;
  const auto map = obstab::im::stability_map(plant.motor, obs, plant.speed, plant.rotor_flux, grid);
  for (std::size_t i = 0; i < map.p1.size(); ++i)
    for (std::size_t j = 0; j < map.p2.size(); ++j) {
      if (std::abs(plant.motor.rpm_to_electrical(map.p1[i]) + map.p2[j]) <= 1e-9) continue;  // omega_e = 0
      ++a.map_points;
      a.map_max_real = std::max(a.map_max_real, map.max_real_part(static_cast<Eigen::Index>(i),
                                                                  static_cast<Eigen::Index>(j)));
      a.map_unstable += map.at(i, j) == obstab::core::Verdict::stable ? 0 : 1;
    }
  return a;
}

TunerOptions fast() {
  TunerOptions t;
  t.quiet = true;
  t.max_evaluations = 200;
  t.xtol_rel = 1e-4;
  t.ftol_rel = 1e-7;
  return t;
}

}  // namespace

TEST_CASE("the IM tuning grids leave out the w_e = 0 points", "[tune][im]") {
  const obstab::im::MotorParameters motor;
  ImTuningOptions o;  // -1800..1800 r/min x 25 (step 150 r/min, 0 included), slip 0; map slip -30..30 x 13
  const auto g = obstab::tune::im_grid(motor, o);
  CHECK(g.margin_speeds_rpm.size() == 24);
  CHECK(g.excluded_margin_points == 1);
  CHECK(g.map_points.size() == 25u * 13u - 1u);  // only (0 r/min, 0 rad/s) has w_e = 0
  CHECK(g.excluded_map_points == 1);
  CHECK(std::find(g.margin_speeds_rpm.begin(), g.margin_speeds_rpm.end(), 0.0) == g.margin_speeds_rpm.end());
  // At a slip of 10 rad/s the w_e = 0 speed (-10 rad/s electrical = -47.7 r/min) is not on the grid.
  o.slip = 10.0;
  CHECK(obstab::tune::im_grid(motor, o).margin_speeds_rpm.size() == 25);
}

TEST_CASE("the IM problem's objective and constraint equal the im module's margins and map", "[tune][im]") {
  // Property over a few designs of both methods, not only the paper's: the tuner's functions are
  // the analysis layer's numbers.
  const ImPlant plant;
  ImTuningOptions o;
  o.speed_points = 13;
  o.slip_points = 7;
  for (const ObserverMethod method : {ObserverMethod::proposed, ObserverMethod::conventional}) {
    o.method = method;
    ObserverOptions base;
    const auto problem = obstab::tune::make_im_problem(with(plant, base), o);
    const std::vector<obstab::tune::Values> samples =
        method == ObserverMethod::proposed
            ? std::vector<obstab::tune::Values>{{{"zeta", 1.0}, {"wn_min", 62.83}, {"wn_factor", 1.0}},
                                                {{"zeta", 0.5}, {"wn_min", 20.0}, {"wn_factor", 2.5}},
                                                {{"zeta", 2.2}, {"wn_min", 300.0}, {"wn_factor", 0.4}}}
            : std::vector<obstab::tune::Values>{{{"k", 0.7}}, {{"k", 1.3}}, {{"k", 2.4}}};
    for (const auto& v : samples) {
      ObserverOptions obs = obstab::tune::apply_im_values(base, v);
      obs.method = method;
      const Analysis a = analyse(plant, obs, o);
      INFO(obstab::im::to_string(method) << " design " << v.begin()->first << " = " << v.begin()->second);
      // Same arithmetic on both sides (same loop function, same core::margins grid): 1e-12 is round-off room.
      CHECK(problem.problem.objective(v) == Approx(a.worst_pm).epsilon(1e-12));
      CHECK(problem.margins(v).p_at_worst_phase_margin == a.worst_pm_speed);
      REQUIRE(problem.problem.constraints.size() == 1);
      CHECK(problem.problem.constraints[0].name == "map_stability");
      // The map: the problem's fixed-size hqr (core::eigenvalues<5>) against im::stability_map's
      // solver: equal to ~eps ||A|| cond(lambda) / |lambda|, 1e-10 relative.
      CHECK(problem.problem.constraints[0].function(v) ==
            Approx(a.map_max_real + o.sigma_min).epsilon(1e-10));
      CHECK(problem.map(v).points == a.map_points);
    }
  }
}

TEST_CASE("tuning the proposed gains raises the worst phase margin and keeps the map stable", "[tune][im]") {
  const ImPlant plant;
  const ObserverOptions paper;  // proposed, zeta = 1, wn_min = 2 pi 10 Hz, wn_factor = 1
  const ImTuningOptions o;      // defaults of `obstab tune im`
  const auto r = obstab::tune::tune_im(with(plant, paper), o, fast());
  const Analysis tuned = analyse(plant, r.tuned, o);
  const Analysis base = analyse(plant, paper, o);
  INFO(r.summary.FullReport());
  CHECK(r.summary.feasible);
  CHECK(r.summary.objective == Approx(tuned.worst_pm).epsilon(1e-12));
  CHECK(r.baseline_objective == Approx(base.worst_pm).epsilon(1e-12));
  CHECK(r.summary.objective >= r.baseline_objective);
  // The constraint holds by the map's own verdict, with the sigma_min margin.
  CHECK(tuned.map_unstable == 0);
  CHECK(tuned.map_max_real <= -o.sigma_min + 1e-9);
  CHECK(r.tuned.method == ObserverMethod::proposed);
  for (const auto& name : {"zeta", "wn_min", "wn_factor"}) {
    const auto b = obstab::tune::default_im_bounds().at(name);
    CHECK(r.summary.params.at(name) >= b.first);
    CHECK(r.summary.params.at(name) <= b.second);
  }
}

TEST_CASE("tuning the conventional k on a motoring-only map is feasible and no worse than k = 1.3",
          "[tune][im]") {
  // On a map that includes regenerating points the conventional gains are unstable for every k
  // in the bounds (the band between w_e = 0 and w_c = 0.533 k w_r, (13)); motoring only:
  const ImPlant plant;
  ObserverOptions paper;
  paper.method = ObserverMethod::conventional;  // k = 1.3 (paper's experiments)
  ImTuningOptions o;
  o.method = ObserverMethod::conventional;
  o.speed_rpm_min = 100;
  o.speed_rpm_max = 1800;
  o.speed_points = 18;
  o.slip = 5.0;
  o.slip_min = 0.0;
  o.slip_max = 30.0;
  o.slip_points = 7;
  const auto r = obstab::tune::tune_im(with(plant, paper), o, fast());
  INFO(r.summary.FullReport());
  const Analysis tuned = analyse(plant, r.tuned, o);
  CHECK(r.summary.params.size() == 1);
  CHECK(r.summary.feasible);
  CHECK(r.summary.objective == Approx(tuned.worst_pm).epsilon(1e-12));
  CHECK(r.summary.objective >= r.baseline_objective);
  CHECK(tuned.map_unstable == 0);
}

TEST_CASE("the default map makes every conventional k infeasible and the tuner says so", "[tune][im]") {
  const ImPlant plant;
  ObserverOptions paper;
  ImTuningOptions o;  // default grid: 150 r/min x 5 rad/s steps. At 150 r/min (w_r = 31.4 rad/s) (13)
  o.method = ObserverMethod::conventional;  // fails for slips in (-w_r, 0.533 k w_r - w_r), which holds
  // grid slips -30 ... for every k >= 0.5. (A coarser grid can miss the band: 300 r/min x 10 rad/s
  // is "stable" for k < 0.98.)
  auto t = fast();
  t.max_evaluations = 40;
  const auto r = obstab::tune::tune_im(with(plant, paper), o, t);
  CHECK_FALSE(r.baseline_feasible);
  CHECK_FALSE(r.summary.feasible);
  CHECK_THAT(r.summary.message, Contains("no feasible point"));
  CHECK(analyse(plant, r.tuned, o).map_unstable > 0);
}

TEST_CASE("IM tuning input errors name the key, the value and the rule", "[tune][im]") {
  const ImPlant plant;
  const ObserverOptions paper;
  auto message = [&](const ImTuningOptions& o) {
    try {
      obstab::tune::make_im_problem(with(plant, paper), o);
    } catch (const obstab::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ImTuningOptions o;
  o.params = {"alpha"};
  CHECK_THAT(message(o), Contains("tune.params = alpha: not a parameter of the proposed gains; valid names: "
                                  "zeta, wn_min, wn_factor"));
  o.params = {"k"};
  CHECK_THAT(message(o), Contains("tune.params = k: not a parameter of the proposed gains"));
  o.params = {"zeta", "zeta"};
  CHECK_THAT(message(o), Contains("tune.params = zeta: given twice"));
  o = {};
  o.bounds["zeta"] = {2.0, 1.0};
  CHECK_THAT(message(o), Contains("tune.bounds.zeta = [2, 1]: must be finite with lower < upper"));
  o.bounds["zeta"] = {2.0, 3.0};  // the paper's zeta = 1 is the start
  CHECK_THAT(message(o), Contains("zeta"));
  CHECK_THAT(message(o), Contains("start"));
  o.bounds["zeta"] = {-1.0, 3.0};
  CHECK_THAT(message(o),
             Contains("tune.bounds.zeta = [-1, 3]: im.observer.zeta = -1: must be finite and > 0"));
  o = {};
  o.method = ObserverMethod::poles;
  CHECK_THAT(message(o), Contains("tune.im.method = poles: must be proposed or conventional"));
  o = {};
  o.speed_rpm_min = o.speed_rpm_max = 0.0;
  o.speed_points = 1;
  CHECK_THAT(message(o), Contains("every speed has omega_e = 0"));
  o = {};
  o.sigma_min = -1.0;
  CHECK_THAT(message(o), Contains("tune.im.sigma_min = -1: must be finite and >= 0"));
  o = {};
  o.w_min = 0.0;
  CHECK_THAT(message(o), Contains("tune.im.frequency_range = [0, 10000]"));
  o = {};
  o.slip = std::nan("");
  CHECK_THAT(message(o), Contains("tune.im.slip = nan: must be finite"));
}

TEST_CASE("the IM parameter names map onto the observer options and back", "[tune][im]") {
  ObserverOptions base;
  const auto o =
      obstab::tune::apply_im_values(base, {{"zeta", 0.7}, {"wn_min", 40.0}, {"wn_factor", 1.5}, {"k", 2.0}});
  CHECK(o.zeta == 0.7);
  CHECK(o.wn_min == 40.0);
  CHECK(o.wn_factor == 1.5);
  CHECK(o.k == 2.0);
  const auto v = obstab::tune::im_values(o, {"zeta", "wn_factor"});
  CHECK(v.size() == 2);
  CHECK(v.at("wn_factor") == 1.5);
  CHECK_THROWS_AS(obstab::tune::apply_im_values(base, {{"nope", 1.0}}), obstab::InputError);
  CHECK(obstab::tune::im_parameter_names(ObserverMethod::conventional) == std::vector<std::string>{"k"});
}
