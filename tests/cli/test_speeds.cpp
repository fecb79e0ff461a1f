// Tests of src/cli/speeds.hpp: the r/min <-> p.u. conversion of each motor, the speed options and
// ranges (forms, defaults, conflicts) and the damping of a pole (MATLAB's damp); the parameter
// mismatch of the IM observer (src/cli/mismatch.hpp, im_options.hpp).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "im_options.hpp"
#include "mismatch.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/pmsm/motor.hpp"
#include "speeds.hpp"

#include "../support/motors.hpp"

using Catch::Matchers::Contains;
using obstab::cli::Damping;
using obstab::cli::pole_damping;
using obstab::cli::SpeedConversion;
using obstab::cli::SpeedOption;
using obstab::cli::SpeedRange;
using obstab::cli::SpeedUnit;

namespace {

void parse(CLI::App& app, std::vector<std::string> args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses a reversed vector
  app.parse(reversed);
}

}  // namespace

TEST_CASE("speeds: r/min per p.u. is 60 f_N / pole pairs of the configured motor", "[cli][speeds]") {
  // paper 001 PMSM: 60 * 75 Hz / 3 = 1500 r/min
  CHECK(SpeedConversion::of(obstab::pmsm::MotorParameters{}).rpm_per_pu() == 1500.0);
  // paper 002 (Table I) IM: 60 * 60 Hz / (4 / 2) = 1800 r/min, so 1800 r/min = 1 p.u. exactly
  const SpeedConversion table1 = SpeedConversion::of(obstab::im::MotorParameters{});
  CHECK(table1.rpm_per_pu() == 1800.0);
  CHECK(table1.convert(1.0, SpeedUnit::pu, SpeedUnit::rpm) == 1800.0);
  CHECK(table1.convert(1800.0, SpeedUnit::rpm, SpeedUnit::pu) == 1.0);

  // small IPMSM, 100 Hz, 4 pole pairs: 60 * 100 / 4 = 1500 r/min; 750 r/min = 0.5 p.u.
  const obstab::pmsm::MotorParameters ipmsm = obstab::test_support::small_ipmsm();
  CHECK(SpeedConversion::of(ipmsm).convert(750.0, SpeedUnit::rpm, SpeedUnit::pu) == 0.5);
  // large surface PMSM, 50 Hz, 5 pole pairs: 60 * 50 / 5 = 600 r/min; 0.25 p.u. = 150 r/min
  const obstab::pmsm::MotorParameters spmsm = obstab::test_support::large_spmsm();
  CHECK(SpeedConversion::of(spmsm).rpm_per_pu() == 600.0);
  CHECK(SpeedConversion::of(spmsm).convert(0.25, SpeedUnit::pu, SpeedUnit::rpm) == 150.0);
  // 2.2 kW and 30 kW IMs, 50 Hz, 4 poles: 60 * 50 / 2 = 1500 r/min; 1430 r/min = 1430/1500 p.u.,
  // 1475 r/min = 1475/1500 p.u.
  const obstab::im::MotorParameters im22 = obstab::test_support::im_2k2();
  CHECK(SpeedConversion::of(im22).convert(im22.rated_rpm, SpeedUnit::rpm, SpeedUnit::pu) ==
        Approx(0.953333333333333));
  CHECK(SpeedConversion::of(obstab::test_support::im_30k()).rpm_per_pu() == 1500.0);
  CHECK(SpeedConversion::of(obstab::test_support::im_30k()).convert(1475.0, SpeedUnit::rpm, SpeedUnit::pu) ==
        Approx(0.983333333333333));
  // the same p.u. speed is the same electrical angular speed 2 pi f_N p.u. on the motor's own scale
  CHECK(im22.rpm_to_electrical(SpeedConversion::of(im22).convert(0.5, SpeedUnit::pu, SpeedUnit::rpm)) ==
        Approx(0.5 * 2 * obstab::pi<double> * 50.0));
  // 6-pole IM, 60 Hz: 60 * 60 / 3 = 1200 r/min
  obstab::im::MotorParameters im6;
  im6.poles = 6;
  CHECK(SpeedConversion::of(im6).rpm_per_pu() == 1200.0);
}

