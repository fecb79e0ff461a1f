// Tests of include/obstab/im/transfer.hpp: paper 002 (7), (9), (10), (13)-(14), (19).
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"

using namespace obstab::im;
using cd = std::complex<double>;

namespace {

std::vector<ObserverOptions> sample_methods() {
  std::vector<ObserverOptions> v;
  for (double k : {1.0, 1.3, 2.0}) {
    ObserverOptions o;
    o.method = ObserverMethod::conventional;
    o.k = k;
    v.push_back(o);
  }
  ObserverOptions p;
  p.method = ObserverMethod::proposed;
  v.push_back(p);
  p.zeta = 0.7;
  v.push_back(p);
  ObserverOptions q;
  q.method = ObserverMethod::poles;
  q.pole1 = cd(-150.0, -40.0);
  q.pole2 = cd(-400.0, 90.0);
  v.push_back(q);
  return v;
}

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> w;
  for (int i = 0; i < n; ++i) w.push_back(lo * std::pow(hi / lo, i / double(n - 1)));
  return w;
}

}  // namespace

TEST_CASE("G(s) of (7) equals the transfer function of the error dynamics (6)", "[im][transfer]") {
  // (6) in complex form, stationary frame: s e = M e + b u with u = j Delta_omega lambda_est and
  // b = [-1/c, 1]; (7) states e_i = G(s) (-u).
  const MotorParameters mo;
  for (const ObserverOptions& o : sample_methods()) {
    for (double w : {-700.0, -120.0, 0.0, 35.0, 377.0, 731.0}) {
      const auto g = observer_gains(mo, w, o);
      const obstab::core::ComplexRational G = transfer_G(mo, transfer_coefficients(mo, w, g));
      Eigen::Matrix2cd M;
      M << cd(mo.a_r11() - g.h1, -g.h2), cd(mo.a_r12(), mo.a_i12(w)), cd(mo.a_r21() - g.h3, -g.h4),
          cd(mo.a_r22(), mo.a_i22(w));
      const Eigen::Vector2cd b(-1.0 / mo.c(), 1.0);
      for (double f : log_grid(0.1, 1e5, 40)) {
        for (const cd s : {cd(0.0, f), cd(0.0, -f), cd(-0.3 * f, f)}) {
          const Eigen::Vector2cd e = (s * Eigen::Matrix2cd::Identity() - M).partialPivLu().solve(b);
          const cd want = -e(0);
          // 2x2 solve vs closed form: ~1e-13 relative; 1e-10 covers cancellation near the poles
          CHECK(std::abs(G(s) - want) <= 1e-10 * std::abs(want));
        }
      }
    }
  }
}

TEST_CASE("x of (7) is h1 + R_s/(sigma L_s) + R_r/(sigma L_r) (erratum of the printed x)",
          "[im][transfer][errata]") {
  const MotorParameters mo;
  const auto g = observer_gains(mo, 200.0, ObserverOptions{});
  const auto t = transfer_coefficients(mo, 200.0, g);
  const double want = g.h1 + mo.R_s / (mo.sigma() * mo.L_s) + mo.R_r / (mo.sigma() * mo.L_r);
  CHECK(t.x == Approx(want).epsilon(1e-12));
  // printed form differs whenever h3 != R_r c/(sigma L_r)
  const double printed = g.h1 + mo.R_s / (mo.sigma() * mo.L_s) + g.h3 / mo.c();
  CHECK(std::abs(printed - want) > 1e-3 * std::abs(want));
}

TEST_CASE("G'22 closed form (9) equals [G(s + j w_e) + G*(s - j w_e)]/2", "[im][transfer]") {
  const MotorParameters mo;
  std::mt19937 rng{42};
  const double wr_rated = mo.rated_omega_r();
  std::uniform_real_distribution<double> speed(-2.0 * wr_rated, 2.0 * wr_rated), slip(-30.0, 30.0);
  for (const ObserverOptions& o : sample_methods()) {
    for (int trial = 0; trial < 20; ++trial) {
      const double wr = speed(rng), we = wr + slip(rng);
      const auto t = transfer_coefficients(mo, wr, observer_gains(mo, wr, o));
      const RealRational G22 = transfer_G22(mo, t, we);
      const obstab::core::ComplexRational G = transfer_G(mo, t);
      for (double f : log_grid(0.1, 1e5, 60)) {
        const cd s(0.0, f);
        const cd a = G22(s), b = G22_by_rotation(G, we, s);
        // quartic/cubic evaluation vs two quadratics: rounding ~1e-13 relative away from zeros;
        // 1e-9 of the larger of |a| and the two rotated terms covers cancellation at the zeros.
        const double scale = std::abs(G(s + cd(0, we))) + std::abs(conjugated_coefficients(G)(s - cd(0, we)));
        CHECK(std::abs(a - b) <= 1e-9 * scale);
      }
    }
  }
}

