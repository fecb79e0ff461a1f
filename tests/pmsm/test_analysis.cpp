// Tests of include/obstab/pmsm/analysis.hpp: the statements of Section IV-D of paper 001, with
// the numbers obstab computes (Table I motor, Section V tuning, nominal current, MTPA).
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <complex>
#include <utility>
#include <vector>

#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"
#include "obstab/pmsm/analysis.hpp"

#include "../support/matrix_compare.hpp"
#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::pmsm;
using obstab::test_support::compare_matrices;

namespace {
Eigen::Index j_max(const Eigen::VectorXcd& e) {
  Eigen::Index j = 0;
  e.cwiseAbs().maxCoeff(&j);
  return j;
}
double upper_unstable_end(const core::StabilityReport& r) {
  double hi = -1e300;
  for (const auto& i : r.unstable) hi = std::max(hi, i.hi);
  return hi;
}
}  // namespace

TEST_CASE("(38) at nominal current is stable above 0.05 p.u. (Fig. 5(a), (b))", "[pmsm][analysis]") {
  AnalysisSetup s;  // constant k_psi = 0.2 omega_B L_d, as in Fig. 5
  const core::StabilityReport r = unstable_speed_intervals(s, -1.0, 1.0, 2001);
  INFO("unstable " << r.unstable.size() << " interval(s), upper end " << upper_unstable_end(r));
  // One unstable interval (0, 0.04153) p.u. at low positive speed (motoring), refined to 1e-9
  // p.u.; zero speed itself is marginal (position unobservable without injection).
  REQUIRE(r.unstable.size() == 1);
  CHECK(r.unstable[0].lo >= -1e-9);  // zero speed is the marginal end, located to 1e-9 p.u.
  CHECK(r.unstable[0].lo < 1e-6);
  CHECK(r.unstable[0].hi > 0.03);
  CHECK(r.unstable[0].hi < 0.05);  // the paper's statement
  // The upper end by a second path (the number `obstab report` prints, 0.0415...): the root
  // of the largest real part of Eigen's general eigensolver on the same matrices, by plain
  // bisection on [0.03, 0.05] (no core sweep, no fixed-size solver).
  const ClosedLoopBuilder b(s);
  const auto alpha = [&](double speed) {
    return Eigen::EigenSolver<Eigen::MatrixXd>(b(speed), false).eigenvalues().real().maxCoeff();
  };
  double lo = 0.03, hi = 0.05;
  REQUIRE(alpha(lo) > 0.0);
  REQUIRE(alpha(hi) < 0.0);
  for (int k = 0; k < 40; ++k) (alpha(0.5 * (lo + hi)) > 0.0 ? lo : hi) = 0.5 * (lo + hi);
  CHECK(r.unstable[0].hi == Approx(0.5 * (lo + hi)).margin(1e-8));
  CHECK(0.5 * (lo + hi) == Approx(0.04153).margin(1e-5));
  for (std::size_t i = 0; i < r.grid_verdict.size(); ++i) {
    const double speed = -1.0 + 0.001 * static_cast<double>(i);
    if (speed >= 0.05 || speed < 0.0) CHECK(r.grid_verdict[i] == core::Verdict::stable);
  }
}

TEST_CASE("PM-flux adaptation slightly enlarges the low-speed unstable region", "[pmsm][analysis]") {
  AnalysisSetup s;
  const core::StabilityReport with = unstable_speed_intervals(s, -0.2, 0.2, 401);
  const core::StabilityReport without =
      unstable_speed_intervals(s, -0.2, 0.2, 401, {}, SweepModel::speed_only);
  REQUIRE(with.unstable.size() == 1);
  REQUIRE(without.unstable.size() == 1);
  const double w_with = with.unstable[0].hi - with.unstable[0].lo;
  const double w_without = without.unstable[0].hi - without.unstable[0].lo;
  INFO("unstable width with " << w_with << ", without " << w_without);
  CHECK(without.unstable[0].lo >= with.unstable[0].lo - 1e-9);
  CHECK(w_with > w_without);         // enlarged ...
  CHECK(w_with - w_without < 0.02);  // ... slightly (obstab: 0.04153 vs 0.02514 p.u.)
}

