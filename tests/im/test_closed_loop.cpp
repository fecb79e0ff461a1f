// Tests of include/obstab/im/closed_loop.hpp: the 5-state closed loop (6) + (8), stability map
// against condition (13), observer pole loci.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/linearize.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/im/closed_loop.hpp"

#include "../support/motors.hpp"

using namespace obstab::im;
using cd = std::complex<double>;

namespace {

std::vector<ObserverOptions> methods() {
  std::vector<ObserverOptions> v;
  for (double k : {1.0, 1.3, 2.5}) {
    ObserverOptions o;
    o.method = ObserverMethod::conventional;
    o.k = k;
    v.push_back(o);
  }
  ObserverOptions p;
  v.push_back(p);  // proposed, zeta = 1
  p.zeta = 0.6;
  p.wn_min = 20.0;
  v.push_back(p);
  ObserverOptions q;
  q.method = ObserverMethod::poles;
  q.pole1 = cd(-120.0, -30.0);
  q.pole2 = cd(-350.0, 60.0);
  v.push_back(q);
  return v;
}

ClosedLoopModel random_model(std::mt19937& rng, const ObserverOptions& o) {
  std::uniform_real_distribution<double> speed(-731.0, 731.0), slip(-30.0, 30.0), flux(0.2, 0.6);
  ClosedLoopModel m;
  m.observer = o;
  m.omega_r = speed(rng);
  m.omega_slip = slip(rng);
  m.rotor_flux = flux(rng);
  return m;
}

obstab::core::RealStateSpace to_state_space(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            const Eigen::MatrixXd& C) {
  obstab::core::RealStateSpace s;
  s.A = A;
  s.B = B;
  s.C = C;
  s.D = Eigen::MatrixXd::Zero(C.rows(), B.cols());
  return s;
}

}  // namespace

TEST_CASE("AutoDiff linearization of the nonlinear closed loop equals the closed-form 5-state model",
          "[im][closed_loop]") {
  std::mt19937 rng{42};
  for (const ObserverOptions& o : methods()) {
    for (int trial = 0; trial < 20; ++trial) {
      const ClosedLoopModel model = random_model(rng, o);
      REQUIRE(model.validate().empty());
      const auto lin = obstab::core::linearize(model, model.equilibrium_state(), model.equilibrium_input());
      const ClosedLoopLinear cf = closed_loop_linear(model);
      CHECK(lin.f0.norm() == 0.0);  // the operating point is an equilibrium (exactly)
      // AutoDiff vs closed form: same arithmetic up to reassociation, ~1e-15 relative; 1e-12
      const double scale = cf.A.norm();
      CHECK((lin.A - cf.A).norm() <= 1e-12 * scale);
      CHECK((lin.B - cf.B).norm() <= 1e-12 * cf.B.norm());
      // central differences: ~eps^(2/3) relative (core/linearize.hpp), 1e-7
      const auto num =
          obstab::core::linearize_numeric([&model](const Eigen::VectorXd& x, const Eigen::VectorXd& u)
                                              -> Eigen::VectorXd { return model(x, u); },
                                          model.equilibrium_state(), model.equilibrium_input());
      CHECK((num.A - cf.A).norm() <= 1e-7 * scale);
    }
  }
}

TEST_CASE("5-state closed-loop eigenvalues are the roots of 1 + L(s) of (10)", "[im][closed_loop]") {
  std::mt19937 rng{42};
  for (const ObserverOptions& o : methods()) {
    for (int trial = 0; trial < 20; ++trial) {
      const ClosedLoopModel model = random_model(rng, o);
      Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(closed_loop_matrix(model), false);
      const auto t =
          transfer_coefficients(model.motor, model.omega_r, observer_gains(model.motor, model.omega_r, o));
      const auto roots =
          speed_loop_closed_loop_poles(model.motor, t, model.omega_e(), model.rotor_flux, model.speed);
      double scale = 0.0;
      for (const cd& r : roots) scale = std::max(scale, std::abs(r));
      for (int i = 0; i < 5; ++i) {
        double best = 1e300;
        for (const cd& r : roots) best = std::min(best, std::abs(es.eigenvalues()(i) - r));
        // two different eigenvalue problems (5x5 matrix, degree-5 polynomial): ~1e-12 of the
        // spectral radius; near-double roots lose half the digits, so 1e-7
        CHECK(best <= 1e-7 * scale);
      }
    }
  }
}

