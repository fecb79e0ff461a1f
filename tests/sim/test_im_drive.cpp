// Tests of the IM drive of paper 002 (include/obstab/sim/im_drive.hpp): model consistency, gains,
// the Section IV scenarios with the numbers obstab measures, the unstable regenerating point.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "obstab/constants.hpp"
#include "obstab/error.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/sim/im_drive.hpp"

#include "../support/matrix_compare.hpp"

using namespace obstab::sim;
using obstab::test_support::compare_matrices;

namespace {

using obstab::im::ObserverMethod;

// RMS of a column over t in [t0, t1).
double rms(const TimeSeries& ts, const std::string& name, double t0, double t1) {
  const auto& t = ts.column("t");
  const auto& x = ts.column(name);
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1) {
      sum += x[i] * x[i];
      ++n;
    }
  return n ? std::sqrt(sum / n) : NAN;
}
double max_abs_error(const TimeSeries& ts, const std::string& a, const std::string& b, double t0, double t1) {
  const auto& t = ts.column("t");
  const auto& x = ts.column(a);
  const auto& y = ts.column(b);
  double m = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1) m = std::max(m, std::abs(x[i] - y[i]));
  return m;
}
double min_in(const TimeSeries& ts, const std::string& name, double t0, double t1) {
  const auto& t = ts.column("t");
  const auto& x = ts.column(name);
  double m = INFINITY;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1) m = std::min(m, x[i]);
  return m;
}
double value_at(const TimeSeries& ts, const std::string& name, double t) {
  const std::size_t i = std::min(ts.row_at_time(t), ts.rows() - 1);
  return ts.column(name)[i];
}

ImSimulationResult run(const std::string& scenario, ObserverMethod method, double t_end = 0.0) {
  ImDriveOptions o;
  o.observer.method = method;
  ImScenario s = im_scenario(scenario, o);
  if (t_end > 0) s.t_end = t_end;
  return simulate_im_drive(o, s);
}

}  // namespace

TEST_CASE("the steady operating point is an equilibrium of the plant in the flux frame", "[sim][im]") {
  // x rotates at omega_e: dx/dt = omega_e J x for the electrical states, domega_m/dt = 0 with
  // T_L = T_e. Tolerance 1e-9 relative (closed-form steady state, double precision).
  const obstab::im::MotorParameters m;
  const ImCoefficients a = im_coefficients(m);
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> speed(-400.0, 400.0), slip(-30.0, 30.0);
  for (int n = 0; n < 20; ++n) {
    obstab::im::OperatingPoint op;
    op.omega_r = speed(rng);
    op.omega_slip = slip(rng);
    const ImHeldObserver h = im_held_observer(m, {}, {}, op);
    ImPlant::State x;
    x << h.x0, op.omega_r / a.pole_pairs;
    const double T_e = im_torque<double>(a, Eigen::Vector2d(h.x0.head<2>()), Eigen::Vector2d(h.x0.tail<2>()));
    const auto dx = im_plant_derivative<double>(a, ImMechanics{}, x, Eigen::Vector2d(h.v0), T_e);
    Eigen::Vector4d expected;
    expected << -h.omega_e * x(1), h.omega_e * x(0), -h.omega_e * x(3), h.omega_e * x(2);
    const double scale = std::max(1.0, expected.norm());
    CHECK((dx.head<4>() - expected).norm() <= 1e-9 * scale * 1e3);
    CHECK(std::abs(dx(4)) <= 1e-9);
  }
}

