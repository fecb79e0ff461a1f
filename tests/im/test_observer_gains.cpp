// Tests of include/obstab/im/observer_gains.hpp: paper 002 (11)-(22).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <random>

#include <Eigen/Dense>

#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"

using namespace obstab::im;
using cd = std::complex<double>;

namespace {

// Largest per-pole relative distance |computed - requested| / |requested| over the best matching
// of the four eigenvalues (all 24 permutations).
double max_relative_mismatch(std::array<cd, 4> computed, const std::array<cd, 4>& requested) {
  std::sort(computed.begin(), computed.end(),
            [](cd a, cd b) { return a.real() < b.real() || (a.real() == b.real() && a.imag() < b.imag()); });
  double best = 1e300;
  do {
    double worst = 0.0;
    for (std::size_t i = 0; i < 4; ++i)
      worst =
          std::max(worst, std::abs(computed[i] - requested[i]) / std::max(std::abs(requested[i]), 1e-300));
    best = std::min(best, worst);
  } while (std::next_permutation(computed.begin(), computed.end(), [](cd a, cd b) {
    return a.real() < b.real() || (a.real() == b.real() && a.imag() < b.imag());
  }));
  return best;
}

// Characteristic polynomial s^4 + c3 s^3 + c2 s^2 + c1 s + c0 of a 4x4 matrix by Faddeev-LeVerrier
// (independent of (11)); returned as {c3, c2, c1, c0}.
std::array<double, 4> charpoly(const Eigen::Matrix4d& a) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  std::array<double, 4> c{};
  for (int k = 1; k <= 4; ++k) {
    const Eigen::Matrix4d AM = a * M;
    const double ck = -AM.trace() / k;
    c[static_cast<std::size_t>(k - 1)] = ck;
    M = AM + ck * Eigen::Matrix4d::Identity();
  }
  return c;
}

std::array<double, 4> poly_from_roots(const std::array<cd, 4>& r) {
  std::array<cd, 5> p{1.0, 0.0, 0.0, 0.0, 0.0};  // descending
  for (const cd& root : r) {
    for (std::size_t i = 4; i >= 1; --i) p[i] = p[i] - root * p[i - 1];
  }
  return {p[1].real(), p[2].real(), p[3].real(), p[4].real()};
}

std::vector<double> speeds_minus2_to_2_rated(const MotorParameters& m) {
  std::vector<double> w;
  const double wr = m.rated_omega_r();
  for (int i = -40; i <= 40; ++i) w.push_back(wr * i / 20.0);  // includes 0, +-rated, +-2 rated
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(-2.0 * wr, 2.0 * wr);
  for (int i = 0; i < 40; ++i) w.push_back(u(rng));
  w.push_back(1e-3);  // near zero speed
  return w;
}

// QR eigenvalues of a 4x4 with distinct poles: ~1e-13 relative here; the requirement is 1e-9.
constexpr double kPoleTol = 1e-9;

}  // namespace

TEST_CASE("conventional gains (12): observer poles equal k x motor poles from -2 to +2 rated speed",
          "[im][gains]") {
  const MotorParameters m;
  for (double k : {0.5, 1.0, 1.3, 2.0, 4.0}) {
    ObserverOptions o;
    o.method = ObserverMethod::conventional;
    o.k = k;
    for (double w : speeds_minus2_to_2_rated(m)) {
      const auto g = observer_gains(m, w, o);
      const auto mp = motor_poles_complex(m, w);
      std::array<cd, 4> want{k * mp.first, k * mp.second, k * std::conj(mp.first), k * std::conj(mp.second)};
      INFO("k = " << k << ", omega_r = " << w);
      CHECK(max_relative_mismatch(observer_poles(m, w, g), want) < kPoleTol);
      CHECK(max_relative_mismatch(observer_poles(m, w, g), requested_poles(m, w, o)) < kPoleTol);
    }
  }
}

TEST_CASE("conventional gains with k = 1 are zero", "[im][gains]") {
  const MotorParameters m;
  const auto g = conventional_gains(m, 123.0, 1.0);
  CHECK(g.h1 == 0.0);
  CHECK(g.h2 == 0.0);
  CHECK(g.h3 == 0.0);
  CHECK(g.h4 == 0.0);
}