TEST_CASE("speeds: one speed in one of its forms", "[cli][speeds]") {
  const SpeedConversion c(1500.0);
  auto make = [](CLI::App& app, SpeedOption& s) {
    s.add_options(app, "speed", "", "--speed", SpeedUnit::pu);
  };
  SECTION("the default when none is given, named by the older option") {
    CLI::App app;
    SpeedOption s;
    make(app, s);
    parse(app, {});
    const auto g = s.resolve(0.25, SpeedUnit::pu);
    CHECK(g.option == "--speed");
    CHECK(g.in(SpeedUnit::rpm, c) == 375.0);  // 0.25 * 1500
    CHECK_THROWS_WITH(s.required(), "--speed: required (or --speed-pu or --speed-rpm)");
  }
  SECTION("--speed-rpm converts, --speed-pu and --speed agree") {
    for (const auto& args : std::vector<std::vector<std::string>>{{"--speed-rpm", "750"},
                                                                  {"--speed-pu", "0.5"},
                                                                  {"--speed", "0.5"}}) {
      CLI::App app;
      SpeedOption s;
      make(app, s);
      parse(app, args);
      CHECK(s.required().option == args[0]);
      CHECK(s.required().in(SpeedUnit::pu, c) == 0.5);  // 750 / 1500
    }
  }
  SECTION("two forms of one speed are an error naming both") {
    CLI::App app;
    SpeedOption s;
    make(app, s);
    parse(app, {"--speed-rpm", "750", "--speed-pu", "0.5"});
    CHECK_THROWS_WITH(s.required(), Contains("--speed-rpm = 750: conflicts with --speed-pu = 0.5"));
  }
}

TEST_CASE("speeds: a range keeps the unit the user gave", "[cli][speeds]") {
  const SpeedConversion c(1800.0);
  auto make = [](CLI::App& app, SpeedRange& r) { r.add_options(app, "lowest", "highest", "", ""); };
  SECTION("defaults in r/min, a p.u. end: the other end converted into p.u.") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-pu-max", "0.5"});
    const auto v = r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm);
    CHECK(v.unit() == SpeedUnit::pu);
    CHECK(v.min.value == -1.0);  // -1800 / 1800
    CHECK(v.min.option == "--speed-pu-min");
    CHECK(v.max.option == "--speed-pu-max");
    // grid: linspace(-1, 0.5, 4) = -1, -0.5, 0, 0.5 p.u. = -1800, -900, 0, 900 r/min
    CHECK(v.grid(4, SpeedUnit::pu, c) == std::vector<double>{-1.0, -0.5, 0.0, 0.5});
    CHECK(v.grid(4, SpeedUnit::rpm, c) == std::vector<double>{-1800.0, -900.0, 0.0, 900.0});
  }
  SECTION("nothing given: the defaults, under the default unit's names") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {});
    const auto v = r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm);
    CHECK(v.min.option == "--speed-rpm-min");
    CHECK(v.max.value == 1800.0);
  }
  SECTION("ends in different units are an error") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-rpm-min", "0", "--speed-pu-max", "1"});
    CHECK_THROWS_WITH(
        r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm),
        "--speed-pu-max = 1: in p.u., but --speed-rpm-min = 0 is in r/min (give both ends of the "
        "range in one unit)");
  }
  SECTION("two forms of one end are an error") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-rpm-min", "0", "--speed-pu-min", "0"});
    CHECK_THROWS_WITH(r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm), Contains("conflicts with"));
  }
}

TEST_CASE("speeds: damping and natural frequency as MATLAB's damp", "[cli][speeds]") {
  // p = -3 + 4j: |p| = sqrt(9 + 16) = 5, zeta = 3 / 5 = 0.6
  Damping d = pole_damping({-3.0, 4.0});
  CHECK(d.wn == Approx(5.0));
  CHECK(d.zeta == Approx(0.6));
  // the conjugate has the same damping
  CHECK(pole_damping({-3.0, -4.0}).zeta == Approx(0.6));
  // p = 2 (unstable, real): wn = 2, zeta = -1 (MATLAB's example: pole 1 has damping -1)
  d = pole_damping({2.0, 0.0});
  CHECK(d.wn == Approx(2.0));
  CHECK(d.zeta == Approx(-1.0));
  // p = -7: zeta = 1; p = 10j: zeta = 0
  CHECK(pole_damping({-7.0, 0.0}).zeta == Approx(1.0));
  CHECK(pole_damping({0.0, 10.0}).zeta == Approx(0.0).margin(1e-15));
  CHECK(pole_damping({0.0, 10.0}).wn == Approx(10.0));
  // p = 1 + 1j: wn = sqrt 2, zeta = -1 / sqrt 2 = -0.70710678
  CHECK(pole_damping({1.0, 1.0}).zeta == Approx(-0.7071067811865476));
  // the origin: wn = 0 and zeta = -1 (MATLAB: -cos(angle(0)) = -cos(0)), also for -0
  CHECK(pole_damping({0.0, 0.0}).zeta == -1.0);
  CHECK(pole_damping({0.0, 0.0}).wn == 0.0);
  CHECK(pole_damping({-0.0, 0.0}).zeta == -1.0);
}

