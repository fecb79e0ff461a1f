// Numerical edge cases with documented behaviour (docs/development.md, "Numerical edge cases"):
// speed exactly 0; |omega| at the switch omega_B of (7) and at the schedule kinks omega_Delta and
// omega_psi; L_d = L_q; repeated eigenvalues (the proposed IM gains' double pole); near-singular
// and defective matrices.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "obstab/core/eigen.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/linear_models.hpp"

namespace {

double relative_gap(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

bool all_finite(const Eigen::MatrixXd& a) { return a.allFinite(); }

}  // namespace

TEST_CASE("edge: (38) and (39) at speed exactly 0 are finite and the one-sided limits of the sweep",
          "[edge][pmsm]") {
  for (obstab::pmsm::Loop loop : {obstab::pmsm::Loop::flux, obstab::pmsm::Loop::resistance}) {
    obstab::pmsm::AnalysisSetup setup;
    setup.loop = loop;
    const obstab::pmsm::ClosedLoopBuilder b(setup);
    const Eigen::MatrixXd A0 = b(0.0);
    REQUIRE(all_finite(A0));
    // The schedules f, g of Fig. 3 are continuous at 0 (|omega| enters), so the matrix is the limit
    // from both sides: the gap at +-1e-9 p.u. is O(1e-9) relative.
    CHECK(relative_gap(b(1e-9), A0) <= 1e-6);
    CHECK(relative_gap(b(-1e-9), A0) <= 1e-6);
    CHECK(std::isfinite(obstab::core::spectral_abscissa(A0)));
  }
}

TEST_CASE("edge: (38) is continuous across the switch omega_B of (7) and the kinks omega_Delta, omega_psi",
          "[edge][pmsm]") {
  obstab::pmsm::AnalysisSetup setup;
  setup.tuning.psi_schedule = obstab::pmsm::PsiSchedule::scheduled;
  const obstab::pmsm::ClosedLoopBuilder b(setup);
  // Speeds in p.u. of omega_B: the switch of (7) is at |omega| = 1 p.u.
  for (double kink : {1.0, setup.tuning.omega_delta_pu, setup.tuning.omega_psi_pu}) {
    for (double sign : {1.0, -1.0}) {
      const double w = sign * kink;
      const Eigen::MatrixXd at = b(w);
      REQUIRE(all_finite(at));
      INFO("kink at " << w << " p.u.");
      // The gains are continuous (kinks, not jumps): a step of 1e-9 p.u. changes the matrix by
      // O(1e-9) relative.
      CHECK(relative_gap(b(w + 1e-9), at) <= 1e-6);
      CHECK(relative_gap(b(w - 1e-9), at) <= 1e-6);
    }
  }
}

TEST_CASE("edge: (39) loses exactly two eigenvalues at |omega| = omega_Delta and beyond", "[edge][pmsm]") {
  obstab::pmsm::AnalysisSetup setup;
  setup.loop = obstab::pmsm::Loop::resistance;
  const obstab::pmsm::ClosedLoopBuilder b(setup);
  const double wd = setup.tuning.omega_delta_pu;
  for (double w : {wd, -wd, 1.5 * wd}) CHECK(obstab::pmsm::zero_eigenvalue_count(b(w)) == 2);
  CHECK(obstab::pmsm::zero_eigenvalue_count(b(0.5 * wd)) == 0);
}

TEST_CASE("edge: a non-salient PMSM (L_d = L_q) has a flux loop and a refused resistance loop",
          "[edge][pmsm]") {
  obstab::pmsm::AnalysisSetup setup;
  setup.motor.L_q = setup.motor.L_d;
  const obstab::pmsm::ClosedLoopBuilder flux(setup);
  CHECK(all_finite(flux(0.3)));
  setup.loop = obstab::pmsm::Loop::resistance;
  CHECK_THROWS_AS(obstab::pmsm::ClosedLoopBuilder(setup), obstab::InputError);
  CHECK_THROWS_WITH(obstab::pmsm::ClosedLoopBuilder(setup), Catch::Contains("L_q"));
}

TEST_CASE("edge: the proposed IM gains' double pole has damping 1 and continuous loci", "[edge][im]") {
  const obstab::im::MotorParameters motor;
  obstab::im::ObserverOptions o;  // proposed, zeta = 1: (s + w_n)^2 twice (with the conjugates)
  const double w = 0.5 * motor.rated_omega_r();
  const auto g = obstab::im::observer_gains(motor, w, o);
  Eigen::MatrixXd A = obstab::im::observer_error_matrix(motor, w, g);
  const auto p = obstab::core::poles(A);
  const double wn = obstab::im::proposed_natural_frequency(w, o.wn_min);
  for (const auto& pole : p) {
    // A double (defective) root of (11): the computed poles split by ~sqrt(eps ||A||) relative;
    // damping and natural frequency stay within 1e-6.
    CHECK(std::abs(pole.value + wn) <= 1e-5 * wn);
    CHECK(pole.damping == Approx(1.0).margin(1e-6));
    CHECK(pole.natural_frequency == Approx(wn).epsilon(1e-6));
  }
  const auto loci = obstab::im::observer_pole_loci(motor, o, obstab::core::linspace(-1800.0, 1800.0, 181));
  REQUIRE(loci.observer.allFinite());
  // Continuous despite the repeated eigenvalue: no branch moves more than the grid's w_n step
  // (20 r/min = 4.2 rad/s electrical) plus the split of the double pole.
  for (Eigen::Index i = 0; i + 1 < loci.observer.rows(); ++i)
    for (Eigen::Index k = 0; k < 4; ++k)
      CHECK(std::abs(loci.observer(i + 1, k) - loci.observer(i, k)) <= 4.3 + 1e-3);
}

TEST_CASE("edge: near-singular and defective matrices give finite poles of the documented accuracy",
          "[edge][core]") {
  // Jordan block of size 3 at -1 perturbed by delta in the corner: eigenvalues -1 + delta^(1/3) w_k.
  for (double delta : {0.0, 1e-15, 1e-9}) {
    Eigen::MatrixXd J = -Eigen::MatrixXd::Identity(3, 3);
    J(0, 1) = 1.0;
    J(1, 2) = 1.0;
    J(2, 0) = delta;
    const auto p = obstab::core::poles(J);
    REQUIRE(p.size() == 3);
    for (const auto& pole : p) {
      INFO("delta " << delta << ", pole " << pole.value);
      CHECK(std::isfinite(pole.value.real()));
      CHECK(std::isfinite(pole.damping));
      // (eps ||A||)^(1/3) ~ 6e-6 for the exact Jordan block; delta^(1/3) = 1e-3 for delta = 1e-9.
      CHECK(std::abs(pole.value + 1.0) <= std::max(1e-4, 2.0 * std::cbrt(delta)));
    }
  }
  // A singular matrix: an exact zero eigenvalue is a pole at 0 with damping 1 by convention.
  Eigen::MatrixXd S(2, 2);
  S << 0.0, 1.0, 0.0, -2.0;
  const auto ps = obstab::core::poles(S);
  CHECK(ps.back().value == std::complex<double>(0.0, 0.0));
  CHECK(ps.back().damping == 1.0);
  // Non-finite entries are refused, never propagated.
  S(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(obstab::core::poles(S), obstab::InputError);
}
