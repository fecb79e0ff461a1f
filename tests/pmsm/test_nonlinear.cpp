// Tests of include/obstab/pmsm/nonlinear.hpp: the nonlinear PMSM (1), (2), the averaged HF
// injection (13) and the combined observer of paper 001 as separate models, the equilibrium by
// Newton's method and the AutoDiff linearization, against the closed forms (37), (38), (39) of
// linear_models.hpp and against steady-state relations derived by hand for a parameter mismatch.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "../support/matrix_compare.hpp"
#include "../support/motors.hpp"
#include "obstab/core/linearize.hpp"
#include "obstab/error.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/pmsm/loop_response.hpp"
#include "obstab/pmsm/nonlinear.hpp"
#include "pmsm_test_util.hpp"

using namespace obstab::pmsm;
using obstab::pmsm::testing::random_motor;
using obstab::test_support::compare_matrices;

namespace {

// Entry-wise |a - b| <= tol ||b|| (Frobenius), as in tests/im/test_nonlinear.cpp.
template <class DA, class DB>
obstab::test_support::MatrixComparison near(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b,
                                            double tol) {
  return compare_matrices(a, b, tol * b.norm());
}

// Table I, the small IPMSM, the large surface PMSM (non-salient) and random motors of both kinds.
std::vector<MotorParameters> motors(std::mt19937& rng, int random_count) {
  std::vector<MotorParameters> v = {MotorParameters{}, obstab::test_support::small_ipmsm(),
                                    obstab::test_support::large_spmsm()};
  for (int i = 0; i < random_count; ++i) v.push_back(random_motor(rng, i % 3 != 2));
  return v;
}

// Random operating points: |speed| in [0.02, speed_limit] p.u. either sign (motoring and
// regenerating: the torque sign is drawn independently), current 0.05 ... 1.5 p.u. on the MTPA
// locus, plus the schedule kinks; for the resistance loop also zero speed.
std::vector<std::pair<double, double>> points(std::mt19937& rng, double speed_limit, bool with_zero) {
  std::uniform_real_distribution<double> speed(0.02, speed_limit), current(0.05, 1.5);
  std::bernoulli_distribution negative(0.5);
  std::vector<std::pair<double, double>> v;
  for (int k = 0; k < 12; ++k) {  // one draw per statement: the order of arguments is unspecified
    const double s = negative(rng) ? -speed(rng) : speed(rng);
    const double i = current(rng);
    v.emplace_back(s, i);
  }
  for (double s : {0.13, -0.13, 0.2, -0.2, 1.0, -1.3})
    if (std::abs(s) <= speed_limit) v.emplace_back(s, 1.0);
  if (with_zero) v.emplace_back(0.0, 1.0);
  return v;
}

ErrorDynamicsModel model_at(const MotorParameters& motor, const ObserverTuning& tuning, Loop loop,
                            double speed, double current, int sign) {
  AnalysisSetup s;
  s.motor = motor;
  s.tuning = tuning;
  s.loop = loop;
  s.current_pu = current;
  s.torque_sign = sign;
  return ClosedLoopBuilder(s).model(speed);
}

// |f_i(x0, u0)| <= tol * sum_j (|A_ij x0_j| + |B_ij u0_j|): the derivative vanishes to tol relative
// to the size of the terms that cancel in it.
bool is_equilibrium(const LoopLinearization& lin, double tol) {
  const Eigen::VectorXd f = lin.model(lin.x0, lin.u0);
  const Eigen::VectorXd scale =
      lin.full.A.cwiseAbs() * lin.x0.cwiseAbs() + lin.full.B.cwiseAbs() * lin.u0.cwiseAbs();
  for (Eigen::Index i = 0; i < f.size(); ++i)
    if (!(std::abs(f(i)) <= tol * scale(i) + 1e-300)) {
      UNSCOPED_INFO("state " << i << ": derivative " << f(i) << ", scale " << scale(i));
      return false;
    }
  return true;
}

}  // namespace

TEST_CASE("PMSM motor + observer builder equals (37), (38), (39) with exact observer parameters",
          "[pmsm][nonlinear]") {
  std::mt19937 rng(20261217);
  std::bernoulli_distribution negative(0.5);
  int flux = 0, resistance = 0;
  for (const MotorParameters& m : motors(rng, 6)) {
    for (PsiSchedule sched : {PsiSchedule::constant, PsiSchedule::scheduled}) {
      ObserverTuning t;
      t.psi_schedule = sched;
      for (Loop loop : {Loop::flux, Loop::resistance}) {
        if (loop == Loop::resistance && !m.salient()) continue;  // (39) needs L_d != L_q
        for (auto [speed, current] : points(rng, loop == Loop::flux ? 1.6 : 0.3, loop == Loop::resistance)) {
          const int sign = negative(rng) ? -1 : 1;
          const ErrorDynamicsModel em = model_at(m, t, loop, speed, current, sign);
          const LoopLinearization lin = linearize_loop(em);
          INFO("R_s " << m.R_s << ", L_d " << m.L_d << ", L_q " << m.L_q << ", psi_pm " << m.psi_pm
                      << ", loop " << to_string(loop) << ", schedule " << to_string(sched) << ", speed "
                      << speed << " p.u., current " << current << " p.u., sign " << sign);
          if (loop == Loop::flux) {
            CHECK(near(lin.A, flux_loop_matrix(em), 1e-12));
            ++flux;
          } else {
            CHECK(near(lin.A, resistance_loop_matrix(em), 1e-12));
            ++resistance;
          }
          CHECK(lin.state_names == closed_loop_state_names(loop));
          const OpenLoopModel ol = open_loop_model(em);
          CHECK(near(lin.open_loop.A, ol.A, 1e-12));
          CHECK(near(lin.open_loop.B, ol.B, 1e-12));
          CHECK(near(lin.open_loop.C, ol.C, 1e-12));
          CHECK(near(lin.open_loop.D, ol.D, 1e-12));
          // the error rows do not see the motor's flux deviation
          CHECK(lin.motor_coupling.norm() <= 1e-12 * lin.error.norm());
          // the equilibrium is the motor's state: no estimation error
          const LoopEquilibrium& e = lin.equilibrium;
          CHECK(std::abs(e.theta_m_err) <= 1e-13);
          CHECK(std::abs(e.omega_m_err) <= 1e-12 * std::max(1.0, std::abs(em.op.omega_m0)));
          CHECK(std::abs(e.psi_pm_err) <= 1e-13 * m.psi_pm);
          CHECK(std::abs(e.R_s_err) <= 1e-13 * m.R_s);
          CHECK(std::abs(e.omega_eps) <= 1e-12);
          CHECK(e.i_s_err.norm() <= 1e-12 * std::max(1.0, em.op.i_s0.norm()));
          CHECK(lin.newton_iterations <= 2);
          CHECK(is_equilibrium(lin, 1e-12));
        }
      }
    }
  }
  // 9 motors x 2 schedules: 18 flux points each; 6 salient motors x 2 schedules: 17 resistance points
  CHECK(flux == 9 * 2 * 18);
  CHECK(resistance == 6 * 2 * 17);
}

