#include "obstab/sim/pmsm_validation.hpp"

#include <cmath>

#include <catch2/catch.hpp>

#include "obstab/error.hpp"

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
  for (const auto& [speed, current, sign] :
       {std::tuple{0.5, 1.0, 1}, {1.0, 1.0, 1}, {-0.5, 0.5, 1}, {0.3, 1.0, -1}, {1.5, 1.0, 1}, {0.2, 0.0, 1}}) {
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
  for (const auto& [speed, current] :
       {std::pair{0.0, 1.0}, {0.05, 1.0}, {-0.1, 1.0}, {0.1, 0.5}}) {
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
  // 0.02 p.u. at nominal current: below the 0.05 p.u. of Section IV-D. Measured spectral
  // abscissa 0.1985 1/s; over the 5 s horizon every perturbation grows 1.1 to 2.6 times in both.
  const auto r = run(Loop::flux, 0.02);
  REQUIRE(r.integration_ok);
  CHECK(r.linear_unstable);
  CHECK(r.spectral_abscissa == Approx(0.1985).epsilon(1e-3));
  CHECK(r.all_grow_linear);
  CHECK(r.all_grow_nonlinear);
  CHECK(r.min_error_order > 1.9);
  CHECK(r.max_error_order < 2.1);
  for (const auto& c : r.cases) {
    CHECK(c.growth_linear > 0);
    CHECK(c.growth_nonlinear > 0);
  }
}

TEST_CASE("validation options are checked with the option named", "[sim][pmsm_validation]") {
  PmsmValidationOptions o;
  o.size = 0.5;
  CHECK(o.validate() == "--size = 0.5: must be in (0, 0.1] (p.u.)");
  CHECK_THROWS_AS(validate_pmsm_small_signal({}, {}, o), obstab::InputError);
  o = PmsmValidationOptions{};
  o.torque_sign = 0;
  CHECK(o.validate() == "--torque-sign = 0: must be 1 or -1");
  o = PmsmValidationOptions{};
  o.current_pu = -1;
  CHECK(o.validate() == "--current = -1: must be finite and >= 0 (p.u.)");
}
