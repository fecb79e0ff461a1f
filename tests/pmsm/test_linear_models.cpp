// Tests of include/obstab/pmsm/linear_models.hpp: the closed-form (37), (38), (39) equal the
// AutoDiff Jacobians of the nonlinear error dynamics; quasi-steady bandwidths (27), (32); the
// loops broken at an adaptation input (loop_response.hpp) close to (38), (39) and [18].
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <limits>
#include <optional>
#include <random>

#include <Eigen/Eigenvalues>

#include "../support/motors.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/error.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/pmsm/loop_response.hpp"
#include "pmsm_test_util.hpp"

using namespace obstab::pmsm;
using obstab::pmsm::testing::autodiff_jacobian;
using obstab::pmsm::testing::random_motor;

namespace {

// Entry-wise relative agreement: |a - b| <= 1e-9 |b| + 1e-13 max|row of b|. Both sides are exact
// formulas in double, so they agree to roundoff; the absolute floor (relative to the row scale)
// covers entries that are zero in exact arithmetic and carry cancellation roundoff on one side.
template <class A, class B>
bool agree(const A& a, const B& b, std::string* where) {
  for (int i = 0; i < b.rows(); ++i) {
    const double row = b.row(i).cwiseAbs().maxCoeff();
    for (int j = 0; j < b.cols(); ++j)
      if (!(std::abs(a(i, j) - b(i, j)) <= 1e-9 * std::abs(b(i, j)) + 1e-13 * row)) {
        *where = "entry (" + std::to_string(i) + "," + std::to_string(j) + "): " + std::to_string(a(i, j)) +
                 " vs " + std::to_string(b(i, j));
        return false;
      }
  }
  return true;
}

Eigen::MatrixXd restrict(const Eigen::Matrix<double, 7, 7>& J, const std::vector<int>& idx) {
  Eigen::MatrixXd R(idx.size(), idx.size());
  for (size_t i = 0; i < idx.size(); ++i)
    for (size_t j = 0; j < idx.size(); ++j) R(i, j) = J(idx[i], idx[j]);
  return R;
}

// The operating points of the cross-check: random speeds in [-1.6, 1.6] p.u. (|speed| both below
// and above omega_B, where (7) switches branch), currents in [0, 1.5] p.u. and both torque signs,
// plus the kinks of the schedules and zero current.
std::vector<std::pair<double, double>> speed_current_points(std::mt19937& rng, double speed_limit) {
  std::uniform_real_distribution<double> speed(-speed_limit, speed_limit), current(0.0, 1.5);
  std::vector<std::pair<double, double>> pts;
  for (int k = 0; k < 40; ++k) pts.emplace_back(speed(rng), current(rng));
  for (double s : {0.0, 0.13, -0.13, 0.2, -0.2, 1.0, -1.0, 1.3, -1.3})
    if (std::abs(s) <= speed_limit) {
      pts.emplace_back(s, 1.0);
      pts.emplace_back(s, 0.0);
    }
  return pts;
}

}  // namespace

TEST_CASE("closed-form (38) equals the AutoDiff Jacobian of the error dynamics", "[pmsm][linear]") {
  std::mt19937 rng{42};
  int n = 0;
  for (int motor_k = 0; motor_k < 6; ++motor_k) {
    const MotorParameters motor = motor_k == 0 ? MotorParameters{} : random_motor(rng, motor_k != 5);
    for (PsiSchedule sched : {PsiSchedule::constant, PsiSchedule::scheduled}) {
      for (int sign : {1, -1}) {
        for (auto [speed, current] : speed_current_points(rng, 1.6)) {
          AnalysisSetup s;
          s.motor = motor;
          s.tuning.psi_schedule = sched;
          s.current_pu = current;
          s.torque_sign = sign;
          const ClosedLoopBuilder b(s);
          const ErrorDynamicsModel m = b.model(speed);
          const Eigen::MatrixXd J =
              restrict(autodiff_jacobian(m, error_equilibrium()), closed_loop_state_indices(Loop::flux));
          std::string where;
          INFO("speed " << speed << " p.u., current " << current << ", sign " << sign << ", L_d " << motor.L_d
                        << ", L_q " << motor.L_q);
          CHECK(agree(J, b.flux(speed), &where));
          INFO(where);
          ++n;
        }
      }
    }
  }
  CHECK(n > 1000);
}

