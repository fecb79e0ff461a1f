// Tests of include/obstab/pmsm/error_dynamics.hpp: the nonlinear error dynamics (20)-(21) with the
// adaptation laws are checked against the observer equations they were derived from.
#include <catch2/catch.hpp>

#include <random>

#include "obstab/error.hpp"
#include "obstab/pmsm/error_dynamics.hpp"
#include "pmsm_test_util.hpp"

using namespace obstab::pmsm;
using obstab::pmsm::testing::random_motor;
using obstab::pmsm::testing::random_operating_point;

namespace {

Eigen::Matrix2d rot(double th) {
  Eigen::Matrix2d r;
  r << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
  return r;
}
const Eigen::Matrix2d Jm = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();

ErrorVector<double> random_state(std::mt19937& rng, double omega_max) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ErrorVector<double> x;
  x << 0.02 * u(rng), 0.02 * u(rng), 0.3 * u(rng), omega_max * u(rng), 0.03 * u(rng), 5.0 * u(rng),
      0.4 * u(rng);
  return x;
}

// Directional derivative of a scalar function g of the state along F(x): d/dt g(x(t)).
// Central differences with a step of 1e-4 / max(1, |F|) along F: truncation O(h^2) and roundoff
// O(1e-16 / h) both stay below ~1e-9 relative (1e-6 was found roundoff-limited at ~1e-7).
template <class G>
double along_flow(const ErrorDynamicsModel& m, const ErrorVector<double>& x, G g) {
  const ErrorVector<double> f = error_dynamics<double>(m, x);
  const double h = 1e-4 / std::max(1.0, f.norm());
  return (g(ErrorVector<double>(x + h * f)) - g(ErrorVector<double>(x - h * f))) / (2 * h);
}

}  // namespace

TEST_CASE("the operating point is an equilibrium of the error dynamics", "[pmsm][error_dynamics]") {
  std::mt19937 rng{42};
  for (int k = 0; k < 40; ++k) {
    const MotorParameters motor = random_motor(rng);
    const OperatingPoint op = random_operating_point(rng, motor, 1.5);
    for (Loop loop : {Loop::flux, Loop::resistance}) {
      const auto m = make_error_dynamics_model(motor, ObserverTuning{}, op, loop);
      // zero up to the roundoff of psi_s0 = L i_s0 + psi_pm (a few ulp of the flux, times the gains)
      const double scale = m.motor.R_s / m.motor.L_d + m.observer.omega_B + m.observer.alpha_fo;
      CHECK(error_dynamics<double>(m, error_equilibrium()).norm() <= 1e-12 * scale);
    }
  }
}

TEST_CASE("current error equals the paper's form (20b) with (21)", "[pmsm][error_dynamics]") {
  std::mt19937 rng{42};
  for (int k = 0; k < 40; ++k) {
    const MotorParameters motor = random_motor(rng);
    const OperatingPoint op = random_operating_point(rng, motor, 1.0);
    const auto m = make_error_dynamics_model(motor, ObserverTuning{}, op, Loop::flux);
    const ErrorVector<double> x = random_state(rng, 10.0);
    const double th = x(theta_m_err), pe = x(psi_pm_err);
    const Eigen::Vector2d psi_err = x.head<2>();
    const Eigen::Matrix2d Linv = Eigen::Vector2d(1 / motor.L_d, 1 / motor.L_q).asDiagonal();
    const Eigen::Matrix2d Lrot = rot(th) * Linv * rot(-th);
    const Eigen::Vector2d e_d(1, 0);
    const Eigen::Vector2d psi_pm_err_vec =
        (rot(th) - Eigen::Matrix2d::Identity()) * motor.psi_pm * e_d + pe * e_d;  // (21)
    const Eigen::Vector2d psi_est = rot(th) * op.psi_s0 - psi_err;
    const Eigen::Vector2d psi_pm_est = (motor.psi_pm - pe) * e_d;
    const Eigen::Vector2d expected =
        Lrot * (psi_err - psi_pm_err_vec) + (Lrot - Linv) * (psi_est - psi_pm_est);  // (20b)
    const Eigen::Vector2d got = current_error<double>(m, psi_err, th, pe);
    CHECK((got - expected).norm() <= 1e-12 * (1 + expected.norm()));
  }
}

