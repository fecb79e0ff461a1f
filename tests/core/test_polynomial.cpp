// Tests of include/obstab/core/polynomial.hpp: polynomial_roots, quadratic_roots.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <vector>

#include "obstab/core/polynomial.hpp"
#include "obstab/error.hpp"

using namespace obstab::core;
using cd = std::complex<double>;

namespace {
bool close(cd a, cd b, double rel) { return std::abs(a - b) <= rel * std::max(1.0, std::abs(b)); }
}  // namespace

TEST_CASE("polynomial_roots of polynomials with known roots", "[core][polynomial]") {
  // (s - 1)(s - 2)(s - 3) = s^3 - 6 s^2 + 11 s - 6
  const auto r = polynomial_roots({1.0, -6.0, 11.0, -6.0});
  REQUIRE(r.size() == 3);
  CHECK(close(r[0], 1.0, 1e-13));
  CHECK(close(r[1], 2.0, 1e-13));
  CHECK(close(r[2], 3.0, 1e-13));
  // 2 s (s^2 + 4) = 2 s^3 + 8 s: roots 0, +-2j; sorted by (re, im): -2j, 0, 2j
  const auto z = polynomial_roots({2.0, 0.0, 8.0, 0.0});
  REQUIRE(z.size() == 3);
  CHECK(z[1] == cd(0.0, 0.0));  // the trailing zero coefficient: exactly 0
  CHECK(close(z[0], cd(0.0, -2.0), 1e-13));
  CHECK(close(z[2], cd(0.0, 2.0), 1e-13));
  // constant polynomial: no roots
  CHECK(polynomial_roots({5.0}).empty());
}

TEST_CASE("polynomial_roots keeps small roots accurate when the coefficients span many decades",
          "[core][polynomial]") {
  // (s + 1e-3)(s + 1)(s + 1e4)(s + 1e7): coefficients from 1 to 1e8 (s^0 term 1e-3 * 1e4 * 1e7 = 1e8)
  const double a = 1e-3, b = 1.0, c = 1e4, d = 1e7;
  const std::vector<double> p = {1.0, a + b + c + d, a * b + a * c + a * d + b * c + b * d + c * d,
                                 a * b * c + a * b * d + a * c * d + b * c * d, a * b * c * d};
  const auto r = polynomial_roots(p);
  REQUIRE(r.size() == 4);
  CHECK(std::abs(r[0] - cd(-d)) <= 1e-9 * d);
  CHECK(std::abs(r[1] - cd(-c)) <= 1e-9 * c);
  CHECK(std::abs(r[2] - cd(-b)) <= 1e-9 * b);
  CHECK(std::abs(r[3] - cd(-a)) <= 1e-7 * a);  // relative 1e-7 on the smallest root
}

TEST_CASE("polynomial_roots refuses a zero or non-finite leading coefficient", "[core][polynomial]") {
  CHECK_THROWS_AS(polynomial_roots({}), obstab::InputError);
  CHECK_THROWS_AS(polynomial_roots({0.0, 1.0}), obstab::InputError);
  CHECK_THROWS_AS(polynomial_roots({INFINITY, 1.0}), obstab::InputError);
}

TEST_CASE("quadratic_roots of complex quadratics", "[core][polynomial]") {
  // roots -1 and -2 - j: p = -(r1 + r2) = 3 + j, q = r1 r2 = (-1)(-2 - j) = 2 + j
  const ComplexPair r = quadratic_roots(cd(3.0, 1.0), cd(2.0, 1.0));
  CHECK(close(r.first, cd(-2.0, -1.0), 1e-15));  // smaller real part first
  CHECK(close(r.second, cd(-1.0, 0.0), 1e-15));
  // s^2 + 1e8 s + 1 = 0: roots -1e8 and -1e-8 (1 / 1e8 to relative 1e-16); the textbook formula
  // (-p + sqrt(p^2 - 4q)) / 2 loses every digit of the small one
  const ComplexPair c = quadratic_roots(cd(1e8, 0.0), cd(1.0, 0.0));
  CHECK(std::abs(c.first - cd(-1e8)) <= 1e-15 * 1e8);
  CHECK(std::abs(c.second - cd(-1e-8)) <= 1e-15 * 1e-8);
  // s^2 = 0: both roots 0
  const ComplexPair z = quadratic_roots(cd(0.0), cd(0.0));
  CHECK(z.first == cd(0.0));
  CHECK(z.second == cd(0.0));
  // s^2 + 4 = 0: +-2j, sorted by imaginary part
  const ComplexPair o = quadratic_roots(cd(0.0), cd(4.0));
  CHECK(close(o.first, cd(0.0, -2.0), 1e-15));
  CHECK(close(o.second, cd(0.0, 2.0), 1e-15));
}

TEST_CASE("less_by_re_im orders by real part, then imaginary part", "[core][polynomial]") {
  CHECK(less_by_re_im(cd(-1.0, 5.0), cd(0.0, -5.0)));
  CHECK(less_by_re_im(cd(1.0, -1.0), cd(1.0, 1.0)));
  CHECK_FALSE(less_by_re_im(cd(1.0, 1.0), cd(1.0, 1.0)));
}