TEST_CASE("(39) is stable on (-omega_Delta, omega_Delta) and drops to order four at its ends (Fig. 5(c))",
          "[pmsm][analysis]") {
  AnalysisSetup s;
  s.loop = Loop::resistance;
  const double wd = s.tuning.omega_delta_pu;
  const core::StabilityReport r = unstable_speed_intervals(s, -wd, wd, 1001);
  CHECK(r.unstable.empty());
  // Interior grid points stable, the two ends marginal (two zero eigenvalues).
  for (std::size_t i = 1; i + 1 < r.grid_verdict.size(); ++i)
    CHECK(r.grid_verdict[i] == core::Verdict::stable);
  CHECK(r.grid_verdict.front() == core::Verdict::marginal);
  CHECK(r.grid_verdict.back() == core::Verdict::marginal);
  const ClosedLoopBuilder b(s);
  CHECK(zero_eigenvalue_count(b(wd)) == 2);
  CHECK(zero_eigenvalue_count(b(-wd)) == 2);
  CHECK(zero_eigenvalue_count(b(0.99 * wd)) == 0);
  CHECK(zero_eigenvalue_count(b(0.0)) == 0);
  // The two eigenvalues move continuously to the origin: the smallest |lambda| shrinks with f.
  double previous = 1e300;
  for (double frac : {0.9, 0.99, 0.999}) {
    const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(b(frac * wd)).eigenvalues();
    const double smallest = e.cwiseAbs().minCoeff();
    CHECK(smallest < previous);
    previous = smallest;
  }
}

TEST_CASE("reversing speed and torque together mirrors the spectrum", "[pmsm][analysis]") {
  // The drive is symmetric under (omega_m0, i_q0) -> (-omega_m0, -i_q0) (a reflection of the q axis).
  for (Loop loop : {Loop::flux, Loop::resistance}) {
    AnalysisSetup plus, minus;
    plus.loop = minus.loop = loop;
    minus.torque_sign = -1;
    const ClosedLoopBuilder bp(plus), bm(minus);
    for (double w : {0.01, 0.04, 0.1, 0.7, 1.2}) {
      if (loop == Loop::resistance && w > 0.13) continue;
      Eigen::VectorXcd ep = Eigen::EigenSolver<Eigen::MatrixXd>(bp(w)).eigenvalues();
      Eigen::VectorXcd em = Eigen::EigenSolver<Eigen::MatrixXd>(bm(-w)).eigenvalues();
      for (Eigen::Index i = 0; i < ep.size(); ++i) {
        double best = 1e300;
        for (Eigen::Index j = 0; j < em.size(); ++j) best = std::min(best, std::abs(ep(i) - em(j)));
        CHECK(best <= 1e-8 * (1 + std::abs(ep(i))));  // eigen-solver accuracy of 5x5 / 6x6
      }
    }
  }
  AnalysisSetup minus;
  minus.torque_sign = -1;
  const core::StabilityReport r = unstable_speed_intervals(minus, -1.0, 1.0, 2001);
  REQUIRE(r.unstable.size() == 1);
  CHECK(r.unstable[0].hi <= 1e-6);
  CHECK(r.unstable[0].lo > -0.05);
}