TEST_CASE("closed-form (39) equals the AutoDiff Jacobian of the error dynamics", "[pmsm][linear]") {
  std::mt19937 rng{42};
  for (int motor_k = 0; motor_k < 6; ++motor_k) {
    const MotorParameters motor = motor_k == 0 ? MotorParameters{} : random_motor(rng, true);
    for (int sign : {1, -1}) {
      for (auto [speed, current] : speed_current_points(rng, 0.3)) {
        AnalysisSetup s;
        s.motor = motor;
        s.loop = Loop::resistance;
        s.current_pu = current;
        s.torque_sign = sign;
        const ClosedLoopBuilder b(s);
        const ErrorDynamicsModel m = b.model(speed);
        const Eigen::MatrixXd J =
            restrict(autodiff_jacobian(m, error_equilibrium()), closed_loop_state_indices(Loop::resistance));
        std::string where;
        INFO("speed " << speed << " p.u., current " << current << ", sign " << sign);
        CHECK(agree(J, b.resistance(speed), &where));
        INFO(where);
      }
    }
  }
}

TEST_CASE("closed-form (37) equals the AutoDiff Jacobian of (20a) and (20b)", "[pmsm][linear]") {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 6, 1>>;
  std::mt19937 rng{42};
  for (int k = 0; k < 60; ++k) {
    const MotorParameters motor = random_motor(rng, k % 4 != 0);
    const OperatingPoint op = testing::random_operating_point(rng, motor, 1.6);
    const auto m = make_error_dynamics_model(motor, ObserverTuning{}, op, Loop::flux);
    // variables: psi_d_err, psi_q_err | theta_m_err, psi_pm_err, R_s_err, omega_eps
    Eigen::Matrix<AD, 6, 1> v;
    for (int i = 0; i < 6; ++i) v(i) = AD(0.0, 6, i);
    const Vector2T<AD> psi = v.head<2>();
    const Vector2T<AD> dpsi = flux_error_derivative<AD>(m, psi, v(2), AD(0.0), v(3), v(5), v(4));
    const Vector2T<AD> i_err = current_error<AD>(m, psi, v(2), v(3));
    Eigen::Matrix<double, 2, 6> Jf, Jg;
    for (int r = 0; r < 2; ++r) {
      Jf.row(r) = dpsi(r).derivatives().transpose();
      Jg.row(r) = i_err(r).derivatives().transpose();
    }
    const OpenLoopModel ol = open_loop_model(m);
    Eigen::Matrix<double, 2, 6> expected_f, expected_g;
    expected_f << ol.A, ol.B;
    expected_g << ol.C, ol.D;
    std::string where;
    CHECK(agree(Jf, expected_f, &where));
    CHECK(agree(Jg, expected_g, &where));
    INFO(where);
  }
}

TEST_CASE("(38) reduces to the observer of [18] when psi_pm_err = 0", "[pmsm][linear]") {
  // The speed-only model is the top-left block; with k_psi = 0 the eigenvalues of (38) are those
  // of the speed-only model plus a zero (the frozen PM-flux error).
  AnalysisSetup s;
  s.tuning.k_psi_pu = 0.0;
  const ClosedLoopBuilder b(s);
  for (double w : {-0.7, -0.03, 0.02, 0.4}) {
    Eigen::VectorXcd e5 = Eigen::EigenSolver<Eigen::MatrixXd>(b.flux(w)).eigenvalues();
    Eigen::VectorXcd e4 = Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(b.speed_only(w))).eigenvalues();
    int zeros = 0;
    for (int i = 0; i < 5; ++i) zeros += std::abs(e5(i)) < 1e-9;
    CHECK(zeros == 1);
    for (int i = 0; i < 4; ++i) {
      double best = 1e300;
      for (int j = 0; j < 5; ++j) best = std::min(best, std::abs(e4(i) - e5(j)));
      CHECK(best <= 1e-9 * (1 + std::abs(e4(i))));
    }
  }
}

