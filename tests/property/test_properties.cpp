// Property tests: over randomly drawn, physically valid motors and tunings (fixed
// seeds, so every run draws the same cases), the identities that the module tests check on the
// papers' Table I motors:
//   - IM: AutoDiff linearization of the nonlinear 5-state closed loop = the closed form;
//   - IM: pole placement (17, corrected) and the proposed gains (22, corrected) place the poles;
//   - IM: G'22 from the closed form (9) = G'22 by rotating G of (7);
//   - PMSM (38) and IM observer pole loci are continuous: halving the grid step shrinks the
//     largest branch jump (by 1/2 for a smooth locus, 1/sqrt(2) at a square-root branch point);
//   - PMSM (38): the unstable intervals refined by bisection agree with a pole-locus sweep of the
//     same grid, and each refined boundary is a sign change of the spectral abscissa.
// The PMSM AutoDiff-versus-closed-form property over random motors is in tests/pmsm
// (test_linear_models.cpp) and is not repeated here.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <vector>

#include "../pmsm/pmsm_test_util.hpp"
#include "obstab/core/eigen.hpp"
#include "obstab/core/linearize.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/pmsm/analysis.hpp"

namespace {

using cd = std::complex<double>;

/// Table I motor of paper 002 with R_s, R_r, L_m and the transient inductance scaled by factors
/// in [0.5, 2] (so sigma, tau_r and c all vary); always passes MotorParameters::validate().
obstab::im::MotorParameters random_im_motor(std::mt19937& rng) {
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  const obstab::im::MotorParameters table1;
  obstab::im::MotorParameters m =
      obstab::im::MotorParameters::from_transient_inductance(table1.R_s * scale(rng), table1.R_r * scale(rng),
                                                             table1.L_m * scale(rng),
                                                             table1.L_sigma() * scale(rng));
  return m;
}

/// A random observer tuning of one of the three methods, physically sensible ranges.
obstab::im::ObserverOptions random_im_observer(std::mt19937& rng, int which) {
  std::uniform_real_distribution<double> k(0.5, 2.5), zeta(0.4, 1.5), wn(10.0, 150.0), re(-600.0, -20.0),
      im(-200.0, 200.0);
  obstab::im::ObserverOptions o;
  if (which == 0) {
    o.method = obstab::im::ObserverMethod::conventional;
    o.k = k(rng);
  } else if (which == 1) {
    o.method = obstab::im::ObserverMethod::proposed;
    o.zeta = zeta(rng);
    o.wn_min = wn(rng);
  } else {
    o.method = obstab::im::ObserverMethod::poles;
    o.pole1 = cd(re(rng), im(rng));
    o.pole2 = cd(re(rng), im(rng));
  }
  return o;
}

/// Largest |lambda_k(p_{i+1}) - lambda_k(p_i)| over branches k and grid steps i.
double largest_jump(const Eigen::MatrixXcd& loci) {
  double jump = 0.0;
  for (Eigen::Index i = 0; i + 1 < loci.rows(); ++i)
    for (Eigen::Index k = 0; k < loci.cols(); ++k)
      jump = std::max(jump, std::abs(loci(i + 1, k) - loci(i, k)));
  return jump;
}

}  // namespace

TEST_CASE("property: IM AutoDiff closed loop equals the closed form for random motors and gains",
          "[property][im]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> speed_pu(-1.2, 1.2), slip(-40.0, 40.0), flux_scale(0.3, 1.2);
  int n = 0;
  for (int trial = 0; trial < 60; ++trial) {
    obstab::im::ClosedLoopModel model;
    model.motor = random_im_motor(rng);
    model.observer = random_im_observer(rng, trial % 3);
    model.omega_r = speed_pu(rng) * model.motor.rated_omega_r();
    model.omega_slip = slip(rng);
    model.rotor_flux = flux_scale(rng) * obstab::im::rated_rotor_flux(model.motor);
    INFO("trial " << trial << ": " << model.validate());
    REQUIRE(model.validate().empty());
    const auto lin = obstab::core::linearize(model, model.equilibrium_state(), model.equilibrium_input());
    const obstab::im::ClosedLoopLinear cf = obstab::im::closed_loop_linear(model);
    // Same arithmetic up to reassociation (~1e-15 relative to the matrix norm): 1e-12.
    CHECK((lin.A - cf.A).norm() <= 1e-12 * cf.A.norm());
    CHECK((lin.B - cf.B).norm() <= 1e-12 * cf.B.norm());
    ++n;
  }
  CHECK(n == 60);
}