// ---------------------------------------------------------------------------------------------
// Parameter mismatch of the IM observer (src/cli/mismatch.hpp, im_options.hpp).

namespace {

obstab::cli::Mismatch im_mismatch(const std::vector<std::string>& typed) {
  return obstab::cli::parse_mismatch("--mismatch", typed, obstab::cli::im_mismatch_spec());
}

// The equilibria of the observer as roots of one scalar function, independent of the builder's
// Newton method: with the motor at its steady state in the rotor-flux frame,
//   i_s = (|lambda_r|/L_m)(1 + j omega_slip tau_r),
//   u_s = (R_s + j omega_e sigma L_s) i_s + j omega_e (L_m/L_r)|lambda_r|,
// the observer (5) at a constant speed estimate w is linear in its states: in the frame rotating
// at omega_e (complex notation, observer's coefficients at w, gains H_1, H_2 at w)
//   (a11 - H_1 - j w_e) i_est + a12(w) lambda_est = -b1 u_s - H_1 i_s
//   (a21 - H_2) i_est + (a22(w) - j w_e) lambda_est = -H_2 i_s,
// and with K_I > 0 the equilibrium needs eps(w) = Im(conj(lambda_est)(i_est - i_s)) = 0.
struct ScalarEquilibrium {
  double eps;
  std::complex<double> flux_est;
};
ScalarEquilibrium scalar_equilibrium(const obstab::im::ClosedLoopModel& p,
                                     const obstab::im::MotorParameters& o, double w) {
  using cd = std::complex<double>;
  const obstab::im::MotorParameters& m = p.motor;
  const double w_e = p.omega_e(), flux = p.rotor_flux;
  const cd i_s = (flux / m.L_m) * cd(1.0, p.omega_slip * m.tau_r());
  const cd u_s = cd(m.R_s, w_e * m.sigma() * m.L_s) * i_s + cd(0.0, w_e * m.L_m / m.L_r * flux);
  const auto g = obstab::im::observer_gains(o, w, p.observer);
  const cd H1(g.h1, g.h2), H2(g.h3, g.h4);
  const cd A11 = o.a_r11() - H1 - cd(0.0, w_e), A12(o.a_r12(), o.a_i12(w));
  const cd A21 = o.a_r21() - H2, A22 = cd(o.a_r22(), o.a_i22(w) - w_e);
  const cd r1 = -o.b_1() * u_s - H1 * i_s, r2 = -H2 * i_s;
  const cd det = A11 * A22 - A12 * A21;
  const cd i_est = (r1 * A22 - A12 * r2) / det, l_est = (A11 * r2 - A21 * r1) / det;
  return {(std::conj(l_est) * (i_est - i_s)).imag(), l_est};
}

// Roots w of eps within omega_r +- 60 rad/s whose flux estimate is within 90 degrees of the
// motor's (the equilibria near the true state), by sign changes on a 0.01 rad/s grid and bisection.
std::vector<double> near_roots(const obstab::im::ClosedLoopModel& p, const obstab::im::MotorParameters& o) {
  std::vector<double> roots;
  const double lo = p.omega_r - 60.0, step = 0.01;
  double a = lo, fa = scalar_equilibrium(p, o, a).eps;
  for (int k = 1; k <= 12000; ++k) {
    const double b = lo + k * step, fb = scalar_equilibrium(p, o, b).eps;
    if ((fa > 0) != (fb > 0)) {
      double x0 = a, x1 = b, f0 = fa;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (x0 + x1), fm = scalar_equilibrium(p, o, mid).eps;
        if ((fm > 0) == (f0 > 0)) {
          x0 = mid;
          f0 = fm;
        } else {
          x1 = mid;
        }
      }
      if (scalar_equilibrium(p, o, x0).flux_est.real() > 0.0) roots.push_back(x0);
    }
    a = b;
    fa = fb;
  }
  return roots;
}

}  // namespace