TEST_CASE("pole placement (17, corrected) puts the roots of (11) where asked", "[im][gains]") {
  const MotorParameters m;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> re(-1500.0, -5.0), im(-800.0, 800.0);
  const auto speeds = speeds_minus2_to_2_rated(m);
  for (int trial = 0; trial < 200; ++trial) {
    ObserverOptions o;
    o.method = ObserverMethod::poles;
    o.pole1 = cd(re(rng), im(rng));
    o.pole2 = cd(re(rng), im(rng));
    if (trial % 10 == 0) o.pole2 = cd(-o.pole2.real(), o.pole2.imag());  // right half-plane is allowed
    const double w = speeds[static_cast<std::size_t>(trial) % speeds.size()];
    const auto g = observer_gains(m, w, o);
    INFO("trial " << trial << ", omega_r = " << w);
    CHECK(max_relative_mismatch(observer_poles(m, w, g), requested_poles(m, w, o)) < kPoleTol);
  }
}

TEST_CASE("pole placement (17) with the motor's own polynomial gives zero gains", "[im][gains]") {
  const MotorParameters m;
  for (double w : {-500.0, 0.0, 377.0}) {
    const auto mp = motor_poles_complex(m, w);
    const auto g = pole_placement_gains(m, w, mp.first, mp.second);
    const double scale_h = std::abs(m.a_r11()), scale_H2 = std::abs(m.a_r21()) + m.c() * std::abs(m.a_r11());
    CHECK(std::abs(g.h1) < 1e-12 * scale_h);
    CHECK(std::abs(g.h2) < 1e-12 * (scale_h + std::abs(w)));
    CHECK(std::abs(g.h3) < 1e-12 * scale_H2);
    CHECK(std::abs(g.h4) < 1e-12 * (scale_H2 + m.c() * std::abs(w)));
  }
}

TEST_CASE("the printed (17)/(22) does not place the poles (erratum errata-im 1)", "[im][gains][errata]") {
  // As printed, the last terms of h3 and h4 have the opposite sign and D enters conjugated.
  const MotorParameters m;
  const double w = 300.0, wn = 300.0, zeta = 1.0, c = m.c(), tr = m.tau_r(), wt = w * tr;
  ObserverGains<double> printed;
  printed.h1 = m.a_r11() + m.a_r22() + 2 * zeta * wn;
  printed.h2 = w;
  printed.h3 = m.a_r21() - c * m.a_r22() - 2 * c * zeta * wn - c * wn * wn * tr / (wt * wt + 1);
  printed.h4 = -c * w - c * wn * wn * tr * wt / (wt * wt + 1);
  const auto q = observer_characteristic(m, w, printed);
  // the printed gains give s^2 + 2 zeta wn s - wn^2
  CHECK(q.q.real() == Approx(-wn * wn).epsilon(1e-12));
  CHECK(std::abs(q.q.imag()) < 1e-9 * wn * wn);
  double max_re = -1e300;
  for (const cd& p : observer_poles(m, w, printed)) max_re = std::max(max_re, p.real());
  CHECK(max_re > 0.0);
  // while the corrected (22) gives s^2 + 2 zeta wn s + wn^2
  const auto qc = observer_characteristic(m, w, proposed_gains(m, w, zeta, 1.0));
  CHECK(qc.p.real() == Approx(2 * zeta * wn).epsilon(1e-12));
  CHECK(qc.q.real() == Approx(wn * wn).epsilon(1e-12));
}