TEST_CASE("PMSM motor + observer: blocks are (1) and the AutoDiff Jacobian equals differences",
          "[pmsm][nonlinear]") {
  const MotorParameters m = obstab::test_support::small_ipmsm();
  for (Loop loop : {Loop::flux, Loop::resistance}) {
    const ErrorDynamicsModel em =
        model_at(m, ObserverTuning{}, loop, loop == Loop::flux ? 0.6 : -0.05, 0.8, 1);
    MotorParameters obs = m;
    obs.L_q *= 0.9;
    obs.R_s *= 1.2;
    obs.psi_pm *= 0.95;
    const LoopLinearization lin = linearize_loop(em, obs);
    // motor: psi_s' = u_s - R_s L^{-1} (psi_s - psi_pm) - omega_m J psi_s
    const double w = em.op.omega_m0;
    Eigen::Matrix2d Am;
    Am << -m.R_s / m.L_d, w, -w, -m.R_s / m.L_q;
    CHECK(near(lin.full.A.topLeftCorner<2, 2>(), Am, 1e-15));
    CHECK(lin.full.A.topRightCorner<2, 7>().norm() == 0.0);  // the motor does not see the observer
    // u_s0 holds the motor at i_s0: u_s0 = R_s i_s0 + omega_m0 J psi_s0
    const Eigen::Vector2d psi0 = stator_flux(m, em.op.i_s0);
    CHECK(lin.u0(0) == Approx(m.R_s * em.op.i_s0(0) - w * psi0(1)));
    CHECK(lin.u0(1) == Approx(m.R_s * em.op.i_s0(1) + w * psi0(0)));
    CHECK(lin.u0(2) == w);
    const auto num =
        obstab::core::linearize_numeric([&lin](const Eigen::VectorXd& x,
                                               const Eigen::VectorXd& u) { return lin.model(x, u); },
                                        lin.x0, lin.u0);
    CHECK(near(lin.full.A, num.A, 1e-7));
    CHECK(near(lin.full.B, num.B, 1e-7));
    // with a mismatch the error rows depend on the motor's flux
    CHECK(lin.motor_coupling.norm() > 1e-6 * lin.error.norm());
  }
}

TEST_CASE("PMSM motor + observer: the nonlinear loop settles at the builder's equilibrium",
          "[pmsm][nonlinear]") {
  // Integrating the nonlinear model (RK4) from the observer started on the motor's state with its
  // own (wrong) parameters: where the linearization is stable, the trajectory ends at x0, and the
  // distance to x0 shrinks at the rate of the spectral abscissa of the error system `error`.
  const MotorParameters m = obstab::test_support::small_ipmsm();
  const MotorParameters obs =
      mismatched_parameters(m, {{"pmsm.L_q", -0.1}, {"pmsm.R_s", 0.05}, {"pmsm.psi_pm", 0.1}});
  for (double speed : {0.5, -0.3}) {
    const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, speed, 1.0, 1);
    const LoopLinearization lin = linearize_loop(em, obs);
    // the error states with the motor held (the motor's own modes are not excited: it starts, and
    // stays, at its operating point); the fastest mode of the whole model sets the step
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(lin.error)).eigenvalues();
    const Eigen::VectorXcd ev_all = Eigen::EigenSolver<Eigen::MatrixXd>(lin.full.A).eigenvalues();
    double abscissa = -1e300, fastest = ev_all.cwiseAbs().maxCoeff();
    for (const auto& e : ev) {
      if (std::abs(e) < 1e-9 * lin.error.norm()) continue;  // the frozen omega_eps, R_s_err
      abscissa = std::max(abscissa, e.real());
    }
    INFO("speed " << speed << " p.u., abscissa " << abscissa);
    REQUIRE(abscissa < 0.0);
    const double dt = 0.1 / fastest, t_end = 12.0 / -abscissa;
    REQUIRE(t_end / dt < 40000);
    Eigen::VectorXd x = lin.x0;
    x(2) = obs.L_d * em.op.i_s0(0) + obs.psi_pm;  // the observer on the motor's state
    x(3) = obs.L_q * em.op.i_s0(1);
    x(4) = 0.0;
    x(5) = -em.op.omega_m0;
    x(6) = obs.psi_pm;
    const Eigen::VectorXd scale = lin.x0.cwiseAbs().cwiseMax(1e-3);
    const auto distance = [&](const Eigen::VectorXd& v) { return (v - lin.x0).cwiseQuotient(scale).norm(); };
    const double d0 = distance(x);
    REQUIRE(d0 > 1e-3);
    double d_mid = 0.0;
    const int steps = static_cast<int>(t_end / dt);
    for (int k = 0; k < steps; ++k) {
      const Eigen::VectorXd k1 = lin.model(x, lin.u0);
      const Eigen::VectorXd k2 = lin.model(Eigen::VectorXd(x + 0.5 * dt * k1), lin.u0);
      const Eigen::VectorXd k3 = lin.model(Eigen::VectorXd(x + 0.5 * dt * k2), lin.u0);
      const Eigen::VectorXd k4 = lin.model(Eigen::VectorXd(x + dt * k3), lin.u0);
      x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      if (k == steps / 2) d_mid = distance(x);
    }
    const double d_end = distance(x);
    CHECK(d_end <= 1e-4 * d0);
    // from the middle to the end (6 time constants of the slowest mode): exp(abscissa t) within a
    // factor 3 (a complex pair and the other modes bend the pure exponential)
    const double expected = std::exp(abscissa * (steps - steps / 2 - 1) * dt);
    CHECK(d_end / d_mid < 3.0 * expected);
    CHECK(d_end / d_mid > expected / 3.0);
  }
}