TEST_CASE("critical frequency: conventional k w_r R_s L_r/(R_s L_r + R_r L_s), (19) -D/A, proposed 0",
          "[im][transfer]") {
  const MotorParameters mo;
  for (double w : {-731.0, -100.0, 0.0, 50.0, 365.0}) {
    for (double k : {0.8, 1.0, 1.3, 3.0}) {
      ObserverOptions o;
      o.method = ObserverMethod::conventional;
      o.k = k;
      const double want = k * w * mo.R_s * mo.L_r / (mo.R_s * mo.L_r + mo.R_r * mo.L_s);
      CHECK(critical_frequency(mo, w, o) == Approx(want).margin(1e-12 * std::abs(w) + 1e-14));
    }
    ObserverOptions p;
    p.method = ObserverMethod::proposed;
    CHECK(std::abs(critical_frequency(mo, w, p)) < 1e-9 * std::max(std::abs(w), p.wn_min));
    ObserverOptions q;
    q.method = ObserverMethod::poles;
    q.pole1 = cd(-150.0, -40.0);
    q.pole2 = cd(-400.0, 90.0);
    const auto d = DesiredPolynomial::from_roots(q.pole1, q.pole2);
    CHECK(critical_frequency(mo, w, q) == Approx(-d.D / d.A).epsilon(1e-9));
  }
  // Table I, equal split, k = 1: w_c / w_r = R_s/(R_s + R_r)
  CHECK(mo.R_s / (mo.R_s + mo.R_r) == Approx(0.384 / 0.72));
}

TEST_CASE("Routh-Hurwitz of the G'22 numerator agrees with the location of its zeros", "[im][transfer]") {
  const MotorParameters mo;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> speed(-731.0, 731.0), slip(-60.0, 60.0);
  int checked = 0, unstable = 0;
  for (const ObserverOptions& o : sample_methods()) {
    for (int trial = 0; trial < 300; ++trial) {
      const double wr = speed(rng), we = wr + slip(rng);
      const auto t = transfer_coefficients(mo, wr, observer_gains(mo, wr, o));
      const auto z = zeros_G22(t, we);
      REQUIRE(z.size() == 3);
      double max_re = -1e300;
      for (const cd& zi : z) max_re = std::max(max_re, zi.real());
      double scale = 0.0;
      for (const cd& zi : z) scale = std::max(scale, std::abs(zi));
      if (std::abs(max_re) < 1e-7 * scale) continue;  // on the boundary within root accuracy
      ++checked;
      const auto rh = numerator_routh_hurwitz(t, we);
      CHECK(rh.hurwitz() == (max_re < 0.0));
      if (max_re >= 0.0) ++unstable;
      // (13) is the a0 condition when x > 0
      if (rh.a2 > 0.0) CHECK((rh.a0 > 0.0) == condition_13(we, critical_frequency(t)));
    }
  }
  CHECK(checked > 1500);
  CHECK(unstable > 0);  // the sample does contain non-minimum-phase cases (conventional, regenerating)
}