TEST_CASE("transfer functions of the 5-state model: G'22 a third way, and (10)", "[im][closed_loop]") {
  std::mt19937 rng{42};
  const auto w = obstab::core::logspace(0.1, 1e5, 120);
  for (const ObserverOptions& o : methods()) {
    for (int trial = 0; trial < 5; ++trial) {
      const ClosedLoopModel model = random_model(rng, o);
      const double flux = model.rotor_flux, c = model.motor.c();
      // open loop: Delta_omega -> eps = |lambda| e_iq equals -|lambda|^2 G'22 (section (9)-(10))
      Eigen::MatrixXd b(4, 1), r(1, 4);
      b << 0.0, -flux / c, 0.0, flux;
      r << 0.0, flux, 0.0, 0.0;
      const auto open =
          obstab::core::frequency_response(to_state_space(error_matrix_flux_frame(model), b, r), w);
      const auto g22 = bode_G22(model.motor, o, model.op(), w);
      const auto t =
          transfer_coefficients(model.motor, model.omega_r, observer_gains(model.motor, model.omega_r, o));
      const RealRational L = speed_loop(model.motor, t, model.omega_e(), flux, model.speed);
      const ClosedLoopLinear lin = closed_loop_linear(model);
      const auto closed = obstab::core::frequency_response(to_state_space(lin.A, lin.B, lin.C), w);
      for (std::size_t i = 0; i < w.size(); ++i) {
        const cd want = -flux * flux * g22.value[i];
        // Hessenberg solve vs quartic closed form; 1e-8 relative (cond(jwI - A) up to ~1e4 near
        // lightly damped observer poles)
        CHECK(std::abs(open.value[i] - want) <= 1e-8 * (std::abs(want) + 1e-12 * flux * flux / c));
        const cd Li = L(cd(0.0, w[i]));
        const cd T = Li / (1.0 + Li);
        CHECK(std::abs(closed.value[i] - T) <= 1e-8 * (std::abs(T) + 1e-12));
      }
    }
  }
}

TEST_CASE("conventional gains (k = 1): unstable regenerating band equals condition (13)",
          "[im][closed_loop]") {
  // At 100 r/min the 5-state model is unstable exactly for omega_e in (0, omega_c), i.e.
  // slip in (-omega_r, omega_c - omega_r): the closed-loop constant term is |lambda|^2 K_I x w_e (w_e - w_c).
  ClosedLoopModel model;
  model.observer.method = ObserverMethod::conventional;
  model.observer.k = 1.0;
  model.omega_r = model.motor.rpm_to_electrical(100.0);
  const double wc = critical_frequency(model.motor, model.omega_r, model.observer);
  const auto grid = obstab::core::linspace(-40.0, 20.0, 121);
  const auto report = obstab::core::stability_intervals(
      [model](double slip) mutable -> Eigen::MatrixXd {
        model.omega_slip = slip;
        return closed_loop_matrix(model);
      },
      grid);
  REQUIRE(report.unstable.size() == 1);
  CHECK(report.unstable[0].lo == Approx(-model.omega_r).margin(1e-6));      // omega_e = 0
  CHECK(report.unstable[0].hi == Approx(wc - model.omega_r).margin(1e-6));  // omega_e = omega_c
  CHECK(report.unstable[0].hi < 0.0);  // regenerating (slip opposite to speed)
}