TEST_CASE("PMSM flux loop with mismatched parameters: equilibrium against the derived steady state",
          "[pmsm][nonlinear]") {
  // Steady state of the flux loop (derivation). At an equilibrium theta_m_err' = omega_m -
  // omega_m_est = 0, x_w' = k_i i_q_err = 0 and psi_pm_est' = -k_psi i_d_err = 0 (k_psi > 0), so
  // i_s_err = 0, omega_m_est = omega_m, omega_eps = 0 and R_s_est = R_s_obs (frozen). With
  // i_s_est = i_s' = e^{J th} i_s, (14) at psi_s_est' = 0 reads
  //   e^{J th} (u_s - R_s_obs i_s) = omega_m J psi_s_est,
  // and with u_s = R_s i_s + omega_m J psi_s (the motor held) and J^{-1} = -J,
  //   psi_s_est = e^{J th} v,  v = psi_s - (R_s - R_s_obs) J i_s / omega_m = psi_s + dR/omega_m [i_q, -i_d].
  // (5) with i_s_est = e^{J th} i_s: L_obs e^{J th} i_s + [psi_pm_est 0]^T = e^{J th} v. Its q row,
  //   sin(th) v_d + cos(th) v_q = L_q,obs (sin(th) i_d + cos(th) i_q),
  // gives tan(th) = -(v_q - L_q,obs i_q) / (v_d - L_q,obs i_d), and its d row
  //   psi_pm_est = cos(th) (v_d - L_d,obs i_d) - sin(th) (v_q - L_d,obs i_q).
  // psi_pm_obs drops out: the PM-flux adaptation absorbs it.
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> rel(-0.2, 0.2), speed(0.05, 1.2), current(0.1, 1.5);
  std::bernoulli_distribution negative(0.5);
  int n = 0;
  for (const MotorParameters& m : motors(rng, 4)) {
    for (int rep = 0; rep < 6; ++rep) {
      const double s = negative(rng) ? -speed(rng) : speed(rng);
      const double cur = current(rng);  // one draw per statement (unspecified argument order)
      const int sign = negative(rng) ? -1 : 1;
      const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, s, cur, sign);
      const MotorParameters obs = mismatched_parameters(m, {{"pmsm.R_s", rel(rng)},
                                                            {"pmsm.L_d", rel(rng)},
                                                            {"pmsm.L_q", rel(rng)},
                                                            {"pmsm.psi_pm", rel(rng)}});
      const LoopLinearization lin = linearize_loop(em, obs);
      INFO("L_d " << m.L_d << ", L_q " << m.L_q << ", speed " << s << " p.u.");
      CHECK(is_equilibrium(lin, 1e-10));
      const Eigen::Vector2d i = em.op.i_s0, psi = stator_flux(m, i);
      const double w = em.op.omega_m0, dR = m.R_s - obs.R_s;
      const Eigen::Vector2d v(psi(0) + dR / w * i(1), psi(1) - dR / w * i(0));
      const double th = std::atan(-(v(1) - obs.L_q * i(1)) / (v(0) - obs.L_q * i(0)));
      const double psi_pm_est =
          std::cos(th) * (v(0) - obs.L_d * i(0)) - std::sin(th) * (v(1) - obs.L_d * i(1));
      const LoopEquilibrium& e = lin.equilibrium;
      CHECK(e.theta_m_err == Approx(th).margin(1e-11));
      CHECK(e.psi_pm_err == Approx(m.psi_pm - psi_pm_est).margin(1e-11 * m.psi_pm));
      CHECK(e.R_s_err == Approx(dR).margin(1e-14 * m.R_s));
      CHECK(std::abs(e.omega_m_err) <= 1e-9 * std::abs(w));
      CHECK(e.i_s_err.norm() <= 1e-11 * i.norm());
      CHECK(e.omega_eps == 0.0);
      CHECK(std::abs(e.theta_m_err) > 1e-6);  // the mismatch does shift the equilibrium
      ++n;
    }
  }
  CHECK(n == 7 * 6);

  // By hand: small IPMSM, i_s0 = [0, 5] A (not MTPA) at 0.5 p.u., exact R_s, L_q,obs = 0.9 L_q
  // = 40.5 mH. v = psi_s0 = [0.38, 0.045 * 5] = [0.38, 0.225] Vs; tan(th) = -(0.225 - 0.0405 * 5) /
  // 0.38 = -0.0225 / 0.38 = -0.0592105263, th = -0.0591414764 rad (-3.389 deg, at any speed);
  // psi_pm_est = cos(th) 0.38 - sin(th) (0.225 - 0.020 * 5) = 0.3793360 + 0.0073904 = 0.3867240 Vs,
  // psi_pm_err = 0.38 - 0.386724 = -0.006724 Vs.
  const MotorParameters m = obstab::test_support::small_ipmsm();
  ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, 0.5, 1.0, 1);
  em.op = operating_point(m, em.op.omega_m0, Eigen::Vector2d(0.0, 5.0));
  const LoopLinearization lin = linearize_loop(em, mismatched_parameters(m, {{"pmsm.L_q", -0.1}}));
  CHECK(lin.equilibrium.theta_m_err == Approx(-0.0591414764).epsilon(1e-9));
  CHECK(lin.equilibrium.psi_pm_err == Approx(-0.006724004).epsilon(1e-6));
  // a PM-flux error alone is removed by the adaptation: the equilibrium and the matrix are exact
  const LoopLinearization pm = linearize_loop(em, mismatched_parameters(m, {{"pmsm.psi_pm", 0.15}}));
  CHECK(std::abs(pm.equilibrium.theta_m_err) <= 1e-13);
  CHECK(std::abs(pm.equilibrium.psi_pm_err) <= 1e-13);
  CHECK(near(pm.A, flux_loop_matrix(em), 1e-12));
}