TEST_CASE("scheduled k_psi freezes the PM-flux estimate below omega_Delta", "[pmsm][analysis]") {
  AnalysisSetup s;
  s.tuning.psi_schedule = PsiSchedule::scheduled;
  const ClosedLoopBuilder b(s);
  CHECK(zero_eigenvalue_count(b(0.1)) == 1);  // g = 0: psi_pm_err is constant
  CHECK(zero_eigenvalue_count(b(0.3)) == 0);
  const core::StabilityReport r = unstable_speed_intervals(s, -1.0, 1.0, 2001);
  // Unstable only where the observer of [18] is (PM-flux adaptation off below omega_Delta).
  const core::StabilityReport speed_only =
      unstable_speed_intervals(s, -1.0, 1.0, 2001, {}, SweepModel::speed_only);
  REQUIRE(r.unstable.size() == speed_only.unstable.size());
  for (std::size_t i = 0; i < r.unstable.size(); ++i) {
    CHECK(r.unstable[i].lo == Approx(speed_only.unstable[i].lo).margin(1e-8));
    CHECK(r.unstable[i].hi == Approx(speed_only.unstable[i].hi).margin(1e-8));
  }
}

TEST_CASE("speed x current map agrees with the one-speed verdicts", "[pmsm][analysis]") {
  AnalysisSetup s;
  const std::vector<double> speeds = core::linspace(-0.1, 0.1, 21);
  const std::vector<double> currents = core::linspace(0.0, 1.5, 4);
  const core::StabilityMap map = speed_current_map(s, speeds, currents);
  Eigen::MatrixXd want(speeds.size(), currents.size());
  for (std::size_t j = 0; j < currents.size(); ++j) {
    AnalysisSetup c = s;
    c.current_pu = currents[j];
    const ClosedLoopBuilder b(c);
    for (std::size_t i = 0; i < speeds.size(); ++i)
      want(i, j) = Eigen::EigenSolver<Eigen::MatrixXd>(b(speeds[i])).eigenvalues().real().maxCoeff();
  }
  CHECK(compare_matrices(map.max_real_part, want, 1e-9));
  CHECK(map.count(core::Verdict::unstable) > 0);
  CHECK_THROWS_AS(speed_current_map(s, speeds, {-1.0, 1.0}), InputError);
}

TEST_CASE("open-loop (37) state space carries its names", "[pmsm][analysis]") {
  AnalysisSetup s;
  const ClosedLoopBuilder b(s);
  const core::RealStateSpace sys = open_loop_state_space(b.model(0.5));
  CHECK(sys.validate().empty());
  CHECK(sys.input_names == std::vector<std::string>{"theta_m_err", "psi_pm_err", "R_s_err", "omega_eps"});
  CHECK(sys.output_names == std::vector<std::string>{"i_d_err", "i_q_err"});
  CHECK((sys.A - b.flux(0.5).topLeftCorner<2, 2>()).norm() == 0.0);
}

TEST_CASE("pole loci of (38) and (39) are the eigenvalues at every speed (Fig. 5)", "[pmsm][analysis]") {
  for (Loop loop : {Loop::flux, Loop::resistance}) {
    AnalysisSetup s;
    s.loop = loop;
    const double lim = loop == Loop::flux ? 1.0 : s.tuning.omega_delta_pu;
    const std::vector<double> grid = core::linspace(-lim, lim, 41);
    const core::PoleLocus locus = speed_pole_locus(s, grid);
    REQUIRE(locus.branches() == (loop == Loop::flux ? 5 : 6));
    const ClosedLoopBuilder b(s);
    for (std::size_t i = 0; i < grid.size(); i += 10) {
      const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(b(grid[i])).eigenvalues();
      for (Eigen::Index k = 0; k < locus.branches(); ++k) {
        double best = 1e300;
        for (Eigen::Index j = 0; j < e.size(); ++j)
          best = std::min(best, std::abs(locus.eigenvalues(i, k) - e(j)));
        CHECK(best <= 1e-9 * (1 + std::abs(e(j_max(e)))));
      }
    }
  }
}