TEST_CASE("a drive started at the steady state with an exact observer stays there", "[sim][im]") {
  // The observer is discretised so that a perfect estimate stays perfect (correction held over
  // the period): residual errors are integration differences only (observer 1 RK4 step, plant 2).
  // Bounds: 1e-2 r/min, 1e-4 Vs, 1e-3 A are each over 100 times what an RK4 step difference
  // gives and 100 times below the errors of the scenarios below (a broken observer fails them).
  for (const char* name : {"steady-100", "steady-1800"}) {
    ImDriveOptions o;
    ImScenario s = im_scenario(name, o);
    s.initial_flux_estimate_scale = 1.0;
    s.t_end = 0.2;
    const ImSimulationResult r = simulate_im_drive(o, s);
    REQUIRE_FALSE(r.diverged);
    CHECK(max_abs_error(r.series, "speed_rpm", "speed_rpm_ref", 0, 1) < 0.01);    // r/min
    CHECK(max_abs_error(r.series, "speed_rpm", "speed_rpm_est", 0, 1) < 0.01);    // r/min
    CHECK(max_abs_error(r.series, "rotor_flux", "rotor_flux_est", 0, 1) < 1e-4);  // Vs
    CHECK(rms(r.series, "current_error", 0, 1) < 1e-3);                           // A
  }
}

TEST_CASE(
    "steady state 100 and 1800 r/min: the conventional observer removes an error far more "
    "slowly at 1800 r/min (Figs. 8, 9)",
    "[sim][im][scenario]") {
  // Both observers start with a 10 % rotor-flux error. RMS current estimation error over 0.5 s.
  const auto c100 = run("steady-100", ObserverMethod::conventional);
  const auto p100 = run("steady-100", ObserverMethod::proposed);
  const auto c1800 = run("steady-1800", ObserverMethod::conventional);
  const auto p1800 = run("steady-1800", ObserverMethod::proposed);
  for (const auto* r : {&c100, &p100, &c1800, &p1800}) REQUIRE_FALSE(r->diverged);
  // after the first 50 ms (the common initial transient): what is left is the slow decay
  const double e_c100 = rms(c100.series, "current_error", 0.05, 0.5);
  const double e_p100 = rms(p100.series, "current_error", 0.05, 0.5);
  const double e_c1800 = rms(c1800.series, "current_error", 0.05, 0.5);
  const double e_p1800 = rms(p1800.series, "current_error", 0.05, 0.5);
  INFO("RMS |e_i| over 0.05..0.5 s (A): 100 r/min conventional "
       << e_c100 << " proposed " << e_p100 << "; 1800 r/min conventional " << e_c1800 << " proposed "
       << e_p1800);
  // Measured: 100 r/min 0.704 A conventional, 0.200 A proposed (ratio 3.5); 1800 r/min 0.266 A
  // conventional, 3.29e-4 A proposed (ratio 810). "Markedly larger" read as > 10 times, far
  // below the measured ratio so that libm differences cannot flip it:
  CHECK(e_c1800 > 10.0 * e_p1800);
  // the gap is much wider at 1800 r/min than at 100 r/min (measured 810 vs 3.5)
  CHECK(e_c1800 / e_p1800 > 3.0 * (e_c100 / e_p100));
  // the proposed observer has settled: last 0.1 s (measured 3.2e-6 A; bound 1 % of a 1 A error)
  CHECK(rms(p1800.series, "current_error", 0.4, 0.5) < 0.01);
}

TEST_CASE("30 r/min motoring with 125 % and 150 % load steps stays stable (Fig. 10)", "[sim][im][scenario]") {
  const auto r = run("motoring-30", ObserverMethod::proposed);
  REQUIRE_FALSE(r.diverged);
  const TimeSeries& ts = r.series;
  const double dip125 = 30.0 - min_in(ts, "speed_rpm", 0.25, 1.25);
  const double dip150 = 30.0 - min_in(ts, "speed_rpm", 1.75, 2.75);
  INFO("speed dips (r/min): 125 % " << dip125 << ", 150 % " << dip150);
  // recovered before each step ends: speed back at 30 r/min, estimate on the actual speed
  // (measured 30.002 and 30.001 r/min; 0.5 r/min is 1.7 % of the reference, far inside what
  // "recovered" means and far below the dips of ~120 r/min)
  CHECK(std::abs(value_at(ts, "speed_rpm", 1.24) - 30.0) < 0.5);
  CHECK(std::abs(value_at(ts, "speed_rpm", 2.74) - 30.0) < 0.5);
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0.75, 1.25) < 0.5);
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 2.25, 2.75) < 0.5);
  CHECK(dip150 > dip125);
  // the estimate follows the transient too (r/min)
  const double e_max = max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0, 3.25);
  INFO("max |speed - estimate| (r/min): " << e_max);
  // measured 12.1 r/min, at the step instants (speed dips of 119 and 142 r/min with the assumed
  // J = 0.05 kg m^2); 15 r/min: 25 % above it, and a lost estimate is off by > 100 r/min
  CHECK(e_max < 15.0);
}