TEST_CASE("PMSM resistance loop with mismatched parameters: equilibrium against the derived steady state",
          "[pmsm][nonlinear]") {
  // Steady state of the resistance loop (derivation), |omega_m| < omega_Delta, i_q0 != 0. At an
  // equilibrium x_e' = gamma_i K_eps sin(2 th) = 0 gives th = 0 (the branch at 0: the injection
  // sees the true position), R_s_est' = -k_R omega_eps = 0 gives omega_eps = 0 (then x_e = 0),
  // x_w' = k_i i_q_err = 0 gives i_q_err = 0 and omega_m_est = omega_m. psi_pm_est = psi_pm_obs
  // (frozen). With x = i_d_err: i_s_est = [i_d - x, i_q], psi_s_est = [L_d,obs (i_d - x) +
  // psi_pm_obs, L_q,obs i_q], lambda i_s_err = 2 R (a x, b x) by (7) with a = |w|/omega_B,
  // b = w/omega_B, R = R_s_est. (14) at psi_s_est' = 0 with u_s = R_s i_s + w J psi_s:
  //   d: R (i_d - (1 + 2a) x) = P,          P = u_d + w L_q,obs i_q
  //   q: R (i_q - 2 b x) = Q + w L_d,obs x, Q = u_q - w (L_d,obs i_d + psi_pm_obs)
  // Eliminating R = P / (i_d - (1 + 2a) x) from q:
  //   w L_d,obs (1 + 2a) x^2 + (Q (1 + 2a) - 2 b P - w L_d,obs i_d) x + (P i_q - Q i_d) = 0,
  // the root of smaller |x|; at w = 0 the linear equation gives x = 0, R = R_s (the inductances and
  // psi_pm do not matter at standstill). Where the discriminant is negative there is no equilibrium:
  // the two roots meet at a fold (a real eigenvalue of the loop reaches zero) at a fraction t* of the
  // parameter error, and linearize_loop must stop its continuation there with NoEquilibriumError.
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> rel(-0.15, 0.15), speed(0.0, 0.12), current(0.2, 1.5);
  std::bernoulli_distribution negative(0.5);
  int n = 0, flipped = 0, folds = 0;
  std::vector<MotorParameters> ms = motors(rng, 4);
  for (const MotorParameters& m : ms) {
    if (!m.salient()) continue;
    for (int rep = 0; rep < 6; ++rep) {
      // one draw per statement: the order of evaluation of function arguments is unspecified, and
      // GCC and clang would draw different cases
      const double s = rep == 0 ? 0.0 : (negative(rng) ? -speed(rng) : speed(rng));
      const double cur = current(rng);
      const int sign = negative(rng) ? -1 : 1;
      const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::resistance, s, cur, sign);
      const std::vector<ParameterMismatch> errors = {{"pmsm.R_s", rel(rng)},
                                                     {"pmsm.L_d", rel(rng)},
                                                     {"pmsm.L_q", rel(rng)},
                                                     {"pmsm.psi_pm", rel(rng)}};
      const MotorParameters obs = mismatched_parameters(m, errors);
      if ((obs.L_q > obs.L_d) !=
          (m.L_q > m.L_d)) {  // the saliency of the other sign: (16) has the wrong sign
        CHECK_THROWS_WITH(linearize_loop(em, obs),
                          Catch::StartsWith("observer pmsm.L_q = ") &&
                              Catch::Contains("must be on the same side of observer pmsm.L_d"));
        ++flipped;
        continue;
      }
      INFO("L_d " << m.L_d << ", L_q " << m.L_q << ", speed " << s << " p.u., current " << cur << " p.u.");
      const Eigen::Vector2d i = em.op.i_s0;
      const double w = em.op.omega_m0, wB = em.observer.omega_B, a = std::abs(w) / wB, b = w / wB;
      // u_s0 = R_s i_s0 + w J psi_s0 (the motor held at the point)
      const Eigen::Vector2d psi0 = stator_flux(m, i);
      const Eigen::Vector2d u0(m.R_s * i(0) - w * psi0(1), m.R_s * i(1) + w * psi0(0));
      // the quadratic's coefficients for the observer's parameters moved the fraction t of the way
      const auto quadratic = [&](double t) {
        std::vector<ParameterMismatch> part = errors;
        for (ParameterMismatch& e : part) e.relative *= t;
        const MotorParameters o = mismatched_parameters(m, part);
        const double P = u0(0) + w * o.L_q * i(1);
        const double Q = u0(1) - w * (o.L_d * i(0) + o.psi_pm);
        return std::make_tuple(w * o.L_d * (1 + 2 * a), Q * (1 + 2 * a) - 2 * b * P - w * o.L_d * i(0),
                               P * i(1) - Q * i(0), P, Q);
      };
      const auto discriminant = [&](double t) {
        const auto [qa, qb, qc, P, Q] = quadratic(t);
        return qb * qb - 4 * qa * qc;
      };
      if (discriminant(1.0) < 0.0) {
        // the fold t*: the discriminant is positive at t = 0 (x = 0 is a root there); bisection
        double lo = 0.0, hi = 1.0;
        REQUIRE(discriminant(lo) > 0.0);
        for (int k = 0; k < 60; ++k) (discriminant(0.5 * (lo + hi)) > 0.0 ? lo : hi) = 0.5 * (lo + hi);
        try {
          linearize_loop(em, obs);
          FAIL("an equilibrium beyond the fold at t* = " << lo);
        } catch (const NoEquilibriumError& e) {
          // the continuation reaches the fold's neighbourhood and never passes it
          INFO("stopped at " << e.fraction() << ", fold at " << lo);
          CHECK(e.fraction() <= lo);
          CHECK(e.fraction() >= lo - 0.05);
        }
        ++folds;
        continue;
      }
      const LoopLinearization lin = linearize_loop(em, obs);
      CHECK(is_equilibrium(lin, 1e-10));
      CHECK(near(lin.u0.head<2>(), u0, 1e-14));
      const auto [qa, qb, qc, P, Q] = quadratic(1.0);
      double x = 0.0;
      if (qa == 0.0) {
        x = -qc / qb;
      } else {
        const double disc = std::sqrt(qb * qb - 4 * qa * qc);
        const double q = -0.5 * (qb + (qb >= 0 ? disc : -disc));  // the stable form of the roots
        const double r1 = q / qa, r2 = qc / q;
        x = std::abs(r1) < std::abs(r2) ? r1 : r2;
      }
      const double R = (Q + w * obs.L_d * x) / (i(1) - 2 * b * x);  // q row (i_q0 is not small)
      const LoopEquilibrium& e = lin.equilibrium;
      CHECK(std::abs(e.theta_m_err) <= 1e-12);
      CHECK(std::abs(e.omega_eps) <= 1e-9);
      CHECK(e.i_s_err(0) == Approx(x).margin(1e-10 * i.norm()));
      CHECK(std::abs(e.i_s_err(1)) <= 1e-10 * i.norm());
      CHECK(e.R_s_err == Approx(m.R_s - R).margin(1e-10 * m.R_s));
      CHECK(e.psi_pm_err == Approx(m.psi_pm - obs.psi_pm).margin(1e-15));
      if (s == 0.0) CHECK(std::abs(e.R_s_err) <= 1e-10 * m.R_s);
      // The omega_eps row: omega_eps' = gamma_p eps' + gamma_i eps with eps = K_eps(motor) sin(2 th),
      // th' = omega_m_err; at th = 0 only d/d th and d/d omega_m_err survive, scaled by
      // rho = K_eps(motor) / K_eps(observer) against (39): [0 0 rho alpha_i^2/3 rho alpha_i 0 0 0].
      const double rho = ((m.L_q - m.L_d) / (m.L_q * m.L_d)) / ((obs.L_q - obs.L_d) / (obs.L_q * obs.L_d));
      const double alpha_i = (1.0 - std::abs(s) / em.observer.omega_delta * wB) * em.observer.alpha_i_prime;
      Eigen::Matrix<double, 1, 7> row = Eigen::Matrix<double, 1, 7>::Zero();
      row(theta_m_err) = rho * alpha_i * alpha_i / 3.0;
      row(omega_m_err) = rho * alpha_i;
      CHECK(near(lin.error.row(omega_eps), row, 1e-12));
      CHECK(std::abs(rho - 1.0) > 1e-3);
      ++n;
    }
  }
  CHECK(n + flipped + folds == 5 * 6);
  CHECK(n >= 20);
  CHECK(folds >= 1);  // +-15 % reaches the fold of one case (the small IPMSM at -0.10 p.u.)
  // an R_s error alone is removed by the adaptation: the equilibrium and the matrix are exact
  const MotorParameters m = MotorParameters{};
  const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::resistance, 0.05, 1.0, -1);
  const LoopLinearization lr = linearize_loop(em, mismatched_parameters(m, {{"pmsm.R_s", -0.15}}));
  CHECK(std::abs(lr.equilibrium.R_s_err) <= 1e-12 * m.R_s);
  CHECK(near(lr.A, resistance_loop_matrix(em), 1e-12));
}

