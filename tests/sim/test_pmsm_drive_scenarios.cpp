// The simulations of Section V of paper 001 (Figs. 7, 10, 13) as tests. Each bound is set from
// the value obstab measured (noted next to it) with a margin for compiler/libm differences; the
// margins are far from the paper's claims they check, so a broken observer fails them.
#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "obstab/pmsm/observer.hpp"
#include "obstab/sim/pmsm_drive.hpp"

using namespace obstab::sim;

namespace {
double value_at(const TimeSeries& ts, const char* column, double t) {
  return ts.at(std::min(ts.row_at_time(t), ts.rows() - 1), column);
}
// max and mean of |column - ref_column| (ref_column may be "" for 0) over [t0, t1).
struct Deviation {
  double max = 0, mean = 0;
};
Deviation deviation(const TimeSeries& ts, const char* column, const char* ref_column, double t0, double t1) {
  Deviation d;
  int n = 0;
  for (std::size_t r = ts.row_at_time(t0); r < ts.rows() && ts.at(r, "t") < t1; ++r) {
    const double v = std::abs(ts.at(r, column) - (*ref_column ? ts.at(r, ref_column) : 0.0));
    d.max = std::max(d.max, v);
    d.mean += v;
    ++n;
  }
  d.mean /= std::max(n, 1);
  return d;
}
}  // namespace

TEST_CASE(
    "flux adaptation removes a 15 % PM-flux error after the acceleration and the load step does not disturb "
    "it (Fig. 7)",
    "[sim][pmsm_drive][scenario]") {
  const TimeSeries ts = simulate_pmsm(pmsm_scenario(PmsmScenario::flux_adaptation));
  auto rel = [&](double t) { return (value_at(ts, "psi_pm_est", t) - 0.545) / 0.545; };
  CHECK(rel(0.49) == Approx(0.15).margin(1e-12));  // not adapted at standstill (g = 0)
  CHECK(std::abs(rel(0.7)) < 2e-3);                // measured 2.6e-4, 0.2 s after the speed step
  CHECK(std::abs(rel(0.99)) < 1e-3);               // measured 9e-5
  // Nominal load at 1 s: a transient deviation only (measured max 1.2 %), gone by 1.5 s.
  CHECK(deviation(ts, "psi_pm_est", "psi_pm", 1.0, 1.5).max < 0.03 * 0.545);
  CHECK(std::abs(rel(1.499)) < 1e-3);  // measured 7e-5
  // With the flux right, the torque estimate and the position are right (measured 0.010 N m and
  // 2.7e-4 rad over [1.3, 1.5] s).
  CHECK(deviation(ts, "T_e_est", "T_L", 1.3, 1.5).max < 0.1);
  CHECK(deviation(ts, "theta_m_err", "", 1.3, 1.5).max < 3e-3);
  CHECK(value_at(ts, "omega_m", 1.49) == Approx(0.5 * 2 * M_PI * 75).epsilon(1e-3));
}

TEST_CASE(
    "resistance adaptation converges after the load step and follows a 1 ohm step at zero speed (Fig. 10)",
    "[sim][pmsm_drive][scenario]") {
  const TimeSeries ts = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_adaptation));
  auto rel = [&](double t) {
    return (value_at(ts, "R_s_est", t) - value_at(ts, "R_s", t)) / value_at(ts, "R_s", t);
  };
  // No load: R_s is unobservable (k_R of (36) ~ i_q = 0), the estimate stays 15 % low.
  CHECK(rel(0.99) == Approx(-0.15).margin(1e-6));
  // "Close to the actual resistance in less than 1 s" after each event (measured -2.0 % at
  // 1.5 s, -0.30 % at 1.999 s; -2.7 % at 2.5 s and -0.40 % at 2.999 s after the +1 Ohm step).
  CHECK(std::abs(rel(1.5)) < 0.04);
  CHECK(std::abs(rel(1.999)) < 0.01);
  CHECK(rel(2.0) == Approx(-0.22).margin(0.01));  // the step: 3.58 / 4.59 - 1
  CHECK(std::abs(rel(2.5)) < 0.05);
  CHECK(std::abs(rel(2.999)) < 0.01);
  // The drive holds zero speed under nominal load (measured |omega_m| < 0.05 rad/s at the end).
  CHECK(std::abs(value_at(ts, "omega_m", 2.99)) < 0.5);
}