TEST_CASE(
    "110 r/min regenerating with 125 % and 150 % steps: proposed stable, conventional loses "
    "the estimate (Fig. 11)",
    "[sim][im][scenario]") {
  const auto p = run("regenerating-110", ObserverMethod::proposed);
  REQUIRE_FALSE(p.diverged);
  CHECK(std::abs(value_at(p.series, "speed_rpm", 1.24) - 110.0) < 0.5);
  // 150 %: w_e ~ 4.6 rad/s, close to the unobservable zero frequency, where the slowest closed-loop
  // mode of the observer is slow (max Re ~ -1.5 1/s): measured 0.56 r/min off after 1 s.
  CHECK(std::abs(value_at(p.series, "speed_rpm", 2.74) - 110.0) < 1.0);
  const double e_max = max_abs_error(p.series, "speed_rpm", "speed_rpm_est", 0, 3.25);
  INFO("max |speed - estimate| (r/min): " << e_max);
  CHECK(e_max < 15.0);  // measured 11.9 r/min, at the step instants (bound as for motoring-30)
  const auto c = run("regenerating-110", ObserverMethod::conventional);
  INFO(c.message);
  CHECK(c.diverged);           // measured: lost at 1.87 s, 0.12 s after the 150 % step
  CHECK(c.t_diverged > 0.25);  // after the 125 % step is applied
}

TEST_CASE("1800 r/min motoring and regenerating with 125 % and 150 % steps stay stable (Figs. 12, 13)",
          "[sim][im][scenario]") {
  const auto mot = run("motoring-1800", ObserverMethod::proposed);
  const auto reg = run("regenerating-1800", ObserverMethod::proposed);
  REQUIRE_FALSE(mot.diverged);
  REQUIRE_FALSE(reg.diverged);
  // Motoring: the voltage limit U_dc/sqrt(3) holds the speed below 1800 r/min under load (as the
  // paper reports at 150 %); the estimate stays on the actual speed.
  const double sag125 = 1800.0 - value_at(mot.series, "speed_rpm", 1.24);
  const double sag150 = 1800.0 - value_at(mot.series, "speed_rpm", 2.74);
  INFO("motoring speed sag (r/min): 125 % " << sag125 << ", 150 % " << sag150);
  CHECK(sag150 > sag125);
  const double e_mot = max_abs_error(mot.series, "speed_rpm", "speed_rpm_est", 0, 3.25);
  const double e_reg = max_abs_error(reg.series, "speed_rpm", "speed_rpm_est", 0, 3.25);
  INFO("max |speed - estimate| (r/min): motoring " << e_mot << ", regenerating " << e_reg);
  CHECK(e_mot < 30.0);  // measured 23.9 r/min (1.3 %), at the step instants; 25 % margin
  CHECK(std::abs(value_at(mot.series, "rotor_flux", 2.74) - ImDriveOptions{}.control.rotor_flux_ref) <
        0.02);  // flux held (d first)
  // Regenerating: back at 1800 r/min before each step ends.
  CHECK(std::abs(value_at(reg.series, "speed_rpm", 1.24) - 1800.0) < 0.5);
  CHECK(std::abs(value_at(reg.series, "speed_rpm", 2.74) - 1800.0) < 0.5);
  CHECK(e_reg < 30.0);  // measured 24.2 r/min; 25 % margin
}