TEST_CASE("proposed gains (22, corrected) give s^2 + 2 zeta w_n s + w_n^2 with w_n = max(|w|, wn_min)",
          "[im][gains]") {
  const MotorParameters m;
  for (double zeta : {0.3, 0.7, 1.0, 1.5, 3.0}) {
    for (double wn_min : {10.0, 62.83, 300.0}) {
      ObserverOptions o;
      o.method = ObserverMethod::proposed;
      o.zeta = zeta;
      o.wn_min = wn_min;
      for (double w : speeds_minus2_to_2_rated(m)) {
        const double wn = std::max(std::abs(w), wn_min);
        CHECK(proposed_natural_frequency(w, wn_min) == wn);
        const auto g = observer_gains(m, w, o);
        const auto want = requested_poles(m, w, o);
        INFO("zeta = " << zeta << ", wn_min = " << wn_min << ", omega_r = " << w);
        // Characteristic polynomial of the real 4x4 error matrix (Faddeev-LeVerrier, independent of
        // (11)) against (s^2 + 2 zeta wn s + wn^2)^2; coefficient of s^(4-i) scaled by wn^i. 1e-9.
        const auto cp = charpoly(observer_error_matrix(m, w, g));
        const auto cw = poly_from_roots(want);
        for (std::size_t i = 0; i < 4; ++i) {
          const double scale = std::pow(wn, static_cast<double>(i + 1));
          CHECK(std::abs(cp[i] - cw[i]) / scale < 1e-9);
        }
        if (zeta != 1.0) {
          // distinct roots p, conj(p) of (21), each a double but semisimple eigenvalue of the real
          // 4x4 (M and its conjugate): QR gives ~1e-14 relative; the requirement is 1e-9.
          CHECK(max_relative_mismatch(observer_poles(m, w, g), want) < kPoleTol);
        } else {
          // zeta = 1: quadruple real pole -wn in two Jordan blocks of size 2, so QR eigenvalues are
          // perturbed by ~ sqrt(eps) (measured 7e-8 relative); the polynomial check above is the 1e-9 one.
          CHECK(max_relative_mismatch(observer_poles(m, w, g), want) < 1e-6);
        }
      }
    }
  }
}

TEST_CASE("proposed gains with wn_factor place the roots of (21) at w_n = max(wn_factor |w|, wn_min)",
          "[im][gains]") {
  // obstab extension for tuning (tune/im_problems.hpp): w_n = wn_factor |w_r|; wn_factor = 1 is the paper.
  const MotorParameters m;
  for (double factor : {0.25, 1.0, 2.0, 4.0}) {
    ObserverOptions o;
    o.method = ObserverMethod::proposed;
    o.zeta = 0.8;
    o.wn_factor = factor;
    for (double w : speeds_minus2_to_2_rated(m)) {
      const double wn = std::max(factor * std::abs(w), o.wn_min);
      CHECK(proposed_natural_frequency(w, o.wn_min, factor) == wn);
      INFO("wn_factor = " << factor << ", omega_r = " << w);
      // (11) of the gains against s^2 + 2 zeta wn s + wn^2 (closed form, 1e-12 relative to wn^i).
      const auto q = observer_characteristic(m, w, observer_gains(m, w, o));
      CHECK(std::abs(q.p - std::complex<double>(2 * o.zeta * wn, 0.0)) < 1e-12 * wn);
      CHECK(std::abs(q.q - std::complex<double>(wn * wn, 0.0)) < 1e-12 * wn * wn);
      // and the eigenvalues of the real 4x4 error matrix are the requested poles (distinct pair, zeta < 1)
      CHECK(max_relative_mismatch(observer_poles(m, w, observer_gains(m, w, o)), requested_poles(m, w, o)) <
            kPoleTol);
    }
  }
  ObserverOptions bad;
  bad.wn_factor = 0.0;
  CHECK_THAT(bad.validate(), Catch::StartsWith("im.observer.wn_factor = 0: must be finite and > 0"));
}

TEST_CASE("observer options validation and warnings", "[im][gains]") {
  ObserverOptions o;
  CHECK(o.validate().empty());
  o.zeta = 0.0;
  CHECK_THAT(o.validate(), Catch::StartsWith("im.observer.zeta = 0: must be finite and > 0"));
  o = ObserverOptions{};
  o.k = -1.0;
  CHECK_THAT(o.validate(), Catch::StartsWith("im.observer.k = -1: must be finite and > 0"));
  o = ObserverOptions{};
  o.wn_min = std::nan("");
  CHECK_THAT(o.validate(), Catch::StartsWith("im.observer.wn_min = nan"));
  o = ObserverOptions{};
  o.method = ObserverMethod::poles;
  o.pole1 = cd(10.0, 5.0);
  CHECK(o.validate().empty());
  CHECK_THAT(o.warnings(), Catch::Contains("im.observer.pole1") && Catch::Contains("left half-plane"));
  CHECK(parse_observer_method("conventional") == ObserverMethod::conventional);
  CHECK_THROWS_WITH(parse_observer_method("kalman"), Catch::StartsWith("im.observer.method = kalman"));
}