namespace {
// L(z) = C (z I - A)^-1 B + D of a single-input single-output model, by a dense complex LU.
std::complex<double> loop_value(const core::RealStateSpace& L, std::complex<double> z) {
  const Eigen::Index n = L.A.rows();
  const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - L.A.cast<std::complex<double>>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(L.B.col(0).cast<std::complex<double>>());
  return (L.C.row(0).cast<std::complex<double>>() * x)(0) + L.D(0, 0);
}
// Every eigenvalue of a within tol of one of b and the other way round.
bool same_spectrum(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b, double tol) {
  const auto covered = [tol](const Eigen::VectorXcd& x, const Eigen::VectorXcd& y) {
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      double best = 1e300;
      for (Eigen::Index j = 0; j < y.size(); ++j) best = std::min(best, std::abs(x(i) - y(j)));
      if (!(best <= tol)) return false;
    }
    return true;
  };
  return a.size() == b.size() && covered(a, b) && covered(b, a);
}
std::vector<std::pair<const char*, MotorParameters>> loop_test_motors() {
  return {{"Table I", MotorParameters{}},
          {"small IPMSM", obstab::test_support::small_ipmsm()},
          {"large SPMSM", obstab::test_support::large_spmsm()}};
}
}  // namespace

TEST_CASE("broken loops closed with u = -y give the eigenvalues of [18], (38) and (39)", "[pmsm][analysis]") {
  for (const auto& [name, motor] : loop_test_motors()) {
    for (BrokenLoop where : {BrokenLoop::speed, BrokenLoop::flux, BrokenLoop::resistance}) {
      if (where == BrokenLoop::resistance && !motor.salient()) continue;
      const bool low = where == BrokenLoop::resistance;
      for (double current : {0.0, 0.5, 1.0}) {
        AnalysisSetup s;
        s.motor = motor;
        s.current_pu = current;
        s.loop = closed_loop_of(where);
        const ClosedLoopBuilder b(s);
        for (double speed :
             low ? std::vector<double>{-0.1, 0.02, 0.09} : std::vector<double>{-0.8, 0.1, 1.3}) {
          INFO(name << ", loop " << to_string(where) << ", current " << current << ", speed " << speed);
          const ErrorDynamicsModel m = b.model(speed);
          const core::RealStateSpace L = broken_loop_state_space(m, where);
          REQUIRE(L.validate().empty());
          CHECK(L.D.norm() == 0.0);
          const Eigen::MatrixXd closed = where == BrokenLoop::speed ? Eigen::MatrixXd(speed_loop_matrix(m))
                                         : where == BrokenLoop::flux
                                             ? Eigen::MatrixXd(flux_loop_matrix(m))
                                             : Eigen::MatrixXd(resistance_loop_matrix(m));
          const Eigen::VectorXcd want = Eigen::EigenSolver<Eigen::MatrixXd>(closed, false).eigenvalues();
          const Eigen::VectorXcd got =
              Eigen::EigenSolver<Eigen::MatrixXd>(L.A - L.B * L.C, false).eigenvalues();
          // two eigenvalue problems of similar matrices: round-off, 1e-9 of the spectral radius
          CHECK(same_spectrum(got, want, 1e-9 * (1.0 + want.cwiseAbs().maxCoeff())));
        }
      }
    }
  }
}

TEST_CASE("speed loop: L = -(k_p0 + k_i0 / s) G_{i_q, theta}(s) / s with G from the open loop (37)",
          "[pmsm][analysis]") {
  for (const auto& [name, motor] : loop_test_motors()) {
    AnalysisSetup s;
    s.motor = motor;
    const ClosedLoopBuilder b(s);
    for (double speed : {-0.6, 0.05, 0.9}) {
      const ErrorDynamicsModel m = b.model(speed);
      const core::RealStateSpace L = broken_loop_state_space(m, BrokenLoop::speed);
      CHECK(L.input_names == std::vector<std::string>{"omega_m_err"});
      CHECK(L.output_names == std::vector<std::string>{"omega_m_est"});
      // the other path: (37) from theta_m_err (input 0) to i_q_err (output 1), then (10) and (8)
      const core::RealStateSpace ol = open_loop_state_space(m);
      const OperatingGains g = operating_gains(m);
      for (double w : {0.3, 7.0, 120.0, 4000.0}) {
        INFO(name << ", speed " << speed << ", w " << w);
        const std::complex<double> jw(0.0, w);
        const Eigen::VectorXcd x = (jw * Eigen::Matrix2cd::Identity() - ol.A.cast<std::complex<double>>())
                                       .partialPivLu()
                                       .solve(ol.B.col(0).cast<std::complex<double>>());
        const std::complex<double> G = (ol.C.row(1).cast<std::complex<double>>() * x)(0) + ol.D(1, 0);
        const std::complex<double> want = -(g.k_p0 + g.k_i0 / jw) * G / jw;
        CHECK(std::abs(loop_value(L, jw) - want) <= 1e-10 * std::abs(want));
      }
    }
  }
}

