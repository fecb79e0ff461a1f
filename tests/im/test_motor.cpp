// Tests of include/obstab/im/motor.hpp: paper 002 (1)-(4), leakage split, operating point.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <random>

#include <Eigen/Eigenvalues>

#include "obstab/constants.hpp"
#include "obstab/error.hpp"
#include "obstab/im/motor.hpp"

using obstab::im::LeakageSplit;
using obstab::im::MotorParameters;
using cd = std::complex<double>;

TEST_CASE("the equal leakage split reproduces the transient inductance sigma L_s", "[im][motor]") {
  for (double L_sigma : {1e-4, 5.9e-3, 0.05, 0.5}) {
    const MotorParameters m = MotorParameters::from_transient_inductance(0.384, 0.336, 66.547e-3, L_sigma);
    CHECK(m.validate().empty());
    CHECK(m.L_s == m.L_r);
    CHECK(m.L_sigma() == Approx(L_sigma).epsilon(1e-12));  // closed form, ~1e-12 relative
  }
  const MotorParameters eq;  // default = Table I with the equal split
  CHECK(eq.L_s == eq.L_r);
  CHECK(eq.L_sigma() == Approx(5.9e-3).epsilon(1e-12));
  CHECK(obstab::im::parse_leakage_split("equal") == LeakageSplit::equal);
  CHECK_THROWS_WITH(obstab::im::parse_leakage_split("gamma"),
                    Catch::StartsWith("im.leakage_split = gamma: must be"));
  CHECK_THROWS_WITH(obstab::im::split_leakage(0.01, -0.02, LeakageSplit::equal),
                    Catch::StartsWith("im.L_sigma = -0.02: must be finite and > 0 (H)"));
}

TEST_CASE("state matrix A(omega_r) is equation (1) written in real coordinates", "[im][motor]") {
  const MotorParameters m;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const cd j(0.0, 1.0);
  const double sLs = m.sigma() * m.L_s, tr = m.tau_r(), s = m.sigma();
  for (int trial = 0; trial < 50; ++trial) {
    const double w = 800.0 * u(rng);
    const cd i(u(rng) * 20, u(rng) * 20), lam(u(rng), u(rng)), v(u(rng) * 300, u(rng) * 300);
    // (1), directly from the paper's text
    const cd di = -(m.R_s / sLs + (1.0 - s) / (s * tr)) * i + m.L_m / (sLs * m.L_r) / tr * lam -
                  m.L_m / (sLs * m.L_r) * j * w * lam + v / sLs;
    const cd dlam = m.L_m / tr * i - lam / tr + j * w * lam;
    Eigen::Vector4d x(i.real(), i.imag(), lam.real(), lam.imag());
    const Eigen::Vector4d dx = m.A(w) * x + m.B() * Eigen::Vector2d(v.real(), v.imag());
    const double scale = 1.0 + std::abs(di) + std::abs(dlam);
    CHECK(std::abs(dx(0) - di.real()) / scale < 1e-12);
    CHECK(std::abs(dx(1) - di.imag()) / scale < 1e-12);
    CHECK(std::abs(dx(2) - dlam.real()) / scale < 1e-12);
    CHECK(std::abs(dx(3) - dlam.imag()) / scale < 1e-12);
    CHECK((m.C() * x - Eigen::Vector2d(i.real(), i.imag())).norm() == 0.0);
  }
  // a_r12 = 1/(c tau_r), a_i12 = -omega_r / c, a_r21/c = (1 - sigma)/(sigma tau_r): identities used in (7)
  CHECK(m.a_r12() == Approx(1.0 / (m.c() * m.tau_r())).epsilon(1e-12));
  CHECK(m.a_i12(100.0) == Approx(-100.0 / m.c()).epsilon(1e-12));
  CHECK(m.a_r21() / m.c() == Approx((1.0 - s) / (s * tr)).epsilon(1e-12));
}

