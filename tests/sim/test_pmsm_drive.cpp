// Properties of the PMSM plant, controller and their assembly (pmsm_drive.hpp). The paper's
// scenarios are in test_pmsm_drive_scenarios.cpp.
#include "obstab/sim/pmsm_drive.hpp"

#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "obstab/error.hpp"
#include "obstab/pmsm/motor.hpp"

using namespace obstab::sim;
using obstab::pmsm::MotorParameters;

namespace {
Eigen::Vector2d rot(double a, const Eigen::Vector2d& x) {
  return {std::cos(a) * x(0) - std::sin(a) * x(1), std::sin(a) * x(0) + std::cos(a) * x(1)};
}
}  // namespace

TEST_CASE("plant flux derivative vanishes at the steady-state voltage of any operating point",
          "[sim][pmsm_drive]") {
  // u_s = R_s i_s + omega_m J psi_s (1) with psi_s' = 0, rotated to stationary coordinates.
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(-1, 1);
  PmsmPlantParameters p;
  PmsmPlant plant(p);
  const MotorParameters& m = p.motor;
  for (int n = 0; n < 50; ++n) {
    const Eigen::Vector2d i(5 * u(rng), 8 * u(rng));
    const Eigen::Vector2d psi = obstab::pmsm::stator_flux(m, i);
    const double omega = 500 * u(rng), theta = 10 * u(rng);
    PmsmPlant::State x;
    x << psi, omega, theta;
    const Eigen::Vector2d u_dq = m.R_s * i + omega * Eigen::Vector2d(-psi(1), psi(0));
    const PmsmPlant::State dx = plant.derivative(0.0, x, rot(theta, u_dq));
    // Closed forms evaluated in two ways: roundoff of |u| ~ 300 V terms, 1e-11 absolute.
    CHECK(std::abs(dx(0)) < 1e-11);
    CHECK(std::abs(dx(1)) < 1e-11);
    CHECK(dx(3) == omega);
    // Mechanics: omega_m' = p (T_e - T_L) / J with (3) from pmsm/motor.hpp (T_L = 0 here).
    const double T_e = obstab::pmsm::electromagnetic_torque(m, psi, i);
    CHECK(plant.torque(x) == Approx(T_e).epsilon(1e-12));
    CHECK(dx(2) == Approx(m.pole_pairs * T_e / m.J).epsilon(1e-12));
    // Measurement: the rotor-frame current rotated by theta_m.
    CHECK((plant.measure(0.0, x).i_s_stator - rot(theta, i)).norm() < 1e-12);
  }
}

TEST_CASE("plant holds load and resistance steps from the sampling instant and can impose the speed",
          "[sim][pmsm_drive]") {
  PmsmPlantParameters p;
  p.load_torque = StepProfile(0.0, {{1.0, 14.0}});
  p.R_s_added = StepProfile(0.0, {{2.0, 1.0}});
  p.speed_imposed = true;
  p.imposed_speed = StepProfile(100.0);
  PmsmPlant plant(p);
  PmsmPlant::State x = plant.initial_state(0.3);
  CHECK(x(2) == 100.0);
  plant.begin_interval(0.9998);
  const Eigen::Vector2d u(0, 0);
  CHECK(plant.derivative(1.0, x, u)(2) == 0.0);  // imposed speed: no mechanics
  CHECK(plant.derivative(1.0, x, u)(3) == 100.0);
  plant.begin_interval(2.0);
  // Zero current, zero voltage, R_s + 1 Ohm: psi' = -omega J psi only.
  CHECK(plant.derivative(2.0, x, u)(1) == Approx(-100.0 * p.motor.psi_pm).epsilon(1e-14));
  CHECK(plant.R_s(2.0) == p.motor.R_s + 1.0);
  CHECK(plant.load_torque(1.5) == 14.0);
}

TEST_CASE("the inverter limit holds the voltage vector inside U_dc / sqrt(3) and is reached",
          "[sim][pmsm_drive]") {
  // Flux-adaptation set-up with a 200 V DC link: at 0.5 p.u. the back-emf (~128 V) exceeds the
  // 115.5 V limit, so the limit must be active during the acceleration.
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.controller.control.U_dc = 200.0;
  PmsmPlant plant(sim.plant);
  PmsmController controller(sim.controller);
  SampledDrive<PmsmPlant, PmsmController> drive(plant, controller, plant.initial_state(),
                                                Eigen::Vector2d::Zero(), sim.sampling);
  double u_max = 0;
  drive.run_until(0.8, [&](double, const PmsmPlant::State&, const Eigen::Vector2d& u) {
    u_max = std::max(u_max, u.norm());
  });
  const double limit = 200.0 / std::sqrt(3.0);
  CHECK(u_max <= limit * (1 + 1e-12));
  CHECK(u_max >= limit * (1 - 1e-9));
}