TEST_CASE("PMSM observer without parameter adaptation: [18], and the position error of a PM-flux error",
          "[pmsm][nonlinear]") {
  std::mt19937 rng(31);
  std::bernoulli_distribution negative(0.5);
  for (const MotorParameters& m : motors(rng, 3)) {
    for (auto [speed, current] : points(rng, 1.6, false)) {
      const ErrorDynamicsModel em =
          model_at(m, ObserverTuning{}, Loop::flux, speed, current, negative(rng) ? -1 : 1);
      const LoopLinearization lin = linearize_speed_loop(em, m);
      INFO("L_d " << m.L_d << ", L_q " << m.L_q << ", speed " << speed << " p.u.");
      CHECK(near(lin.A, speed_loop_matrix(em), 1e-12));
      CHECK(lin.state_names ==
            std::vector<std::string>{"psi_d_err", "psi_q_err", "theta_m_err", "omega_m_err"});
      CHECK(lin.error.row(psi_pm_err).norm() == 0.0);  // psi_pm_est is not adapted
    }
  }
  // No load, exact R_s and L, psi_pm_est = (1 + r) psi_pm (derivation). The equilibrium has
  // omega_m_est = omega_m, i_q_err = 0, and i_s' = 0, so i_s_est = -i_s_err = [-x, 0] and
  // psi_s_est = [psi_pm_est - L_d x, 0]. (14) at psi_s_est' = 0 with u_s = [0, w psi_pm] and
  // lambda i_s_err = 2 R_s x [a, b] ((7): a = |w|/omega_B, b = w/omega_B for |w| <= omega_B, else
  // a = 1, b = sign(w)):
  //   d: -sin(th) w psi_pm + R_s (1 + 2a) x = 0            =>  x = sin(th) w psi_pm / (R_s (1 + 2a))
  //   q: cos(th) w psi_pm - w (psi_pm_est - L_d x) + 2 R_s b x = 0
  //   =>  cos(th) + K sin(th) = 1 + r,  K = (L_d + 2 R_s b / w) w / (R_s (1 + 2a)),
  // so sqrt(1 + K^2) cos(th - atan K) = 1 + r and th = atan K - sign(K) acos((1 + r) / sqrt(1 + K^2))
  // (the branch with th = 0 at r = 0).
  for (const MotorParameters& m :
       {MotorParameters{}, obstab::test_support::small_ipmsm(), obstab::test_support::large_spmsm()}) {
    for (double speed : {0.3, -0.8, 1.4}) {
      for (double r : {0.1, -0.1}) {
        const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, speed, 0.0, 1);
        const LoopLinearization lin =
            linearize_speed_loop(em, mismatched_parameters(m, {{"pmsm.psi_pm", r}}));
        const double w = em.op.omega_m0, wB = em.observer.omega_B;
        const double a = std::abs(w) <= wB ? std::abs(w) / wB : 1.0,
                     b = std::abs(w) <= wB ? w / wB : (w > 0 ? 1 : -1);
        const double K = (m.L_d + 2 * m.R_s * b / w) * w / (m.R_s * (1 + 2 * a));
        const double th = std::atan(K) - (K > 0 ? 1 : -1) * std::acos((1 + r) / std::sqrt(1 + K * K));
        const double x = std::sin(th) * w * m.psi_pm / (m.R_s * (1 + 2 * a));
        INFO("L_d " << m.L_d << ", speed " << speed << ", r " << r);
        CHECK(is_equilibrium(lin, 1e-10));
        CHECK(lin.equilibrium.theta_m_err == Approx(th).epsilon(1e-10));
        CHECK(lin.equilibrium.i_s_err(0) == Approx(x).epsilon(1e-9));
        CHECK(std::abs(lin.equilibrium.i_s_err(1)) <= 1e-12);
        CHECK(lin.equilibrium.psi_pm_err == Approx(-r * m.psi_pm).epsilon(1e-14));
      }
    }
  }
  // Where an adaptation's gain is zero at omega_m0 its estimate stays at the observer's value, and
  // the loop is the observer without adaptation: the flux loop with the scheduled k_psi of (35)
  // below omega_Delta, and the resistance loop above omega_Delta (f = 0 in (17), (36)). Same
  // equilibrium and the same first four rows as linearize_speed_loop.
  for (const MotorParameters& m : {MotorParameters{}, obstab::test_support::small_ipmsm()}) {
    const MotorParameters obs =
        mismatched_parameters(m, {{"pmsm.R_s", 0.01}, {"pmsm.L_q", -0.05}, {"pmsm.psi_pm", 0.03}});
    ObserverTuning scheduled;
    scheduled.psi_schedule = PsiSchedule::scheduled;
    for (auto [loop, speed, tuning] :
         {std::make_tuple(Loop::flux, 0.08, scheduled), std::make_tuple(Loop::flux, -0.12, scheduled),
          std::make_tuple(Loop::resistance, 0.2, ObserverTuning{}),
          std::make_tuple(Loop::resistance, -0.5, ObserverTuning{})}) {
      const ErrorDynamicsModel em = model_at(m, tuning, loop, speed, 1.0, 1);
      ErrorDynamicsModel ef = em;
      ef.loop = Loop::flux;
      const LoopLinearization a = linearize_loop(em, obs), b = linearize_speed_loop(ef, obs);
      INFO("loop " << to_string(loop) << ", speed " << speed);
      CHECK(std::abs(a.equilibrium.theta_m_err) > 1e-4);
      CHECK(a.equilibrium.theta_m_err == Approx(b.equilibrium.theta_m_err).epsilon(1e-12));
      CHECK(near(a.equilibrium.i_s_err, b.equilibrium.i_s_err, 1e-11));
      CHECK(a.equilibrium.R_s_err == Approx(m.R_s - obs.R_s).epsilon(1e-14));
      CHECK(near(a.error.topLeftCorner<4, 4>(), b.A, 1e-12));
    }
  }
  CHECK_THROWS_WITH(linearize_speed_loop(model_at(MotorParameters{}, ObserverTuning{}, Loop::resistance, 0.05,
                                                  1.0, 1),
                                         MotorParameters{}),
                    Catch::StartsWith("loop = resistance: "));
}