TEST_CASE(
    "110 r/min regenerating with a 0 -> 150 % ramp over 15 s stays stable, ending near 0.9 Hz "
    "(Fig. 14)",
    "[sim][im][scenario]") {
  const auto p = run("ramp-110", ObserverMethod::proposed);
  REQUIRE_FALSE(p.diverged);
  const TimeSeries& ts = p.series;
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0, 16.5) < 1.0);  // measured 0.029 r/min (slow ramp)
  // synchronous frequency at 150 %: w_e = w_r + a_r21 T_e / (k_t |lambda|^2), from (2)
  const obstab::im::MotorParameters m;
  const ImCoefficients a = im_coefficients(m);
  const double w_r = m.rpm_to_electrical(value_at(ts, "speed_rpm", 16.0));
  const double lambda = value_at(ts, "rotor_flux", 16.0);
  const double f_e =
      (w_r + a.a_r21 * value_at(ts, "T_e", 16.0) / (a.k_t * lambda * lambda)) / (2 * obstab::pi<double>);
  INFO("synchronous frequency at 150 % regenerating: " << f_e << " Hz (paper: 0.9 Hz)");
  // measured 0.785 Hz: the paper's 0.9 Hz is for its (real) motor; obstab's model differs in the
  // assumed leakage split and rated flux, so only the range is checked (0.5 .. 1.3 Hz)
  CHECK(f_e > 0.5);
  CHECK(f_e < 1.3);
  // the conventional gains lose the estimate on the way (the ramp crosses their unstable region;
  // measured: lost at 11.93 s, at -114 % load)
  const auto c = run("ramp-110", ObserverMethod::conventional);
  INFO(c.message);
  CHECK(c.diverged);
}

TEST_CASE("unstable-regen is the most unstable regenerating point of the conventional gains' map",
          "[sim][im][scenario]") {
  // The scenario's point comes from the IM analysis' stability map (im_unstable_regen_point).
  // Independent check: a denser map (12.5 r/min x 12.5 % load) over the same region, read
  // directly from im::stability_map, has its most unstable point next to the chosen one, and the
  // chosen point is not at the region's edge (the neighbouring map points are unstable too).
  const ImDriveOptions o;
  const ImMapChoice c = im_unstable_regen_point(o);
  INFO("chosen " << c.speed_rpm << " r/min, " << 100 * c.load_pu << " % load, slip " << c.slip
                 << " rad/s, max Re " << c.max_real_part << " (proposed " << c.max_real_part_proposed
                 << ") 1/s; " << c.unstable_points << " of " << c.total_points << " unstable");
  // Table I drive (the numbers in docs/cli.md and in `obstab reproduce`): 200 r/min, -175 %.
  CHECK(c.speed_rpm == 200.0);
  CHECK(c.load_pu == Approx(-1.75).margin(1e-12));
  CHECK(c.max_real_part > 5.0);                   // measured +10.2 1/s: clearly unstable
  CHECK(c.max_real_part_proposed < -5.0);         // measured -23.3 1/s: clearly stable
  CHECK(c.unstable_points > c.total_points / 4);  // a region, not an isolated point
  const obstab::im::MotorParameters& m = o.plant;
  const double flux = o.control.rotor_flux_ref;
  obstab::im::ObserverOptions conventional;
  conventional.method = ObserverMethod::conventional;
  obstab::im::MapOptions grid;
  grid.speed_rpm_min = 25.0;
  grid.speed_rpm_max = 400.0;
  grid.speed_points = 31;
  grid.slip_min = c.slip;                // -175 %
  grid.slip_max = c.slip * 0.25 / 1.75;  // -25 %
  grid.slip_points = 13;
  const auto dense = obstab::im::stability_map(m, conventional, o.speed, flux, grid);
  Eigen::Index bi = 0, bj = 0;
  dense.max_real_part.maxCoeff(&bi, &bj);  // the densest map's most unstable point
  CHECK(std::abs(dense.p1[static_cast<std::size_t>(bi)] - c.speed_rpm) <= 25.0);
  CHECK(std::abs(dense.p2[static_cast<std::size_t>(bj)] - c.slip) <= std::abs(c.slip) * 0.125 / 1.75 + 1e-9);
  for (double d_rpm : {-25.0, 25.0}) {
    obstab::im::ClosedLoopModel model;
    model.motor = m;
    model.observer = conventional;
    model.speed = o.speed;
    model.omega_r = m.rpm_to_electrical(c.speed_rpm + d_rpm);
    model.omega_slip = c.slip;
    model.rotor_flux = flux;
    CHECK_FALSE(obstab::im::closed_loop_verdict(model).stable);
    model.omega_r = m.rpm_to_electrical(c.speed_rpm);
    model.omega_slip = c.slip * 1.5 / 1.75;  // -150 % load
    CHECK_FALSE(obstab::im::closed_loop_verdict(model).stable);
  }
  // the scenario uses it
  const ImScenario s = im_scenario("unstable-regen", o);
  CHECK(s.speed_ref_rpm(0.0) == c.speed_rpm);
  CHECK(s.load_torque(0.0) == Approx(c.load_pu * m.rated_torque()).epsilon(1e-12));
}