TEST_CASE("slow closed-loop eigenvalue tends to the dc-gain quasi-steady bandwidth", "[pmsm][linear]") {
  // Singular perturbation: as the adaptation gain goes to zero, the slow eigenvalue of (38) / (39)
  // tends to -alpha_dc (QuasiSteadyBandwidths). The relative gap must shrink with the gain and be
  // below 1 % for a gain 1000x below the Section V tuning.
  const auto nearest_gap = [](const Eigen::MatrixXd& A, double alpha) {
    const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A).eigenvalues();
    double best = 1e300;
    for (int i = 0; i < e.size(); ++i) best = std::min(best, std::abs(e(i) + alpha));
    return best / alpha;
  };
  for (double speed : {-1.5, -1.0, -0.5, -0.2, 0.2, 0.5, 1.0, 1.5}) {
    double previous = 1e300;
    for (double k : {0.2, 0.02, 0.002, 0.0002}) {
      AnalysisSetup s;
      s.tuning.k_psi_pu = k;
      const ClosedLoopBuilder b(s);
      const QuasiSteadyBandwidths q = quasi_steady_bandwidths(b.model(speed));
      CHECK(q.alpha_psi0 ==
            Approx(k * b.base().omega_B).epsilon(1e-14));  // (27), k_psi0 = k' = k omega_B L_d
      REQUIRE(q.alpha_psi0_dc.has_value());
      const double gap = nearest_gap(b.flux(speed), *q.alpha_psi0_dc);
      INFO("speed " << speed << " k_psi_pu " << k << " gap " << gap);
      CHECK(gap < previous);
      previous = gap;
    }
    CHECK(previous < 0.01);
  }
  for (double speed : {-0.05, -0.03, 0.0, 0.03, 0.05}) {
    double previous = 1e300;
    for (double a : {0.01, 0.001, 0.0001}) {
      AnalysisSetup s;
      s.loop = Loop::resistance;
      s.tuning.alpha_R_pu = a;
      const ClosedLoopBuilder b(s);
      const QuasiSteadyBandwidths q = quasi_steady_bandwidths(b.model(speed));
      // (32) with (36): alpha_R0 = alpha'_R f(omega_m0) (i_q0 / I_B)^2
      const double iq = b.model(speed).op.i_s0(1) / b.base().I_B;
      CHECK(q.alpha_R0 == Approx(a * b.base().omega_B * schedule_f(speed, 0.13) * iq * iq).epsilon(1e-12));
      REQUIRE(q.alpha_R0_dc.has_value());
      const double gap = nearest_gap(b.resistance(speed), *q.alpha_R0_dc);
      INFO("speed " << speed << " alpha_R_pu " << a << " gap " << gap);
      CHECK(gap < previous);
      previous = gap;
    }
    CHECK(previous < 0.01);
  }
}

TEST_CASE("paper bandwidths (27), (32) approximate the dc-gain values", "[pmsm][linear]") {
  // (24) neglects (R_s I + lambda_0) i_s_err in (23); at the Table I motor lambda_0 reaches 2 R_s,
  // so (27) overestimates the dc-gain bandwidth: obstab finds ratios 1.18 to 1.66 over
  // 0.2 <= |speed| <= 1.5 p.u. at nominal current. (30) assumes psi_s0 = psi_pm and lambda_0 = 0:
  // (32) is within 25 % of the dc-gain value for |speed| <= 0.05 p.u. and within 32 % at 0.1 p.u.
  AnalysisSetup s;
  const ClosedLoopBuilder b(s);
  for (double speed : {-1.5, -1.0, -0.5, -0.2, 0.2, 0.5, 1.0, 1.5}) {
    const QuasiSteadyBandwidths q = quasi_steady_bandwidths(b.model(speed));
    const double ratio = q.alpha_psi0 / *q.alpha_psi0_dc;
    INFO("speed " << speed << " ratio " << ratio);
    CHECK(ratio > 1.1);
    CHECK(ratio < 1.7);
  }
  s.loop = Loop::resistance;
  const ClosedLoopBuilder r(s);
  for (double speed : {-0.1, -0.05, 0.0, 0.05, 0.1}) {
    const QuasiSteadyBandwidths q = quasi_steady_bandwidths(r.model(speed));
    const double ratio = q.alpha_R0 / *q.alpha_R0_dc;
    INFO("speed " << speed << " ratio " << ratio);
    CHECK(std::abs(ratio - 1) < (std::abs(speed) <= 0.05 ? 0.25 : 0.35));
  }
  // singular fast parts: no dc value at zero speed for (38), at omega_Delta for (39)
  CHECK_FALSE(quasi_steady_bandwidths(b.model(0.0)).alpha_psi0_dc.has_value());
  CHECK_FALSE(quasi_steady_bandwidths(r.model(0.13)).alpha_R0_dc.has_value());
}

