// Tests of include/obstab/pmsm/observer.hpp: gains (7), (9), (13), (16), schedules (17), (35), (36).
#include <catch2/catch.hpp>

#include <random>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "obstab/error.hpp"
#include "obstab/pmsm/observer.hpp"

using namespace obstab::pmsm;

TEST_CASE("schedules f and g have the shape of Fig. 3", "[pmsm][observer]") {
  const double wd = 0.13, wp = 0.2;
  CHECK(schedule_f(0.0, wd) == 1.0);
  CHECK(schedule_f(wd / 2, wd) == Approx(0.5).epsilon(1e-15));
  CHECK(schedule_f(-wd / 2, wd) == Approx(0.5).epsilon(1e-15));
  CHECK(schedule_f(wd, wd) == 0.0);
  CHECK(schedule_f(-3 * wd, wd) == 0.0);
  CHECK(schedule_g(0.0, wd, wp) == 0.0);
  CHECK(schedule_g(wd, wd, wp) == 0.0);
  CHECK(schedule_g(-(wd + wp) / 2, wd, wp) == Approx(0.5).epsilon(1e-14));
  CHECK(schedule_g(wp, wd, wp) == 1.0);
  CHECK(schedule_g(-5.0, wd, wp) == 1.0);
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> w(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    const double v = w(rng);
    CHECK(schedule_f(v, wd) == schedule_f(-v, wd));  // even
    CHECK(schedule_g(v, wd, wp) == schedule_g(-v, wd, wp));
    CHECK(schedule_f(v, wd) * schedule_g(v, wd, wp) == 0.0);  // never both active
    // the slope is the derivative: central difference away from the kinks (1e-7, FD of a line)
    if (std::abs(std::abs(v) - wd) > 1e-3 && std::abs(v) > 1e-3) {
      const double h = 1e-6;
      CHECK(schedule_f_slope(v, wd) ==
            Approx((schedule_f(v + h, wd) - schedule_f(v - h, wd)) / (2 * h)).margin(1e-7));
    }
  }
}

TEST_CASE("AutoDiff differentiates through the schedules", "[pmsm][observer]") {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  const AD w(0.05, 1, 0);
  CHECK(schedule_f(w, 0.13).derivatives()(0) == Approx(-1 / 0.13).epsilon(1e-15));
  CHECK(schedule_g(AD(-0.15, 1, 0), 0.13, 0.2).derivatives()(0) == Approx(-1 / 0.07).epsilon(1e-12));
  const auto lambda = observer_gain(AD(-0.3, 1, 0), AD(2.0), 1.0);
  CHECK(lambda(1, 0).derivatives()(0) == Approx(4.0).epsilon(1e-15));   // d(2 R w / w_B)/dw
  CHECK(lambda(0, 0).derivatives()(0) == Approx(-4.0).epsilon(1e-15));  // d(2 R |w| / w_B)/dw, w < 0
}

TEST_CASE("observer gain (7) is continuous at the base speed and zero at standstill", "[pmsm][observer]") {
  const double wB = 471.2, R = 3.59;
  CHECK(observer_gain(0.0, R, wB).norm() == 0.0);
  for (double sgn : {-1.0, 1.0}) {
    const Eigen::Matrix2d below = observer_gain(sgn * wB * (1 - 1e-12), R, wB);
    const Eigen::Matrix2d above = observer_gain(sgn * wB * (1 + 1e-12), R, wB);
    CHECK((below - above).norm() < 1e-9);
    Eigen::Matrix2d expected;
    expected << 2 * R, -2 * R * sgn, 2 * R * sgn, 2 * R;
    CHECK((observer_gain(sgn * 3 * wB, R, wB) - expected).norm() < 1e-15);
  }
  const Eigen::Matrix2d half = observer_gain(wB / 2, R, wB);
  CHECK(half(0, 0) == Approx(R).epsilon(1e-15));
  CHECK(half(1, 0) == Approx(R).epsilon(1e-15));
  CHECK(half(0, 1) == Approx(-R).epsilon(1e-15));
}

