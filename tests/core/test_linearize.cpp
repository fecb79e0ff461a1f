#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "obstab/core/linearize.hpp"

#include "../support/matrix_compare.hpp"

using namespace obstab::core;
using obstab::test_support::compare_matrices;

namespace {

// Damped pendulum theta'' = -(g/l) sin(theta) - c theta' + u / (m l^2); x = (theta, omega).
struct Pendulum {
  double g = 9.81, l = 0.7, c = 0.3, m = 1.5;
  template <class T>
  Eigen::Matrix<T, -1, 1> operator()(const Eigen::Matrix<T, -1, 1>& x,
                                     const Eigen::Matrix<T, -1, 1>& u) const {
    using std::sin;
    Eigen::Matrix<T, -1, 1> f(2);
    f(0) = x(1);
    f(1) = -(g / l) * sin(x(0)) - c * x(1) + u(0) / (m * l * l);
    return f;
  }
  Eigen::MatrixXd A(double theta) const {
    Eigen::MatrixXd a(2, 2);
    a << 0, 1, -(g / l) * std::cos(theta), -c;
    return a;
  }
};

// Lorenz system with a forcing input on the first equation.
struct Lorenz {
  double sigma = 10.0, rho = 28.0, beta = 8.0 / 3.0;
  template <class T>
  Eigen::Matrix<T, -1, 1> operator()(const Eigen::Matrix<T, -1, 1>& x,
                                     const Eigen::Matrix<T, -1, 1>& u) const {
    Eigen::Matrix<T, -1, 1> f(3);
    f(0) = sigma * (x(1) - x(0)) + u(0);
    f(1) = x(0) * (rho - x(2)) - x(1);
    f(2) = x(0) * x(1) - beta * x(2);
    return f;
  }
  Eigen::MatrixXd A(const Eigen::Vector3d& x) const {
    Eigen::MatrixXd a(3, 3);
    a << -sigma, sigma, 0, rho - x(2), -1, -x(0), x(1), x(0), -beta;
    return a;
  }
};

}  // namespace

TEST_CASE("AutoDiff linearisation of the pendulum equals the closed-form Jacobian", "[core][linearize]") {
  const Pendulum p;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> th(-3.0, 3.0);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x0(2), u0(1);
    x0 << th(rng), th(rng);
    u0 << th(rng);
    const Linearization lin = linearize(p, x0, u0);
    // Closed form: exact up to rounding (1e-13 absolute, entries O(10)).
    CHECK(compare_matrices(lin.A, p.A(x0(0)), 1e-13));
    CHECK(lin.B(0, 0) == 0.0);  // theta' = omega does not involve u
    CHECK(lin.B(1, 0) == Approx(1.0 / (p.m * p.l * p.l)).epsilon(1e-14));
    CHECK(lin.f0(0) == Approx(x0(1)).epsilon(1e-15));
  }
  // At the hanging equilibrium the linear model is the textbook one: omega_n^2 = g/l.
  const Linearization eq = linearize(p, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(1));
  CHECK(eq.f0.norm() == 0.0);
  CHECK(eq.A(1, 0) == Approx(-p.g / p.l).epsilon(1e-15));
}

TEST_CASE("AutoDiff linearisation of the Lorenz system equals the closed-form Jacobian",
          "[core][linearize]") {
  const Lorenz lz;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> r(-20.0, 20.0);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d x(r(rng), r(rng), r(rng) + 20.0);
    const Linearization lin = linearize(lz, Eigen::VectorXd(x), Eigen::VectorXd::Constant(1, 0.5));
    CHECK(compare_matrices(lin.A, lz.A(x), 1e-12));  // exact up to rounding
    CHECK(lin.B(0, 0) == 1.0);
    CHECK(lin.B(1, 0) == 0.0);  // f(1) does not involve u: empty derivative -> zero row entry
    CHECK(lin.B(2, 0) == 0.0);
  }
  // Equilibrium (sqrt(beta (rho-1)), same, rho-1): f0 = 0 to rounding.
  const double e = std::sqrt(lz.beta * (lz.rho - 1));
  const Eigen::Vector3d xe(e, e, lz.rho - 1);
  const auto lin = linearize(lz, Eigen::VectorXd(xe), Eigen::VectorXd::Zero(1));
  CHECK(lin.f0.norm() < 1e-13);
}

