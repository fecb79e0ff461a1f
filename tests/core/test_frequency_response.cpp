#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/LU>

#include "obstab/constants.hpp"
#include "obstab/core/frequency_response.hpp"

using namespace obstab::core;
using cd = std::complex<double>;

namespace {

RealStateSpace siso(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, double D) {
  return RealStateSpace{A, B, C, Eigen::MatrixXd::Constant(1, 1, D), {}, {}, {}};
}

// wn^2 / (s^2 + 2 zeta wn s + wn^2) in companion form.
RealStateSpace second_order(double zeta, double wn) {
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, -wn * wn, -2 * zeta * wn;
  B << 0, wn * wn;
  C << 1, 0;
  return siso(A, B, C, 0.0);
}
}  // namespace

TEST_CASE("linspace and logspace hit their ends and spacing", "[core][frequency_response]") {
  const auto l = linspace(-1.0, 3.0, 5);
  REQUIRE(l.size() == 5);
  CHECK(l[0] == -1.0);
  CHECK(l[2] == 1.0);
  CHECK(l[4] == 3.0);
  const auto g = logspace(0.1, 1000.0, 5);
  REQUIRE(g.size() == 5);
  CHECK(g.front() == 0.1);
  CHECK(g.back() == 1000.0);
  for (int i = 0; i < 5; ++i)
    CHECK(g[static_cast<std::size_t>(i)] == Approx(std::pow(10.0, i - 1)).epsilon(1e-14));
  CHECK(linspace(2.0, 5.0, 1) == std::vector<double>{2.0});
  CHECK_THROWS_AS(logspace(0.0, 10.0, 3), obstab::InputError);
  CHECK_THROWS_AS(linspace(0.0, 1.0, 0), obstab::InputError);
}

TEST_CASE("first-order lag: -3.01 dB and -45 deg at the corner", "[core][frequency_response]") {
  // G = a / (s + a), corner w = a: |G| = 1/sqrt(2), phase -45 deg; w = 10 a: phase -atan(10).
  const double a = 2.5;
  const RealStateSpace ss = siso(Eigen::MatrixXd::Constant(1, 1, -a), Eigen::MatrixXd::Constant(1, 1, a),
                                 Eigen::MatrixXd::Constant(1, 1, 1.0), 0.0);
  const std::vector<double> w{a, 10 * a};
  const auto r = frequency_response(ss, w);
  // Closed forms, 1e-12 relative (a few roundings in a 1x1 solve).
  CHECK(r.mag_db[0] == Approx(-10.0 * std::log10(2.0)).epsilon(1e-12));
  CHECK(r.phase_deg[0] == Approx(-45.0).epsilon(1e-12));
  CHECK(r.phase_deg[1] == Approx(-std::atan(10.0) * 180 / obstab::pi<double>).epsilon(1e-12));
  const auto rr = frequency_response(ComplexRational{{a}, {1.0, a}}, w);
  const auto rf = frequency_response([a](double x) { return a / (cd(0, x) + a); }, w);
  for (std::size_t k = 0; k < w.size(); ++k) {
    CHECK(std::abs(rr.value[k] - r.value[k]) < 1e-14);
    CHECK(std::abs(rf.value[k] - r.value[k]) < 1e-14);
  }
}

TEST_CASE("second-order resonance: 1/(2 zeta) and -90 deg at wn, phase tends to -180 continuously",
          "[core][frequency_response]") {
  for (const double zeta : {0.05, 0.3, 0.7}) {
    const double wn = 40.0;
    const auto r = frequency_response(second_order(zeta, wn), logspace(0.1, 1e5, 400));
    const auto at = frequency_response(second_order(zeta, wn), std::vector<double>{wn});
    CHECK(std::abs(at.value[0]) == Approx(1.0 / (2 * zeta)).epsilon(1e-12));
    CHECK(at.phase_deg[0] == Approx(-90.0).epsilon(1e-12));
    // Unwrapped: the phase falls monotonically from ~0 to ~-180 and never jumps to +180.
    for (std::size_t k = 1; k < r.w.size(); ++k) CHECK(r.phase_deg[k] <= r.phase_deg[k - 1] + 1e-12);
    // Closed form -atan2(2 zeta wn w, wn^2 - w^2) at both ends (1e-9 relative: unwrapped sum).
    const auto closed = [&](double x) {
      return -std::atan2(2 * zeta * wn * x, wn * wn - x * x) * 180 / obstab::pi<double>;
    };
    CHECK(r.phase_deg.front() == Approx(closed(0.1)).epsilon(1e-9));
    CHECK(r.phase_deg.back() == Approx(closed(1e5)).epsilon(1e-9));
    CHECK(r.phase_deg.back() < -179.0);
    // Magnitude far above wn: -40 dB/decade, |G| ~ (wn/w)^2 (relative error ~ (wn/w)^2 = 1.6e-7).
    CHECK(r.mag_db.back() == Approx(40.0 * std::log10(wn / 1e5)).epsilon(1e-5));
  }
}

