// Bode data of G'22 and speed-loop margins of the IM speed-adaptive observer (paper 002) for
// YOUR induction motor, with the conventional gains (12) and the proposed gains (21)-(22).
//
// Steps:
//   1. describe the motor (here a 7.5 kW, 4-pole, 400 V, 50 Hz machine, not the paper's Table I);
//   2. G'22(j w) of (9) at a few speeds (Figs. 4 and 7 of the paper, for this motor);
//   3. the critical frequency w_c of (14): the observer is unstable where w_e (w_e - w_c) < 0 (13);
//   4. the speed loop L(s) = |lambda_r|^2 G'22(s) (K_P + K_I/s) of (10): margins and closed-loop
//      poles at the rated point and at a low-speed regenerating point.
// Units: speeds in r/min (mechanical) where the name says rpm, else electrical rad/s; w in rad/s;
// magnitudes in dB, phases in degrees. Paper 002 error sign: e = estimate - actual.
//
// The program checks its own results (non-zero exit when something is off), so it doubles as a
// smoke test: see the end of main().
#include <cmath>
#include <cstdio>
#include <vector>

#include "obstab/core/frequency_response.hpp"  // core::logspace
#include "obstab/im/transfer.hpp"

int main() {
  using namespace obstab;

  // ---- 1. the motor (include/obstab/im/motor.hpp) -------------------------------------------
  // Name-plate style data: R_s, R_r, L_m and the transient inductance sigma L_s; the leakage is
  // split equally between stator and rotor (give motor.L_s, motor.L_r yourself for another split).
  im::MotorParameters motor = im::MotorParameters::from_transient_inductance(
      /*R_s=*/0.75, /*R_r=*/0.55, /*L_m=*/0.150, /*L_sigma=*/0.012);
  motor.poles = 4;
  motor.f_N = 50.0;          // Hz
  motor.U_N = 400.0;         // V, rms line-to-line
  motor.I_N = 15.0;          // A, rms
  motor.rated_rpm = 1450.0;  // r/min
  motor.P_N = 7500.0;        // W
  if (const std::string why = motor.validate(); !why.empty()) {
    std::fprintf(stderr, "bad motor: %s\n", why.c_str());
    return 1;
  }
  const double rotor_flux = im::rated_rotor_flux(motor);  // Vs, rated voltage at the rated point
  std::printf(
      "motor: L_s = L_r = %.2f mH, sigma = %.4f, tau_r = %.4f s, rated slip %.2f rad/s, flux %.3f Vs\n",
      motor.L_s * 1e3, motor.sigma(), motor.tau_r(), motor.rated_slip(), rotor_flux);

  // ---- the two gain designs (include/obstab/im/observer_gains.hpp) -----------------------------
  im::ObserverOptions conventional;
  conventional.method = im::ObserverMethod::conventional;
  conventional.k = 1.3;  // observer poles = 1.3 x motor poles (the paper's experiments)
  im::ObserverOptions proposed;
  proposed.method = im::ObserverMethod::proposed;
  proposed.zeta = 1.0;            // quadruple real pole at -w_n
  proposed.wn_min = 31.4;         // rad/s: w_n = max(|omega_r_est|, wn_min), about 2 pi 5 Hz
  const im::SpeedLoopOptions pi;  // speed adaptation PI (8): K_P = 5, K_I = 6000 (paper)

  // ---- 2. Bode data of G'22 at a few speeds, zero slip ----------------------------------------
  const std::vector<double> speeds_rpm = {100.0, 500.0, 1450.0};
  const std::vector<double> w = core::logspace(1.0, 1e4, 61);  // rad/s
  for (const im::ObserverOptions* o : {&conventional, &proposed}) {
    const std::vector<im::BodeCurve> curves =
        im::bode_G22_speeds(motor, *o, speeds_rpm, /*omega_slip=*/0.0, rotor_flux, w);
    std::printf("\nG'22(jw), %s gains: magnitude (dB) / phase (deg)\n       w (rad/s)",
                im::to_string(o->method).c_str());
    for (const im::BodeCurve& c : curves) std::printf("   %6.0f r/min     ", c.speed_rpm);
    std::printf("\n");
    for (std::size_t i = 0; i < w.size(); i += 10) {
      std::printf("  %12.1f", w[i]);
      for (const im::BodeCurve& c : curves)
        std::printf("   %7.2f / %6.1f", c.response.mag_db[i], c.response.phase_deg[i]);
      std::printf("\n");
    }
  }

  // ---- 3. critical frequency (14) over speed ------------------------------------------------
  const std::vector<double> crit_speeds = {-1450.0, -500.0, -100.0, 100.0, 500.0, 1450.0};
  const auto wc_conv = im::critical_frequency_over_speed(motor, conventional, crit_speeds);
  const auto wc_prop = im::critical_frequency_over_speed(motor, proposed, crit_speeds);
  std::printf("\ncritical frequency w_c (rad/s); (13) fails for w_e between 0 and w_c\n");
  std::printf("  speed (r/min)   conventional   proposed\n");
  for (std::size_t i = 0; i < crit_speeds.size(); ++i)
    std::printf("  %13.0f   %12.4f   %8.2g\n", crit_speeds[i], wc_conv[i].omega_c, wc_prop[i].omega_c);

  // ---- 4. speed-loop margins (10) ------------------------------------------------------------
  im::OperatingPoint rated;  // rated speed, rated slip (motoring)
  rated.omega_r = motor.rated_omega_r();
  rated.omega_slip = motor.rated_slip();
  rated.rotor_flux = rotor_flux;
  // Low-speed regenerating point inside the conventional gains' unstable band: w_e = 0.3 w_r,
  // so 0 < w_e < w_c (conventional w_c is about 0.5 k w_r here).
  im::OperatingPoint regen;
  regen.omega_r = motor.rpm_to_electrical(100.0);
  regen.omega_slip = -0.7 * regen.omega_r;
  regen.rotor_flux = rotor_flux;
  const std::vector<double> w_loop = core::logspace(0.01, 1e5, 400);
  struct Row {
    const char* point;
    const im::ObserverOptions* gains;
    im::SpeedLoopAnalysis a;
  };
  std::vector<Row> rows;
  for (const im::ObserverOptions* o : {&conventional, &proposed}) {
    rows.push_back({"rated", o, im::analyze_speed_loop(motor, *o, pi, rated, w_loop)});
    rows.push_back({"100 r/min regen", o, im::analyze_speed_loop(motor, *o, pi, regen, w_loop)});
  }
  // Read the verdict from the closed-loop poles, not from the phase margin alone: L(s) has a pole at
  // s = 0 whose residue changes sign where (13) fails, so the Nyquist curve encircles -1 through its
  // arc at w -> 0 while the margin at the gain crossover still looks normal (conventional, regen).
  std::printf(
      "\nspeed loop (10): point, gains, PM (deg) at w_gc (rad/s), GM (dB), largest closed-loop Re (1/s)\n");
  for (const Row& row : rows) {
    double max_re = -INFINITY;
    for (const auto& p : row.a.closed_loop_poles) max_re = std::max(max_re, p.real());
    std::printf("  %-16s %-12s PM %7.2f at %8.2f, GM %7.2f, max Re %9.3f -> %s\n", row.point,
                im::to_string(row.gains->method).c_str(), row.a.margins.phase_margin_deg,
                row.a.margins.gain_crossover_w, row.a.margins.gain_margin_db, max_re,
                row.a.closed_loop_stable ? "stable" : "UNSTABLE");
  }

  // ---- self-checks (the smoke test) -----------------------------------------------------------
  int failures = 0;
  const auto expect = [&failures](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "CHECK FAILED: %s\n", what);
      ++failures;
    }
  };
  // (19): the proposed gains have D = 0, so w_c = 0 at every speed (to rounding).
  for (std::size_t i = 0; i < crit_speeds.size(); ++i)
    expect(std::abs(wc_prop[i].omega_c) <= 1e-9 * std::abs(wc_prop[i].omega_r),
           "proposed gains: critical frequency zero");
  // Conventional gains (12): w_c = k omega_r R_s L_r / (R_s L_r + R_r L_s), a closed form derived
  // independently of (14) (docs/errata.md, paper 002); 1e-9 relative covers the rounding of both routes.
  for (std::size_t i = 0; i < crit_speeds.size(); ++i) {
    const double expected = conventional.k * wc_conv[i].omega_r * motor.R_s * motor.L_r /
                            (motor.R_s * motor.L_r + motor.R_r * motor.L_s);
    expect(std::abs(wc_conv[i].omega_c - expected) <= 1e-9 * std::abs(expected),
           "conventional gains: w_c matches k w_r R_s L_r / (R_s L_r + R_r L_s)");
  }
  // (9) two ways: the closed form and [G(s + j w_e) + G*(s - j w_e)]/2 from G of (7).
  {
    const double w_r = motor.rpm_to_electrical(500.0);
    const im::TransferCoefficients t =
        im::transfer_coefficients(motor, w_r, im::observer_gains(motor, w_r, proposed));
    const im::RealRational g22 = im::transfer_G22(motor, t, w_r);
    const core::ComplexRational G = im::transfer_G(motor, t);
    for (double wi : w) {
      const std::complex<double> s(0.0, wi), a = g22(s), b = im::G22_by_rotation(G, w_r, s);
      expect(std::abs(a - b) <= 1e-9 * std::abs(a), "G'22 closed form (9) equals the rotated G of (7)");
    }
  }
  // Condition (13) decides the speed loop: stable at the rated point for both designs, and at the
  // regenerating point unstable with conventional gains (0 < w_e < w_c), stable with proposed ones.
  expect(rows[0].a.closed_loop_stable, "conventional gains: speed loop stable at the rated point");
  expect(!rows[1].a.closed_loop_stable,
         "conventional gains: speed loop unstable at 100 r/min, w_e = 0.3 w_r");
  expect(rows[2].a.closed_loop_stable, "proposed gains: speed loop stable at the rated point");
  expect(rows[3].a.closed_loop_stable, "proposed gains: speed loop stable at 100 r/min, w_e = 0.3 w_r");
  expect(std::isfinite(rows[2].a.margins.phase_margin_deg) && rows[2].a.margins.phase_margin_deg > 0,
         "proposed gains: a positive phase margin at the rated point");
  std::printf("\n%s\n", failures == 0 ? "all checks passed" : "SOME CHECKS FAILED");
  return failures == 0 ? 0 : 1;
}