TEST_CASE("no load makes the stator resistance unobservable", "[pmsm][linear]") {
  AnalysisSetup s;
  s.loop = Loop::resistance;
  s.current_pu = 0.0;
  const ClosedLoopBuilder b(s);
  const ErrorDynamicsModel m = b.model(0.05);
  CHECK(operating_gains(m).k_R0 == 0.0);
  CHECK(quasi_steady_bandwidths(m).alpha_R0 == 0.0);
  CHECK(b.resistance(0.05).row(5).norm() == 0.0);
}

TEST_CASE("analysis setup rejects bad input", "[pmsm][linear]") {
  AnalysisSetup s;
  s.current_pu = -0.5;
  CHECK(s.validate() == "current = -0.5: must be finite and >= 0 (p.u.)");
  s = AnalysisSetup{};
  s.torque_sign = 0;
  CHECK(s.validate() == "torque-sign = 0: must be 1 or -1");
  s = AnalysisSetup{};
  s.loop = Loop::resistance;
  s.motor.L_q = s.motor.L_d;
  CHECK_THROWS_WITH(ClosedLoopBuilder(s), Catch::Contains("K_eps = 0"));
  s.loop = Loop::flux;
  CHECK_NOTHROW(ClosedLoopBuilder(s));
  CHECK_THROWS_AS(ClosedLoopBuilder(s).model(std::nan("")), obstab::InputError);
}

// ---- loops broken at an adaptation input (loop_response.hpp) ----------------------------------