TEST_CASE("speed-loop closed-loop poles are roots of 1 + L(s) of (10)", "[im][transfer]") {
  const MotorParameters mo;
  const SpeedLoopOptions pi;
  const double flux = rated_rotor_flux(mo);
  for (const ObserverOptions& o : sample_methods()) {
    for (double wr : {-300.0, 20.0, 377.0}) {
      const double we = wr + 10.0;
      const auto t = transfer_coefficients(mo, wr, observer_gains(mo, wr, o));
      const auto poles = speed_loop_closed_loop_poles(mo, t, we, flux, pi);
      REQUIRE(poles.size() == 5);
      const RealRational L = speed_loop(mo, t, we, flux, pi);
      for (const cd& p : poles) {
        // polynomial form of 1 + L = 0: c s D + |lambda|^2 (K_P s + K_I) N = 0; residual relative to
        // the magnitudes of its two terms, 1e-9 (scaled companion matrix + Newton polish: ~1e-14).
        cd den = 0.0, num = 0.0;
        for (double c : L.den) den = den * p + c;
        for (double c : L.num) num = num * p + c;
        CHECK(std::abs(den + num) <= 1e-9 * (std::abs(den) + std::abs(num)));
      }
    }
  }
  SpeedLoopOptions bad;
  bad.K_P = -1.0;
  CHECK_THAT(bad.validate(), Catch::StartsWith("im.speed.K_P = -1: must be finite and >= 0"));
}

TEST_CASE("G'22 from the core complex frequency response of rotated G equals the closed form (9)",
          "[im][transfer]") {
  const MotorParameters mo;
  const auto w = obstab::core::logspace(0.1, 1e5, 300);
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> speed(-731.0, 731.0), slip(-30.0, 30.0);
  for (const ObserverOptions& o : sample_methods()) {
    for (int trial = 0; trial < 5; ++trial) {
      OperatingPoint op;
      op.omega_r = speed(rng);
      op.omega_slip = slip(rng);
      const auto closed = bode_G22(mo, o, op, w);
      const auto t = transfer_coefficients(mo, op.omega_r, observer_gains(mo, op.omega_r, o));
      const auto rotated = G22_response_by_rotation(transfer_G(mo, t), op.omega_e(), w);
      const auto G = transfer_G(mo, t);
      for (std::size_t i = 0; i < w.size(); ++i) {
        const double scale = std::abs(G(cd(0.0, w[i] + op.omega_e()))) +
                             std::abs(conjugated_coefficients(G)(cd(0.0, w[i] - op.omega_e())));
        CHECK(std::abs(closed.value[i] - rotated.value[i]) <= 1e-9 * scale);  // as above
      }
      // both unwrap the phase along the same grid: equal phase curves where |G'22| is not tiny
      CHECK(std::abs(closed.phase_deg.back() - rotated.phase_deg.back()) < 1e-6);
    }
  }
}

TEST_CASE("speed-loop margins are consistent with the closed-loop poles of (10)", "[im][transfer]") {
  const MotorParameters mo;
  const SpeedLoopOptions pi;
  const auto w = obstab::core::logspace(0.01, 1e5, 400);
  ObserverOptions conv;
  conv.method = ObserverMethod::conventional;
  conv.k = 1.0;
  OperatingPoint motoring;  // 1000 r/min, rated slip: stable for every method
  motoring.omega_r = mo.rpm_to_electrical(1000.0);
  motoring.omega_slip = mo.rated_slip();
  const auto a = analyze_speed_loop(mo, conv, pi, motoring, w);
  CHECK(a.closed_loop_stable);
  REQUIRE(std::isfinite(a.margins.gain_crossover_w));
  CHECK(a.margins.phase_margin_deg > 0.0);
  CHECK(std::abs(std::abs(speed_loop(mo,
                                     transfer_coefficients(mo, motoring.omega_r,
                                                           observer_gains(mo, motoring.omega_r, conv)),
                                     motoring.omega_e(), motoring.rotor_flux,
                                     pi)(cd(0.0, a.margins.gain_crossover_w))) -
                 1.0) < 1e-9);
  // regenerating inside the conventional unstable band: omega_e = omega_c / 2 (see (13))
  OperatingPoint regen = motoring;
  regen.omega_r = mo.rpm_to_electrical(100.0);
  const double wc = critical_frequency(mo, regen.omega_r, conv);
  regen.omega_slip = 0.5 * wc - regen.omega_r;
  const auto b = analyze_speed_loop(mo, conv, pi, regen, w);
  CHECK_FALSE(b.closed_loop_stable);
  ObserverOptions prop;  // proposed gains at the same point: stable
  const auto c = analyze_speed_loop(mo, prop, pi, regen, w);
  CHECK(c.closed_loop_stable);
}
