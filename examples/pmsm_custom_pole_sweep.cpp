// Pole loci and unstable speed ranges of the PMSM observer of paper 001 for YOUR motor.
//
// The library's defaults are the paper's Table I motor and Section V tuning; here we describe a
// different machine (a smaller, more salient 4-pole-pair motor at 100 Hz) and a slower speed
// adaptation, then
//   1. sweep the eigenvalues of the closed loop (38) (speed + PM-flux adaptation) over the
//      operating-point speed -1..1 p.u. at nominal current (Fig. 5(a) of the paper, for this motor),
//   2. find the unstable speed intervals with bisection-refined ends,
//   3. check the HF-injection loop (39) (speed + R_s adaptation) on (-omega_Delta, omega_Delta),
//   4. map the spectral abscissa of (38) over speed x current.
// Units: speeds in p.u. of omega_B = 2 pi f_N (electrical), currents in p.u. of I_B = sqrt(2) I_N,
// eigenvalues in 1/s. Paper 001 error sign: x_err = x - x_est.
//
// The program checks its own results (non-zero exit when something is off), so it doubles as a
// smoke test: see the end of main().
#include <cmath>
#include <cstdio>
#include <vector>

#include "obstab/core/frequency_response.hpp"  // core::linspace
#include "obstab/pmsm/analysis.hpp"

