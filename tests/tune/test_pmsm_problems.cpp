#include "obstab/tune/pmsm_problems.hpp"

#include <catch2/catch.hpp>

#include <cmath>

#include "obstab/core/eigen.hpp"
#include "obstab/error.hpp"

using obstab::pmsm::Loop;
using obstab::tune::PmsmTuningOptions;
using obstab::tune::TunerOptions;
using obstab::tune::Values;

namespace {

// Independent of tune::pmsm_spectrum: the analysis layer's dynamic-size matrix of (38) / (39)
// (ClosedLoopBuilder::operator()) and core::spectral_abscissa / core::poles at every grid point.
struct Worst {
  double abscissa = -INFINITY;
  double damping = INFINITY;
};
Worst analysis_worst(const obstab::pmsm::ObserverTuning& tuning, const PmsmTuningOptions& o) {
  const auto grid = obstab::tune::pmsm_grid(tuning, o);
  Worst w;
  for (const double current : grid.currents_pu) {
    obstab::pmsm::AnalysisSetup setup;
    setup.tuning = tuning;
    setup.current_pu = current;
    setup.torque_sign = o.torque_sign;
    setup.loop = o.loop;
    const obstab::pmsm::ClosedLoopBuilder builder(setup);
    for (const double speed : grid.speeds_pu) {
      const Eigen::MatrixXd A = builder(speed);
      w.abscissa = std::max(w.abscissa, obstab::core::spectral_abscissa(A));
      for (const auto& p : obstab::core::poles(A)) w.damping = std::min(w.damping, p.damping);
    }
  }
  return w;
}

TunerOptions fast() {
  TunerOptions t;
  t.quiet = true;
  t.max_evaluations = 300;
  t.xtol_rel = 1e-4;
  t.ftol_rel = 1e-7;
  return t;
}

}  // namespace

TEST_CASE("the flux-loop grid keeps the speeds where the PM-flux adaptation is active", "[tune][pmsm]") {
  const obstab::pmsm::ObserverTuning paper;
  PmsmTuningOptions o;  // -1..1 p.u., 201 points
  const auto g = obstab::tune::pmsm_grid(paper, o);
  // linspace(-1, 1, 201) has step 0.01: |w| >= 0.13 keeps 2 x 88 points, including +-0.13.
  CHECK(g.speeds_pu.size() == 176);
  CHECK(g.currents_pu == std::vector<double>{1.0});
  for (const double w : g.speeds_pu) CHECK(std::abs(w) >= 0.13 - 1e-12);
  CHECK(std::count_if(g.speeds_pu.begin(), g.speeds_pu.end(),
                      [](double w) { return std::abs(std::abs(w) - 0.13) < 1e-12; }) == 2);
  o.loop = Loop::resistance;
  const auto r = obstab::tune::pmsm_grid(paper, o);
  CHECK(r.speeds_pu.size() == 25);  // -0.12 .. 0.12: the open interval (-w_Delta, w_Delta)
  CHECK(r.currents_pu.size() == 15);
  CHECK(r.currents_pu.front() == Approx(0.1));
  CHECK(r.currents_pu.back() == Approx(1.5));
}

TEST_CASE("the flux-loop objective equals the analysis layer's worst abscissa, paper and tuned",
          "[tune][pmsm]") {
  const obstab::pmsm::MotorParameters motor;
  const obstab::pmsm::ObserverTuning paper;
  PmsmTuningOptions o;
  o.speed_points = 81;  // step 0.025; keeps the test fast
  const auto r = obstab::tune::tune_pmsm(motor, paper, o, fast());
  INFO(r.summary.FullReport());
  // The paper's gains (the start point and the baseline).
  const Worst base = analysis_worst(paper, o);
  // The same matrices through two eigen solvers (the objective's fixed-size hqr, the analysis
  // layer's warm-started hqr on the loci): agreement to round-off, ~eps ||A|| cond(lambda) / |lambda|
  // with ||A|| ~ 1e4 1/s here: 1e-10 relative.
  CHECK(r.baseline_objective == Approx(base.abscissa).epsilon(1e-10));
  CHECK(r.summary.start_objective == r.baseline_objective);
  CHECK(r.baseline.at("alpha_fo_pu") == 0.667);
  CHECK(r.baseline.at("k_psi_pu") == 0.2);
  CHECK(r.baseline_constraints.at("damping") == Approx(0.2 - base.damping).epsilon(1e-10));
  CHECK(base.abscissa < 0);  // paper 001: (38) stable above 0.05 p.u.
  // The tuned point: the reported objective and constraint are what the analysis computes.
  const Worst tuned = analysis_worst(r.tuned, o);
  CHECK(r.summary.objective == Approx(tuned.abscissa).epsilon(1e-10));
  CHECK(r.summary.constraints.at("damping") == Approx(0.2 - tuned.damping).epsilon(1e-10));
  CHECK(r.tuned.alpha_fo_pu == r.summary.params.at("alpha_fo_pu"));
  CHECK(r.tuned.k_psi_pu == r.summary.params.at("k_psi_pu"));
  CHECK(r.tuned.alpha_i_pu == paper.alpha_i_pu);  // untouched
  CHECK(r.summary.feasible);
  CHECK(tuned.damping >= 0.2 - 1e-9);
  // The paper's gains have min damping 0.12 < 0.2 (infeasible), so the tuned point need not beat
  // their abscissa by construction; it does, by a wide margin (about -14 vs -4.9 1/s).
  CHECK_FALSE(r.baseline_feasible);
  CHECK(r.summary.objective < r.baseline_objective);
}

