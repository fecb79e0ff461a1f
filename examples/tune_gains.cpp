// Tune observer gains with obstab's NLopt tuner and compare them with the papers' gains.
//  1. PMSM (paper 001): alpha_fo_pu and k_psi_pu of the flux loop (38), minimising the worst
//     spectral abscissa over the speeds where the PM-flux adaptation is active, damping >= 0.2.
//  2. IM (paper 002): zeta, wn_min and wn_factor of the proposed gains, maximising the worst
//     speed-loop phase margin over speed, with every point of a speed x slip map stable.
//  3. Your own problem: any objective of named, bounded parameters (here a spectral abscissa).
#include <cmath>
#include <cstdio>

#include "obstab/core/eigen.hpp"
#include "obstab/tune/im_problems.hpp"
#include "obstab/tune/pmsm_problems.hpp"

int main() {
  using namespace obstab;
  tune::TunerOptions tuner;  // defaults: LN_COBYLA (constrained) / LN_SBPLX, at most 1000 evaluations
  tuner.quiet = true;        // no progress lines on stderr
  tuner.xtol_rel = 1e-4;

  // 1. PMSM flux loop on a 101-point speed grid (-1..1 p.u.), Table I motor, Section V gains.
  const pmsm::MotorParameters motor;      // Table I
  const pmsm::ObserverTuning paper_pmsm;  // Section V (the start point and the baseline)
  tune::PmsmTuningOptions flux;
  flux.speed_points = 101;
  const tune::PmsmTuningResult p = tune::tune_pmsm(motor, paper_pmsm, flux, tuner);
  std::printf("PMSM flux loop: %s\n", p.summary.BriefReport().c_str());
  std::printf("  worst abscissa: paper %.3f 1/s, tuned %.3f 1/s (alpha_fo_pu = %.4f, k_psi_pu = %.4f)\n",
              p.baseline_objective, p.summary.objective, p.tuned.alpha_fo_pu, p.tuned.k_psi_pu);

  // 2. IM proposed gains on a coarse grid: 13 speeds (-1800..1800 r/min) at slip 0, map 13 x 7.
  // Table I motor, proposed gains (zeta = 1, w_n = max(|w_r|, 2 pi 10 Hz)), K_P = 5, K_I = 6000,
  // rated rotor flux
  const im::AnalysisSetup paper_im;
  tune::ImTuningOptions im_options;
  im_options.speed_points = 13;
  im_options.slip_points = 7;
  const tune::ImTuningResult q = tune::tune_im(paper_im, im_options, tuner);
  std::printf("IM proposed gains: %s\n", q.summary.BriefReport().c_str());
  std::printf(
      "  worst phase margin: paper %.2f deg, tuned %.2f deg (zeta = %.3f, wn_min = %.1f rad/s, "
      "wn_factor = %.3f)\n",
      q.baseline_objective, q.summary.objective, q.tuned.zeta, q.tuned.wn_min, q.tuned.wn_factor);

  // 3. A problem of your own: the gain k of s^2 + k s + 4 that puts its slowest root furthest left,
  //    within 0.5 <= k <= 10 (answer: k = 4, the double pole -2; minimised by default).
  tune::Problem own;
  own.parameters = {{"k", 0.5, 10.0, 1.0}};  // name, lower, upper, start
  own.objective = [](const tune::Values& v) {
    Eigen::Matrix2d A;
    A << 0.0, 1.0, -4.0, -v.at("k");
    return core::spectral_abscissa(A);
  };
  const tune::Summary s = tune::solve(own, tuner);
  std::printf("own problem: k = %.4f, spectral abscissa %.4f 1/s (%d evaluations)\n", s.params.at("k"),
              s.objective, s.evaluations);

  // Smoke test: the tuned gains are no worse than the papers' and feasible; k found near 4 (the
  // abscissa rises like sqrt(k - 4) right of the double pole, so x tolerance 1e-4 relative gives
  // k within ~1e-3; checked to 1e-2).
  const bool ok = p.summary.feasible && p.summary.objective <= p.baseline_objective && q.summary.feasible &&
                  q.summary.objective >= q.baseline_objective && std::abs(s.params.at("k") - 4.0) < 1e-2;
  return ok ? 0 : 1;
}