namespace {

// Every eigenvalue of `a` has one of `b` within tol (and the counts agree): a matching without
// assignment, enough for the well-separated spectra of the points below.
bool same_spectrum(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b, double tol, std::string* where) {
  if (a.size() != b.size()) {
    *where = "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    return false;
  }
  for (const Eigen::VectorXcd* x : {&a, &b}) {
    const Eigen::VectorXcd& y = x == &a ? b : a;
    for (Eigen::Index i = 0; i < x->size(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < y.size(); ++j) best = std::min(best, std::abs((*x)(i)-y(j)));
      if (!(best <= tol)) {
        *where = "eigenvalue " + std::to_string((*x)(i).real()) + " + " + std::to_string((*x)(i).imag()) +
                 "j: nearest of the other set " + std::to_string(best) + " away";
        return false;
      }
    }
  }
  return true;
}

// The second path: the broken loops assembled from the blocks of (37) and the adaptation laws
// (8), (18), (19), (15)-(17), with the speed PI's integral x_w as a state in every loop (not
// from the matrices (38), (39) as the library builds them). With i_s_err = C psi_s_err +
// d_theta theta_m_err (+ d_psi u for flux) and omega_m_err = k_p0 i_q_err + x_w:
//   speed:      theta_m_err' = u, y = -(k_p0 i_q_err + x_w), x_w' = k_i0 i_q_err;
//   flux:       u = psi_pm_err into b_psi, d_psi; y = psi_pm_est, y' = -k_psi0 i_d_err;
//   resistance: u = R_s_err into b_R; omega_eps' = alpha_i0^2/3 theta_m_err + alpha_i0 omega_m_err;
//               y = R_s_est, y' = -k_R0 omega_eps.
obstab::core::RealStateSpace reference_broken_loop(const ErrorDynamicsModel& m, BrokenLoop loop) {
  const OpenLoopBlocks b = open_loop_blocks(m);
  const OperatingGains g = operating_gains(m);
  const int n = loop == BrokenLoop::speed ? 4 : loop == BrokenLoop::flux ? 5 : 6;
  obstab::core::RealStateSpace L;
  L.A = Eigen::MatrixXd::Zero(n, n);
  L.B = Eigen::MatrixXd::Zero(n, 1);
  L.C = Eigen::MatrixXd::Zero(1, n);
  L.D = Eigen::MatrixXd::Zero(1, 1);
  L.state_names = {"psi_d_err", "psi_q_err", "theta_m_err", "x_w"};
  // (37a): psi_s_err' = A psi_s_err + b_theta theta_m_err (+ the cut input's column below)
  L.A.block<2, 2>(0, 0) = b.A;
  L.A.block<2, 1>(0, 2) = b.b_theta;
  // i_q_err = C_q psi_s_err + d_theta,q theta_m_err (37b); x_w' = k_i0 i_q_err (8)
  const double c_q0 = b.C(1, 0), c_q1 = b.C(1, 1), d_q = b.d_theta(1);
  L.A(3, 0) = g.k_i0 * c_q0;
  L.A(3, 1) = g.k_i0 * c_q1;
  L.A(3, 2) = g.k_i0 * d_q;
  if (loop == BrokenLoop::speed) {
    // theta_m_err' = u (10); y = omega_m_est - omega_m0 = -(k_p0 i_q_err + x_w) (8)
    L.B(2, 0) = 1.0;
    L.C(0, 0) = -g.k_p0 * c_q0;
    L.C(0, 1) = -g.k_p0 * c_q1;
    L.C(0, 2) = -g.k_p0 * d_q;
    L.C(0, 3) = -1.0;
    L.input_names = {"omega_m_err"};
    L.output_names = {"omega_m_est"};
    return L;
  }
  // speed loop closed: theta_m_err' = omega_m_err = k_p0 i_q_err + x_w
  L.A(2, 0) = g.k_p0 * c_q0;
  L.A(2, 1) = g.k_p0 * c_q1;
  L.A(2, 2) = g.k_p0 * d_q;
  L.A(2, 3) = 1.0;
  L.C(0, n - 1) = 1.0;  // y = the estimate's deviation, the last state
  if (loop == BrokenLoop::flux) {
    // u = psi_pm_err enters (37) through b_psi and d_psi (d_psi,q = 0, kept for the form)
    L.B(0, 0) = b.b_psi(0);
    L.B(1, 0) = b.b_psi(1);
    L.B(2, 0) = g.k_p0 * b.d_psi(1);
    L.B(3, 0) = g.k_i0 * b.d_psi(1);
    // (18): psi_pm_est' = -k_psi0 i_d_err, i_d_err = C_d psi_s_err + d_theta,d theta_m_err + d_psi,d u
    L.A(4, 0) = -g.k_psi0 * b.C(0, 0);
    L.A(4, 1) = -g.k_psi0 * b.C(0, 1);
    L.A(4, 2) = -g.k_psi0 * b.d_theta(0);
    L.B(4, 0) = -g.k_psi0 * b.d_psi(0);
    L.state_names.push_back("psi_pm_est");
    L.input_names = {"psi_pm_err"};
    L.output_names = {"psi_pm_est"};
    return L;
  }
  // resistance: psi_s_err' gets b_eps omega_eps + b_R u (37a)
  L.A.block<2, 1>(0, 4) = b.b_eps;
  L.B(0, 0) = b.b_R(0);
  L.B(1, 0) = b.b_R(1);
  // (15)-(17) linearized: omega_eps' = alpha_i0^2 / 3 theta_m_err + alpha_i0 omega_m_err
  const double a = g.alpha_i0;
  L.A(4, 0) = a * L.A(2, 0);
  L.A(4, 1) = a * L.A(2, 1);
  L.A(4, 2) = a * a / 3.0 + a * L.A(2, 2);
  L.A(4, 3) = a;
  // (19): R_s_est' = -k_R0 omega_eps
  L.A(5, 4) = -g.k_R0;
  L.state_names.push_back("omega_eps");
  L.state_names.push_back("R_s_est");
  L.input_names = {"R_s_err"};
  L.output_names = {"R_s_est"};
  return L;
}

AnalysisSetup loop_setup(const MotorParameters& motor, Loop loop, double current_pu, int torque_sign = 1) {
  AnalysisSetup s;
  s.motor = motor;
  s.loop = loop;
  s.current_pu = current_pu;
  s.torque_sign = torque_sign;
  return s;
}

}  // namespace

