// Tests of include/obstab/pmsm/linear_models.hpp: the closed-form (37), (38), (39) equal the
// AutoDiff Jacobians of the nonlinear error dynamics; quasi-steady bandwidths (27), (32).
#include <catch2/catch.hpp>

#include <random>

#include <Eigen/Eigenvalues>

#include "obstab/error.hpp"
#include "obstab/pmsm/linear_models.hpp"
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
