#include "obstab/sim/pmsm_validation.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include "obstab/error.hpp"
#include "obstab/pmsm/linear_models.hpp"

using obstab::pmsm::Loop;
using namespace obstab::sim;

namespace {
PmsmValidationResult run(Loop loop, double speed_pu, double current_pu = 1.0, int torque_sign = 1) {
  PmsmValidationOptions o;
  o.loop = loop;
  o.speed_pu = speed_pu;
  o.current_pu = current_pu;
  o.torque_sign = torque_sign;
  o.points = 101;
  return validate_pmsm_small_signal({}, {}, o);
}
}  // namespace

TEST_CASE("nonlinear error trajectories match exp(A t) x0 of (38) with an error of second order",
          "[sim][pmsm_validation]") {
  // Flux loop at speeds where (38) is stable, both signs of speed and torque, partial load.
  // Measured: orders 2.000 to 2.001, relative errors 4.5e-4 to 6e-4 at size 1e-3 p.u.
  for (const auto& [speed, current, sign] : {std::tuple{0.5, 1.0, 1},
                                             {1.0, 1.0, 1},
                                             {-0.5, 0.5, 1},
                                             {0.3, 1.0, -1},
                                             {1.5, 1.0, 1},
                                             {0.2, 0.0, 1}}) {
    CAPTURE(speed, current, sign);
    const auto r = run(Loop::flux, speed, current, sign);
    REQUIRE(r.integration_ok);
    CHECK_FALSE(r.linear_unstable);
    CHECK(r.cases.size() == 10);
    // Order 2 within the noise of a two-point estimate (the O(size^3) remainder): [1.9, 2.1].
    CHECK(r.min_error_order > 1.9);
    CHECK(r.max_error_order < 2.1);
    // Relative error O(size) = 1e-3 times an O(1) curvature factor.
    CHECK(r.max_relative_error < 5e-3);
    // The decay rates agree (the linear rate over the second half approaches the slowest mode).
    for (const auto& c : r.cases) CHECK(c.growth_nonlinear == Approx(c.growth_linear).epsilon(1e-2));
  }
}

TEST_CASE("nonlinear error trajectories match exp(A t) x0 of (39) with an error of second order",
          "[sim][pmsm_validation]") {
  // Resistance loop with HF injection inside (-omega_Delta, omega_Delta), including zero speed
  // where |omega_est| in (7) and (17) has a kink (it multiplies terms that vanish at the point,
  // so the error stays second order). Measured: orders 1.983 to 2.006, relative errors up to
  // 7.9e-3 (the omega_eps perturbation, whose sin(2 theta_m_err) nonlinearity is the largest).
  for (const auto& [speed, current] : {std::pair{0.0, 1.0}, {0.05, 1.0}, {-0.1, 1.0}, {0.1, 0.5}}) {
    CAPTURE(speed, current);
    const auto r = run(Loop::resistance, speed, current);
    REQUIRE(r.integration_ok);
    CHECK_FALSE(r.linear_unstable);
    CHECK(r.cases.size() == 12);
    CHECK(r.min_error_order > 1.9);
    CHECK(r.max_error_order < 2.1);
    CHECK(r.max_relative_error < 2e-2);
  }
}

TEST_CASE("at an operating point that (38) calls unstable both trajectories diverge",
          "[sim][pmsm_validation]") {
  // 0.02 p.u. at nominal current: below the 0.05 p.u. of Section IV-D. Spectral abscissa 0.1985
  // 1/s: the largest real part of the eigenvalues of the (38) matrix of pmsm::ClosedLoopBuilder
  // (Table I motor, Section V tuning) at 0.02 p.u., by Eigen's general solver (a second path:
  // the validation takes its eigenvalues from its own linearization); over the 5 s horizon every
  // perturbation grows 1.1 to 2.6 times in both.
  const auto r = run(Loop::flux, 0.02);
  REQUIRE(r.integration_ok);
  CHECK(r.linear_unstable);
  const Eigen::VectorXcd lambda =
      Eigen::EigenSolver<Eigen::MatrixXd>(obstab::pmsm::ClosedLoopBuilder(obstab::pmsm::AnalysisSetup{})(
                                              0.02),
                                          false)
          .eigenvalues();
  CHECK(r.spectral_abscissa == Approx(lambda.real().maxCoeff()).epsilon(1e-9));
  CHECK(lambda.real().maxCoeff() == Approx(0.1985).epsilon(1e-3));
  CHECK(r.all_grow_linear);
  CHECK(r.all_grow_nonlinear);
  CHECK(r.min_error_order > 1.9);
  CHECK(r.max_error_order < 2.1);
  for (const auto& c : r.cases) {
    CHECK(c.growth_linear > 0);
    CHECK(c.growth_nonlinear > 0);
  }
}

TEST_CASE("validation options are checked with the field named", "[sim][pmsm_validation]") {
  PmsmValidationOptions o;
  o.size = 0.5;
  CHECK(o.validate() == "sim::PmsmValidationOptions::size = 0.5: must be in [1e-06, 0.1] (p.u.)");
  CHECK_THROWS_AS(validate_pmsm_small_signal({}, {}, o), obstab::InputError);
  // A perturbation at the integrator's tolerance is refused (1e-308 would step the integrator to its
  // step limit); the bounds themselves are accepted.
  o.size = 1e-308;
  CHECK(o.validate() == "sim::PmsmValidationOptions::size = 1e-308: must be in [1e-06, 0.1] (p.u.)");
  o.size = 9.9e-7;
  CHECK(!o.validate().empty());
  o.size = 1e-6;
  CHECK(o.validate().empty());
  o.size = 0.1;
  CHECK(o.validate().empty());
  o = PmsmValidationOptions{};
  o.torque_sign = 0;
  CHECK(o.validate() == "sim::PmsmValidationOptions::torque_sign = 0: must be 1 or -1");
  o = PmsmValidationOptions{};
  o.current_pu = -1;
  CHECK(o.validate() == "sim::PmsmValidationOptions::current_pu = -1: must be finite and >= 0 (p.u.)");
}