int main() {
  using namespace obstab;

  // ---- the motor: every field is SI (see include/obstab/pmsm/motor.hpp) ----------------------
  pmsm::MotorParameters motor;
  motor.R_s = 1.2;      // Ohm
  motor.L_d = 12.0e-3;  // H
  motor.L_q = 22.0e-3;  // H  (L_q / L_d = 1.83: more salient than Table I's 1.42)
  motor.psi_pm = 0.25;  // Vs
  motor.pole_pairs = 4;
  motor.J = 0.004;    // kg m^2
  motor.U_N = 400.0;  // V, rms line-to-line
  motor.I_N = 6.0;    // A, rms
  motor.f_N = 100.0;  // Hz -> omega_B = 628.3 rad/s electrical
  motor.T_N = 9.0;    // N m (informative)

  // ---- the observer tuning, in p.u. (include/obstab/pmsm/observer.hpp) ------------------------
  pmsm::ObserverTuning tuning;  // Section V defaults, then our changes:
  tuning.alpha_fo_pu = 0.4;     // slower speed adaptation (9) than the paper's 0.667 p.u.
  tuning.k_psi_pu = 0.1;        // PM-flux adaptation gain k'_psi / (omega_B L_d) (35)
  tuning.psi_schedule = pmsm::PsiSchedule::constant;  // as in Fig. 5(a)

  pmsm::AnalysisSetup setup;  // motor + tuning + operating point on the MTPA locus
  setup.motor = motor;
  setup.tuning = tuning;
  setup.current_pu = 1.0;         // nominal current
  setup.torque_sign = 1;          // positive torque (motoring for positive speed)
  setup.loop = pmsm::Loop::flux;  // (38)
  // validate() names the first bad field: "pmsm.L_d = -0.012: must be > 0 (H)".
  if (const std::string why = setup.validate(); !why.empty()) {
    std::fprintf(stderr, "bad setup: %s\n", why.c_str());
    return 1;
  }
  const pmsm::BaseValues base = pmsm::base_values(motor);
  std::printf("motor: omega_B = %.1f rad/s, I_B = %.3f A, psi_pm = %.3f p.u.\n", base.omega_B, base.I_B,
              base.flux_to_pu(motor.psi_pm));

  // ---- 1. pole loci of (38) over speed --------------------------------------------------------
  // One matrix per speed from a ClosedLoopBuilder (the speed-independent parts computed once);
  // columns of locus.eigenvalues are continuous branches (minimum-distance matching).
  const std::vector<double> speeds = core::linspace(-1.0, 1.0, 201);
  const core::PoleLocus locus = pmsm::speed_pole_locus(setup, speeds);
  std::printf("\n(38) eigenvalues (1/s) at a few speeds (%ld branches):\n",
              static_cast<long>(locus.branches()));
  for (std::size_t i = 0; i < speeds.size(); i += 25) {
    std::printf("  speed %+5.2f p.u.:", speeds[i]);
    for (Eigen::Index j = 0; j < locus.branches(); ++j) {
      const std::complex<double> s = locus.eigenvalues(static_cast<Eigen::Index>(i), j);
      if (s.imag() >= 0) std::printf("  %8.1f%+8.1fj", s.real(), s.imag());  // upper half-plane
    }
    std::printf("\n");
  }

  // ---- 2. unstable speed intervals, ends refined by bisection to 1e-9 p.u. -------------------
  const core::StabilityReport r = pmsm::unstable_speed_intervals(setup, -1.0, 1.0, 2001);
  std::printf("\n(38) unstable speed intervals (p.u.):");
  if (r.unstable.empty()) std::printf(" none");
  for (const core::Interval& u : r.unstable) std::printf(" [%.6g, %.6g]", u.lo, u.hi);
  std::printf("\n    largest real part %.3f 1/s at %.4f p.u.; %d eigenvalue solves\n", r.max_real_part,
              r.parameter_at_max, r.evaluations);
  // The same without PM-flux adaptation (the speed-adaptive observer of [18] alone).
  const core::StabilityReport r_speed =
      pmsm::unstable_speed_intervals(setup, -1.0, 1.0, 2001, {}, pmsm::SweepModel::speed_only);
  std::printf("speed-only observer [18] unstable intervals (p.u.):");
  if (r_speed.unstable.empty()) std::printf(" none");
  for (const core::Interval& u : r_speed.unstable) std::printf(" [%.6g, %.6g]", u.lo, u.hi);
  std::printf("\n");

  // ---- 3. the low-speed loop (39): speed + R_s adaptation with HF injection ------------------
  pmsm::AnalysisSetup low = setup;
  low.loop = pmsm::Loop::resistance;
  const double wd = tuning.omega_delta_pu;
  // open interval (-omega_Delta, omega_Delta): at +-omega_Delta alpha_i0 = k_R0 = 0 and (39)
  // loses two orders (two zero eigenvalues), which is marginal by construction.
  const core::StabilityReport r39 = pmsm::unstable_speed_intervals(low, -0.999 * wd, 0.999 * wd, 401);
  std::printf(
      "\n(39) on (-%.2f, %.2f) p.u.: %zu unstable, %zu marginal intervals, largest real part %.3g 1/s\n", wd,
      wd, r39.unstable.size(), r39.marginal.size(), r39.max_real_part);

  // ---- 4. speed x current map of (38) ---------------------------------------------------------
  const std::vector<double> map_speeds = core::linspace(0.0, 0.3, 31);
  const std::vector<double> currents = core::linspace(0.0, 1.5, 7);
  const core::StabilityMap map = pmsm::speed_current_map(setup, map_speeds, currents);
  std::printf(
      "\n(38) map speed 0..0.3 p.u. x current 0..1.5 p.u.: %zu stable, %zu marginal, %zu unstable points\n",
      map.count(core::Verdict::stable), map.count(core::Verdict::marginal),
      map.count(core::Verdict::unstable));
  std::printf("  lowest speed of the stable run up to 0.3 p.u., per current (p.u.):\n   ");
  for (std::size_t j = 0; j < currents.size(); ++j) {
    double lowest = NAN;
    for (std::size_t i = map_speeds.size(); i-- > 0;) {  // from the top: first non-stable speed ends the run
      if (map.at(i, j) != core::Verdict::stable) break;
      lowest = map_speeds[i];
    }
    std::printf("  |i_s| %.2f: %.2f", currents[j], lowest);
  }
  std::printf("\n");

  // ---- self-checks (the smoke test) -----------------------------------------------------------
  int failures = 0;
  const auto expect = [&failures](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "CHECK FAILED: %s\n", what);
      ++failures;
    }
  };
  expect(locus.branches() == 5 && locus.eigenvalues.rows() == 201 && locus.eigenvalues.allFinite(),
         "the locus of (38) has 5 finite branches at 201 speeds");
  // Two routes to the same answer: the locus (eigenvalues at the grid speeds) and the interval
  // search (spectral abscissa + bisection). A grid speed with an eigenvalue clearly in the right
  // half-plane must lie in a reported interval, and one clearly in the left half-plane must not.
  for (Eigen::Index i = 0; i < locus.eigenvalues.rows(); ++i) {
    const double alpha = locus.eigenvalues.row(i).real().maxCoeff();
    const double p = speeds[static_cast<std::size_t>(i)];
    bool inside = false;
    for (const core::Interval& u : r.unstable) inside = inside || (p >= u.lo - 1e-9 && p <= u.hi + 1e-9);
    if (alpha > 1e-6) expect(inside, "a speed with Re(lambda) > 0 lies in an unstable interval");
    if (alpha < -1e-6) expect(!inside, "a speed with Re(lambda) < 0 lies outside every unstable interval");
  }
  // What the paper shows for its motor holds for this one too: the instability of (38) is a
  // low-speed phenomenon (stable at medium and high speeds), and (39) is stable below omega_Delta.
  for (const core::Interval& u : r.unstable)
    expect(std::abs(u.lo) < 0.2 && std::abs(u.hi) < 0.2, "(38) is unstable only below 0.2 p.u.");
  expect(r39.unstable.empty(), "(39) is stable on (-omega_Delta, omega_Delta)");
  expect(map.count(core::Verdict::unstable) + map.count(core::Verdict::marginal) +
                 map.count(core::Verdict::stable) ==
             map_speeds.size() * currents.size(),
         "every map point has a verdict");
  std::printf("\n%s\n", failures == 0 ? "all checks passed" : "SOME CHECKS FAILED");
  return failures == 0 ? 0 : 1;
}