TEST_CASE(
    "PMSM observer without parameter adaptation: a stator-resistance error ends the equilibrium in a fold",
    "[pmsm][nonlinear]") {
  // Table I at 0.08 p.u. and nominal current: the position error grows faster than linearly with
  // the R_s error, and a few per cent end the equilibrium (the low-speed loaded operation the paper
  // calls sensitive to R_s). At a fold (saddle-node) two equilibria merge, so a real eigenvalue of
  // the linearization passes through zero: its smallest |eigenvalue| shrinks as the fold nears.
  const MotorParameters m;
  const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, 0.08, 1.0, 1);
  double fraction = -1.0;
  try {
    linearize_speed_loop(em, mismatched_parameters(m, {{"pmsm.R_s", 0.1}}));
    FAIL("expected NoEquilibriumError");
  } catch (const NoEquilibriumError& e) {
    fraction = e.fraction();
    CHECK(e.theta_m_err() > 0.1);
  }
  REQUIRE(fraction > 0.1);
  REQUIRE(fraction < 1.0);
  const auto smallest = [&](double r) {
    const LoopLinearization lin = linearize_speed_loop(em, mismatched_parameters(m, {{"pmsm.R_s", r}}));
    CHECK(is_equilibrium(lin, 1e-10));
    return Eigen::EigenSolver<Eigen::MatrixXd>(lin.A).eigenvalues().cwiseAbs().minCoeff();
  };
  const double far = smallest(0.05 * fraction), near_fold = smallest(0.1 * fraction);
  CHECK(near_fold < 0.25 * far);
  // the position error grows faster than linearly in the R_s error
  const double th1 =
      linearize_speed_loop(em, mismatched_parameters(m, {{"pmsm.R_s", 0.01}})).equilibrium.theta_m_err;
  const double th2 =
      linearize_speed_loop(em, mismatched_parameters(m, {{"pmsm.R_s", 0.02}})).equilibrium.theta_m_err;
  CHECK(th1 > 0.0);
  CHECK(th2 > 2.0 * th1);
}

