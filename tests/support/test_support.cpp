// Tests of the shared test utilities (tests/support): the matrix comparison and its diagnostic.
// The allocation counter's own test is in tests/property/test_allocations.cpp beside the claims.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <limits>

#include <Eigen/Core>

#include "matrix_compare.hpp"

using Catch::Matchers::Contains;
using obstab::test_support::compare_matrices;
using obstab::test_support::MatrixCompareType;

TEST_CASE("compare_matrices: absolute and relative tolerances, worst entry in the message", "[support]") {
  Eigen::Matrix2d a, b;
  a << 1.0, 2.0, 3.0, 4000.0;
  b << 1.0, 2.0 + 1e-10, 3.0 - 3e-10, 4000.0 + 1e-7;
  // absolute: the largest difference is 1e-7 (entry (1, 1))
  CHECK(compare_matrices(a, b, 2e-7));
  const auto abs_fail = compare_matrices(a, b, 1e-9);
  CHECK_FALSE(abs_fail);
  // worst by |difference| / allowed: 1e-7 / 1e-9 at (1, 1) beats 3e-10 / 1e-9 at (1, 0) (which passes)
  CHECK_THAT(abs_fail.message, Contains("matrices differ at (1, 1)") &&
                                   Contains("(absolute tolerance 1.0000000000000001e-09)"));
  CHECK_THAT(abs_fail.message, Contains("first =\n  [1, 2]\n  [3, 4000]"));
  // relative: 1e-7 / 4000 = 2.5e-11, 3e-10 / 3 = 1e-10, 1e-10 / 2 = 5e-11: the worst is (1, 0)
  CHECK(compare_matrices(a, b, 1.1e-10, MatrixCompareType::relative));
  const auto rel_fail = compare_matrices(a, b, 6e-11, MatrixCompareType::relative);
  CHECK_FALSE(rel_fail);
  CHECK_THAT(rel_fail.message,
             Contains("matrices differ at (1, 0): 3 vs 2.9999999997") && Contains("relative"));
  // zero tolerance: only identical entries pass
  CHECK(compare_matrices(a, a, 0.0));
  CHECK_FALSE(compare_matrices(a, b, 0.0));
}

TEST_CASE("compare_matrices: sizes, NaN, infinities and complex entries", "[support]") {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Ones(2, 3);
  const auto sizes = compare_matrices(a, Eigen::MatrixXd::Ones(3, 2), 1.0);
  CHECK_FALSE(sizes);
  CHECK(sizes.message == "sizes differ: 2x3 vs 3x2");
  Eigen::MatrixXd n = a;
  n(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(compare_matrices(n, n, 0.0));  // NaN where both are NaN
  const auto one_nan = compare_matrices(a, n, 1e300);
  CHECK_FALSE(one_nan);  // no tolerance covers a NaN on one side
  CHECK_THAT(one_nan.message, Contains("matrices differ at (1, 2)"));
  Eigen::MatrixXd inf = a;
  inf(0, 0) = std::numeric_limits<double>::infinity();
  CHECK(compare_matrices(inf, inf, 0.0));
  CHECK_FALSE(compare_matrices(inf, a, 1e300));
  CHECK_FALSE(compare_matrices(inf, -inf, 1e300, MatrixCompareType::relative));
  // complex: |a - b| is the modulus of the difference (3-4-5 triangle)
  Eigen::Vector2cd z, w;
  z << std::complex<double>(1.0, 1.0), std::complex<double>(0.0, 0.0);
  w << std::complex<double>(1.0, 1.0), std::complex<double>(3e-9, 4e-9);
  CHECK(compare_matrices(z, w, 5.000001e-9));
  CHECK_FALSE(compare_matrices(z, w, 4.99999e-9));
}
