#include <catch2/catch.hpp>

#include <cmath>

#include "obstab/constants.hpp"
#include "obstab/core/margins.hpp"

using namespace obstab::core;
using cd = std::complex<double>;

namespace {

// L = K / (s (s+1) (s+2)) as a callable and as a companion-form state space.
std::function<cd(double)> type1_loop(double K) {
  return [K](double w) {
    const cd s(0.0, w);
    return K / (s * (s + 1.0) * (s + 2.0));
  };
}
RealStateSpace type1_ss(double K) {
  // s^3 + 3 s^2 + 2 s: controllable canonical form, y = K x1.
  RealStateSpace L;
  L.A = Eigen::MatrixXd::Zero(3, 3);
  L.A << 0, 1, 0, 0, 0, 1, 0, -2, -3;
  L.B = Eigen::MatrixXd::Zero(3, 1);
  L.B(2, 0) = 1.0;
  L.C = Eigen::MatrixXd::Zero(1, 3);
  L.C(0, 0) = K;
  L.D = Eigen::MatrixXd::Zero(1, 1);
  return L;
}
}  // namespace

TEST_CASE("K/(s(s+1)(s+2)): phase crossover sqrt(2), GM = 6/K", "[core][margins]") {
  for (const double K : {0.5, 2.0, 4.0}) {
    const Margins m = margins(type1_loop(K), 1e-3, 1e3);
    // Phase -90 - atan(w) - atan(w/2) = -180 at w = sqrt(2), where |L| = K/6.
    // Bisection to 1e-14 relative in w; 1e-10 leaves room for the phase's rounding (~1e-15 rad).
    CHECK(m.phase_crossover_w == Approx(std::sqrt(2.0)).epsilon(1e-10));
    CHECK(m.gain_margin_db == Approx(20.0 * std::log10(6.0 / K)).epsilon(1e-10));
    REQUIRE(m.phase_crossovers.size() == 1);
    // Gain crossover: x = w^2 solves x (x+1) (x+4) = K^2; Newton on the cubic (independent).
    double x = 1.0;
    for (int i = 0; i < 60; ++i) {
      const double f = x * (x + 1) * (x + 4) - K * K, df = 3 * x * x + 10 * x + 4;
      x -= f / df;
    }
    const double wgc = std::sqrt(x);
    const double pm = 90.0 - (std::atan(wgc) + std::atan(wgc / 2.0)) * 180.0 / obstab::pi<double>;
    CHECK(m.gain_crossover_w == Approx(wgc).epsilon(1e-10));
    CHECK(m.phase_margin_deg == Approx(pm).epsilon(1e-10));
  }
}

TEST_CASE("1/(s(s+1)): PM by hand, no phase crossover gives GM = +inf", "[core][margins]") {
  const Margins m = margins(
      [](double w) {
        const cd s(0.0, w);
        return 1.0 / (s * (s + 1.0));
      },
      1e-2, 1e2, 500);
  // |L| = 1 <=> w^2 (w^2 + 1) = 1 <=> w^2 = (sqrt 5 - 1)/2; PM = 90 - atan(w_gc) = 51.827 deg.
  const double wgc = std::sqrt((std::sqrt(5.0) - 1.0) / 2.0);
  CHECK(m.gain_crossover_w == Approx(wgc).epsilon(1e-10));
  CHECK(m.phase_margin_deg == Approx(90.0 - std::atan(wgc) * 180.0 / obstab::pi<double>).epsilon(1e-10));
  CHECK(m.phase_margin_deg == Approx(51.827).epsilon(1e-4));  // the textbook rounded value
  CHECK(std::isinf(m.gain_margin_db));
  CHECK(m.gain_margin_db > 0);
  CHECK(std::isnan(m.phase_crossover_w));
  CHECK(m.phase_crossovers.empty());
}

TEST_CASE("integrator with delay: many phase crossovers, the smallest GM is reported", "[core][margins]") {
  // L = e^{-s T}/s, T = 1: |L| = 1/w -> w_gc = 1, PM = 90 - 180/pi deg;
  // phase -90 - w 180/pi = -180 - 360 k at w_k = pi/2 + 2 pi k, GM_k = 20 log10(w_k).
  const Margins m = margins([](double w) { return std::exp(cd(0, -w)) / cd(0, w); }, 0.1, 30.0, 3000);
  CHECK(m.gain_crossover_w == Approx(1.0).epsilon(1e-10));
  CHECK(m.phase_margin_deg == Approx(90.0 - 180.0 / obstab::pi<double>).epsilon(1e-10));
  REQUIRE(m.phase_crossovers.size() == 5);  // pi/2 + 2 pi k < 30 for k = 0..4
  for (std::size_t k = 0; k < 5; ++k) {
    const double wk = obstab::pi<double> / 2 + 2 * obstab::pi<double> * static_cast<double>(k);
    CHECK(m.phase_crossovers[k] == Approx(wk).epsilon(1e-10));
    CHECK(m.gain_margins_db[k] == Approx(20.0 * std::log10(wk)).epsilon(1e-10));
  }
  CHECK(m.phase_crossover_w == Approx(obstab::pi<double> / 2).epsilon(1e-10));
  CHECK(m.gain_margin_db == Approx(20.0 * std::log10(obstab::pi<double> / 2)).epsilon(1e-10));
}