TEST_CASE("central differences agree with AutoDiff to about 1e-7 relative", "[core][linearize]") {
  const Lorenz lz;
  const Pendulum pd;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> r(-10.0, 10.0);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x(3), u(1);
    x << r(rng), r(rng), r(rng);
    u << r(rng);
    const auto ad = linearize(lz, x, u);
    const auto fd = linearize_numeric(lz, x, u);
    // Central differences: error ~ eps^(2/3) * |f'''| scale; 1e-7 relative to max(1, |J|).
    const double scale = std::max(1.0, ad.A.cwiseAbs().maxCoeff());
    CHECK(compare_matrices(ad.A, fd.A, 1e-7 * scale));
    CHECK(compare_matrices(ad.B, fd.B, 1e-7));
    CHECK((ad.f0 - fd.f0).norm() == 0.0);  // both evaluate f(x0, u0) with doubles

    Eigen::VectorXd xp(2), up(1);
    xp << r(rng) * 0.3, r(rng);
    up << r(rng);
    const auto adp = linearize(pd, xp, up);
    const auto fdp = linearize_numeric(pd, xp, up);
    CHECK(compare_matrices(adp.A, fdp.A, 1e-7 * std::max(1.0, adp.A.cwiseAbs().maxCoeff())));
    CHECK(compare_matrices(adp.B, fdp.B, 1e-7));
  }
}

TEST_CASE("jacobian of a vector function with more outputs than inputs", "[core][linearize]") {
  // f(x) = (x0 x1, sin x0, exp(x1), x0^2): J = [[x1, x0], [cos x0, 0], [0, exp x1], [2 x0, 0]].
  const auto f = [](const auto& x) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    using std::exp;
    using std::sin;
    Eigen::Matrix<T, -1, 1> y(4);
    y(0) = x(0) * x(1);
    y(1) = sin(x(0));
    y(2) = exp(x(1));
    y(3) = x(0) * x(0);
    return y;
  };
  Eigen::VectorXd x(2);
  x << 0.3, -1.2;
  const Eigen::MatrixXd J = jacobian(f, x);
  Eigen::MatrixXd want(4, 2);
  want << x(1), x(0), std::cos(x(0)), 0, 0, std::exp(x(1)), 2 * x(0), 0;
  CHECK(compare_matrices(J, want, 1e-15));
  const Eigen::MatrixXd Jn = jacobian_numeric(f, x);
  CHECK(compare_matrices(J, Jn, 1e-8));  // central differences, entries O(1)
}

TEST_CASE("linearize rejects non-finite points and wrong output sizes", "[core][linearize]") {
  const Pendulum p;
  Eigen::VectorXd x(2), u(1);
  x << std::nan(""), 0;
  u << 0;
  CHECK_THROWS_AS(linearize(p, x, u), obstab::InputError);
  CHECK_THROWS_AS(linearize_numeric(p, x, u), obstab::InputError);
  const auto wrong = [](const auto& x, const auto&) { return x.head(1).eval(); };
  CHECK_THROWS_WITH(linearize(wrong, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(1)),
                    "linearize: f returned 1 components: must return one per state (2)");
}

TEST_CASE("fixed-size AutoDiff linearisation equals the dynamic one", "[core][linearize]") {
  const Lorenz lz;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> r(-10.0, 10.0);
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd x(3), u(1);
    x << r(rng), r(rng), r(rng);
    u << r(rng);
    const auto a = linearize(lz, x, u);
    const auto b = linearize_fixed<3, 1>(lz, x, u);
    CHECK(compare_matrices(a.A, b.A, 0.0));  // same operations, same rounding
    CHECK(compare_matrices(a.B, b.B, 0.0));
    CHECK(compare_matrices(a.f0, b.f0, 0.0));
  }
  CHECK_THROWS_AS((linearize_fixed<3, 1>(lz, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(1))),
                  obstab::InputError);
}