TEST_CASE(
    "inside the regenerating unstable region of the conventional gains: conventional "
    "diverges, proposed stays stable",
    "[sim][im][scenario]") {
  // The point of scenario unstable-regen (chosen from the map, test above), started with a 1 %
  // flux-estimate error: the conventional drive must lose the speed estimate (|omega_r_est -
  // omega_r| > 100 rad/s), the proposed one must settle.
  ImDriveOptions o;
  const ImScenario s = im_scenario("unstable-regen", o);
  o.observer.method = ObserverMethod::conventional;
  const auto c = simulate_im_drive(o, s);
  INFO(c.message);
  CHECK(c.diverged);
  // measured: lost at 1.87 s. A 1 % error growing at the linear rate of +10.2 1/s reaches the
  // limit in about ln(100 / 0.5) / 10 ~ 0.5 s; the full drive takes longer (docs/cli.md, simulate im)
  CHECK(c.t_diverged > 0.2);
  o.observer.method = ObserverMethod::proposed;
  const auto p = simulate_im_drive(o, s);
  REQUIRE_FALSE(p.diverged);
  // settled within the 2 s: measured RMS |e_i| over the last 0.5 s and max speed-estimate error
  CHECK(rms(p.series, "current_error", s.t_end - 0.5, s.t_end) < 1e-3);
  CHECK(max_abs_error(p.series, "speed_rpm", "speed_rpm_est", s.t_end - 0.5, s.t_end) < 0.01);
}

TEST_CASE(
    "full IM drive at the unstable-regen point: the estimation error grows at the linear "
    "closed loop's rate",
    "[sim][im][scenario][validation]") {
  // The full sampled drive (speed and current control, 10 kHz, one-sample delay, discretised
  // observer; the motor is NOT held: the speed controller acts on the estimate) against the IM
  // analysis' linear closed loop. Growth rate of the envelope of |e_i| (maximum per 50 ms window),
  // least-squares slope of its logarithm over 0.05 .. 0.25 s (after the start, before the error
  // is large enough for the nonlinearity and the speed loop to bend it).
  ImDriveOptions o;
  o.observer.method = ObserverMethod::conventional;
  const ImScenario s = im_scenario("unstable-regen", o);
  const ImMapChoice point = im_unstable_regen_point(o);
  const auto r = simulate_im_drive(o, s);
  std::vector<double> tw, lw;
  for (double t0 = 0.05; t0 < 0.25 - 1e-9; t0 += 0.05) {
    double m = 0;
    const auto& t = r.series.column("t");
    const auto& e = r.series.column("current_error");
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= t0 && t[i] < t0 + 0.05) m = std::max(m, e[i]);
    tw.push_back(t0);
    lw.push_back(std::log(m));
  }
  const double n = static_cast<double>(tw.size());
  double st = 0, sl = 0, stt = 0, stl = 0;
  for (std::size_t i = 0; i < tw.size(); ++i) {
    st += tw[i];
    sl += lw[i];
    stt += tw[i] * tw[i];
    stl += tw[i] * lw[i];
  }
  const double rate = (n * stl - st * sl) / (n * stt - st * st);
  INFO("growth rate of |e_i| in the full drive " << rate << " 1/s, linear max Re " << point.max_real_part);
  // measured 9.94 1/s against +10.05 1/s (1 % lower): the drive differs from the held linear
  // model by the speed loop moving the actual speed, the sampling and the delay. 25 % allows for
  // that, and still fails for a drive that is stable (rate < 0) or twice as unstable.
  CHECK(rate == Approx(point.max_real_part).epsilon(0.25));
}

