// Tests of include/obstab/pmsm/motor.hpp: Table I data, base values, (2), (3), MTPA.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "obstab/error.hpp"
#include "obstab/pmsm/motor.hpp"
#include "pmsm_test_util.hpp"

using namespace obstab::pmsm;

TEST_CASE("base values are those of Section V", "[pmsm][motor]") {
  const MotorParameters m;
  const BaseValues b = base_values(m);
  // Closed forms: 1e-15 relative.
  CHECK(b.U_B == Approx(std::sqrt(2.0 / 3.0) * 370.0).epsilon(1e-15));
  CHECK(b.I_B == Approx(std::sqrt(2.0) * 4.3).epsilon(1e-15));
  CHECK(b.omega_B == Approx(2.0 * obstab::pi<double> * 75.0).epsilon(1e-15));
  CHECK(b.psi_B == Approx(b.U_B / b.omega_B).epsilon(1e-15));
  CHECK(b.L_B * b.omega_B * b.I_B == Approx(b.U_B).epsilon(1e-14));
  CHECK(b.T_B == Approx(1.5 * 3 * b.psi_B * b.I_B).epsilon(1e-15));
  // Per-unit helpers round-trip.
  CHECK(b.speed_from_pu(b.speed_to_pu(123.4)) == Approx(123.4).epsilon(1e-15));
  CHECK(b.current_to_pu(b.I_B) == 1.0);
  CHECK(b.inductance_to_pu(b.inductance_from_pu(0.3)) == Approx(0.3).epsilon(1e-15));
}

TEST_CASE("torque (3) equals the reluctance-torque form", "[pmsm][motor]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> cur(-8.0, 8.0);
  for (int k = 0; k < 50; ++k) {
    const MotorParameters m = testing::random_motor(rng);
    const Eigen::Vector2d i{cur(rng), cur(rng)};
    const double expected = 1.5 * m.pole_pairs * (m.psi_pm * i(1) + (m.L_d - m.L_q) * i(0) * i(1));
    CHECK(electromagnetic_torque(m, stator_flux(m, i), i) == Approx(expected).epsilon(1e-12).margin(1e-12));
  }
}

TEST_CASE("MTPA current maximises the torque for its magnitude", "[pmsm][motor]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> cur(0.0, 12.0);
  for (int k = 0; k < 30; ++k) {
    const MotorParameters m = testing::random_motor(rng, k % 5 != 0);
    const double I = cur(rng);
    const Eigen::Vector2d i = mtpa_current(m, I, 1);
    CHECK(i.norm() == Approx(I).epsilon(1e-12).margin(1e-14));
    const double t_mtpa = electromagnetic_torque(m, stator_flux(m, i), i);
    // Every other current vector of the same magnitude gives less torque (fine angle grid; the
    // optimum is smooth, so the grid optimum is within 1e-9 relative below the true one).
    double best = -1e300;
    for (int j = 0; j <= 20000; ++j) {
      const double beta = obstab::pi<double> * j / 20000.0;  // angle from the d axis
      const Eigen::Vector2d v{I * std::cos(beta), I * std::sin(beta)};
      best = std::max(best, electromagnetic_torque(m, stator_flux(m, v), v));
    }
    CHECK(t_mtpa >= best - 1e-12 * (1 + std::abs(best)));
    CHECK(t_mtpa <= best + 1e-6 * (1 + std::abs(best)));
    if (!m.salient()) CHECK(i(0) == 0.0);
    if (m.L_d < m.L_q) CHECK(i(0) <= 0.0);  // IPM: negative d current
  }
}

TEST_CASE("negative torque sign mirrors i_q and the torque", "[pmsm][motor]") {
  const MotorParameters m;
  const OperatingPoint p = mtpa_operating_point(m, 0.3, 1.0, 1);
  const OperatingPoint n = mtpa_operating_point(m, 0.3, 1.0, -1);
  CHECK(n.i_s0(0) == p.i_s0(0));
  CHECK(n.i_s0(1) == -p.i_s0(1));
  CHECK(n.T_e0 == Approx(-p.T_e0).epsilon(1e-15));
  CHECK(p.T_e0 > 0);
  CHECK(p.current_pu == 1.0);
  CHECK(p.omega_m0 == Approx(0.3 * 2 * obstab::pi<double> * 75).epsilon(1e-15));
  CHECK(p.psi_s0(0) == Approx(m.L_d * p.i_s0(0) + m.psi_pm).epsilon(1e-15));
}

TEST_CASE("operating point from torque produces that torque", "[pmsm][motor]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> torque(-25.0, 25.0);
  const MotorParameters m;
  for (int k = 0; k < 20; ++k) {
    const double t = torque(rng);
    const OperatingPoint op = mtpa_operating_point_for_torque(m, -0.4, t);
    CHECK(op.T_e0 == Approx(t).epsilon(1e-11));  // bisection to 1e-13 in the current
    const Eigen::Vector2d i = mtpa_current(m, op.current_pu * base_values(m).I_B, t < 0 ? -1 : 1);
    CHECK((op.i_s0 - i).norm() < 1e-12);
  }
  CHECK(mtpa_operating_point_for_torque(m, 0.1, 0.0).current_pu == 0.0);
}

TEST_CASE("invalid motor data is rejected with key, value and rule", "[pmsm][motor]") {
  MotorParameters m;
  CHECK(m.validate().empty());
  m.L_d = -0.036;
  CHECK(m.validate() == "pmsm.L_d = -0.036: must be > 0 (H)");
  m = MotorParameters{};
  m.R_s = 0;
  CHECK(m.validate() == "pmsm.R_s = 0: must be > 0 (Ohm)");
  m = MotorParameters{};
  m.psi_pm = std::nan("");
  CHECK(m.validate() == "pmsm.psi_pm = nan: must be finite (Vs)");
  m = MotorParameters{};
  m.pole_pairs = 0;
  CHECK(m.validate() == "pmsm.pole_pairs = 0: must be >= 1 and <= 1000 (integer)");
  m = MotorParameters{};
  m.f_N = -75;
  CHECK_THROWS_AS(base_values(m), obstab::InputError);
  CHECK_THROWS_WITH(mtpa_operating_point(MotorParameters{}, 0.1, -1.0),
                    "current_pu = -1: must be finite and >= 0 (p.u.)");
  CHECK_THROWS_WITH(mtpa_operating_point(MotorParameters{}, 0.1, 1.0, 2), "torque_sign = 2: must be 1 or -1");
}