TEST_CASE("adaptation moves the estimate, never the plant's parameters", "[sim][pmsm_drive]") {
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::resistance_adaptation);
  sim.t_end = 1.5;
  PmsmPlant plant(sim.plant);
  PmsmController controller(sim.controller);
  SampledDrive<PmsmPlant, PmsmController> drive(plant, controller, plant.initial_state(),
                                                Eigen::Vector2d::Zero(), sim.sampling);
  drive.run_until(sim.t_end);
  CHECK(plant.parameters().motor.R_s == sim.plant.motor.R_s);
  CHECK(plant.parameters().motor.psi_pm == sim.plant.motor.psi_pm);
  CHECK(controller.parameters().motor.R_s == sim.controller.motor.R_s);  // initial estimate kept
  // The estimate did move (by more than 10 % of R_s here: from -15 % to about -2 %).
  CHECK(controller.signals().R_s_est - sim.controller.motor.R_s > 0.1 * sim.plant.motor.R_s);
  const TimeSeries ts = simulate_pmsm(sim);
  for (std::size_t r = 0; r < ts.rows(); r += 97) CHECK(ts.at(r, "R_s") == sim.plant.motor.R_s);
}

TEST_CASE("one RK4 step per sampling period matches sixteen sub-steps", "[sim][pmsm_drive]") {
  // The voltage is constant over a sampling period and the plant's time constants (L/R ~ 10 ms,
  // 1/omega_m >= 4 ms) are long against T_s = 200 us, so a single RK4 step is accurate: the
  // trajectories of the whole closed loop (load step, R_s adaptation) differ by less than
  // 1e-6 rad/s in speed and 1e-7 Ohm in the estimate (measured: ~1e-8 and ~1e-10).
  PmsmSimulation a = pmsm_scenario(PmsmScenario::resistance_adaptation);
  a.t_end = 1.3;
  REQUIRE(a.sampling.substeps == 1);
  PmsmSimulation b = a;
  b.sampling.substeps = 16;
  const TimeSeries ta = simulate_pmsm(a), tb = simulate_pmsm(b);
  REQUIRE(ta.rows() == tb.rows());
  double d_omega = 0, d_R = 0;
  for (std::size_t r = 0; r < ta.rows(); ++r) {
    d_omega = std::max(d_omega, std::abs(ta.at(r, "omega_m") - tb.at(r, "omega_m")));
    d_R = std::max(d_R, std::abs(ta.at(r, "R_s_est") - tb.at(r, "R_s_est")));
  }
  CHECK(d_omega < 1e-6);
  CHECK(d_R < 1e-7);
}

TEST_CASE("time series has the documented columns and one row per sample", "[sim][pmsm_drive]") {
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.t_end = 0.01;
  sim.sampling.record_every = 5;
  const TimeSeries ts = simulate_pmsm(sim);
  const std::vector<std::string> expected{"t",           "omega_m",    "omega_m_est", "omega_m_ref",
                                          "theta_m_err", "T_L",        "T_e",         "T_e_est",
                                          "psi_pm",      "psi_pm_est", "R_s",         "R_s_est",
                                          "eps",         "omega_eps",  "i_d",         "i_q"};
  CHECK(ts.column_names() == expected);
  CHECK(ts.rows() == 10);  // 50 samples, every 5th
  CHECK(ts.at(1, "t") == Approx(1e-3).epsilon(1e-12));
  CHECK(ts.at(0, "psi_pm_est") == Approx(1.15 * 0.545).epsilon(1e-15));
}

TEST_CASE("drive set-up validation names the key, value and rule", "[sim][pmsm_drive]") {
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.controller.control.U_dc = -1;
  CHECK(sim.validate() == "sim.pmsm.U_dc = -1: must be > 0 and finite (V)");
  CHECK_THROWS_AS(simulate_pmsm(sim), obstab::InputError);
  sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.controller.motor.L_q = sim.controller.motor.L_d;
  CHECK_THAT(sim.validate(), Catch::StartsWith("pmsm.L_q = 0.036: must differ from pmsm.L_d"));
  sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.controller.sampling_period = 1e-4;
  CHECK(sim.validate() == "controller sampling_period = 0.0001: must equal the drive's 0.0002 (s)");
  sim = pmsm_scenario(PmsmScenario::flux_adaptation);
  sim.plant.R_s_added = StepProfile(0.0, {{1.0, -5.0}});
  CHECK(sim.validate() == "sim.pmsm.R_s_added = -5: R_s + R_s_added must stay > 0 (Ohm)");
  CHECK_THROWS_WITH(parse_pmsm_scenario("fig7"),
                    "scenario = fig7: must be flux-adaptation, resistance-adaptation or resistance-error");
  CHECK(parse_pmsm_scenario("resistance-error") == PmsmScenario::resistance_error);
}
