// Tests of include/obstab/im/nonlinear.hpp: the nonlinear motor (1)-(4) and observer (5), (8)
// models, the equilibrium by Newton's method and the AutoDiff linearization, against the
// closed-form 5-state closed loop (closed_loop.hpp) and G'22 of (9) (transfer.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "obstab/core/linearize.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/nonlinear.hpp"
#include "obstab/im/transfer.hpp"

#include "../support/matrix_compare.hpp"
#include "../support/motors.hpp"

using namespace obstab::im;
using obstab::test_support::compare_matrices;
using cd = std::complex<double>;

namespace {

std::vector<ObserverOptions> gain_designs() {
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
  p.wn_factor = 1.7;
  v.push_back(p);
  ObserverOptions q;
  q.method = ObserverMethod::poles;
  q.pole1 = cd(-120.0, -30.0);
  q.pole2 = cd(-350.0, 60.0);
  v.push_back(q);
  return v;
}

// Table I, the 2.2 kW and 30 kW motors, and random motors (resistances and inductances drawn
// independently, L_s != L_r).
std::vector<MotorParameters> motors(std::mt19937& rng, int random_count) {
  std::vector<MotorParameters> v = {MotorParameters{}, obstab::test_support::im_2k2(),
                                    obstab::test_support::im_30k()};
  std::uniform_real_distribution<double> R(0.05, 4.0), Lm(0.02, 0.5), leak(0.01, 0.08);
  for (int i = 0; i < random_count; ++i) {
    MotorParameters m;
    m.R_s = R(rng);
    m.R_r = R(rng);
    m.L_m = Lm(rng);
    m.L_s = m.L_m * (1.0 + leak(rng));
    m.L_r = m.L_m * (1.0 + leak(rng));
    v.push_back(m);
  }
  return v;
}

// A random operating point of the motor: |omega_r| up to 1.2 x rated synchronous speed, slip up
// to 2 x rated slip either sign, flux 0.5 ... 1.2 x rated; |omega_e| >= 1 rad/s.
ClosedLoopModel random_point(std::mt19937& rng, const MotorParameters& m, const ObserverOptions& o) {
  const double we = m.rated_omega_e(), slip = m.rated_slip();
  std::uniform_real_distribution<double> speed(-1.2 * we, 1.2 * we), s(-2.0 * slip, 2.0 * slip),
      flux(0.5, 1.2), KP(0.0, 10.0), KI(0.0, 10000.0);
  ClosedLoopModel p;
  p.motor = m;
  p.observer = o;
  p.speed.K_P = KP(rng);
  p.speed.K_I = KI(rng);
  p.rotor_flux = flux(rng) * rated_rotor_flux(m);
  do {
    p.omega_r = speed(rng);
    p.omega_slip = s(rng);
  } while (std::abs(p.omega_e()) < 1.0);
  return p;
}

// Entry-wise |a - b| <= tol ||b|| (Frobenius): relative to the size of the matrix, so that entries
// that are zero in one form and rounding-level in the other compare equal.
template <class DA, class DB>
obstab::test_support::MatrixComparison near(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b,
                                            double tol) {
  return compare_matrices(a, b, tol * b.norm());
}

cd transfer_at(const obstab::core::RealStateSpace& s, cd point) {
  const Eigen::Index n = s.A.rows();
  const Eigen::MatrixXcd M = point * Eigen::MatrixXcd::Identity(n, n) - s.A.cast<cd>();
  const Eigen::MatrixXcd x = M.partialPivLu().solve(s.B.cast<cd>());
  return (s.C.cast<cd>() * x)(0, 0) + s.D(0, 0);
}

}  // namespace