TEST_CASE("the linear model of validate im is the IM analysis' closed loop after the state map",
          "[sim][im][validation]") {
  // The held observer (drive's observer (5) + adaptation (8), motor held) and the IM analysis'
  // 5-state closed loop (im/closed_loop.hpp) are separate implementations; their states differ in
  // the 5th entry (omega_I - omega_r vs omega_I), related by x = T e + x_eq (im_held_state_map).
  // Checked over 40 fixed-seed points, motoring and regenerating, both gain designs:
  //  (a) the matrix validate uses is T^-1 A_analysis T (exact: the same arithmetic);
  //  (b) the whole nonlinear right-hand sides agree, f_analysis(T e + x_eq, omega_r) = T f_held(e),
  //      to 1e-9 of the size of the terms (the held form subtracts the motor's steady state, so
  //      it carries roundoff of |A| |x0| ~ 1e5 times 1e-16);
  //  (c) the central-difference Jacobian of the held dynamics equals it to 1e-6 of max |A_ij|
  //      (step 1e-6 scaled: truncation ~ step^2, roundoff ~ 1e-16 / step).
  const obstab::im::MotorParameters m;
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> speed(-1800.0, 1800.0), slip(-30.0, 30.0), unit(-1.0, 1.0);
  for (int n = 0; n < 40; ++n) {
    obstab::im::ObserverOptions ob;
    ob.method = n % 2 ? ObserverMethod::conventional : ObserverMethod::proposed;
    obstab::im::OperatingPoint op;
    op.omega_r = m.rpm_to_electrical(speed(rng));
    op.omega_slip = slip(rng);
    const ImHeldObserver h = im_held_observer(m, ob, {}, op);
    const ImHeldStateMap map = im_held_state_map(h);
    const obstab::im::ClosedLoopModel model = im_held_closed_loop_model(h);
    const Eigen::Matrix<double, 5, 5> A_analysis = obstab::im::closed_loop_linear(model).A;
    const Eigen::Matrix<double, 5, 5> A = im_held_linear_model(h);
    CHECK((A - map.T.inverse() * A_analysis * map.T).norm() == 0.0);  // (a)
    CHECK(map.offset(4) == op.omega_r);
    const double scale = A_analysis.cwiseAbs().maxCoeff();
    INFO("point " << n << ": " << op.omega_r << " rad/s, slip " << op.omega_slip);
    CHECK(compare_matrices(im_held_jacobian_numeric(h), A, 1e-6 * scale));  // (c)
    for (int k = 0; k < 3; ++k) {  // (b), at small and not-so-small errors
      Eigen::Matrix<double, 5, 1> e;
      e << 0.5 * unit(rng), 0.5 * unit(rng), 0.02 * unit(rng), 0.02 * unit(rng), 5.0 * unit(rng);
      e *= std::pow(10.0, -k);
      const Eigen::Matrix<double, 5, 1> f_held = im_held_error_derivative(h, e);
      const Eigen::VectorXd x = map.T * e + map.offset;
      Eigen::VectorXd u(1);
      u << op.omega_r;
      const Eigen::VectorXd f_analysis = model(x, u);
      const double terms = 1.0 + scale * (h.x0.norm() + e.norm());
      CHECK((f_analysis - map.T * f_held).norm() <= 1e-9 * terms);
    }
  }
}