TEST_CASE("a pure delay unwraps over many turns", "[core][frequency_response]") {
  const double T = 0.5;
  const auto w = linspace(0.0, 200.0, 2001);  // phase step 0.1*T rad per point << pi
  const auto r = frequency_response([T](double x) { return std::exp(cd(0, -x * T)); }, w);
  for (std::size_t k = 0; k < w.size(); k += 100)
    CHECK(r.phase_deg[k] == Approx(-w[k] * T * 180 / obstab::pi<double>).margin(1e-9));  // sum of 2000 steps
  CHECK(std::abs(r.mag_db[1000]) < 1e-12);
}

TEST_CASE("Hessenberg path agrees with a dense LU solve on random systems", "[core][frequency_response]") {
  std::mt19937 rng{42};
  std::normal_distribution<double> g(0.0, 1.0);
  const auto w = logspace(0.01, 100.0, 50);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 6;
    RealStateSpace s{Eigen::MatrixXd(n, n),
                     Eigen::MatrixXd(n, 2),
                     Eigen::MatrixXd(3, n),
                     Eigen::MatrixXd(3, 2),
                     {},
                     {},
                     {}};
    for (auto* M : {&s.A, &s.B, &s.C, &s.D})
      for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = g(rng);
    s.A -= 3.0 * Eigen::MatrixXd::Identity(n, n);  // keep poles off the axis
    const auto r = frequency_response(s, w, 1, 2);
    const ComplexStateSpace cs = to_complex(s);
    const auto rc = frequency_response(cs, w, 1, 2);
    for (std::size_t k = 0; k < w.size(); ++k) {
      const Eigen::MatrixXcd M = cd(0, w[k]) * Eigen::MatrixXcd::Identity(n, n) - s.A.cast<cd>();
      const cd ref =
          (s.C.row(2).cast<cd>() * M.partialPivLu().solve(s.B.col(1).cast<cd>())).value() + s.D(2, 1);
      // Both backward stable; cond(jwI - A) is O(10) here, so 1e-12 relative is ample.
      CHECK(std::abs(r.value[k] - ref) < 1e-12 * std::max(1.0, std::abs(ref)));
      CHECK(std::abs(rc.value[k] - r.value[k]) < 1e-12 * std::max(1.0, std::abs(ref)));
    }
  }
}