TEST_CASE(
    "stability map: conventional gains have a regenerating unstable region, proposed gains only w_e = 0",
    "[im][closed_loop]") {
  const MotorParameters mo;
  const SpeedLoopOptions pi;
  MapOptions grid;
  grid.speed_rpm_min = -1800.0;
  grid.speed_rpm_max = 1800.0;
  grid.speed_points = 37;
  grid.slip_min = -30.0;
  grid.slip_max = 30.0;
  grid.slip_points = 31;
  ObserverOptions conv;
  conv.method = ObserverMethod::conventional;
  conv.k = 1.0;
  const auto a = stability_map(mo, conv, pi, rated_rotor_flux(mo), grid);
  REQUIRE(a.p1.size() == 37);
  REQUIRE(a.p2.size() == 31);
  CHECK(a.p1[1] == -1700.0);  // step 3600 / 36 = 100 r/min
  CHECK(a.p2[1] == -28.0);    // step 60 / 30 = 2 rad/s
  CHECK(not_stable_points(a) > 10);
  for (std::size_t i = 0; i < a.p1.size(); ++i)
    for (std::size_t j = 0; j < a.p2.size(); ++j) {
      const double w_r = mo.rpm_to_electrical(a.p1[i]), slip = a.p2[j];
      // the map's verdict is closed_loop_verdict at the same point (one computation, two paths)
      ClosedLoopModel m;
      m.motor = mo;
      m.observer = conv;
      m.speed = pi;
      m.rotor_flux = rated_rotor_flux(mo);
      m.omega_r = w_r;
      m.omega_slip = slip;
      const ClosedLoopVerdict v = closed_loop_verdict(m);
      CHECK(a.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) == v.max_real_part);
      CHECK((a.at(i, j) == obstab::core::Verdict::stable) == v.stable);
      if (!v.stable && w_r + slip != 0.0) CHECK(w_r * slip < 0.0);  // regenerating only (k = 1 < 1.875)
    }
  // every point agrees with (13): real-axis crossings sit exactly on its boundary and the other
  // Routh conditions hold on this grid
  CHECK(critical_condition_map(mo, conv, a).agreement == 1.0);
  ObserverOptions prop;  // proposed, zeta = 1, wn_min default
  const auto b = stability_map(mo, prop, pi, rated_rotor_flux(mo), grid);
  for (std::size_t i = 0; i < b.p1.size(); ++i)
    for (std::size_t j = 0; j < b.p2.size(); ++j)
      if (b.at(i, j) != obstab::core::Verdict::stable)
        CHECK(std::abs(mo.rpm_to_electrical(b.p1[i]) + b.p2[j]) < 1e-9);
  CHECK(not_stable_points(b) < not_stable_points(a));
  CHECK(critical_condition_map(mo, prop, b).agreement == 1.0);
  MapOptions bad = grid;
  bad.slip_points = 0;
  CHECK_THROWS_WITH(stability_map(mo, prop, pi, 0.4, bad),
                    Catch::StartsWith("im::MapOptions::slip_points = 0: must be >= 1"));
  CHECK_THROWS_WITH(stability_map(mo, prop, pi, -0.4, grid), Catch::StartsWith("im.rotor_flux = -0.4"));
}

TEST_CASE("observer pole loci: conventional = k x motor branches, proposed at -w_n", "[im][closed_loop]") {
  const MotorParameters mo;
  const auto speeds = obstab::core::linspace(10.0, 1800.0, 60);
  ObserverOptions conv;
  conv.method = ObserverMethod::conventional;
  conv.k = 1.5;
  const auto loci = observer_pole_loci(mo, conv, speeds);
  REQUIRE(loci.observer.rows() == 60);
  REQUIRE(loci.observer.cols() == 4);
  for (Eigen::Index i = 0; i < loci.observer.rows(); ++i) {
    for (Eigen::Index j = 0; j < 4; ++j) {
      double best = 1e300;
      for (Eigen::Index k = 0; k < 4; ++k)
        best = std::min(best, std::abs(loci.observer(i, j) - 1.5 * loci.motor(i, k)));
      CHECK(best <= 1e-9 * std::abs(loci.observer(i, j)));
    }
  }
  ObserverOptions prop;
  prop.zeta = 0.8;  // distinct poles: -w_n (0.8 +- j 0.6)
  const auto lp = observer_pole_loci(mo, prop, speeds);
  for (Eigen::Index i = 0; i < lp.observer.rows(); ++i) {
    const double wn = std::max(mo.rpm_to_electrical(speeds[static_cast<std::size_t>(i)]), prop.wn_min);
    for (Eigen::Index j = 0; j < 4; ++j) CHECK(std::abs(lp.observer(i, j)) == Approx(wn).epsilon(1e-9));
  }
}

