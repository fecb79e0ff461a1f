#include "obstab/sim/integrators.hpp"

#include <cmath>
#include <random>

#include <complex>

#include <Eigen/Core>
#include <Eigen/LU>
#include <catch2/catch.hpp>

using obstab::sim::AdaptiveOptions;
using obstab::sim::integrate_adaptive;
using obstab::sim::rk4_integrate;
using obstab::sim::rk4_step;

namespace {
// x' = A x + [0; cos t] with A = [[-0.5, 2], [-2, -0.5]]: a damped oscillator with a smooth,
// time-varying input. The exact solution is computed from the matrix exponential of the
// augmented autonomous system, see exact() below.
Eigen::Vector2d rhs(double t, const Eigen::Vector2d& x) {
  Eigen::Matrix2d A;
  A << -0.5, 2, -2, -0.5;
  return A * x + Eigen::Vector2d(0, std::cos(t));
}
// Closed-form reference (independent of any integrator):
// particular solution x_p = Re(X e^{jt}) with (jI - A) X = [0; 1], homogeneous part e^{A t}.
Eigen::Vector2d exact(double t, const Eigen::Vector2d& x0) {
  using C = std::complex<double>;
  Eigen::Matrix2cd M;
  M << C(0.5, 1), C(-2, 0), C(2, 0), C(0.5, 1);  // jI - A
  const Eigen::Vector2cd X = M.inverse() * Eigen::Vector2cd(0, 1);
  auto xp = [&](double s) { return Eigen::Vector2d((X * std::exp(C(0, s))).real()); };
  // e^{A t} = e^{-0.5 t} [[cos 2t, sin 2t], [-sin 2t, cos 2t]]
  Eigen::Matrix2d E;
  E << std::cos(2 * t), std::sin(2 * t), -std::sin(2 * t), std::cos(2 * t);
  E *= std::exp(-0.5 * t);
  return E * (x0 - xp(0)) + xp(t);
}
}  // namespace

TEST_CASE("rk4 global error converges with order 4", "[sim][integrators]") {
  const Eigen::Vector2d x0(1.0, -0.3);
  const double t1 = 3.0;
  const Eigen::Vector2d ref = exact(t1, x0);
  double previous = 0;
  for (int n : {20, 40, 80, 160}) {
    const Eigen::Vector2d x = rk4_integrate(rhs, 0.0, x0, t1, n);
    const double err = (x - ref).norm();
    if (previous > 0) {
      // Halving h divides the error by 2^4 = 16 in the asymptotic range; 14..18 allows the
      // higher-order terms still present at these step sizes.
      const double ratio = previous / err;
      CHECK(ratio > 14.0);
      CHECK(ratio < 18.0);
    }
    previous = err;
  }
  CHECK(previous < 1e-7);  // h = 3/160: error ~ C h^4 with C ~ 1e-1 for this problem
}

TEST_CASE("rk4 works on a scalar state and is exact for cubic polynomials in t", "[sim][integrators]") {
  // x' = 4 t^3 integrates to t^4 - RK4 (Simpson weights) is exact for x' = polynomial of degree 3.
  auto f = [](double t, double) { return 4 * t * t * t; };
  CHECK(rk4_step(f, 0.5, 0.5 * 0.5 * 0.5 * 0.5, 0.7) == Approx(std::pow(1.2, 4)).epsilon(1e-14));
  // x' = -x from 1 over [0, 1] in 100 steps: error ~ h^4 / 120 e^-1 ~ 3e-11 relative.
  const double x = rk4_integrate([](double, double y) { return -y; }, 0.0, 1.0, 1.0, 100);
  CHECK(x == Approx(std::exp(-1.0)).epsilon(1e-9));
}

TEST_CASE("adaptive Dormand-Prince meets its tolerance on random initial states", "[sim][integrators]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(-2, 2);
  AdaptiveOptions o;
  o.rel_tol = 1e-10;
  o.abs_tol = 1e-12;
  REQUIRE(o.validate().empty());
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d x0(u(rng), u(rng));
    const auto r = integrate_adaptive(rhs, 0.0, x0, 5.0, o);
    REQUIRE(r.success);
    CHECK(r.t == 5.0);
    // Global error of a tolerance-controlled method is a small multiple of the tolerance
    // (error accumulation over ~100 steps of a contracting system): 1e-8 absolute.
    CHECK((r.x - exact(5.0, x0)).norm() < 1e-8);
    CHECK(r.accepted > 10);
  }
}

TEST_CASE("adaptive integrator takes fewer steps for looser tolerances and continues from last_step",
          "[sim][integrators]") {
  const Eigen::Vector2d x0(1, 0);
  AdaptiveOptions tight, loose;
  tight.rel_tol = 1e-11;
  loose.rel_tol = 1e-5;
  const auto a = integrate_adaptive(rhs, 0.0, x0, 5.0, tight);
  const auto b = integrate_adaptive(rhs, 0.0, x0, 5.0, loose);
  REQUIRE(a.success);
  REQUIRE(b.success);
  CHECK(b.accepted < a.accepted);
  // Splitting [0, 5] at 2 and continuing with last_step gives the same answer to the tolerance.
  auto first = integrate_adaptive(rhs, 0.0, x0, 2.0, tight);
  AdaptiveOptions cont = tight;
  cont.initial_step = first.last_step;
  const auto second = integrate_adaptive(rhs, 2.0, first.x, 5.0, cont);
  REQUIRE(second.success);
  CHECK((second.x - exact(5.0, x0)).norm() < 1e-9);
}

TEST_CASE("adaptive integrator reports failure instead of throwing on a blow-up", "[sim][integrators]") {
  // x' = x^2 from 1 blows up at t = 1.
  AdaptiveOptions o;
  o.max_steps = 100000;
  const auto r = integrate_adaptive([](double, double x) { return x * x; }, 0.0, 1.0, 2.0, o);
  CHECK_FALSE(r.success);
  CHECK_FALSE(r.message.empty());
  CHECK(r.t < 1.0);
}

TEST_CASE("adaptive options validation names the field", "[sim][integrators]") {
  AdaptiveOptions o;
  CHECK(o.validate().empty());
  o.rel_tol = -1;
  CHECK(o.validate() == "rel_tol = -1: must be > 0 and finite (1)");
  o = AdaptiveOptions{};
  o.max_steps = 0;
  CHECK(o.validate() == "max_steps = 0: must be >= 1 (1)");
}