TEST_CASE("motor_poles_complex and their conjugates are the eigenvalues of A(omega_r)", "[im][motor]") {
  const MotorParameters m;
  for (double rpm = -3490.0; rpm <= 3490.0; rpm += 349.0) {
    const double w = m.rpm_to_electrical(rpm);
    const auto p = obstab::im::motor_poles_complex(m, w);
    Eigen::EigenSolver<Eigen::Matrix4d> es(m.A(w), false);
    for (const cd& want : {p.first, p.second, std::conj(p.first), std::conj(p.second)}) {
      double best = 1e300;
      for (int i = 0; i < 4; ++i) best = std::min(best, std::abs(es.eigenvalues()(i) - want));
      CHECK(best / std::abs(want) < 1e-10);  // distinct poles, QR eigenvalues ~1e-13 relative
    }
  }
}

TEST_CASE("speed conversions: 1800 r/min of the 4-pole motor is 2 pi 60 rad/s electrical", "[im][motor]") {
  const MotorParameters m;
  CHECK(m.rpm_to_electrical(1800.0) == Approx(2.0 * obstab::pi<double> * 60.0).epsilon(1e-14));
  CHECK(m.electrical_to_rpm(m.rpm_to_electrical(-1234.5)) == Approx(-1234.5).epsilon(1e-14));
  CHECK(m.rated_slip() == Approx(m.rpm_to_electrical(55.0)).epsilon(1e-12));  // 1800 - 1745 r/min
}

TEST_CASE("rated rotor flux gives rated voltage in a true steady state of (1)", "[im][motor]") {
  const MotorParameters m;
  obstab::im::OperatingPoint op;
  op.omega_r = m.rated_omega_r();
  op.omega_slip = m.rated_slip();
  op.rotor_flux = obstab::im::rated_rotor_flux(m);
  CHECK(obstab::im::OperatingPoint{}.rotor_flux == op.rotor_flux);
  const auto ss = obstab::im::steady_state(m, op);
  CHECK(std::abs(ss.u_s) == Approx(std::sqrt(2.0 / 3.0) * m.U_N).epsilon(1e-12));
  // steady state in the rotor-flux frame: 0 = (A - j omega_e) X + B u
  const cd j(0.0, 1.0);
  const cd di = m.a_r11() * ss.i_s + cd(m.a_r12(), m.a_i12(op.omega_r)) * ss.lambda_r + m.b_1() * ss.u_s -
                j * op.omega_e() * ss.i_s;
  const cd dl =
      m.a_r21() * ss.i_s + cd(m.a_r22(), m.a_i22(op.omega_r)) * ss.lambda_r - j * op.omega_e() * ss.lambda_r;
  CHECK(std::abs(di) < 1e-9 * m.b_1() * std::abs(ss.u_s));
  CHECK(std::abs(dl) < 1e-12 * std::abs(ss.lambda_r) * op.omega_e());
  // torque: slip relation and the cross product agree
  const double T = obstab::im::torque_at(m, op);
  CHECK(m.torque({ss.i_s.real(), ss.i_s.imag()}, {op.rotor_flux, 0.0}) == Approx(T).epsilon(1e-12));
  const auto op2 = obstab::im::operating_point_from_torque(m, op.omega_r, T, op.rotor_flux);
  CHECK(op2.omega_slip == Approx(op.omega_slip).epsilon(1e-12));
  // plausibility against Table I: rated-point current within the rated current (rms)
  CHECK(std::abs(ss.i_s) / std::sqrt(2.0) < m.I_N);
}

TEST_CASE("motor validation names the key, value and rule", "[im][motor]") {
  MotorParameters m;
  m.R_s = -0.1;
  CHECK_THAT(m.validate(), Catch::StartsWith("im.R_s = -0.1: must be finite and > 0 (Ohm)"));
  m = MotorParameters{};
  m.L_m = m.L_s;  // sigma = 0 with L_s = L_r
  CHECK_THAT(m.validate(), Catch::StartsWith("im.L_m = ") && Catch::Contains("sigma"));
  m = MotorParameters{};
  m.poles = 3;
  CHECK_THAT(m.validate(), Catch::StartsWith("im.poles = 3"));
  m = MotorParameters{};
  m.L_r = std::nan("");
  CHECK_THAT(m.validate(), Catch::StartsWith("im.L_r = nan"));
  obstab::im::OperatingPoint op;
  op.rotor_flux = 0.0;
  CHECK_THAT(op.validate(), Catch::StartsWith("im.rotor_flux = 0: must be finite and > 0 (Vs)"));
}