TEST_CASE("closing a broken loop gives the eigenvalues of (38), (39) and [18]", "[pmsm][linear][loop]") {
  // eig(A - B C) of the loop closed by u = -y must equal the eigenvalues of speed_loop_matrix /
  // flux_loop_matrix / resistance_loop_matrix (the AutoDiff-checked closed-form matrices) to 1e-9
  // of the spectral radius, for the library's loops and for reference_broken_loop (assembled from
  // (37) and the adaptation laws); both have the same L(j w).
  std::mt19937 rng(1907);
  std::vector<std::pair<std::string, MotorParameters>> motors{{"paper", MotorParameters{}},
                                                              {"small IPMSM",
                                                               obstab::test_support::small_ipmsm()},
                                                              {"large SPMSM",
                                                               obstab::test_support::large_spmsm()},
                                                              {"random", random_motor(rng)},
                                                              {"random non-salient",
                                                               random_motor(rng, false)}};
  for (const auto& [name, motor] : motors) {
    for (const BrokenLoop loop : {BrokenLoop::speed, BrokenLoop::flux, BrokenLoop::resistance}) {
      if (loop == BrokenLoop::resistance && !motor.salient()) {
        const ClosedLoopBuilder b(loop_setup(motor, Loop::flux, 1.0));
        CHECK_THROWS_AS(broken_loop_state_space(b.model(0.05), loop), obstab::InputError);
        continue;
      }
      const std::vector<double> speeds = loop == BrokenLoop::resistance
                                             ? std::vector<double>{-0.12, -0.05, 0.02, 0.07, 0.11}
                                             : std::vector<double>{-1.4, -0.8, -0.3, 0.05, 0.4, 1.0, 1.3};
      for (const double current : {1.0, 0.4}) {
        for (const int sign : {1, -1}) {
          const ClosedLoopBuilder b(loop_setup(motor, closed_loop_of(loop), current, sign));
          for (const double speed : speeds) {
            const ErrorDynamicsModel m = b.model(speed);
            const obstab::core::RealStateSpace L = broken_loop_state_space(m, loop);
            std::string where_ref;
            REQUIRE(L.validate().empty());
            REQUIRE(L.D(0, 0) == 0.0);
            // the library's loop and the reference have one transfer function
            const std::vector<double> w{0.3, 7.0, 90.0, 1e3};
            const auto G = obstab::core::frequency_response(L, w);
            const auto R = obstab::core::frequency_response(reference_broken_loop(m, loop), w);
            double largest = 0;
            for (const auto& v : R.value) largest = std::max(largest, std::abs(v));
            // relative, with a floor of the round-off of the smallest |L| against the largest
            for (std::size_t k = 0; k < w.size(); ++k)
              CHECK(std::abs(G.value[k] - R.value[k]) <= 1e-8 * std::abs(R.value[k]) + 1e-13 * largest);
            CHECK(same_spectrum(obstab::core::closed_loop_poles(reference_broken_loop(m, loop)),
                                Eigen::EigenSolver<Eigen::MatrixXd>(closed_loop_matrix(m, loop), false)
                                    .eigenvalues(),
                                1e-9 * std::max(1.0, closed_loop_matrix(m, loop).norm()), &where_ref));
            const Eigen::VectorXcd closed = obstab::core::closed_loop_poles(L);
            const Eigen::VectorXcd expected =
                Eigen::EigenSolver<Eigen::MatrixXd>(closed_loop_matrix(m, loop), false).eigenvalues();
            const double scale = std::max(1.0, expected.cwiseAbs().maxCoeff());
            std::string where;
            INFO(name << ", loop " << to_string(loop) << ", current " << current << ", sign " << sign
                      << ", speed " << speed);
            CHECK(same_spectrum(closed, expected, 1e-9 * scale, &where));
            INFO(where);
            // and loop_margins reports the same poles with the verdict of core::classify
            const LoopMargins a = loop_margins(L, 0.1, 1e5, 200);
            CHECK(same_spectrum(a.closed_loop_poles, expected, 1e-9 * scale, &where));
            CHECK(a.closed_loop_stable == (expected.real().maxCoeff() < -1e-9 * scale));
          }
        }
      }
    }
  }
}

TEST_CASE("the broken speed loop is (k_p + k_i/s) times the theta -> i_q channel of (37)",
          "[pmsm][linear][loop]") {
  // Second path at any operating point: from (8), (10), the loop broken at the speed estimate is
  // L(s) = -(k_p0 + k_i0 / s) G_theta,iq(s) / s with G_theta,iq the theta_m_err -> i_q_err channel of
  // open_loop_state_space (37) (input 0, output 1).
  const std::vector<double> w = obstab::core::logspace(0.3, 3e4, 60);
  for (const MotorParameters& motor :
       {MotorParameters{}, obstab::test_support::small_ipmsm(), obstab::test_support::large_spmsm()}) {
    const ClosedLoopBuilder b(loop_setup(motor, Loop::flux, 0.7));
    for (const double speed : {-0.9, 0.0, 0.1, 0.6, 1.2}) {
      const ErrorDynamicsModel m = b.model(speed);
      const OperatingGains g = operating_gains(m);
      const auto L = obstab::core::frequency_response(broken_loop_state_space(m, BrokenLoop::speed), w);
      const auto G = obstab::core::frequency_response(open_loop_state_space(m), w, 0, 1);
      for (std::size_t k = 0; k < w.size(); ++k) {
        const std::complex<double> s(0.0, w[k]);
        const std::complex<double> expected = -(g.k_p0 + g.k_i0 / s) * G.value[k] / s;
        INFO("speed " << speed << ", w " << w[k]);
        CHECK(std::abs(L.value[k] - expected) <= 1e-9 * std::abs(expected));
      }
    }
  }
}