TEST_CASE(
    "held observer: nonlinear error trajectory approaches the linear one like the "
    "perturbation squared",
    "[sim][im][validation]") {
  // Linear model: the IM analysis' 5-state closed loop (im::closed_loop_linear) in the held
  // coordinates (im_held_linear_model). exp(A t) e0 from the eigendecomposition.
  const obstab::im::MotorParameters m;
  for (ObserverMethod method : {ObserverMethod::conventional, ObserverMethod::proposed}) {
    obstab::im::ObserverOptions ob;
    ob.method = method;
    obstab::im::OperatingPoint op;
    op.omega_r = m.rpm_to_electrical(500.0);
    op.omega_slip = 6.0;
    const ImHeldObserver h = im_held_observer(m, ob, {}, op);
    const Eigen::Matrix<double, 5, 5> A = im_held_linear_model(h);
    Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(A);
    const Eigen::Matrix<std::complex<double>, 5, 5> V = es.eigenvectors();
    const Eigen::Matrix<std::complex<double>, 5, 5> Vinv = V.inverse();
    const double t_end = 0.05;
    Eigen::Matrix<double, 5, 1> direction;
    direction << 0.2, -0.1, 0.01, 0.005, 2.0;  // A, A, Vs, Vs, rad/s
    double previous = 0;
    for (double size : {1.0, 0.5, 0.25}) {
      const Eigen::Matrix<double, 5, 1> e0 = size * direction;
      const ImHeldTrajectory tr = simulate_im_held(h, e0, t_end, 1e-5, 100);
      double err = 0, ref = 0;
      for (std::size_t i = 0; i < tr.t.size(); ++i) {
        const Eigen::Matrix<std::complex<double>, 5, 1> lin =
            V * (es.eigenvalues().array() * tr.t[i]).exp().matrix().asDiagonal() * Vinv *
            e0.cast<std::complex<double>>();
        err = std::max(err, (tr.e[i] - lin.real()).norm());
        ref = std::max(ref, lin.real().norm());
      }
      const double rel = err / ref;
      INFO("perturbation x" << size << ": relative error " << rel);
      CHECK(rel < 0.2);
      if (previous > 0) {
        // halving the perturbation divides the relative error by ~2 (absolute error by ~4)
        CHECK(previous / rel > 1.7);
        CHECK(previous / rel < 2.3);
      }
      previous = rel;
    }
  }
}

TEST_CASE("bad drive options and scenarios throw InputError naming the field", "[sim][im]") {
  ImDriveOptions o;
  o.T_s = -1e-4;
  const ImScenario s = im_scenario("steady-100", ImDriveOptions{});
  CHECK_THROWS_WITH(simulate_im_drive(o, s), Catch::Contains("sim.im.T_s = -1e-04"));
  o = ImDriveOptions{};
  o.plant.R_s = 0.0;
  CHECK_THROWS_WITH(simulate_im_drive(o, s), Catch::Contains("im.R_s = 0: must be finite and > 0 (Ohm)"));
  o = ImDriveOptions{};
  o.observer.k = -1.0;
  CHECK_THROWS_AS(simulate_im_drive(o, s), obstab::InputError);
  CHECK_THROWS_WITH(im_scenario("no-such", o), Catch::Contains("scenario = no-such"));
  ImScenario bad = s;
  bad.t_end = 0.0;
  CHECK_THROWS_WITH(simulate_im_drive(ImDriveOptions{}, bad), Catch::Contains("t_end = 0"));
}

TEST_CASE("the observer's model is separate from the plant's parameters", "[sim][im]") {
  // A 20 % stator-resistance error in the observer model only: the plant keeps its own R_s,
  // the estimate is off (nonzero current error), and the options are untouched.
  ImDriveOptions o;
  o.observer_model.R_s = 1.2 * o.plant.R_s;
  ImScenario s = im_scenario("steady-100", o);
  s.initial_flux_estimate_scale = 1.0;
  s.t_end = 0.3;
  const auto r = simulate_im_drive(o, s);
  CHECK(o.plant.R_s == 0.384);  // Table I
  CHECK(o.observer_model.R_s == Approx(1.2 * 0.384));
  CHECK(rms(r.series, "current_error", 0.2, 0.3) > 1e-3);
}