TEST_CASE("the demodulated error signal equals (13) times the ZOH gain of the sampled carrier",
          "[sim][pmsm_drive][scenario]") {
  // With f_s = 6 f_c the staircase carrier integrates to an HF current larger than the continuous
  // (13) by (omega_c T_s / 2) / sin(omega_c T_s / 2) = (pi / 6) / sin(pi / 6) = 1.0472. Measured
  // ratio eps / (K_eps sin 2 theta_m_err) in the quasi-steady phases after the events: 1.044 to
  // 1.058 (the filters delay eps a little against theta_m_err, which is still converging).
  const TimeSeries ts = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_adaptation));
  const double K_eps = obstab::pmsm::injection_gain(40.0, 2 * M_PI * 5000.0 / 6, 0.036, 0.051);
  for (double t : {1.3, 1.5, 2.3, 2.5}) {
    const std::size_t r = ts.row_at_time(t);
    const double ratio = ts.at(r, "eps") / (K_eps * std::sin(2 * ts.at(r, "theta_m_err")));
    CHECK(ratio == Approx(1.0472).epsilon(0.03));
  }
}

TEST_CASE(
    "with a 15 % resistance error the position error after the acceleration is smaller with adaptation (Fig. "
    "13)",
    "[sim][pmsm_drive][scenario]") {
  const TimeSeries with = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, true));
  const TimeSeries without = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, false));
  // Measured mean |theta_m_err| over [2.5, 3] s: 5.7e-4 rad with, 0.202 rad without adaptation.
  const double e_with = deviation(with, "theta_m_err", "", 2.5, 3.0).mean;
  const double e_without = deviation(without, "theta_m_err", "", 2.5, 3.0).mean;
  CHECK(e_with < 5e-3);
  CHECK(e_without > 0.1);
  CHECK(e_without > 20 * e_with);
  // Both reach 0.15 p.u. (the injection keeps the position at zero speed in both cases).
  CHECK(deviation(with, "omega_m", "omega_m_ref", 2.5, 3.0).max < 0.5);
  CHECK(deviation(without, "omega_m", "omega_m_ref", 2.5, 3.0).max < 0.5);
  // The resistance estimate has converged before the acceleration (measured 3.600 vs 3.59 Ohm).
  CHECK(value_at(with, "R_s_est", 1.999) == Approx(3.59).epsilon(0.01));
}

TEST_CASE("with a 28 % resistance error the drive loses the speed without adaptation and keeps it with",
          "[sim][pmsm_drive][scenario]") {
  // Paper: "with a 28% error in the resistance, the drive becomes unstable without the stator
  // resistance adaptation" (an experiment). obstab's simulation agrees at 28 %; its threshold
  // without adaptation is lower: stable up to 18.5 % (0.36 rad position error at 0.15 p.u.),
  // speed lost from 18.75 % on (scanned in steps of 0.25 %).
  const TimeSeries with = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, true, 1.28));
  const TimeSeries without =
      simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, false, 1.28));
  // Measured over [2.5, 3] s: max |omega_m - omega_m_ref| 185 rad/s without (0.39 p.u.; the speed
  // even reverses) against < 0.1 rad/s with adaptation; mean |theta_m_err| 0.87 rad against 4e-4.
  CHECK(deviation(without, "omega_m", "omega_m_ref", 2.5, 3.0).max > 47.0);  // > 0.1 p.u.
  CHECK(deviation(with, "omega_m", "omega_m_ref", 2.5, 3.0).max < 0.5);
  CHECK(deviation(with, "theta_m_err", "", 2.5, 3.0).mean < 5e-3);
  const TimeSeries at18 = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, false, 1.18));
  CHECK(deviation(at18, "omega_m", "omega_m_ref", 2.5, 3.0).max < 0.5);
  // (1.22 rather than the first failing 1.1875 keeps the check away from the threshold.)
  const TimeSeries at22 = simulate_pmsm(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, false, 1.22));
  CHECK(deviation(at22, "omega_m", "omega_m_ref", 2.5, 3.0).max > 47.0);
}