TEST_CASE("property: IM pole placement and proposed gains place the poles for random motors",
          "[property][im]") {
  std::mt19937 rng{7};
  std::uniform_real_distribution<double> speed_pu(-2.0, 2.0);
  for (int trial = 0; trial < 90; ++trial) {
    const obstab::im::MotorParameters motor = random_im_motor(rng);
    const obstab::im::ObserverOptions o = random_im_observer(rng, trial % 3);
    const double w = speed_pu(rng) * motor.rated_omega_r();
    const auto gains = obstab::im::observer_gains(motor, w, o);
    const auto got_poles = obstab::im::observer_poles(motor, w, gains);
    std::vector<cd> got(got_poles.begin(), got_poles.end());
    const auto want = obstab::im::requested_poles(motor, w, o);
    double scale = 1.0;
    for (cd p : want) scale = std::max(scale, std::abs(p));
    // Each requested pole against the nearest computed one not used yet (sorting alone would pair a
    // conjugate pair's members crosswise when their real parts differ in the last bit).
    // Eigenvalues of a 4x4 with entries ~1e3: roundoff ~1e-13 scale; near-double poles (zeta near
    // 1) lose half the digits: 1e-6 scale.
    for (int i = 0; i < 4; ++i) {
      size_t best = 0;
      for (size_t k = 1; k < got.size(); ++k)
        if (std::abs(got[k] - want[i]) < std::abs(got[best] - want[i])) best = k;
      INFO("trial " << trial << ", method " << obstab::im::to_string(o.method) << ", w " << w << ", pole "
                    << i << ": got " << got[best] << ", want " << want[i]);
      CHECK(std::abs(got[best] - want[i]) <= 1e-6 * scale);
      got.erase(got.begin() + static_cast<std::ptrdiff_t>(best));
    }
  }
}

TEST_CASE("property: IM G'22 closed form (9) equals the rotation of G (7) for random motors",
          "[property][im]") {
  std::mt19937 rng{11};
  std::uniform_real_distribution<double> speed_pu(-1.5, 1.5), slip(-40.0, 40.0), logw(-1.0, 4.0);
  for (int trial = 0; trial < 60; ++trial) {
    const obstab::im::MotorParameters motor = random_im_motor(rng);
    const obstab::im::ObserverOptions o = random_im_observer(rng, trial % 3);
    const double w_r = speed_pu(rng) * motor.rated_omega_r();
    const double w_e = w_r + slip(rng);
    const auto gains = obstab::im::observer_gains(motor, w_r, o);
    const auto t = obstab::im::transfer_coefficients(motor, w_r, gains);
    const auto G22 = obstab::im::transfer_G22(motor, t, w_e);
    const auto G = obstab::im::transfer_G(motor, t);
    for (int k = 0; k < 5; ++k) {
      const cd s(0.0, std::pow(10.0, logw(rng)));
      const cd a = G22(s), b = obstab::im::G22_by_rotation(G, w_e, s);
      // Two evaluations of one rational (expanded polynomials vs two quadratics): relative
      // roundoff grows with the cancellation in the expanded quartic, ~1e-12 here; 1e-9.
      INFO("trial " << trial << ", s " << s << ": " << a << " vs " << b);
      CHECK(std::abs(a - b) <= 1e-9 * std::abs(b));
    }
  }
}

TEST_CASE("property: PMSM (38) pole loci are continuous for random motors", "[property][pmsm]") {
  std::mt19937 rng{5};
  for (int trial = 0; trial < 6; ++trial) {
    obstab::pmsm::AnalysisSetup setup;
    setup.motor = obstab::pmsm::testing::random_motor(rng, trial % 3 != 2);
    setup.current_pu = std::uniform_real_distribution<double>(0.1, 1.5)(rng);
    setup.torque_sign = trial % 2 == 0 ? 1 : -1;
    // Grids of N and 2N - 1 points over [-1, 1] p.u. (the finer one halves the step).
    const std::vector<double> coarse = obstab::core::linspace(-1.0, 1.0, 401);
    const std::vector<double> fine = obstab::core::linspace(-1.0, 1.0, 801);
    const double j1 = largest_jump(obstab::pmsm::speed_pole_locus(setup, coarse).eigenvalues);
    const double j2 = largest_jump(obstab::pmsm::speed_pole_locus(setup, fine).eigenvalues);
    INFO("trial " << trial << ": largest jump " << j1 << " (step 0.005 p.u.) -> " << j2 << " (0.0025 p.u.)");
    // A branch swap would keep the jump at the size of the gap between two branches; a continuous
    // locus has jumps O(h) (O(sqrt(h)) at a double eigenvalue): at most 1/sqrt(2) + 5 % slack.
    CHECK(j2 <= 0.75 * j1);
    CHECK(j1 > 0.0);
  }
}