TEST_CASE("nonlinear IM + observer: equilibrium equals the closed-form steady state", "[im][nonlinear]") {
  std::mt19937 rng(20261217);
  for (const MotorParameters& m : motors(rng, 4)) {
    for (const ObserverOptions& o : gain_designs()) {
      const ClosedLoopModel p = random_point(rng, m, o);
      const LoopLinearization lin = linearize_loop(p);
      // steady_state(): i_s = (|lambda|/L_m)(1 + j slip tau_r), u_s = (R_s + j w_e sigma L_s) i_s + j w_e
      // (L_m/L_r)|lambda| (motor.hpp), an independent closed form.
      const SteadyState ss = steady_state(m, p.op());
      const double iscale = std::abs(ss.i_s), uscale = std::abs(ss.u_s);
      CHECK(lin.x0(0) == Approx(ss.i_s.real()).margin(1e-12 * iscale));
      CHECK(lin.x0(1) == Approx(ss.i_s.imag()).margin(1e-12 * iscale));
      CHECK(lin.x0(2) == Approx(p.rotor_flux).epsilon(1e-13));
      CHECK(std::abs(lin.x0(3)) <= 1e-13 * p.rotor_flux);
      CHECK(lin.u0(0) == Approx(ss.u_s.real()).margin(1e-12 * uscale));
      CHECK(lin.u0(1) == Approx(ss.u_s.imag()).margin(1e-12 * uscale));
      // equal parameters: the observer sits on the motor's state, the speed estimate on omega_r
      CHECK(near(lin.x0.segment<4>(4), lin.x0.head<4>(), 1e-12));
      CHECK(lin.omega_r_est == Approx(p.omega_r).margin(1e-10 * std::max(1.0, std::abs(p.omega_r))));
      CHECK(lin.full.f0.norm() <= 1e-9 * (uscale / m.L_sigma()));
      CHECK(lin.newton_iterations <= 6);
    }
  }
}

TEST_CASE("AutoDiff-linearized IM + observer equals the closed-form 5-state closed loop", "[im][nonlinear]") {
  std::mt19937 rng(7);
  int checked = 0;
  for (const MotorParameters& m : motors(rng, 8)) {
    for (const ObserverOptions& o : gain_designs()) {
      for (int rep = 0; rep < 3; ++rep) {
        ClosedLoopModel p = random_point(rng, m, o);
        if (rep == 2) p.speed.K_I = 0.0;  // integrator pinned at omega_r
        const LoopLinearization lin = linearize_loop(p);
        const ClosedLoopLinear cf = closed_loop_linear(p);
        INFO("motor R_s = " << m.R_s << ", method " << to_string(o.method) << ", omega_r = " << p.omega_r
                            << ", slip = " << p.omega_slip << ", K_P = " << p.speed.K_P
                            << ", K_I = " << p.speed.K_I);
        CHECK(near(lin.error.A, cf.A, 1e-12));
        CHECK(near(lin.error.B, cf.B, 1e-12));
        CHECK(near(lin.error.C, cf.C, 1e-12));
        // the error dynamics do not depend on the motor's state deviation
        CHECK(lin.motor_coupling.norm() <= 1e-12 * cf.A.norm());
        ++checked;
      }
    }
  }
  CHECK(checked == 11 * 6 * 3);
}

TEST_CASE("nonlinear IM + observer: motor block is (3) in the rotating frame, AutoDiff = differences",
          "[im][nonlinear]") {
  std::mt19937 rng(99);
  for (const MotorParameters& m : motors(rng, 2)) {
    ClosedLoopModel p = random_point(rng, m, ObserverOptions{});
    const LoopLinearization lin = linearize_loop(p);
    // motor: A(omega_r) of (3) (stationary frame) minus omega_e J on both complex states
    Eigen::Matrix4d rot = Eigen::Matrix4d::Zero();
    rot.block<2, 2>(0, 0) = complex_block(cd(0.0, -p.omega_e()));
    rot.block<2, 2>(2, 2) = complex_block(cd(0.0, -p.omega_e()));
    const Eigen::Matrix4d Am = m.A(p.omega_r) + rot;
    CHECK(near(lin.full.A.topLeftCorner<4, 4>(), Am, 1e-14));
    CHECK(lin.full.A.topRightCorner<4, 5>().norm() == 0.0);  // the motor does not see the observer
    CHECK(near(lin.full.B.topLeftCorner<4, 2>(), m.B(), 1e-14));
    // central differences: ~eps^(2/3) relative (core/linearize.hpp), 1e-7
    const auto num =
        obstab::core::linearize_numeric([&lin](const Eigen::VectorXd& x,
                                               const Eigen::VectorXd& u) { return lin.model(x, u); },
                                        lin.x0, lin.u0);
    CHECK(near(lin.full.A, num.A, 1e-7));
    CHECK(near(lin.full.B, num.B, 1e-7));
  }
}