TEST_CASE("nonlinear closed loop from a small perturbation follows exp(A t) x0, error ~ perturbation^2",
          "[im][closed_loop]") {
  // RK4 on the templated nonlinear model (double) vs the matrix exponential of the closed form;
  // the linearization error must shrink by ~4x when the perturbation halves.
  ClosedLoopModel model;
  model.observer.method = ObserverMethod::conventional;
  model.observer.k = 1.3;
  model.omega_r = model.motor.rpm_to_electrical(600.0);
  model.omega_slip = 8.0;
  const Eigen::VectorXd x0 = model.equilibrium_state(), u0 = model.equilibrium_input();
  const Eigen::Matrix<double, 5, 5> A = closed_loop_matrix(model);
  Eigen::VectorXd dir(5);
  dir << 0.3, -0.2, 0.01, -0.02, 5.0;  // A, A, Vs, Vs, rad/s
  const double t_end = 0.01, h = 2e-6;
  auto error_for = [&](double eps) {
    Eigen::VectorXd x = x0 + eps * dir;
    const int steps = static_cast<int>(std::lround(t_end / h));
    for (int i = 0; i < steps; ++i) {
      const Eigen::VectorXd k1 = model(x, u0);
      const Eigen::VectorXd k2 = model(Eigen::VectorXd(x + 0.5 * h * k1), u0);
      const Eigen::VectorXd k3 = model(Eigen::VectorXd(x + 0.5 * h * k2), u0);
      const Eigen::VectorXd k4 = model(Eigen::VectorXd(x + h * k3), u0);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    // exp(A t) by scaling and squaring of a Taylor series (||A t|| ~ 10 -> 2^-10 scaling)
    Eigen::Matrix<double, 5, 5> M = A * (t_end / 1024.0), E = Eigen::Matrix<double, 5, 5>::Identity(),
                                term = Eigen::Matrix<double, 5, 5>::Identity();
    for (int k = 1; k < 20; ++k) {
      term = term * M / k;
      E += term;
    }
    for (int k = 0; k < 10; ++k) E = E * E;
    const Eigen::VectorXd lin = x0 + E * (eps * dir);
    return (x - lin).norm() / eps;  // relative to the perturbation size
  };
  const double e1 = error_for(1e-2), e2 = error_for(5e-3), e3 = error_for(2.5e-3);
  // relative error ~ eps: halves with eps (ratio 2 +- 20 %); RK4 error h^4 ~ 1e-20 is negligible
  CHECK(e1 / e2 == Approx(2.0).epsilon(0.2));
  CHECK(e2 / e3 == Approx(2.0).epsilon(0.2));
  CHECK(e3 < 1e-2);
}

TEST_CASE("speed loop broken at the speed estimate: L of (10), closed by u = -y", "[im][closed_loop]") {
  std::mt19937 rng{7};
  const std::vector<MotorParameters> motors{MotorParameters{}, obstab::test_support::im_2k2(),
                                            obstab::test_support::im_30k()};
  for (const MotorParameters& motor : motors) {
    for (const ObserverOptions& o : methods()) {
      for (int trial = 0; trial < 3; ++trial) {
        ClosedLoopModel model = random_model(rng, o);
        model.motor = motor;
        model.rotor_flux = rated_rotor_flux(motor);
        INFO("R_s " << motor.R_s << ", method " << to_string(o.method) << ", omega_r " << model.omega_r
                    << ", slip " << model.omega_slip);
        const obstab::core::RealStateSpace L = speed_loop_state_space(model);
        REQUIRE(L.validate().empty());
        CHECK(L.input_names == std::vector<std::string>{"omega_r_err"});
        CHECK(L.output_names == std::vector<std::string>{"omega_r_est"});
        // closing with u = -y is the 5-state closed loop, entry by entry
        const ClosedLoopLinear lin = closed_loop_linear(model);
        CHECK((L.A - L.B * L.C - lin.A).norm() <= 1e-14 * lin.A.norm());
        // the other path: (10) as the polynomial ratio |lambda_r|^2 N (K_P s + K_I) / (c s D)
        const auto t = transfer_coefficients(motor, model.omega_r, observer_gains(motor, model.omega_r, o));
        const RealRational want = speed_loop(motor, t, model.omega_e(), model.rotor_flux, model.speed);
        for (double w : {0.5, 20.0, 300.0, 5000.0}) {
          const cd jw(0.0, w);
          const Eigen::VectorXcd x = (jw * Eigen::MatrixXcd::Identity(5, 5) - L.A.cast<cd>())
                                         .partialPivLu()
                                         .solve(L.B.col(0).cast<cd>());
          const cd got = (L.C.row(0).cast<cd>() * x)(0);
          // a 5x5 solve vs the polynomial ratio (degree 4 / 5) near lightly damped poles: 1e-8 relative
          CHECK(std::abs(got - want(jw)) <= 1e-8 * std::abs(want(jw)));
        }
      }
    }
  }
  ClosedLoopModel bad;
  bad.rotor_flux = -1.0;
  CHECK_THROWS_AS(speed_loop_state_space(bad), obstab::InputError);
}