TEST_CASE("property: IM observer pole loci are continuous for random motors and gains", "[property][im]") {
  std::mt19937 rng{9};
  for (int trial = 0; trial < 9; ++trial) {
    const obstab::im::MotorParameters motor = random_im_motor(rng);
    const obstab::im::ObserverOptions o = random_im_observer(rng, trial % 3);
    const auto coarse =
        obstab::im::observer_pole_loci(motor, o, obstab::core::linspace(-1800.0, 1800.0, 301));
    const auto fine = obstab::im::observer_pole_loci(motor, o, obstab::core::linspace(-1800.0, 1800.0, 601));
    for (bool observer : {false, true}) {
      const double j1 = largest_jump(observer ? coarse.observer : coarse.motor);
      const double j2 = largest_jump(observer ? fine.observer : fine.motor);
      INFO("trial " << trial << ", method " << obstab::im::to_string(o.method)
                    << (observer ? ", observer" : ", motor") << ": largest jump " << j1 << " -> " << j2);
      // Fixed poles (method poles) do not move: both jumps ~0.
      if (j1 <= 1e-9) {
        CHECK(j2 <= 1e-9);
      } else {
        CHECK(j2 <= 0.75 * j1);
      }
    }
  }
}

TEST_CASE("property: PMSM (38) bisected unstable intervals agree with the pole-locus sweep",
          "[property][pmsm]") {
  std::mt19937 rng{3};
  int boundaries = 0;
  for (int trial = 0; trial < 8; ++trial) {
    obstab::pmsm::AnalysisSetup setup;
    setup.motor = obstab::pmsm::testing::random_motor(rng, true);
    setup.current_pu = std::uniform_real_distribution<double>(0.3, 1.5)(rng);
    setup.torque_sign = trial % 2 == 0 ? 1 : -1;
    const double lo = -0.3, hi = 0.3;
    const int n = 601;
    obstab::core::StabilityOptions options;
    options.tolerance = 1e-10;
    const auto report = obstab::pmsm::unstable_speed_intervals(setup, lo, hi, n, options);
    // The same grid swept for pole loci: the two must agree at every grid point (an interval
    // thinner than a grid step between two stable points is invisible to both: sampling limit).
    const std::vector<double> grid = obstab::core::linspace(lo, hi, n);
    const auto locus = obstab::pmsm::speed_pole_locus(setup, grid);
    // Verdict per grid point with the documented marginal band of core::classify:
    // |max Re| <= 1e-9 max(1, |lambda|) is marginal (e.g. speed 0, where an eigenvalue sits at the
    // origin and the computed real part is roundoff of either sign); marginal points are skipped.
    std::vector<double> abscissa(grid.size());
    std::vector<bool> marginal_point(grid.size());
    for (size_t k = 0; k < grid.size(); ++k) {
      const auto row = locus.eigenvalues.row(static_cast<Eigen::Index>(k));
      Eigen::Index at = 0;
      abscissa[k] = row.real().maxCoeff(&at);
      marginal_point[k] = std::abs(abscissa[k]) <= 1e-9 * std::max(1.0, std::abs(row(at)));
    }
    for (size_t k = 0; k < grid.size(); ++k) {
      bool inside = false, marginal = marginal_point[k];
      for (const auto& iv : report.unstable) inside = inside || (grid[k] >= iv.lo && grid[k] <= iv.hi);
      for (const auto& iv : report.marginal) marginal = marginal || (grid[k] >= iv.lo && grid[k] <= iv.hi);
      if (marginal) continue;
      INFO("trial " << trial << ", speed " << grid[k] << " p.u., max Re " << abscissa[k] << ", inside "
                    << inside);
      CHECK((abscissa[k] > 0.0) == inside);
    }
    // Every refined boundary inside the range is bracketed by grid neighbours of opposite verdict
    // and is a sign change of the spectral abscissa to within the bisection tolerance.
    const obstab::pmsm::ClosedLoopBuilder builder(setup);
    for (const auto& iv : report.unstable) {
      for (double e : {iv.lo, iv.hi}) {
        if (e <= lo || e >= hi) continue;
        ++boundaries;
        const auto k =
            static_cast<size_t>(std::min<double>(n - 2, std::floor((e - lo) / (hi - lo) * (n - 1))));
        INFO("trial " << trial << ", boundary " << e << " p.u. between grid speeds " << grid[k] << " and "
                      << grid[k + 1]);
        if (!marginal_point[k] && !marginal_point[k + 1])
          CHECK(((abscissa[k] > 0.0) != (abscissa[k + 1] > 0.0)));
        const double delta = 1e-7;  // >> the 1e-10 tolerance, << the grid step 1e-3
        const double left = obstab::core::spectral_abscissa(Eigen::MatrixXd(builder(e - delta)));
        const double right = obstab::core::spectral_abscissa(Eigen::MatrixXd(builder(e + delta)));
        CHECK(((left > 0.0) != (right > 0.0)));
      }
    }
  }
  // The draws must exercise the boundaries, not only stable ranges (the low-speed unstable region
  // of Section IV-D exists for most motors).
  CHECK(boundaries >= 3);
}