TEST_CASE("G'22 as C (sI - A)^-1 B of the linearized observer error system equals (9)", "[im][nonlinear]") {
  std::mt19937 rng(2022);
  int checked = 0;
  for (const MotorParameters& m : motors(rng, 3)) {
    for (const ObserverOptions& o : gain_designs()) {
      for (int rep = 0; rep < 2; ++rep) {
        const ClosedLoopModel p = random_point(rng, m, o);
        const LoopLinearization lin = linearize_loop(p);
        const TransferCoefficients t = transfer_coefficients(m, p.omega_r, observer_gains(m, p.omega_r, o));
        const RealRational g22 = transfer_G22(m, t, p.omega_e());
        const auto G = transfer_G(m, t);
        for (double w : {0.3, 7.0, 60.0, 377.0, 2500.0}) {
          for (cd s : {cd(0.0, w), cd(-0.2 * w, w)}) {
            const cd ad = transfer_at(lin.observer_error, s);
            INFO("method " << to_string(o.method) << ", omega_r = " << p.omega_r
                           << ", omega_e = " << p.omega_e() << ", s = " << s);
            CHECK(std::abs(ad - g22(s)) <= 1e-12 * std::abs(g22(s)));
            // the complex-frequency-shift form [G(s + j w_e) + G*(s - j w_e)]/2
            CHECK(std::abs(ad - G22_by_rotation(G, p.omega_e(), s)) <= 1e-12 * std::abs(ad));
            ++checked;
          }
        }
      }
    }
  }
  CHECK(checked == 6 * 6 * 2 * 10);
}

TEST_CASE("nonlinear IM + observer: no equilibrium, no convergence, invalid input", "[im][nonlinear]") {
  ClosedLoopModel p;
  p.omega_r = 10.0;
  p.omega_slip = -10.0;  // omega_e = 0: the speed is not observable
  try {
    linearize_loop(p);
    FAIL("expected InputError");
  } catch (const obstab::InputError& e) {
    const std::string what = e.what();
    CHECK(what.find("omega_r = 10 rad/s, omega_slip = -10 rad/s") != std::string::npos);
    CHECK(what.find("no isolated equilibrium") != std::string::npos);
  }
  // an observer with a 20 % rotor-resistance error needs more than one Newton step
  p.omega_slip = 5.0;
  MotorParameters obs = p.motor;
  obs.R_r *= 1.2;
  NewtonOptions one;
  one.max_iterations = 1;
  try {
    linearize_loop(p, obs, one);
    FAIL("expected runtime_error");
  } catch (const obstab::InputError&) {
    FAIL("expected runtime_error, not InputError");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("omega_r = 10 rad/s, omega_slip = 5 rad/s") != std::string::npos);
    CHECK(std::string(e.what()).find("did not converge in 1 iterations") != std::string::npos);
  }
  const LoopLinearization lin = linearize_loop(p, obs);
  CHECK(lin.newton_iterations > 1);
  CHECK(lin.full.f0.norm() <= 1e-9 * lin.u0.head<2>().norm() / p.motor.L_sigma());
  // A rotor-resistance error is absorbed by the speed estimate: with x_est = x the observer's rotor
  // equation needs (omega_e - omega_r_est) / R_r_est = omega_slip / R_r, and its stator equation
  // a11 i_s + a12 lambda_r = -R_s/(sigma L_s) i_s - j omega_e lambda_r / c (with the rotor
  // equation) does not contain R_r. So e = 0 and omega_r_est = omega_e - 1.2 omega_slip
  // = 15 - 6 = 9 rad/s.
  CHECK((lin.x0.segment<4>(4) - lin.x0.head<4>()).norm() <= 1e-12 * lin.x0.head<4>().norm());
  CHECK(lin.omega_r_est == Approx(9.0).epsilon(1e-12));
  CHECK(lin.motor_coupling.norm() > 1e-6 * lin.error.A.norm());
  // A stator-resistance error leaves a current and flux estimation error; the AutoDiff Jacobian
  // at that equilibrium still equals central differences.
  MotorParameters obs_rs = p.motor;
  obs_rs.R_s *= 1.1;
  const LoopLinearization lin_rs = linearize_loop(p, obs_rs);
  CHECK(lin_rs.full.f0.norm() <= 1e-9 * lin_rs.u0.head<2>().norm() / p.motor.L_sigma());
  CHECK((lin_rs.x0.segment<4>(4) - lin_rs.x0.head<4>()).norm() > 1e-3 * lin_rs.x0.head<4>().norm());
  const auto num =
      obstab::core::linearize_numeric([&lin_rs](const Eigen::VectorXd& x,
                                                const Eigen::VectorXd& u) { return lin_rs.model(x, u); },
                                      lin_rs.x0, lin_rs.u0);
  CHECK(near(lin_rs.full.A, num.A, 1e-7));
  NewtonOptions bad;
  bad.step_tolerance = 0.0;
  CHECK_THROWS_AS(linearize_loop(p, bad), obstab::InputError);
  ClosedLoopModel neg = p;
  neg.rotor_flux = -1.0;
  CHECK_THROWS_WITH(linearize_loop(neg), Catch::Contains("im.rotor_flux"));
}