#include <unsupported/Eigen/MatrixFunctions>

#include "obstab/pmsm/linear_models.hpp"
#include "obstab/sim/pmsm_drive.hpp"

namespace {
// The full sampled drive with the speed imposed at speed_pu and a constant torque reference
// (14 N m, MTPA), run to steady state; then the PM-flux estimate of one of two identical drives
// is lowered by delta psi_pm. Returns the largest deviation of the responses of psi_pm_err and
// theta_m_err (perturbed minus unperturbed drive) from exp(A t) x0 of (38), relative to the
// largest predicted value, over 0.2 s.
std::pair<double, double> full_drive_discrepancy(double speed_pu, double delta) {
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  const auto base = obstab::pmsm::base_values(sim.plant.motor);
  sim.controller.motor.psi_pm = sim.plant.motor.psi_pm;  // no initial error
  sim.plant.speed_imposed = true;
  sim.plant.imposed_speed = StepProfile(speed_pu * base.omega_B);
  sim.plant.load_torque = StepProfile(0.0);
  sim.controller.torque_control = true;
  sim.controller.torque_ref = StepProfile(14.0);
  PmsmPlant plant_a(sim.plant), plant_b(sim.plant);
  PmsmController ctrl_a(sim.controller), ctrl_b(sim.controller);
  SampledDrive<PmsmPlant, PmsmController> a(plant_a, ctrl_a, plant_a.initial_state(), Eigen::Vector2d::Zero(),
                                            sim.sampling);
  SampledDrive<PmsmPlant, PmsmController> b(plant_b, ctrl_b, plant_b.initial_state(), Eigen::Vector2d::Zero(),
                                            sim.sampling);
  a.run_until(0.5);
  b.run_until(0.5);
  const double psi_pm = sim.plant.motor.psi_pm;
  ctrl_b.set_psi_pm_est(ctrl_b.signals().psi_pm_est - delta * psi_pm);

  obstab::pmsm::AnalysisSetup setup;
  setup.motor = sim.plant.motor;
  setup.tuning = sim.controller.tuning;  // psi_schedule scheduled; g = 1 above 0.2 p.u.
  setup.current_pu = plant_a.current(a.state()).norm() / base.I_B;
  const Eigen::MatrixXd A = obstab::pmsm::ClosedLoopBuilder(setup)(speed_pu);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(5);
  x0(4) = delta * psi_pm;
  const double T_s = sim.sampling.sampling_period;
  const Eigen::MatrixXd Phi = (A * T_s).exp();
  // Errors at t_k as the recorder sees them (plant state and the controller's values at t_k).
  std::vector<double> psi_a, psi_b, th_a, th_b;
  auto recorder = [](const PmsmController& c, std::vector<double>& psi, std::vector<double>& th) {
    return [&c, &psi, &th, psi_pm = 0.545](double, const PmsmPlant::State& x, const Eigen::Vector2d&) {
      psi.push_back(psi_pm - c.signals().psi_pm_est);
      th.push_back(wrap_angle(x(3) - c.signals().theta_m_est));
    };
  };
  a.run_until(0.7, recorder(ctrl_a, psi_a, th_a));
  b.run_until(0.7, recorder(ctrl_b, psi_b, th_b));
  Eigen::VectorXd x = x0;
  double err_psi = 0, max_psi = 0, err_th = 0, max_th = 0;
  for (std::size_t k = 0; k < psi_a.size(); ++k, x = Phi * x) {
    err_psi = std::max(err_psi, std::abs(psi_b[k] - psi_a[k] - x(4)));
    err_th = std::max(err_th, std::abs(th_b[k] - th_a[k] - x(2)));
    max_psi = std::max(max_psi, std::abs(x(4)));
    max_th = std::max(max_th, std::abs(x(2)));
  }
  return {err_psi / max_psi, err_th / max_th};
}
}  // namespace

TEST_CASE("the full sampled drive at imposed speed follows (38) after a PM-flux estimate step",
          "[sim][pmsm_validation][pmsm_drive]") {
  // Measured relative discrepancies (psi_pm_err, theta_m_err): 0.3 p.u. 0.5 %, 1.5 %; 0.5 p.u.
  // 0.6 %, 2.6 % for perturbations of 0.2 %, 1 % and 2 % alike; 1.0 p.u. 0.5 %, 5.4 %. They do
  // not shrink with the perturbation, so they are not nonlinearity: they are the discrete-time
  // implementation (forward-Euler observer, omega_m T_s = 0.05 rad at 0.5 p.u., one-sample delay)
  // and the current control, which keeps the current in estimated coordinates whereas (38) holds
  // it in rotor coordinates; hence the growth with speed.
  const auto [psi_small, th_small] = full_drive_discrepancy(0.5, 0.002);
  const auto [psi_large, th_large] = full_drive_discrepancy(0.5, 0.02);
  CHECK(psi_small < 0.02);
  CHECK(th_small < 0.06);
  CHECK(psi_large == Approx(psi_small).epsilon(0.2));
  CHECK(th_large == Approx(th_small).epsilon(0.2));
  const auto [psi_fast, th_fast] = full_drive_discrepancy(1.0, 0.01);
  CHECK(psi_fast < 0.02);
  CHECK(th_fast < 0.12);
  CHECK(th_fast > th_small);  // grows with omega_m T_s
}