TEST_CASE("PMSM motor + observer: no equilibrium, no convergence, invalid input", "[pmsm][nonlinear]") {
  const MotorParameters m;
  // zero speed in the flux loop: the position is not observable
  try {
    linearize_loop(model_at(m, ObserverTuning{}, Loop::flux, 0.0, 1.0, 1));
    FAIL("expected InputError");
  } catch (const obstab::InputError& e) {
    const std::string what = e.what();
    CHECK(what.find("omega_m0 = 0 rad/s") != std::string::npos);
    CHECK(what.find("loop flux") != std::string::npos);
    CHECK(what.find("no isolated equilibrium") != std::string::npos);
  }
  // no load in the resistance loop: R_s is not observable
  CHECK_THROWS_WITH(linearize_loop(model_at(m, ObserverTuning{}, Loop::resistance, 0.05, 0.0, 1)),
                    Catch::Contains("no isolated equilibrium") && Catch::Contains("loop resistance"));
  // one Newton step is not enough for a 20 % inductance error: the continuation stops at once
  const ErrorDynamicsModel em = model_at(m, ObserverTuning{}, Loop::flux, 0.5, 1.0, 1);
  NewtonOptions one;
  one.max_iterations = 1;
  try {
    linearize_loop(em, mismatched_parameters(m, {{"pmsm.L_q", 0.2}}), one);
    FAIL("expected NoEquilibriumError");
  } catch (const NoEquilibriumError& e) {
    CHECK(std::string(e.what()).find("omega_m0 = ") != std::string::npos);
    CHECK(std::string(e.what()).find("no equilibrium found") != std::string::npos);
    CHECK(e.fraction() == 0.0);
  }
  CHECK(linearize_loop(em, mismatched_parameters(m, {{"pmsm.L_q", 0.2}})).newton_iterations > 2);
  NewtonOptions bad;
  bad.step_tolerance = 0.0;
  CHECK_THROWS_WITH(linearize_loop(em, bad), Catch::Contains("pmsm::NewtonOptions::step_tolerance = 0"));
  // resistance loop: the motor and the observer must be salient
  const MotorParameters surface = obstab::test_support::large_spmsm();
  ErrorDynamicsModel es = model_at(surface, ObserverTuning{}, Loop::flux, 0.05, 1.0, 1);
  es.loop = Loop::resistance;
  CHECK_THROWS_WITH(linearize_loop(es), Catch::StartsWith("pmsm.L_q = 0.002: must differ from pmsm.L_d"));
  ErrorDynamicsModel er = model_at(m, ObserverTuning{}, Loop::resistance, 0.05, 1.0, 1);
  MotorParameters round = m;
  round.L_q = round.L_d;
  CHECK_THROWS_WITH(linearize_loop(er, round), Catch::StartsWith("observer pmsm.L_q = 0.036"));
  round.L_d = -1.0;
  CHECK_THROWS_WITH(linearize_loop(er, round), Catch::StartsWith("pmsm.L_d = -1"));
}

TEST_CASE("PMSM parameter mismatch by key", "[pmsm][nonlinear]") {
  const MotorParameters m = obstab::test_support::small_ipmsm();
  CHECK(mismatch_keys() == std::vector<std::string>{"pmsm.R_s", "pmsm.L_d", "pmsm.L_q", "pmsm.psi_pm"});
  const MotorParameters o =
      mismatched_parameters(m, {{"pmsm.L_q", -0.1}, {"pmsm.R_s", 0.25}, {"pmsm.psi_pm", 0.0}});
  CHECK(o.L_q == Approx(0.0405).epsilon(1e-15));  // 0.9 x 45 mH
  CHECK(o.R_s == Approx(1.5).epsilon(1e-15));     // 1.25 x 1.2 Ohm
  CHECK(o.psi_pm == m.psi_pm);
  CHECK(o.L_d == m.L_d);
  CHECK(o.pole_pairs == m.pole_pairs);
  CHECK(o.I_N == m.I_N);
  CHECK(mismatched_parameters(m, {}).L_q == m.L_q);
  CHECK_THROWS_WITH(
      mismatched_parameters(m, {{"pmsm.J", 0.1}}),
      "pmsm.J = 0.1: unknown mismatch key: must be one of pmsm.R_s, pmsm.L_d, pmsm.L_q, pmsm.psi_pm");
  CHECK_THROWS_WITH(mismatched_parameters(m, {{"pmsm.L_d", 0.1}, {"pmsm.L_d", 0.2}}),
                    "pmsm.L_d = 0.2: mismatch given more than once");
  CHECK_THROWS_WITH(mismatched_parameters(m, {{"pmsm.R_s", -1.0}}),
                    Catch::StartsWith("pmsm.R_s = -1: must be finite and > -1"));
  CHECK_THROWS_AS(mismatched_parameters(m, {{"pmsm.R_s", std::nan("")}}), obstab::InputError);
}

// ---- loops broken in the matrix of a mismatched observer (loop_response.hpp) -----------------