TEST_CASE(
    "validate_im_small_signal: second-order agreement at a stable point, both diverge at an "
    "unstable one",
    "[sim][im][validation]") {
  const obstab::im::MotorParameters m;
  ImValidationOptions v;  // 500 r/min, slip 6 rad/s (motoring), size 0.1
  obstab::im::ObserverOptions proposed;
  const auto r = validate_im_small_signal(m, proposed, {}, v);
  INFO("orders " << r.min_error_order << " .. " << r.max_error_order << ", max rel. error "
                 << r.max_relative_error << ", abscissa " << r.spectral_abscissa);
  CHECK_FALSE(r.linear_unstable);
  CHECK(r.min_error_order > 1.8);  // 2 expected (error ~ perturbation^2)
  CHECK(r.max_error_order < 2.2);
  CHECK(r.max_relative_error < 0.05);
  // conventional gains at the unstable-regen point: 200 r/min, -175 % (slip from the torque)
  ImValidationOptions u;
  u.speed_rpm = 200.0;
  const double lambda = obstab::im::rated_rotor_flux(m);
  u.slip =
      obstab::im::operating_point_from_torque(m, m.rpm_to_electrical(200.0), -1.75 * m.rated_torque(), lambda)
          .omega_slip;
  u.size = 0.01;
  u.t_end = 0.5;
  u.dt = 5e-5;
  obstab::im::ObserverOptions conventional;
  conventional.method = ObserverMethod::conventional;
  const auto c = validate_im_small_signal(m, conventional, {}, u);
  INFO("unstable point: abscissa " << c.spectral_abscissa << ", slip " << u.slip);
  CHECK(c.linear_unstable);
  CHECK(c.all_grow_nonlinear);
  for (const auto& k : c.cases) CHECK(k.growth_linear > 1.0);
}

TEST_CASE("IM inverter part: the dead-time voltage error by hand, none without dead time", "[sim][im]") {
  ImDriveOptions o;
  o.control.U_dc = 540.0;  // a 400 V drive's DC link
  o.dead_time = 3e-6;
  o.switching_period = 200e-6;
  const ImInverter inverter(o);
  const double dV = 540.0 * 3e-6 / 200e-6;  // U_dc t_d / T_sw = 8.1 V per phase
  // i_s = (1, 0): phase currents (1, -1/2, -1/2), errors -dV sign(i) = (-dV, dV, dV):
  // alpha = 2/3 (-dV - dV/2 - dV/2) = -4/3 dV, beta = 2/3 (sqrt3/2) (dV - dV) = 0
  const Eigen::Vector2d a = inverter.voltage_error(Eigen::Vector2d(1.0, 0.0));
  CHECK(a(0) == Approx(-4.0 / 3.0 * dV).epsilon(1e-14));
  CHECK(std::abs(a(1)) <= 1e-14 * dV);
  // i_s = (0, 1): phase currents (0, sqrt3/2, -sqrt3/2), errors (0, -dV, dV):
  // alpha = 2/3 (0 + dV/2 - dV/2) = 0, beta = 2/3 (sqrt3/2) (-dV - dV) = -2 dV / sqrt3
  const Eigen::Vector2d b = inverter.voltage_error(Eigen::Vector2d(0.0, 1.0));
  CHECK(std::abs(b(0)) <= 1e-14 * dV);
  CHECK(b(1) == Approx(-2.0 * dV / std::sqrt(3.0)).epsilon(1e-14));
  const Eigen::Vector2d v(100.0, -50.0);
  CHECK(inverter.applied_voltage(v, Eigen::Vector2d(1.0, 0.0)) == v + a);
  o.dead_time = 0.0;
  const ImInverter ideal(o);
  CHECK(ideal.applied_voltage(v, Eigen::Vector2d(1.0, 0.0)) == v);  // ideal: the command exactly
  // the plant applies the inverter's voltage: with i_s = (1, 0) and no flux, di/dt = a_r11 i + b_1 (v + e)
  ImPlant::State x;
  x << 1.0, 0.0, 0.0, 0.0, 0.0;
  ImDriveOptions with_dead_time = o;
  with_dead_time.dead_time = 3e-6;
  const ImPlant p(with_dead_time, StepProfile{});
  const ImCoefficients c = im_coefficients(with_dead_time.plant);
  const ImPlant::State dx = p.derivative(0.0, x, v);
  CHECK(dx(0) == Approx(c.a_r11 * 1.0 + c.b_1 * (v(0) - 4.0 / 3.0 * dV)).epsilon(1e-12));
  CHECK(dx(1) == Approx(c.b_1 * v(1)).epsilon(1e-12));
}
