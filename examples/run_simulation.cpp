// Time-domain drive simulations through the library API (include/obstab/sim/):
//  1. the sensorless PMSM drive of paper 001 with stator-resistance adaptation (Fig. 10): the
//     observer starts with R_s 15 % low, nominal load at 1 s, the actual R_s steps by +1 ohm at 2 s;
//  2. the sensorless IM drive of paper 002 at 1800 r/min (Fig. 9) with the conventional gains
//     (k = 1.3) and the proposed pole-placement gains, both started with a 10 % flux-estimate error.
// Prints a few numbers; returns 1 if they are not what the papers describe (a smoke test).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_drive.hpp"

namespace {
// RMS of a column over t >= t0.
double rms_after(const obstab::sim::TimeSeries& ts, const char* column, double t0) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t r = ts.row_at_time(t0); r < ts.rows(); ++r, ++n)
    sum += ts.at(r, column) * ts.at(r, column);
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}
}  // namespace

int main() {
  using namespace obstab::sim;

  // ---- 1. PMSM, Fig. 10 ----------------------------------------------------------------------
  // pmsm_scenario(scenario, motor, tuning) takes your own pmsm::MotorParameters and
  // pmsm::ObserverTuning; the defaults are Table I and the Section V tuning.
  PmsmSimulation pmsm = pmsm_scenario(PmsmScenario::resistance_adaptation);
  pmsm.sampling.record_every = 5;  // record at 1 kHz (the drive runs at f_s = 5 kHz)
  const TimeSeries p = simulate_pmsm(pmsm);
  std::printf("PMSM resistance adaptation (Fig. 10), R_s_est / R_s - 1:\n");
  double worst_end = 0;
  for (double t : {0.99, 1.99, 2.99}) {
    const std::size_t r = std::min(p.row_at_time(t), p.rows() - 1);
    const double error = p.at(r, "R_s_est") / p.at(r, "R_s") - 1.0;
    std::printf("  t = %.2f s: %+.4f  (R_s = %.3f ohm)\n", t, error, p.at(r, "R_s"));
    if (t > 1.0) worst_end = std::max(worst_end, std::abs(error));
  }

  // ---- 2. IM, Fig. 9 ---------------------------------------------------------------------------
  // ImDriveOptions holds the plant, the observer's own copy of the motor, the gains
  // (im::ObserverOptions) and the speed adaptation (8); im_scenario gives the Section IV set-ups.
  double rms[2] = {0, 0};
  const obstab::im::ObserverMethod methods[2] = {obstab::im::ObserverMethod::conventional,
                                                 obstab::im::ObserverMethod::proposed};
  for (int m = 0; m < 2; ++m) {
    ImDriveOptions options;
    options.observer.method = methods[m];  // conventional uses options.observer.k = 1.3
    const ImScenario scenario = im_scenario("steady-1800", options);
    const ImSimulationResult r = simulate_im_drive(options, scenario);
    rms[m] = rms_after(r.series, "current_error", 0.05);
    std::printf(
        "IM 1800 r/min, %s gains: RMS current estimation error after 0.05 s %.3g A (%s, %.0f "
        "simulated s per wall s)\n",
        obstab::im::to_string(methods[m]).c_str(), rms[m], r.message.c_str(),
        r.simulated_seconds / r.wall_seconds);
  }

  // Paper 001: "close to the actual resistance in less than 1 s" after each event;
  // paper 002: the error is markedly larger with the conventional gains at 1800 r/min.
  const bool ok = worst_end < 0.02 && rms[0] > 10.0 * rms[1];
  std::printf("%s\n", ok ? "as in the papers" : "NOT as in the papers");
  return ok ? 0 : 1;
}