TEST_CASE("broken speed loop at zero speed and no load: hand-derived L(s) and margins",
          "[pmsm][linear][loop]") {
  // At omega_m0 = 0, i_s0 = 0: lambda_0 = 0 (7), psi_s0 = [psi_pm, 0], so with a = R_s / L_q
  //   psi_q_err' = -a psi_q_err + a psi_pm theta,  i_q_err = psi_q_err / L_q - (psi_pm / L_q) theta
  //   => i_q_err / theta = -(psi_pm / L_q) s / (s + a);  theta = u / s
  //   y = -(k_p + k_i / s) i_q_err,  k_p psi_pm / L_q = 2 alpha_fo, k_i psi_pm / L_q = alpha_fo^2 (9)
  //   => L(s) = (2 alpha_fo s + alpha_fo^2) / (s (s + a)).
  // Small IPMSM: omega_B = 2 pi 100 = 628.3185 rad/s, alpha_fo = 0.667 omega_B = 419.0885 rad/s,
  // a = 1.2 / 0.045 = 26.6667 rad/s. At w = 100 rad/s:
  //   num = 175635.2 + 83817.7 j, den = j 100 (26.6667 + 100 j) = -10000 + 2666.67 j
  //   L = (num * conj(den)) / |den|^2 = (-1.532838e9 - 1.306537e9 j) / 1.071111e8 = -14.3107 - 12.1980 j.
  // Gain crossover: w^4 + (a^2 - 4 alpha^2) w^2 - alpha^4 = 0 (|num|^2 = |den|^2), so
  //   w_gc^2 = ((4 alpha^2 - a^2) + sqrt((4 alpha^2 - a^2)^2 + 4 alpha^4)) / 2 -> w_gc = 862.165 rad/s,
  //   PM = 180 + atan(2 w / alpha) - 90 - atan(w / a) = 90 + 76.339 - 88.228 = 78.111 deg.
  // The phase stays in (-180, -90): no phase crossover, GM = +inf.
  const MotorParameters motor = obstab::test_support::small_ipmsm();
  const ClosedLoopBuilder b(loop_setup(motor, Loop::flux, 0.0));
  const ErrorDynamicsModel m = b.model(0.0);
  const obstab::core::RealStateSpace L = broken_loop_state_space(m, BrokenLoop::speed);
  const double alpha = 0.667 * 2 * M_PI * 100, a = 1.2 / 0.045;
  const auto fr = obstab::core::frequency_response(L, {100.0});
  CHECK(fr.value[0].real() == Approx(-14.3107).epsilon(1e-5));
  CHECK(fr.value[0].imag() == Approx(-12.1980).epsilon(1e-5));
  const std::complex<double> s(0, 100.0);
  const std::complex<double> closed_form = (2 * alpha * s + alpha * alpha) / (s * (s + a));
  CHECK(std::abs(fr.value[0] - closed_form) <= 1e-12 * std::abs(closed_form));
  const LoopMargins lm = loop_margins(L, 0.1, 1e5, 2000);
  const double q = 4 * alpha * alpha - a * a;
  const double w_gc = std::sqrt((q + std::sqrt(q * q + 4 * std::pow(alpha, 4))) / 2);
  CHECK(w_gc == Approx(862.165).epsilon(1e-6));
  CHECK(lm.margins.gain_crossover_w == Approx(w_gc).epsilon(1e-10));
  const double pm = 90 + std::atan(2 * w_gc / alpha) * 180 / M_PI - std::atan(w_gc / a) * 180 / M_PI;
  CHECK(pm == Approx(78.111).epsilon(1e-5));
  CHECK(lm.margins.phase_margin_deg == Approx(pm).epsilon(1e-9));
  CHECK(std::isinf(lm.margins.gain_margin_db));
  // closed loop: -R_s/L_d (psi_d decoupled), the position mode at 0 (unobservable without
  // injection at zero speed: marginal, not stable) and s^2 + (a + 2 alpha) s + alpha^2 = 0
  CHECK_FALSE(lm.closed_loop_stable);
  const double disc = std::sqrt((a + 2 * alpha) * (a + 2 * alpha) - 4 * alpha * alpha);
  for (const double p : {-1.2 / 0.020, 0.0, (-(a + 2 * alpha) + disc) / 2, (-(a + 2 * alpha) - disc) / 2}) {
    double best = 1e300;
    for (Eigen::Index i = 0; i < lm.closed_loop_poles.size(); ++i)
      best = std::min(best, std::abs(lm.closed_loop_poles(i) - p));
    INFO("pole " << p);
    CHECK(best <= 1e-9 * 2 * alpha);
  }
}