TEST_CASE("PM-flux and R_s loops: s L(s) tends to the quasi-steady bandwidths, (27) at high frequency",
          "[pmsm][analysis]") {
  for (const auto& [name, motor] : loop_test_motors()) {
    AnalysisSetup s;
    s.motor = motor;
    const ClosedLoopBuilder b(s);
    const double omega_B = b.base().omega_B;
    for (double speed : {-0.7, 0.3, 1.1}) {
      INFO(name << ", flux loop, speed " << speed);
      const ErrorDynamicsModel m = b.model(speed);
      const core::RealStateSpace L = broken_loop_state_space(m, BrokenLoop::flux);
      const QuasiSteadyBandwidths q = quasi_steady_bandwidths(m);
      REQUIRE(q.alpha_psi0_dc.has_value());
      // L = -k_psi0 G(s) / s with G(0) = G0: s L -> -k_psi0 G0 = alpha_psi0_dc, with an O(s) error
      const std::complex<double> low(0.0, 1e-6);
      CHECK(std::abs(low * loop_value(L, low) - *q.alpha_psi0_dc) <= 1e-4 * std::abs(*q.alpha_psi0_dc));
      // G(inf) = d_psi = -1/L_d: s L -> k_psi0 / L_d = (27); the default constant k_psi = 0.2 omega_B L_d
      // makes it 0.2 omega_B
      const std::complex<double> high(0.0, 1e10);
      CHECK(std::abs(high * loop_value(L, high) - 0.2 * omega_B) <= 1e-5 * 0.2 * omega_B);
    }
    if (!motor.salient()) {
      s.loop = Loop::resistance;
      CHECK_THROWS_AS(broken_loop_state_space(b.model(0.05), BrokenLoop::resistance), InputError);
      continue;
    }
    s.loop = Loop::resistance;
    const ClosedLoopBuilder r(s);
    for (double speed : {-0.09, 0.04}) {
      INFO(name << ", resistance loop, speed " << speed);
      const ErrorDynamicsModel m = r.model(speed);
      const core::RealStateSpace L = broken_loop_state_space(m, BrokenLoop::resistance);
      CHECK(L.input_names == std::vector<std::string>{"R_s_err"});
      const QuasiSteadyBandwidths q = quasi_steady_bandwidths(m);
      REQUIRE(q.alpha_R0_dc.has_value());
      const std::complex<double> low(0.0, 1e-6);
      CHECK(std::abs(low * loop_value(L, low) - *q.alpha_R0_dc) <= 1e-4 * std::abs(*q.alpha_R0_dc));
      // omega_eps has no direct path from R_s_err: L falls as 1/s^2 (C B = 0)
      CHECK((L.C * L.B).norm() == 0.0);
    }
  }
}

TEST_CASE("broken-loop names parse and print", "[pmsm][analysis]") {
  for (BrokenLoop w : {BrokenLoop::speed, BrokenLoop::flux, BrokenLoop::resistance})
    CHECK(parse_broken_loop(to_string(w)) == w);
  CHECK(closed_loop_of(BrokenLoop::speed) == Loop::flux);
  CHECK(closed_loop_of(BrokenLoop::resistance) == Loop::resistance);
  CHECK_THROWS_WITH(parse_broken_loop("torque"), "--loop = torque: must be speed, flux or resistance");
}