TEST_CASE("mismatch: the observer's parameters of each key", "[cli][mismatch]") {
  using obstab::cli::im_observer_parameters;
  const obstab::im::MotorParameters m = obstab::test_support::im_2k2();
  // R_s: 0.9 x 3.0 Ohm = 2.7 Ohm; R_r 1.25 x 2.2 = 2.75 Ohm
  obstab::im::MotorParameters o = im_observer_parameters(m, im_mismatch({"im.R_s=-0.1", "im.R_r=0.25"}));
  CHECK(o.R_s == Approx(2.7).epsilon(1e-15));
  CHECK(o.R_r == Approx(2.75).epsilon(1e-15));
  CHECK(o.L_m == m.L_m);
  // L_m +5 %: 0.42 H; the leakage inductances 0.412 - 0.40 = 0.012 H kept: L_s = L_r = 0.432 H
  o = im_observer_parameters(m, im_mismatch({"im.L_m=0.05"}));
  CHECK(o.L_m == Approx(0.42).epsilon(1e-15));
  CHECK(o.L_s == Approx(0.432).epsilon(1e-15));
  CHECK(o.L_r == Approx(0.432).epsilon(1e-15));
  // L_sigma +20 %: sigma L_s = 0.412 - 0.16/0.412 = 0.0236504854 H -> 0.0283805825 H, L_m kept,
  // L_s = L_r = (t + sqrt(t^2 + 4 L_m^2))/2 = (0.0283805825 + 0.8005032526)/2 = 0.4144419176 H
  o = im_observer_parameters(m, im_mismatch({"im.L_sigma=0.2"}));
  CHECK(o.L_m == m.L_m);
  CHECK(o.L_s == Approx(0.4144419176).epsilon(1e-9));
  CHECK(o.L_r == o.L_s);
  CHECK(o.L_sigma() == Approx(1.2 * (0.412 - 0.16 / 0.412)).epsilon(1e-12));
  // 30 kW motor: L_m +5 % (0.0315 H) with L_s +10 % (0.03432 H): L_r keeps its leakage,
  // 0.0312 - 0.030 + 0.0315 = 0.0327 H
  const obstab::im::MotorParameters big = obstab::test_support::im_30k();
  o = im_observer_parameters(big, im_mismatch({"im.L_s=0.1", "im.L_m=0.05"}));
  CHECK(o.L_m == Approx(0.0315).epsilon(1e-14));
  CHECK(o.L_s == Approx(0.03432).epsilon(1e-14));
  CHECK(o.L_r == Approx(0.0327).epsilon(1e-14));
  // an observer that is no motor: L_s -90 % is below L_m
  CHECK_THROWS_WITH(im_observer_parameters(big, im_mismatch({"im.L_s=-0.9"})),
                    Contains("--mismatch: im.L_s=-0.9: gives the observer's im.L_m"));
  // parse errors name what was typed
  CHECK_THROWS_WITH(im_mismatch({"pmsm.L_q=-0.1"}),
                    Contains("--mismatch: pmsm.L_q=-0.1: a key of the pmsm motor"));
  CHECK_THROWS_WITH(im_mismatch({"im.R_s=0.1", "im.R_s=0.2"}), Contains("im.R_s given twice"));
  CHECK_THROWS_WITH(im_mismatch({"im.R_s=-1"}), Contains("must be > -1"));
  CHECK_THROWS_WITH(im_mismatch({"im.R_s=0.1x"}), Contains("REL '0.1x' is not a finite number"));
  const obstab::cli::MismatchAxis axis =
      obstab::cli::parse_mismatch_axis("--vary", "im.R_r=-0.5:0.5:21", obstab::cli::im_mismatch_spec());
  CHECK(axis.key == "im.R_r");
  CHECK(axis.lo == -0.5);
  CHECK(axis.hi == 0.5);
  CHECK(axis.points == 21);
  CHECK_THROWS_WITH(obstab::cli::parse_mismatch_axis("--vary", "im.R_r=0.5:-0.5:21",
                                                     obstab::cli::im_mismatch_spec()),
                    Contains("LO must be < HI"));
}