TEST_CASE("flux error dynamics follow from the motor (1) and the observer (14)", "[pmsm][error_dynamics]") {
  // psi_s_est(x) = e^{J th} psi_s0 - psi_s_err must evolve by (14) with u_s' = e^{J th} u_s0 and
  // u_s0 = R_s i_s0 + omega_m0 J psi_s0 (motor (1) in steady state).
  std::mt19937 rng{42};
  for (int k = 0; k < 40; ++k) {
    const MotorParameters motor = random_motor(rng);
    const OperatingPoint op = random_operating_point(rng, motor, 1.5);
    const Loop loop = k % 2 ? Loop::flux : Loop::resistance;
    const auto m = make_error_dynamics_model(motor, ObserverTuning{}, op, loop);
    const ErrorVector<double> x = random_state(rng, 20.0);
    const double th = x(theta_m_err);
    const double w_est = op.omega_m0 - x(omega_m_err), R_est = motor.R_s - x(R_s_err);
    const double psi_pm_est = motor.psi_pm - x(psi_pm_err);
    const Eigen::Vector2d psi_est = rot(th) * op.psi_s0 - x.head<2>();
    const Eigen::Vector2d i_est{(psi_est(0) - psi_pm_est) / motor.L_d, psi_est(1) / motor.L_q};  // (5)
    const Eigen::Vector2d i_meas = rot(th) * op.i_s0;
    const Eigen::Vector2d u_meas = rot(th) * (motor.R_s * op.i_s0 + op.omega_m0 * Jm * op.psi_s0);
    const Eigen::Matrix2d lambda = observer_gain(w_est, R_est, m.observer.omega_B);
    const Eigen::Vector2d expected =
        u_meas - R_est * i_est - (w_est - x(omega_eps)) * Jm * psi_est + lambda * (i_meas - i_est);  // (14)
    for (int c = 0; c < 2; ++c) {
      const double got = along_flow(m, x, [&](const ErrorVector<double>& y) {
        return (rot(y(theta_m_err)) * op.psi_s0 - y.head<2>())(c);
      });
      CHECK(got == Approx(expected(c)).epsilon(1e-7).margin(1e-7 * (1 + expected.norm())));
    }
  }
}

