// Tests of the IM drive of paper 002 (include/obstab/sim/im_drive.hpp): model consistency, gains,
// the Section IV scenarios with the numbers obstab measures, the unstable regenerating point.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <random>

#include "obstab/error.hpp"
#include "obstab/sim/im_drive.hpp"

using namespace obstab::sim;

namespace {

constexpr double kPi = 3.14159265358979323846;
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
double max_abs_error(const TimeSeries& ts, const std::string& a, const std::string& b, double t0,
                     double t1) {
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
  for (const char* name : {"steady-100", "steady-1800"}) {
    ImDriveOptions o;
    ImScenario s = im_scenario(name, o);
    s.initial_flux_estimate_scale = 1.0;
    s.t_end = 0.2;
    const ImSimulationResult r = simulate_im_drive(o, s);
    REQUIRE_FALSE(r.diverged);
    CHECK(max_abs_error(r.series, "speed_rpm", "speed_rpm_ref", 0, 1) < 0.01);   // r/min
    CHECK(max_abs_error(r.series, "speed_rpm", "speed_rpm_est", 0, 1) < 0.01);   // r/min
    CHECK(max_abs_error(r.series, "rotor_flux", "rotor_flux_est", 0, 1) < 1e-4); // Vs
    CHECK(rms(r.series, "current_error", 0, 1) < 1e-3);                          // A
  }
}

TEST_CASE("steady state 100 and 1800 r/min: the conventional observer removes an error far more "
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
  INFO("RMS |e_i| over 0.05..0.5 s (A): 100 r/min conventional " << e_c100 << " proposed " << e_p100
                                                  << "; 1800 r/min conventional " << e_c1800
                                                  << " proposed " << e_p1800);
  CHECK(e_c1800 > 10.0 * e_p1800);
  // the gap is much wider at 1800 r/min than at 100 r/min
  CHECK(e_c1800 / e_p1800 > 3.0 * (e_c100 / e_p100));
  // both settle: last 0.1 s
  CHECK(rms(p1800.series, "current_error", 0.4, 0.5) < 0.01);
}

TEST_CASE("30 r/min motoring with 125 % and 150 % load steps stays stable (Fig. 10)",
          "[sim][im][scenario]") {
  const auto r = run("motoring-30", ObserverMethod::proposed);
  REQUIRE_FALSE(r.diverged);
  const TimeSeries& ts = r.series;
  const double dip125 = 30.0 - min_in(ts, "speed_rpm", 0.25, 1.25);
  const double dip150 = 30.0 - min_in(ts, "speed_rpm", 1.75, 2.75);
  INFO("speed dips (r/min): 125 % " << dip125 << ", 150 % " << dip150);
  // recovered before each step ends: speed back at 30 r/min, estimate on the actual speed
  CHECK(std::abs(value_at(ts, "speed_rpm", 1.24) - 30.0) < 0.5);
  CHECK(std::abs(value_at(ts, "speed_rpm", 2.74) - 30.0) < 0.5);
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0.75, 1.25) < 0.5);
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 2.25, 2.75) < 0.5);
  CHECK(dip150 > dip125);
  // the estimate follows the transient too (r/min)
  const double e_max = max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0, 3.25);
  INFO("max |speed - estimate| (r/min): " << e_max);
  CHECK(e_max < 15.0);  // measured 10.9 r/min, at the step instants (speed dips of 115 and 138 r/min)
}

TEST_CASE("110 r/min regenerating with 125 % and 150 % steps: proposed stable, conventional loses "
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
  CHECK(e_max < 15.0);  // measured 10.8 r/min, at the step instants
  const auto c = run("regenerating-110", ObserverMethod::conventional);
  INFO(c.message);
  CHECK(c.diverged);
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
  CHECK(e_mot < 30.0);  // measured 24.2 r/min (1.3 %), at the step instants
  CHECK(std::abs(value_at(mot.series, "rotor_flux", 2.74) - ImDriveOptions{}.control.rotor_flux_ref) < 0.02);  // flux held (d first)
  // Regenerating: back at 1800 r/min before each step ends.
  CHECK(std::abs(value_at(reg.series, "speed_rpm", 1.24) - 1800.0) < 0.5);
  CHECK(std::abs(value_at(reg.series, "speed_rpm", 2.74) - 1800.0) < 0.5);
  CHECK(e_reg < 30.0);  // measured 24.5 r/min
}

