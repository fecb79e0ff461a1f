#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "obstab/core/eigen.hpp"

using namespace obstab::core;
using cd = std::complex<double>;

TEST_CASE("second-order system poles carry the textbook damping and natural frequency", "[core][eigen]") {
  // x'' + 2 zeta wn x' + wn^2 x = 0 in companion form: poles -zeta wn +- j wn sqrt(1 - zeta^2).
  for (const double zeta : {0.1, 0.5, 0.9}) {
    const double wn = 7.0;
    Eigen::MatrixXd A(2, 2);
    A << 0, 1, -wn * wn, -2 * zeta * wn;
    const auto p = poles(A);
    REQUIRE(p.size() == 2);
    // Tolerance 1e-12 relative: closed form vs a backward-stable 2x2 QR iteration.
    CHECK(p[0].value.imag() == Approx(-wn * std::sqrt(1 - zeta * zeta)).epsilon(1e-12));
    CHECK(p[1].value.imag() == Approx(wn * std::sqrt(1 - zeta * zeta)).epsilon(1e-12));
    for (const auto& q : p) {
      CHECK(q.damping == Approx(zeta).epsilon(1e-12));
      CHECK(q.natural_frequency == Approx(wn).epsilon(1e-12));
      CHECK(q.value.real() == Approx(-zeta * wn).epsilon(1e-12));
    }
  }
}

TEST_CASE("poles are sorted by real then imaginary part, zero pole has damping 1", "[core][eigen]") {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
  A(0, 0) = 3.0;   // unstable real pole
  A(1, 1) = 0.0;   // integrator
  A(2, 2) = -1.0;  // pair -1 +- 2j
  A(2, 3) = 2.0;
  A(3, 2) = -2.0;
  A(3, 3) = -1.0;
  const auto p = poles(A);
  REQUIRE(p.size() == 4);
  CHECK(p[0].value.real() == Approx(-1.0));
  CHECK(p[0].value.imag() == Approx(-2.0));
  CHECK(p[1].value.imag() == Approx(2.0));
  CHECK(p[2].value == cd(0.0, 0.0));
  CHECK(p[2].damping == 1.0);  // documented convention for p = 0
  CHECK(p[2].natural_frequency == 0.0);
  CHECK(p[3].value.real() == Approx(3.0));
  CHECK(p[3].damping == Approx(-1.0));  // unstable real pole: zeta = -1
  CHECK(spectral_abscissa(A) == Approx(3.0));
}

TEST_CASE("eigenvalues of a similarity transform of a known spectrum are recovered", "[core][eigen]") {
  std::mt19937 rng{42};
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd d(5);
    for (int i = 0; i < 5; ++i) d(i) = -1.0 - i + 0.1 * g(rng);
    Eigen::MatrixXd T(5, 5);
    for (int i = 0; i < 25; ++i) T.data()[i] = g(rng);
    T += 5.0 * Eigen::MatrixXd::Identity(5, 5);  // well conditioned
    const Eigen::MatrixXd A = T * d.asDiagonal() * T.inverse();
    const Eigen::VectorXcd l = eigenvalues(A);
    std::vector<double> got, want(d.data(), d.data() + 5);
    for (int i = 0; i < 5; ++i) {
      got.push_back(l(i).real());
      CHECK(std::abs(l(i).imag()) < 1e-9);
    }
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    // 1e-9 absolute: eigenvalue condition numbers of a random well-conditioned T are O(10).
    for (int i = 0; i < 5; ++i) CHECK(got[i] == Approx(want[i]).margin(1e-9));
    CHECK(spectral_abscissa(A) == Approx(want.back()).margin(1e-9));
  }
}

TEST_CASE("fixed-size eigenvalues agree with the dynamic path", "[core][eigen]") {
  std::mt19937 rng{42};
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix4d A;
    for (int i = 0; i < 16; ++i) A.data()[i] = g(rng);
    const Eigen::Vector4cd lf = eigenvalues<4>(A);
    const Eigen::VectorXcd ld = eigenvalues(Eigen::MatrixXd(A));
    // hqr (fixed size) and Eigen::EigenSolver (dynamic size): the same Francis QR iteration,
    // the same eigenvalues up to rounding (1e-12 absolute, |A| ~ 1), possibly in another order.
    for (int i = 0; i < 4; ++i) {
      double nearest = INFINITY;
      for (int j = 0; j < 4; ++j) nearest = std::min(nearest, std::abs(lf(i) - ld(j)));
      CHECK(nearest < 1e-12);
      nearest = INFINITY;
      for (int j = 0; j < 4; ++j) nearest = std::min(nearest, std::abs(ld(i) - lf(j)));
      CHECK(nearest < 1e-12);
    }
    CHECK(spectral_abscissa<4>(A) == Approx(spectral_abscissa(Eigen::MatrixXd(A))).margin(1e-12));
  }
  Eigen::Matrix<double, 1, 1> one;
  one << -2.5;
  CHECK(eigenvalues<1>(one)(0) == cd(-2.5, 0.0));
}

TEST_CASE("complex matrices: rotation j*omega shifts the spectrum", "[core][eigen]") {
  // A = -a I + j w I has the single eigenvalue -a + j w (twice).
  Eigen::MatrixXcd A = Eigen::MatrixXcd::Identity(2, 2) * cd(-0.5, 3.0);
  A(0, 1) = cd(1.0, 0.0);
  const auto l = eigenvalues(A);
  for (int i = 0; i < 2; ++i) CHECK(std::abs(l(i) - cd(-0.5, 3.0)) < 1e-12);
  CHECK(spectral_abscissa(A) == Approx(-0.5).margin(1e-12));
  const auto p = poles(A);
  CHECK(p[0].natural_frequency == Approx(std::abs(cd(-0.5, 3.0))));
}

TEST_CASE("bad matrices are rejected with InputError", "[core][eigen]") {
  CHECK_THROWS_AS(eigenvalues(Eigen::MatrixXd(2, 3)), obstab::InputError);
  CHECK_THROWS_AS(eigenvalues(Eigen::MatrixXd(0, 0)), obstab::InputError);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2);
  A(0, 1) = std::nan("");
  CHECK_THROWS_WITH(spectral_abscissa(A),
                    "eigenvalues: A has a non-finite entry: every entry must be finite");
}