namespace {

// L(s) = C (sI - A)^-1 B + D at a complex s, by an LU solve.
std::complex<double> loop_at(const obstab::core::RealStateSpace& L, std::complex<double> s) {
  const Eigen::Index n = L.A.rows();
  const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(n, n) - L.A.cast<std::complex<double>>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(L.B.col(0).cast<std::complex<double>>());
  return (L.C.row(0).cast<std::complex<double>>() * x)(0) + L.D(0, 0);
}

std::complex<double> det_at(const Eigen::MatrixXd& A, std::complex<double> s) {
  const Eigen::Index n = A.rows();
  return (s * Eigen::MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>()).determinant();
}

LoopLinearization mismatched(const ErrorDynamicsModel& m, BrokenLoop loop, const MotorParameters& obs) {
  return loop == BrokenLoop::speed ? linearize_speed_loop(m, obs) : linearize_loop(m, obs);
}

}  // namespace

TEST_CASE(
    "PMSM loops broken in the linearized matrix: exact parameters give today's L(s), a mismatch its "
    "characteristic equation",
    "[pmsm][nonlinear]") {
  const std::vector<BrokenLoop> loops = {BrokenLoop::speed, BrokenLoop::flux, BrokenLoop::resistance};
  const std::vector<double> w = obstab::core::logspace(0.1, 1e5, 25);
  std::mt19937 rng(9090);
  std::uniform_real_distribution<double> rel(-0.15, 0.15), current(0.2, 1.5);
  std::bernoulli_distribution negative(0.5);
  int exact = 0, checked = 0;
  for (const MotorParameters& motor : motors(rng, 3)) {
    for (BrokenLoop loop : loops) {
      if (loop == BrokenLoop::resistance && !motor.salient()) continue;
      // the resistance loop below omega_Delta (0.13 p.u.); the speed loop (no parameter adaptation)
      // away from low speeds, where a resistance error leaves it without an equilibrium
      const std::vector<double> speeds = loop == BrokenLoop::resistance ? std::vector<double>{0.03, -0.08}
                                         : loop == BrokenLoop::flux     ? std::vector<double>{0.07, -0.6}
                                                                        : std::vector<double>{0.4, -0.7};
      for (double speed : speeds) {
        const int sign = negative(rng) ? -1 : 1;
        const ErrorDynamicsModel m =
            model_at(motor, ObserverTuning{}, closed_loop_of(loop), speed, current(rng), sign);
        INFO("L_d " << motor.L_d << ", L_q " << motor.L_q << ", loop " << to_string(loop) << ", speed "
                    << speed);
        // exact parameters: the frequency response of broken_loop_state_space (a second assembly of
        // the same loop, with x_w as the speed loop's state) to 1e-12 of |L|
        const obstab::core::RealStateSpace ref = broken_loop_state_space(m, loop);
        const obstab::core::RealStateSpace L0 = broken_loop_from_matrix(mismatched(m, loop, motor).A, loop);
        for (double wk : w) {
          const std::complex<double> a = loop_at(L0, {0.0, wk}), b = loop_at(ref, {0.0, wk});
          INFO("w " << wk << ": " << a << " against " << b);
          CHECK(std::abs(a - b) <= 1e-12 * std::abs(b) + 1e-300);
        }
        ++exact;
        // a mismatch of every parameter (the resistance loop's observer keeps the sign of the saliency)
        const MotorParameters obs = mismatched_parameters(motor, {{"pmsm.R_s", rel(rng)},
                                                                  {"pmsm.L_d", rel(rng) / 3},
                                                                  {"pmsm.L_q", rel(rng) / 3},
                                                                  {"pmsm.psi_pm", rel(rng)}});
        const LoopLinearization lin = mismatched(m, loop, obs);
        const obstab::core::RealStateSpace L = broken_loop_from_matrix(lin.A, loop);
        CHECK((L.B.cols() == 1 && L.C.rows() == 1));  // SISO
        CHECK(L.D(0, 0) == 0.0);
        // 1 + L(s) = det(sI - A + B C) / det(sI - A), and A - B C is similar to lin.A (the sign of
        // the last state): 1 + L(s) = det(sI - lin.A) / det(sI - A) at points off both spectra
        for (std::complex<double> s : {std::complex<double>(0.0, 3.0), std::complex<double>(1.0, 40.0),
                                       std::complex<double>(-5.0, 700.0), std::complex<double>(20.0, 0.0)}) {
          const std::complex<double> lhs = 1.0 + loop_at(L, s);
          const std::complex<double> rhs = det_at(lin.A, s) / det_at(L.A, s);
          INFO("s " << s << ": 1 + L = " << lhs << ", det ratio " << rhs);
          CHECK(std::abs(lhs - rhs) <= 1e-8 * std::abs(rhs));
        }
        // the closed loop u = -y has the eigenvalues of lin.A
        const Eigen::VectorXcd closed = Eigen::EigenSolver<Eigen::MatrixXd>(L.A - L.B * L.C).eigenvalues();
        const Eigen::VectorXcd direct = Eigen::EigenSolver<Eigen::MatrixXd>(lin.A).eigenvalues();
        for (Eigen::Index i = 0; i < closed.size(); ++i) {
          double best = std::numeric_limits<double>::infinity();
          for (Eigen::Index j = 0; j < direct.size(); ++j)
            best = std::min(best, std::abs(closed(i) - direct(j)));
          CHECK(best <= 1e-9 * std::max(1.0, std::abs(closed(i))));
        }
        ++checked;
      }
    }
  }
  CHECK(exact == checked);
  CHECK(exact ==
        6 * 2 * 2 + 4 * 2);  // 6 motors x 2 speeds in speed and flux, the 4 salient ones in resistance
  CHECK_THROWS_AS(broken_loop_from_matrix(Eigen::MatrixXd::Zero(5, 5), BrokenLoop::speed),
                  obstab::InputError);
}