TEST_CASE("broken loops: names, zero adaptation gains and bad input", "[pmsm][linear][loop]") {
  const ClosedLoopBuilder b(loop_setup(MotorParameters{}, Loop::flux, 1.0));
  const auto L = broken_loop_state_space(b.model(0.5), BrokenLoop::flux);
  CHECK(L.state_names ==
        std::vector<std::string>{"psi_d_err", "psi_q_err", "theta_m_err", "omega_m_err", "psi_pm_est"});
  CHECK(L.input_names == std::vector<std::string>{"psi_pm_err"});
  CHECK(L.output_names == std::vector<std::string>{"psi_pm_est"});
  // resistance loop at no load: k_R0 = 0 in (36), nothing is fed back (L = 0, infinite margins)
  const ClosedLoopBuilder r(loop_setup(MotorParameters{}, Loop::resistance, 0.0));
  const auto L0 = broken_loop_state_space(r.model(0.05), BrokenLoop::resistance);
  CHECK(obstab::core::frequency_response(L0, {1.0, 10.0}).value[1] == std::complex<double>(0.0, 0.0));
  const LoopMargins m0 = loop_margins(L0, 0.1, 1e4, 100);
  CHECK(std::isinf(m0.margins.phase_margin_deg));
  CHECK(std::isinf(m0.margins.gain_margin_db));
  CHECK(parse_broken_loop("resistance") == BrokenLoop::resistance);
  CHECK(to_string(BrokenLoop::speed) == "speed");
  CHECK_THROWS_WITH(parse_broken_loop("spede", "loop"), "loop = spede: must be speed, flux or resistance");
  CHECK_THROWS_AS(loop_margins(L, 0.1, 1e4, 100, -1.0), obstab::InputError);
  CHECK_THROWS_AS(loop_margins(L, 10.0, 1.0, 100), obstab::InputError);
}

TEST_CASE("slow broken loops are integrators with the dc-gain bandwidth as gain", "[pmsm][linear][loop]") {
  // Third path: with the fast part (speed adaptation, injection PI) closed inside, the flux and
  // resistance loops are L(s) = (k / s) G(s) with G(0) the dc gain of quasi_steady_bandwidths, so
  // s L(s) -> alpha_psi0_dc (flux) or alpha_R0_dc (resistance) as s -> 0: at s = j w the real part
  // differs by O((w T)^2), the imaginary part is O(w T), T the slowest time constant of the fast
  // part (about 12 s for (39) at -0.1 p.u., near omega_Delta, where alpha_i is small). At
  // w = 1e-5 rad/s: (w T)^2 ~ 1e-8, w T ~ 1e-4; the evaluation itself loses about eps ||A|| / w.
  const double w = 1e-5;
  for (const MotorParameters& motor : {MotorParameters{}, obstab::test_support::small_ipmsm()}) {
    for (const BrokenLoop loop : {BrokenLoop::flux, BrokenLoop::resistance}) {
      const ClosedLoopBuilder b(loop_setup(motor, closed_loop_of(loop), 0.8));
      const std::vector<double> speeds = loop == BrokenLoop::flux ? std::vector<double>{-0.7, 0.3, 1.0}
                                                                  : std::vector<double>{-0.1, 0.04, 0.09};
      for (const double speed : speeds) {
        const ErrorDynamicsModel m = b.model(speed);
        const QuasiSteadyBandwidths q = quasi_steady_bandwidths(m);
        const std::optional<double> alpha = loop == BrokenLoop::flux ? q.alpha_psi0_dc : q.alpha_R0_dc;
        REQUIRE(alpha.has_value());
        const std::complex<double> L =
            obstab::core::frequency_response(broken_loop_state_space(m, loop), {w}).value[0];
        const std::complex<double> sL = std::complex<double>(0.0, w) * L;
        INFO("loop " << to_string(loop) << ", speed " << speed << ": s L = " << sL << ", alpha_dc "
                     << *alpha);
        CHECK(std::abs(sL.real() - *alpha) <= 1e-6 * std::abs(*alpha));
        CHECK(std::abs(sL.imag()) <= 1e-3 * std::abs(*alpha));
      }
    }
  }
}