TEST_CASE("mismatch: zero error gives the closed-form closed loop", "[cli][mismatch]") {
  // The builder (motor + observer linearized by AutoDiff at the equilibrium found by continuation)
  // against the hand-written closed form closed_loop_matrix (6)+(8): the same eigenvalues.
  int checked = 0;
  for (const obstab::im::MotorParameters& motor :
       {obstab::im::MotorParameters{}, obstab::test_support::im_2k2(), obstab::test_support::im_30k()}) {
    obstab::im::ClosedLoopModel p;
    p.motor = motor;
    p.observer.wn_min = 2.0 * M_PI * 10.0 * motor.f_N / 60.0;
    p.rotor_flux = obstab::im::rated_rotor_flux(motor);
    for (const double rpm : {-1500.0, -200.0, 35.0, 700.0, 1700.0})
      for (const double slip : {-20.0, -3.0, 4.0, 25.0}) {
        p.omega_r = motor.rpm_to_electrical(rpm);
        p.omega_slip = slip;
        const obstab::cli::LoopPoint lp =
            obstab::cli::evaluate_loop(p,
                                       obstab::cli::im_observer_parameters(motor, im_mismatch({"im.R_s=0"})),
                                       1e-9);
        REQUIRE(lp.determined);
        const Eigen::Matrix<double, 5, 5> Ab = lp.lin.error.A, Ac = obstab::im::closed_loop_matrix(p);
        Eigen::VectorXcd eb = Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>>(Ab).eigenvalues();
        Eigen::VectorXcd ec = Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>>(Ac).eigenvalues();
        const auto less = [](std::complex<double> a, std::complex<double> b) {
          return a.real() < b.real() || (a.real() == b.real() && a.imag() < b.imag());
        };
        std::sort(eb.data(), eb.data() + 5, less);
        std::sort(ec.data(), ec.data() + 5, less);
        const double scale = ec.cwiseAbs().maxCoeff();
        // each closed-form eigenvalue has a builder eigenvalue within 1e-12 of the spectral radius
        for (Eigen::Index i = 0; i < 5; ++i) {
          double nearest = std::numeric_limits<double>::infinity();
          for (Eigen::Index j = 0; j < 5; ++j) nearest = std::min(nearest, std::abs(ec(i) - eb(j)));
          CHECK(nearest <= 1e-12 * scale);
        }
        CHECK(lp.lin.omega_r_est == Approx(p.omega_r).margin(1e-9 * std::max(1.0, std::abs(p.omega_r))));
        ++checked;
      }
  }
  CHECK(checked == 3 * 5 * 4);
}

TEST_CASE(
    "mismatch: a stator-resistance error loses the equilibrium near zero stator frequency, on the "
    "regenerating side when R_s is underestimated",
    "[cli][mismatch]") {
  // At 100 r/min (omega_r = 20.94 rad/s) with slip -15 rad/s the motor regenerates with
  // 0 < omega_e = 5.94 rad/s < omega_r; with slip -25 rad/s, omega_e = -4.06 rad/s < 0 (plugging).
  // An observer R_s 10 % low loses the equilibrium connected to the exact observer's in the
  // regenerating case and keeps it in the other; 10 % high the other way round. Checked against the
  // scalar equilibrium condition eps(w) = 0 (independent of the builder): where the builder finds
  // the equilibrium, eps has a root at its speed estimate; where it reports it lost, eps has no root
  // within omega_r +- 60 rad/s with the flux estimate within 90 degrees of the motor's.
  for (const obstab::im::MotorParameters& motor :
       {obstab::im::MotorParameters{}, obstab::test_support::im_2k2()}) {
    obstab::im::ClosedLoopModel p;
    p.motor = motor;
    p.observer.wn_min = 2.0 * M_PI * 10.0 * motor.f_N / 60.0;
    p.rotor_flux = obstab::im::rated_rotor_flux(motor);
    p.omega_r = motor.rpm_to_electrical(100.0);
    struct Case {
      const char* rs;
      double slip;
      bool found;
    };
    for (const Case& c : {Case{"im.R_s=-0.1", -15.0, false}, Case{"im.R_s=0.1", -15.0, true},
                          Case{"im.R_s=-0.1", -25.0, true}, Case{"im.R_s=0.1", -25.0, false}}) {
      INFO(c.rs << " slip " << c.slip << " motor R_s " << motor.R_s);
      p.omega_slip = c.slip;
      const obstab::im::MotorParameters o = obstab::cli::im_observer_parameters(motor, im_mismatch({c.rs}));
      const obstab::cli::LoopPoint lp = obstab::cli::evaluate_loop(p, o, 1e-9);
      const std::vector<double> roots = near_roots(p, o);
      CHECK(lp.determined == c.found);
      if (c.found) {
        CHECK(lp.equilibrium == obstab::cli::LoopPoint::Equilibrium::found);
        REQUIRE(!roots.empty());
        double nearest = std::numeric_limits<double>::infinity();
        for (const double r : roots) nearest = std::min(nearest, std::abs(r - lp.lin.omega_r_est));
        CHECK(nearest <= 1e-7 * std::max(1.0, std::abs(lp.lin.omega_r_est)));
        // the speed error has the sign of the R_s error here (R_s high: estimate above the speed)
        CHECK(((lp.lin.omega_r_est - p.omega_r) > 0) == (o.R_s > motor.R_s));
      } else {
        CHECK(lp.equilibrium == obstab::cli::LoopPoint::Equilibrium::lost);
        CHECK(roots.empty());
      }
    }
  }
}