TEST_CASE("closed-loop poles reach the axis exactly when the gain margin is used up", "[core][margins]") {
  // 1 + L = 0 <=> s^3 + 3 s^2 + 2 s + K = 0; at K = 6 (GM = 0 dB) the poles are -3, +-j sqrt(2).
  const Eigen::VectorXcd p6 = closed_loop_poles(type1_ss(6.0));
  int on_axis = 0;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const cd q = p6(i);
    if (std::abs(q - cd(-3, 0)) < 1e-12) continue;
    CHECK(std::abs(q.real()) < 1e-12);  // rounding of a 3x3 QR iteration, |A| ~ 6
    CHECK(std::abs(std::abs(q.imag()) - std::sqrt(2.0)) < 1e-12);
    ++on_axis;
  }
  CHECK(on_axis == 2);
  CHECK(margins(type1_loop(6.0), 1e-3, 1e3).gain_margin_db == Approx(0.0).margin(1e-10));
  // Below the critical gain all closed-loop poles are stable, above it two are unstable.
  CHECK(closed_loop_poles(type1_ss(5.0)).real().maxCoeff() < 0.0);
  CHECK(closed_loop_poles(type1_ss(7.0)).real().maxCoeff() > 0.0);
}

TEST_CASE("feedback applies the 1/(1+D) scaling of a direct feedthrough", "[core][margins]") {
  // L = D + b c/(s - a) with a = 1, b = 2, c = 3, D = 0.5: the closed-loop pole is
  // a - b c/(1 + D) = -3, and T(s) must equal L/(1 + L).
  RealStateSpace L{Eigen::MatrixXd::Constant(1, 1, 1.0),
                   Eigen::MatrixXd::Constant(1, 1, 2.0),
                   Eigen::MatrixXd::Constant(1, 1, 3.0),
                   Eigen::MatrixXd::Constant(1, 1, 0.5),
                   {"x"},
                   {"e"},
                   {"y"}};
  const RealStateSpace T = feedback(L);
  CHECK(T.validate().empty());
  CHECK(T.A(0, 0) == Approx(1.0 - 2.0 * 3.0 / 1.5));
  CHECK(T.B(0, 0) == Approx(2.0 / 1.5));
  CHECK(T.C(0, 0) == Approx(3.0 / 1.5));
  CHECK(T.D(0, 0) == Approx(0.5 / 1.5));
  // Against the transfer-function identity T(s) = L(s)/(1 + L(s)) at s = 2j.
  const cd s(0, 2.0), l = 0.5 + 6.0 / (s - 1.0);
  const cd t = T.D(0, 0) + T.C(0, 0) * T.B(0, 0) / (s - T.A(0, 0));
  CHECK(std::abs(t - l / (1.0 + l)) < 1e-14);
  L.D(0, 0) = -1.0;
  CHECK_THROWS_AS(feedback(L), obstab::InputError);
}

TEST_CASE("margins rejects bad ranges and non-finite loops", "[core][margins]") {
  CHECK_THROWS_AS(margins(type1_loop(1.0), 0.0, 10.0), obstab::InputError);
  CHECK_THROWS_AS(margins(type1_loop(1.0), 10.0, 1.0), obstab::InputError);
  CHECK_THROWS_AS(margins(type1_loop(1.0), 1.0, 10.0, 1), obstab::InputError);
  // A loop that is not finite is a failed computation (exit 1 in the CLI), not bad input
  // (std::runtime_error, which obstab::InputError is not).
  CHECK_THROWS_AS(margins([](double) { return cd(INFINITY, 0); }, 1.0, 10.0), std::runtime_error);
}

TEST_CASE("state-space loop gives the same margins as the transfer function", "[core][margins]") {
  const Margins a = margins(type1_ss(2.0), 1e-3, 1e3);
  const Margins b = margins(type1_loop(2.0), 1e-3, 1e3);
  // Two evaluation paths of the same L (Hessenberg solve vs product of factors): 1e-10 relative.
  CHECK(a.gain_margin_db == Approx(b.gain_margin_db).epsilon(1e-10));
  CHECK(a.phase_margin_deg == Approx(b.phase_margin_deg).epsilon(1e-10));
  CHECK(a.phase_crossover_w == Approx(std::sqrt(2.0)).epsilon(1e-10));
  CHECK(a.gain_crossover_w == Approx(b.gain_crossover_w).epsilon(1e-10));
  RealStateSpace mimo = type1_ss(2.0);
  mimo.C = Eigen::MatrixXd::Ones(2, 3);
  mimo.D = Eigen::MatrixXd::Zero(2, 1);
  CHECK_THROWS_AS(margins(mimo, 1e-3, 1e3), obstab::InputError);
}