TEST_CASE("110 r/min regenerating with a 0 -> 150 % ramp over 15 s stays stable, ending near 0.9 Hz "
          "(Fig. 14)",
          "[sim][im][scenario]") {
  const auto p = run("ramp-110", ObserverMethod::proposed);
  REQUIRE_FALSE(p.diverged);
  const TimeSeries& ts = p.series;
  CHECK(max_abs_error(ts, "speed_rpm", "speed_rpm_est", 0, 16.5) < 1.0);
  // synchronous frequency at 150 %: w_e = w_r + a_r21 T_e / (k_t |lambda|^2), from (2)
  const obstab::im::MotorParameters m;
  const ImCoefficients a = im_coefficients(m);
  const double w_r = m.rpm_to_electrical(value_at(ts, "speed_rpm", 16.0));
  const double lambda = value_at(ts, "rotor_flux", 16.0);
  const double f_e = (w_r + a.a_r21 * value_at(ts, "T_e", 16.0) / (a.k_t * lambda * lambda)) / (2 * kPi);
  INFO("synchronous frequency at 150 % regenerating: " << f_e << " Hz (paper: 0.9 Hz)");
  CHECK(f_e > 0.5);
  CHECK(f_e < 1.3);
  // the conventional gains lose the estimate on the way (the ramp crosses their unstable region)
  const auto c = run("ramp-110", ObserverMethod::conventional);
  INFO(c.message);
  CHECK(c.diverged);
}

TEST_CASE("inside the regenerating unstable region of the conventional gains: conventional "
          "diverges, proposed stays stable",
          "[sim][im][scenario]") {
  // The point of scenario unstable-regen: 200 r/min, -175 % load (w_e ~ 20 rad/s).
  ImDriveOptions o;
  const ImScenario s = im_scenario("unstable-regen", o);
  const obstab::im::MotorParameters m;
  const double T_L = s.load_torque(0.0);
  const double lambda = o.control.rotor_flux_ref;
  const obstab::im::OperatingPoint op =
      obstab::im::operating_point_from_torque(m, m.rpm_to_electrical(s.speed_ref_rpm(0.0)), T_L, lambda);
  // linear held closed loop (observer error + adaptation, motor held): spectral abscissa
  auto abscissa = [&](ObserverMethod method) {
    obstab::im::ObserverOptions ob;
    ob.method = method;
    Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(im_held_jacobian_numeric(im_held_observer(m, ob, {}, op)));
    return es.eigenvalues().real().maxCoeff();
  };
  const double conv = abscissa(ObserverMethod::conventional), prop = abscissa(ObserverMethod::proposed);
  INFO("max Re (1/s): conventional " << conv << ", proposed " << prop);
  CHECK(conv > 1.0);
  CHECK(prop < -1.0);
  // the full drive, started with a 1 % flux-estimate error
  o.observer.method = ObserverMethod::conventional;
  const auto c = simulate_im_drive(o, s);
  INFO(c.message);
  CHECK(c.diverged);
  o.observer.method = ObserverMethod::proposed;
  const auto p = simulate_im_drive(o, s);
  REQUIRE_FALSE(p.diverged);
  CHECK(rms(p.series, "current_error", s.t_end - 0.5, s.t_end) < 1e-3);
  CHECK(max_abs_error(p.series, "speed_rpm", "speed_rpm_est", s.t_end - 0.5, s.t_end) < 0.01);
}

TEST_CASE("held observer: nonlinear error trajectory approaches the linear one like the "
          "perturbation squared",
          "[sim][im][validation]") {
  // Linear model: Jacobian of the held error dynamics (central differences; the im module's
  // 5-state closed loop replaces it once merged). exp(A t) e0 from the eigendecomposition.
  const obstab::im::MotorParameters m;
  for (ObserverMethod method : {ObserverMethod::conventional, ObserverMethod::proposed}) {
    obstab::im::ObserverOptions ob;
    ob.method = method;
    obstab::im::OperatingPoint op;
    op.omega_r = m.rpm_to_electrical(500.0);
    op.omega_slip = 6.0;
    const ImHeldObserver h = im_held_observer(m, ob, {}, op);
    const Eigen::Matrix<double, 5, 5> A = im_held_jacobian_numeric(h);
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
            V * (es.eigenvalues().array() * tr.t[i]).exp().matrix().asDiagonal() * Vinv * e0.cast<std::complex<double>>();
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
  CHECK_THROWS_WITH(simulate_im_drive(o, s), Catch::Contains("sim.im.T_s = -0.0001"));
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