TEST_CASE("speed-adaptation gains (9) place the non-salient poles at -alpha_fo (footnote 2)",
          "[pmsm][observer]") {
  // (25b) with L_d = L_q: i_q_err = -(psi_pm / L_q) theta_err; (33) then gives
  // s^2 + k_p (psi_pm / L_q) s + k_i (psi_pm / L_q) = (s + alpha_fo)^2.
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> u(0.1, 2.0);
  for (int k = 0; k < 20; ++k) {
    const double alpha = 300 * u(rng), psi = 0.5 * u(rng), L_q = 0.05 * u(rng);
    CHECK(speed_gain_kp(alpha, psi, L_q) * psi / L_q == Approx(2 * alpha).epsilon(1e-14));
    CHECK(speed_gain_ki(alpha, psi, L_q) * psi / L_q == Approx(alpha * alpha).epsilon(1e-14));
  }
}

TEST_CASE("injection gains (13), (16), (17) of the Section V tuning", "[pmsm][observer]") {
  const MotorParameters m;
  const ObserverConstants c = observer_constants(m, ObserverTuning{});
  const double K = injection_gain(40.0, 2 * obstab::pi<double> * 833, m.L_d, m.L_q);
  CHECK(K ==
        Approx(40.0 / (2 * obstab::pi<double> * 833) * (0.051 - 0.036) / (4 * 0.051 * 0.036)).epsilon(1e-15));
  CHECK(injection_gain(40.0, 100.0, 0.04, 0.04) == 0.0);
  const double a = c.alpha_i_prime;
  CHECK(2 * K * injection_gamma_p(a, K) == Approx(a).epsilon(1e-15));
  CHECK(2 * K * injection_gamma_i(a, K) == Approx(a * a / 3).epsilon(1e-15));
  const double w = 0.5 * c.omega_delta;
  CHECK(injection_amplitude(c, w) == Approx(20.0).epsilon(1e-14));
  CHECK(injection_bandwidth(c, -w) == Approx(0.5 * a).epsilon(1e-14));
  CHECK(injection_bandwidth(c, 1.01 * c.omega_delta) == 0.0);
  CHECK(c.alpha_fo == Approx(0.667 * 2 * obstab::pi<double> * 75).epsilon(1e-15));
  CHECK(c.k_psi_prime == Approx(0.2 * 2 * obstab::pi<double> * 75 * 0.036).epsilon(1e-15));
}

TEST_CASE("adaptation gains (35) and (36) follow the schedules", "[pmsm][observer]") {
  const MotorParameters m;
  ObserverTuning t;
  ObserverConstants c = observer_constants(m, t);
  CHECK(psi_adaptation_gain(c, 0.0) == c.k_psi_prime);  // constant, as in Fig. 5
  t.psi_schedule = PsiSchedule::scheduled;
  c = observer_constants(m, t);
  CHECK(psi_adaptation_gain(c, 0.0) == 0.0);
  CHECK(psi_adaptation_gain(c, -c.omega_psi) == c.k_psi_prime);
  // (36) at zero speed and i_q = I_B: k_R = alpha'_R psi_pm, so (32) gives alpha_R0 = alpha'_R.
  const double kR = resistance_adaptation_gain(c, 0.0, m.psi_pm, c.I_B);
  CHECK(c.I_B * kR / m.psi_pm == Approx(c.alpha_R_prime).epsilon(1e-15));
  CHECK(resistance_adaptation_gain(c, c.omega_delta, m.psi_pm, c.I_B) == 0.0);
  CHECK(resistance_adaptation_gain(c, 0.0, m.psi_pm, -c.I_B) < 0.0);  // same sign as i_q
}

TEST_CASE("invalid tuning is rejected with key, value and rule", "[pmsm][observer]") {
  ObserverTuning t;
  CHECK(t.validate().empty());
  t.omega_delta_pu = 0.2;
  CHECK(t.validate() ==
        "pmsm.observer.omega_delta_pu = 0.2: must be < pmsm.observer.omega_psi_pu = 0.2 (p.u.)");
  t = ObserverTuning{};
  t.alpha_fo_pu = -1;
  CHECK(t.validate() == "pmsm.observer.alpha_fo_pu = -1: must be > 0 (p.u.)");
  t = ObserverTuning{};
  t.f_c = std::numeric_limits<double>::infinity();
  CHECK(t.validate() == "pmsm.observer.f_c = inf: must be finite (Hz)");
  CHECK_THROWS_AS(observer_constants(MotorParameters{}, t), obstab::InputError);
  CHECK(parse_psi_schedule("scheduled") == PsiSchedule::scheduled);
  CHECK_THROWS_WITH(parse_psi_schedule("sometimes"),
                    "pmsm.observer.psi_schedule = sometimes: must be \"constant\" or \"scheduled\"");
}