TEST_CASE("the resistance-loop objective equals the analysis layer's worst abscissa", "[tune][pmsm]") {
  const obstab::pmsm::MotorParameters motor;
  const obstab::pmsm::ObserverTuning paper;
  PmsmTuningOptions o;
  o.loop = Loop::resistance;
  o.speed_points = 51;  // step 0.04: speeds -0.12 .. 0.12 (7 points)
  o.current_min_pu = 0.1;
  o.current_max_pu = 1.5;
  o.current_points = 5;
  o.zeta_min = NAN;  // unconstrained: LN_SBPLX
  const auto r = obstab::tune::tune_pmsm(motor, paper, o, fast());
  INFO(r.summary.FullReport());
  CHECK(r.summary.algorithm == "LN_SBPLX");
  CHECK(r.summary.constraints.empty());
  CHECK(r.grid.speeds_pu.size() == 7);
  CHECK(r.baseline_objective == Approx(analysis_worst(paper, o).abscissa).epsilon(1e-10));
  CHECK(r.summary.objective == Approx(analysis_worst(r.tuned, o).abscissa).epsilon(1e-10));
  CHECK(r.baseline_feasible);
  CHECK(r.summary.objective <= r.baseline_objective);  // the start is feasible: never worse
  CHECK(r.tuned.alpha_R_pu == r.summary.params.at("alpha_R_pu"));
  CHECK(r.tuned.alpha_fo_pu == paper.alpha_fo_pu);
}

TEST_CASE("PMSM tuning input errors name the parameter and the rule", "[tune][pmsm]") {
  const obstab::pmsm::MotorParameters motor;
  const obstab::pmsm::ObserverTuning paper;
  PmsmTuningOptions o;
  o.params = {"alpha_fo_pu", "L_d"};
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    "tune.params = L_d: unknown PMSM parameter; valid names: alpha_fo_pu, k_psi_pu, "
                    "alpha_i_pu, alpha_R_pu");
  o = PmsmTuningOptions{};
  o.bounds["alpha_fo_pu"] = {0.0, 2.0};
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    Catch::StartsWith("tune.bounds.alpha_fo_pu = [0, 2]: pmsm.observer.alpha_fo_pu = 0"));
  o.bounds["alpha_fo_pu"] = {0.8, 2.0};  // excludes the paper's 0.667 start
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    "tune.start.alpha_fo_pu = 0.667: must lie within the bounds [0.8, 2]");
  // Bounds of a parameter the problem does not tune: named, with the tuned ones.
  o = PmsmTuningOptions{};
  o.bounds["alpha_i_pu"] = {0.005, 0.5};
  CHECK_THROWS_WITH(
      obstab::tune::make_pmsm_problem(motor, paper, o),
      "tune.bounds.alpha_i_pu = [0.005, 0.5]: not a tuned parameter; tuned: alpha_fo_pu, k_psi_pu "
      "(the flux loop)");
  o.loop = obstab::pmsm::Loop::resistance;
  o.bounds = {{"alpha_fo_pu", {0.1, 3.0}}};
  CHECK_THROWS_WITH(
      obstab::tune::make_pmsm_problem(motor, paper, o),
      "tune.bounds.alpha_fo_pu = [0.1, 3]: not a tuned parameter; tuned: alpha_i_pu, alpha_R_pu "
      "(the resistance loop)");
  o = PmsmTuningOptions{};
  o.params = {"k_psi_pu"};
  o.bounds = {{"alpha_fo_pu", {0.1, 3.0}}};
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    "tune.bounds.alpha_fo_pu = [0.1, 3]: not a tuned parameter; tuned: k_psi_pu");
  o = PmsmTuningOptions{};
  o.speed_min_pu = -0.1;
  o.speed_max_pu = 0.1;
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    "tune.pmsm.speed = [-0.1, 0.1] x 201: no grid speed in the active region of the flux "
                    "loop (|w| >= omega_Delta = 0.13 p.u.)");
  o = PmsmTuningOptions{};
  o.zeta_min = 2.0;
  CHECK_THROWS_WITH(obstab::tune::make_pmsm_problem(motor, paper, o),
                    "tune.pmsm.zeta_min = 2: must be in [-1, 1] (or NaN to disable)");
}