TEST_CASE("complex state space and complex rational agree; no conjugate symmetry",
          "[core][frequency_response]") {
  // x' = (-a + j w0) x + u, y = x: G(s) = 1/(s + a - j w0), resonant at w = +w0 only.
  const double a = 0.2, w0 = 5.0;
  ComplexStateSpace cs{Eigen::MatrixXcd::Constant(1, 1, cd(-a, w0)),
                       Eigen::MatrixXcd::Ones(1, 1),
                       Eigen::MatrixXcd::Ones(1, 1),
                       Eigen::MatrixXcd::Zero(1, 1),
                       {"x"},
                       {"u"},
                       {"y"}};
  const std::vector<double> w{-w0, 0.0, w0};
  const auto r = frequency_response(cs, w);
  const auto rr = frequency_response(ComplexRational{{1.0}, {1.0, cd(a, -w0)}}, w);
  CHECK(std::abs(r.value[2]) == Approx(1.0 / a).epsilon(1e-13));
  CHECK(std::abs(r.value[0]) == Approx(1.0 / std::abs(cd(a, -2 * w0))).epsilon(1e-13));
  for (std::size_t k = 0; k < w.size(); ++k) CHECK(std::abs(r.value[k] - rr.value[k]) < 1e-14);
  // A 3-state complex system against the dense solve.
  std::mt19937 rng{42};
  std::normal_distribution<double> g(0.0, 1.0);
  ComplexStateSpace c3{Eigen::MatrixXcd(3, 3),
                       Eigen::MatrixXcd(3, 1),
                       Eigen::MatrixXcd(1, 3),
                       Eigen::MatrixXcd::Zero(1, 1),
                       {},
                       {},
                       {}};
  for (auto* M : {&c3.A, &c3.B, &c3.C})
    for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = cd(g(rng), g(rng));
  c3.A -= 4.0 * Eigen::MatrixXcd::Identity(3, 3);
  const auto r3 = frequency_response(c3, linspace(-10, 10, 21));
  for (std::size_t k = 0; k < 21; ++k) {
    const Eigen::MatrixXcd M = cd(0, r3.w[k]) * Eigen::MatrixXcd::Identity(3, 3) - c3.A;
    const cd ref = (c3.C * M.partialPivLu().solve(c3.B)).value();
    CHECK(std::abs(r3.value[k] - ref) < 1e-12 * std::max(1.0, std::abs(ref)));
  }
}

TEST_CASE("Horner evaluation of descending coefficients", "[core][frequency_response]") {
  // (s^2 + 3 s + 2) at s = 1 + j: 2j + (3 + 3j) + 2 = 5 + 5j (exact in floating point).
  CHECK(polyval({1.0, 3.0, 2.0}, cd(1, 1)) == cd(5, 5));
  const ComplexRational G{{cd(0, 1), 1.0}, {1.0, 0.0, 4.0}};  // (j s + 1)/(s^2 + 4)
  CHECK(std::abs(G(cd(0, 1)) - (cd(0, 1) * cd(0, 1) + 1.0) / (cd(0, 1) * cd(0, 1) + 4.0)) < 1e-15);
  CHECK_THROWS_AS(frequency_response(G, std::vector<double>{2.0}), obstab::InputError);  // pole at j2
  CHECK(ComplexRational{{1.0}, {0.0}}.validate() == "complex_rational.den = 0: must not be identically zero");
}

TEST_CASE("frequency_response rejects poles on the grid and bad indices", "[core][frequency_response]") {
  const RealStateSpace integrator =
      siso(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), 0.0);
  CHECK_THROWS_AS(frequency_response(integrator, std::vector<double>{0.0}), obstab::InputError);
  CHECK_NOTHROW(frequency_response(integrator, std::vector<double>{1.0}));
  CHECK_THROWS_WITH(frequency_response(integrator, std::vector<double>{1.0}, 1, 0),
                    "frequency_response: input = 1: must be in [0, 0]");
  CHECK_THROWS_AS(frequency_response(integrator, std::vector<double>{}), obstab::InputError);
  CHECK_THROWS_AS(frequency_response([](double) { return cd(std::nan(""), 0); }, std::vector<double>{1.0}),
                  obstab::InputError);
  // |G| = 0 exactly: -inf dB by the documented convention, phase held.
  const auto r = frequency_response([](double x) { return x == 1.0 ? cd(0, 0) : cd(0, 1); },
                                    std::vector<double>{0.5, 1.0, 2.0});
  CHECK(std::isinf(r.mag_db[1]));
  CHECK(r.phase_deg[1] == Approx(90.0));
}

TEST_CASE("ChannelResponse evaluates single frequencies like the grid version",
          "[core][frequency_response]") {
  const RealStateSpace s = second_order(0.2, 3.0);
  const ChannelResponse G(s);
  const auto w = logspace(0.1, 100.0, 30);
  const auto r = frequency_response(s, w);
  for (std::size_t k = 0; k < w.size(); ++k) CHECK(G(w[k]) == r.value[k]);  // same arithmetic
  CHECK_THROWS_AS(G(std::nan("")), obstab::InputError);
  CHECK_THROWS_AS(ChannelResponse(s, 0, 3), obstab::InputError);
}