TEST_CASE("speed and injection states reproduce the PI integrators (8), (15)", "[pmsm][error_dynamics]") {
  // x_w = -(omega_m_est + k_p i_q_err) must integrate k_i i_q_err (8); x_e = omega_eps -
  // gamma_p eps must integrate gamma_i eps (15); psi_pm_est and R_s_est follow (18), (19).
  std::mt19937 rng{42};
  int checked_injection = 0;
  for (int k = 0; k < 60; ++k) {
    const MotorParameters motor = random_motor(rng);
    const OperatingPoint op = random_operating_point(rng, motor, k % 2 ? 1.5 : 0.12);
    const Loop loop = k % 2 ? Loop::flux : Loop::resistance;
    ObserverTuning tuning;
    tuning.psi_schedule = k % 4 == 1 ? PsiSchedule::scheduled : PsiSchedule::constant;
    const auto m = make_error_dynamics_model(motor, tuning, op, loop);
    const ObserverConstants& oc = m.observer;
    const ErrorVector<double> x = random_state(rng, 5.0);
    const auto i_err = [&](const ErrorVector<double>& y) {
      return current_error<double>(m, y.head<2>(), y(theta_m_err), y(psi_pm_err));
    };
    const auto psi_pm_est = [&](const ErrorVector<double>& y) { return motor.psi_pm - y(psi_pm_err); };
    const auto w_est = [&](const ErrorVector<double>& y) { return op.omega_m0 - y(omega_m_err); };
    const double x_w_rate = along_flow(m, x, [&](const ErrorVector<double>& y) {
      return -(w_est(y) + speed_gain_kp(oc.alpha_fo, psi_pm_est(y), motor.L_q) * i_err(y)(1));
    });
    const double expected_w = speed_gain_ki(oc.alpha_fo, psi_pm_est(x), motor.L_q) * i_err(x)(1);
    CHECK(x_w_rate == Approx(expected_w).margin(1e-6 * (1 + std::abs(expected_w))));
    const ErrorVector<double> f = error_dynamics<double>(m, x);
    if (loop == Loop::flux) {
      CHECK(f(psi_pm_err) == Approx(psi_adaptation_gain(oc, w_est(x)) * i_err(x)(0)).epsilon(1e-14));
      CHECK(f(omega_eps) == 0.0);
      CHECK(f(R_s_err) == 0.0);
    } else {
      CHECK(f(psi_pm_err) == 0.0);
      const double i_q_meas = (rot(x(theta_m_err)) * op.i_s0)(1);
      CHECK(f(R_s_err) ==
            Approx(resistance_adaptation_gain(oc, w_est(x), psi_pm_est(x), i_q_meas) * x(omega_eps))
                .epsilon(1e-14));
      // away from the kinks of f, where the slope f' is defined
      const double w = std::abs(w_est(x));
      if (w > 1.0 && std::abs(w - oc.omega_delta) > 10.0) {
        ++checked_injection;
        const double K = injection_gain(injection_amplitude(oc, w_est(x)), oc.omega_c, motor.L_d, motor.L_q);
        const auto eps = [&](const ErrorVector<double>& y) {  // (13), with the scheduled u_c (17)
          return injection_gain(injection_amplitude(oc, w_est(y)), oc.omega_c, motor.L_d, motor.L_q) *
                 std::sin(2 * y(theta_m_err));
        };
        const double x_e_rate = along_flow(m, x, [&](const ErrorVector<double>& y) {
          const double a = injection_bandwidth(oc, w_est(y));
          const double Ky =
              injection_gain(injection_amplitude(oc, w_est(y)), oc.omega_c, motor.L_d, motor.L_q);
          return y(omega_eps) - (Ky == 0 ? 0.0 : injection_gamma_p(a, Ky) * eps(y));
        });
        const double a = injection_bandwidth(oc, w_est(x));
        const double expected_e = K == 0 ? 0.0 : injection_gamma_i(a, K) * eps(x);
        CHECK(x_e_rate == Approx(expected_e).margin(1e-6 * (1 + std::abs(expected_e))));
      }
    }
  }
  CHECK(checked_injection >= 5);
}

TEST_CASE("AutoDiff Jacobian of the error dynamics equals central differences", "[pmsm][error_dynamics]") {
  std::mt19937 rng{42};
  for (int k = 0; k < 20; ++k) {
    const MotorParameters motor = random_motor(rng);
    const OperatingPoint op = random_operating_point(rng, motor, 1.5);
    const auto m =
        make_error_dynamics_model(motor, ObserverTuning{}, op, k % 2 ? Loop::flux : Loop::resistance);
    const ErrorVector<double> x = random_state(rng, 5.0);
    const Eigen::Matrix<double, 7, 7> J = obstab::pmsm::testing::autodiff_jacobian(m, x);
    for (int j = 0; j < 7; ++j) {
      const double h = 1e-6 * (j == omega_m_err ? 10.0 : (j == omega_eps ? 5.0 : 0.1));
      ErrorVector<double> xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      const ErrorVector<double> fd =
          (error_dynamics<double>(m, xp) - error_dynamics<double>(m, xm)) / (2 * h);
      // Central differences: ~1e-7 relative to the column scale (kinks of the schedules are
      // avoided: |omega_m_est| stays away from 0, omega_Delta, omega_psi, omega_B with these draws
      // except by chance, which the margin covers for the smooth remainder).
      CHECK((J.col(j) - fd).norm() <= 1e-6 * (1 + fd.norm()));
    }
  }
}

TEST_CASE("the resistance loop refuses a non-salient motor", "[pmsm][error_dynamics]") {
  MotorParameters motor;
  motor.L_q = motor.L_d;
  const OperatingPoint op = mtpa_operating_point(motor, 0.0, 1.0);
  CHECK_NOTHROW(make_error_dynamics_model(motor, ObserverTuning{}, op, Loop::flux));
  CHECK_THROWS_WITH(make_error_dynamics_model(motor, ObserverTuning{}, op, Loop::resistance),
                    Catch::Contains("pmsm.L_q = 0.036: must differ from pmsm.L_d = 0.036") &&
                        Catch::Contains("K_eps = 0"));
  CHECK_THROWS_WITH(parse_loop("speed"), "loop = speed: must be \"flux\" or \"resistance\"");
}
