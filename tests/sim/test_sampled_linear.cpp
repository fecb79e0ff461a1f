// Tests of the sampled-data linearization of the drives (include/obstab/sim/sampled_linear.hpp):
// eigenvalue conversion by hand, the fixed point, the central differences, the discrete model
// against the time-domain drive (accuracy target (a)), and the convergence of the equivalent
// s-plane eigenvalues to the continuous models as T_s -> 0 (target (b)).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "../support/motors.hpp"
#include "obstab/constants.hpp"
#include "obstab/error.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/sim/sampled_linear.hpp"

using namespace obstab::sim;
using obstab::test_support::im_2k2;
using obstab::test_support::im_30k;
using obstab::test_support::large_spmsm;
using obstab::test_support::small_ipmsm;

namespace {

// The drive of an induction motor in the paper drive's ratios (sim.im.* derived keys).
ImDriveOptions im_drive(const obstab::im::MotorParameters& m, double J) {
  ImDriveOptions o;
  o.plant = o.observer_model = m;
  o.mechanics.J = J;
  o.control.rotor_flux_ref = obstab::im::rated_rotor_flux(m);
  o.control.current_max = 40.0 * m.I_N / 14.1;
  o.control.U_dc = 311.0 * m.U_N / 220.0;
  return o;
}

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  return {e.data(), e.data() + e.size()};
}

// (38) of the drive's set-up at its speed and current.
Eigen::MatrixXd continuous_38(const PmsmSimulation& sim, double current_pu) {
  obstab::pmsm::AnalysisSetup setup;
  setup.motor = sim.plant.motor;
  setup.tuning = sim.controller.tuning;
  setup.current_pu = current_pu;
  const auto base = obstab::pmsm::base_values(sim.plant.motor);
  return obstab::pmsm::ClosedLoopBuilder(setup)(sim.plant.imposed_speed(0.0) / base.omega_B);
}

// Largest distance from an eigenvalue of the continuous model to the nearest equivalent s of
// the sampled one, relative to the eigenvalue's magnitude.
double eigenvalue_gap(const std::vector<std::complex<double>>& continuous,
                      const std::vector<std::complex<double>>& s) {
  double gap = 0;
  for (const auto& l : continuous) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& e : s) nearest = std::min(nearest, std::abs(e - l));
    gap = std::max(gap, nearest / std::abs(l));
  }
  return gap;
}

// Scaled max norm of D^-1 M D (D = the state scales): Jacobian entries per unit.
double scaled_max(const SampledPeriodMap& map, const Eigen::MatrixXd& M) {
  double m = 0;
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      m = std::max(m, std::abs(M(i, j)) * map.state_scales()[j] / map.state_scales()[i]);
  return m;
}

struct Discrepancy {
  double psi = 0, theta = 0;        // sampled model: max |measured - Phi^n dx0| / max |Phi^n dx0|
  double psi_38 = 0, theta_38 = 0;  // the same against exp(A t) x0 of (38)
  double start_distance = 0;        // ||state of the unperturbed drive - x*||_s at the step
};

// Measured like `validate` and test_pmsm_validation's full-drive test: two identical drives of
// `sim` (public API; from standstill and run for `settle` s, whole carrier periods; or, with
// from_fixed_point, started at x*), then the PM-flux estimate of b lowered by delta psi_pm (public
// setter). The responses b - a of psi_pm_err and theta_m_err over `horizon` s, at every carrier
// period, against Phi^n dx0 of the sampled model and against exp(A n M T_s) x0 of (38).
Discrepancy pmsm_discrepancy(const PmsmPeriodMap& map, const SampledLinearization& r, double delta,
                             bool from_fixed_point = false, double settle = 0.5, double horizon = 0.2) {
  const PmsmSimulation& sim = map.simulation();
  PmsmPlant plant_a(sim.plant), plant_b(sim.plant);
  PmsmController ctrl_a(sim.controller), ctrl_b(sim.controller);
  PmsmPlant::State x0 = plant_a.initial_state();
  Eigen::Vector2d u0 = Eigen::Vector2d::Zero();
  if (from_fixed_point) {
    u0 = map.load(r.fixed_point, 0.3, x0, ctrl_a);
    map.load(r.fixed_point, 0.3, x0, ctrl_b);
  }
  SampledDrive<PmsmPlant, PmsmController> a(plant_a, ctrl_a, x0, u0, sim.sampling);
  SampledDrive<PmsmPlant, PmsmController> b(plant_b, ctrl_b, x0, u0, sim.sampling);
  const int M = r.period_samples;
  const double T_s = sim.sampling.sampling_period;
  const long k0 = from_fixed_point ? 0 : static_cast<long>(std::ceil(settle / T_s / M)) * M;
  for (long k = 0; k < k0; ++k) {
    a.step();
    b.step();
  }
  Discrepancy d;
  d.start_distance = map.scaled_norm(map.state(a.state(), ctrl_a) - r.fixed_point);
  const double psi_pm = sim.plant.motor.psi_pm;
  ctrl_b.set_psi_pm_est(ctrl_b.signals().psi_pm_est - delta * psi_pm);
  Eigen::VectorXd x = map.state(b.state(), ctrl_b) - map.state(a.state(), ctrl_a);
  const int i_psi = map.index("psi_pm_est"), i_th = map.index("theta_m_err");
  REQUIRE(i_psi >= 0);
  const auto base = obstab::pmsm::base_values(sim.plant.motor);
  const Eigen::MatrixXd A = continuous_38(sim, plant_a.current(a.state()).norm() / base.I_B);
  const Eigen::MatrixXd Phi38 = (A * (M * T_s)).exp();
  Eigen::VectorXd x38 = Eigen::VectorXd::Zero(5);
  x38(4) = delta * psi_pm;  // psi_pm_err = psi_pm - psi_pm_est
  double max_psi = 0, max_th = 0, max38_psi = 0, max38_th = 0;
  const long periods = static_cast<long>(std::ceil(horizon / (M * T_s)));
  for (long n = 0; n <= periods; ++n) {
    // psi_pm_err and theta_m_err of b minus a at the period boundary (the values of that sample)
    const Eigen::VectorXd xa = map.state(a.state(), ctrl_a), xb = map.state(b.state(), ctrl_b);
    const double psi_err = -(xb(i_psi) - xa(i_psi)), theta_err = xb(i_th) - xa(i_th);
    d.psi = std::max(d.psi, std::abs(psi_err + x(i_psi)));
    d.theta = std::max(d.theta, std::abs(theta_err - x(i_th)));
    max_psi = std::max(max_psi, std::abs(x(i_psi)));
    max_th = std::max(max_th, std::abs(x(i_th)));
    d.psi_38 = std::max(d.psi_38, std::abs(psi_err - x38(4)));
    d.theta_38 = std::max(d.theta_38, std::abs(theta_err - x38(2)));
    max38_psi = std::max(max38_psi, std::abs(x38(4)));
    max38_th = std::max(max38_th, std::abs(x38(2)));
    x = r.Phi * x;
    x38 = Phi38 * x38;
    for (int k = 0; k < M; ++k) {
      a.step();
      b.step();
    }
  }
  d.psi /= max_psi;
  d.theta /= max_th;
  d.psi_38 /= max38_psi;
  d.theta_38 /= max38_th;
  return d;
}

// The IM drive's response to a step of the actual rotor flux (delta x the flux scale, along
// the d axis of the estimated frame) of drive b against Phi^n dx0: max_n ||x_b - x_a - Phi^n dx0||_s
// relative to max_n ||Phi^n dx0||_s, over `horizon` s. Both drives start at x* (ImPeriodMap::load)
// and run as SampledDrive with the mechanics (a map with the speed not held).
double im_discrepancy(const ImPeriodMap& map, const SampledLinearization& r, double delta, double horizon) {
  ImPlant plant_a = map.plant(), plant_b = map.plant();
  ImSensorlessController ctrl_a = map.settled_controller(), ctrl_b = map.settled_controller();
  ImPlant::State xa0, xb0;
  const Eigen::Vector2d v0 = map.load(r.fixed_point, 1.0, xa0, ctrl_a);
  map.load(r.fixed_point, 1.0, xb0, ctrl_b);
  SampledDriveOptions sampling;
  sampling.sampling_period = map.options().T_s;
  sampling.substeps = map.options().plant_substeps;
  sampling.computational_delay = map.options().control.computational_delay;
  SampledDrive<ImPlant, ImSensorlessController> a(plant_a, ctrl_a, xa0, v0, sampling);
  SampledDrive<ImPlant, ImSensorlessController> b(plant_b, ctrl_b, xb0, v0, sampling);
  const double scale = map.state_scales()[map.index("lambda_d")];
  // the flux step along the estimated d axis at angle 1 rad
  b.state()(2) += delta * scale * std::cos(1.0);
  b.state()(3) += delta * scale * std::sin(1.0);
  Eigen::VectorXd x = map.state(b.state(), ctrl_b) - map.state(a.state(), ctrl_a);
  double err = 0, peak = 0;
  const long n_end = static_cast<long>(std::ceil(horizon / map.options().T_s));
  for (long n = 0; n <= n_end; ++n) {
    const Eigen::VectorXd dx = map.state(b.state(), ctrl_b) - map.state(a.state(), ctrl_a);
    err = std::max(err, map.scaled_norm(dx - x));
    peak = std::max(peak, map.scaled_norm(x));
    x = r.Phi * x;
    a.step();
    b.step();
  }
  return err / peak;
}

}  // namespace

TEST_CASE("sampled eigenvalues: z and s = ln(z) / (M T_s) by hand", "[sim][sampled]") {
  SampledLinearization r;
  r.period_samples = 6;
  r.sampling_period = 200e-6;  // M T_s = 1.2 ms
  r.Phi = Eigen::MatrixXd::Zero(5, 5);
  r.Phi(0, 0) = 0.5;
  const double a = 0.3, m = 0.8;  // 0.8 e^{+-0.3 j}
  r.Phi(1, 1) = r.Phi(2, 2) = m * std::cos(a);
  r.Phi(1, 2) = -m * std::sin(a);
  r.Phi(2, 1) = m * std::sin(a);
  r.Phi(3, 3) = 1.2;
  r.Phi(4, 4) = 0.0;
  sampled_eigenvalues(r);
  REQUIRE(r.z.size() == 5);
  // by |z| descending: 1.2, 0.8 e^{+0.3 j}, 0.8 e^{-0.3 j}, 0.5, 0
  CHECK(r.z[0].real() == Approx(1.2));
  CHECK(std::abs(r.z[1]) == Approx(0.8));
  CHECK(r.z[1].imag() > 0);
  CHECK(r.z[3].real() == Approx(0.5));
  // ln 1.2 / 1.2e-3 = 0.1823216 / 1.2e-3 = 151.9347 1/s
  CHECK(r.s[0].real() == Approx(151.9347).epsilon(1e-6));
  // ln 0.8 / 1.2e-3 = -0.2231436 / 1.2e-3 = -185.9530; 0.3 / 1.2e-3 = 250 rad/s
  CHECK(r.s[1].real() == Approx(-185.9530).epsilon(1e-6));
  CHECK(r.s[1].imag() == Approx(250.0).epsilon(1e-9));
  CHECK(r.s[2].imag() == Approx(-250.0).epsilon(1e-9));
  // ln 0.5 / 1.2e-3 = -0.6931472 / 1.2e-3 = -577.6227
  CHECK(r.s[3].real() == Approx(-577.6227).epsilon(1e-6));
  CHECK(std::isinf(r.s[4].real()));
  CHECK(r.s[4].real() < 0);
  CHECK(r.spectral_radius == Approx(1.2));
  CHECK_FALSE(r.stable);
  r.Phi(3, 3) = 0.9;
  sampled_eigenvalues(r);
  CHECK(r.spectral_radius == Approx(0.9));
  CHECK(r.stable);
}

TEST_CASE("sampled PMSM drive: the settled drive is the fixed point of the period map, Newton finds it",
          "[sim][sampled]") {
  const PmsmSimulation sim = pmsm_sampled_setup({}, {}, 0.5, 1.0, 1);
  const PmsmPeriodMap settled(sim, 0.5);
  CHECK(settled.period_samples() == 6);  // carrier 833 Hz = 5 kHz / 6
  const SampledLinearization r = settled.linearize({});
  CHECK(r.converged);
  // measured 7.9e-14: the drive itself settles to roundoff in 0.5 s
  CHECK(r.fixed_point_residual < 1e-10);
  CHECK(r.state_names.size() == 28);
  // above omega_Delta (0.13 p.u.) R_s_est is not adapted: held, like the imposed speed and the
  // speed integrator under torque control
  CHECK(r.held_states == std::vector<std::string>{"omega_m", "R_s_est", "x_speed"});
  // From 20 ms of settling (far from steady: the adaptation has not converged) Newton reaches the
  // same fixed point.
  const PmsmPeriodMap early(sim, 0.02);
  CHECK(early.scaled_norm(early.settled_state() - early(early.settled_state())) > 1e-6);
  SampledLinearOptions o;
  o.settle_time = 0.02;
  const SampledLinearization n = early.linearize(o);
  CHECK(n.converged);
  CHECK(n.newton_iterations >= 1);
  CHECK(settled.scaled_norm(n.fixed_point - r.fixed_point) < 1e-8);
  CHECK(scaled_max(settled, n.Phi - r.Phi) < 1e-5);
  // Below omega_Delta the injection's PI and (19) act: R_s_est is a state.
  const PmsmPeriodMap slow(pmsm_sampled_setup({}, {}, 0.05, 1.0, 1), 0.5);
  CHECK(slow.index("R_s_est") >= 0);
  CHECK(std::find(slow.held_states().begin(), slow.held_states().end(), "R_s_est") ==
        slow.held_states().end());
}

TEST_CASE("sampled PMSM drive: central differences with a halved step change Phi by O(h^2)",
          "[sim][sampled]") {
  const PmsmSimulation sim = pmsm_sampled_setup({}, {}, 0.5, 1.0, 1);
  const PmsmPeriodMap map(sim, 0.5);
  const Eigen::VectorXd x = map.linearize({}).fixed_point;
  const Eigen::MatrixXd J1 = map.jacobian(x, 4e-3), J2 = map.jacobian(x, 2e-3), J3 = map.jacobian(x, 1e-3);
  const double d12 = scaled_max(map, J1 - J2), d23 = scaled_max(map, J2 - J3);
  INFO("differences " << d12 << " " << d23);
  // central differences: error c h^2 + O(h^4), so the differences shrink by 4 per halving
  // (measured 6.19e-6 and 1.55e-6 per unit)
  CHECK(d12 / d23 == Approx(4.0).epsilon(0.15));
  CHECK(d12 > 1e-9);  // not roundoff: the map is curved at this step
}

TEST_CASE(
    "sampled PMSM drive: Phi^n dx0 predicts the drive's response to a PM-flux estimate step within 0.5 %",
    "[sim][sampled]") {
  // Accuracy target (a), measured as test_pmsm_validation's full-drive test (there: (38) off by
  // 0.6 % / 2.6 % at 0.5 p.u., 0.5 % / 5.4 % at 1 p.u.). Measured here (psi_pm_err, theta_m_err):
  //   0.5 p.u.: sampled 0.014 % / 0.095 % at delta 0.2 %, 0.0069 % / 0.047 % at 0.1 %;
  //             (38) 0.65 % / 2.5 %
  //   1.0 p.u.: sampled 0.008 % / 0.098 % at 0.2 %, 0.0040 % / 0.049 % at 0.1 %; (38) 0.52 % / 5.2 %
  // The sampled model's discrepancy halves with delta: it is the nonlinearity (trajectory error
  // order 2 in the perturbation), no longer the discretisation.
  for (double speed : {0.5, 1.0}) {
    const PmsmPeriodMap map(pmsm_sampled_setup({}, {}, speed, 1.0, 1), 0.5);
    const SampledLinearization r = map.linearize({});
    REQUIRE(r.converged);
    const Discrepancy d = pmsm_discrepancy(map, r, 0.002);
    const Discrepancy h = pmsm_discrepancy(map, r, 0.001);
    INFO("speed " << speed << ": sampled " << d.psi << " " << d.theta << ", (38) " << d.psi_38 << " "
                  << d.theta_38 << ", half " << h.psi << " " << h.theta << ", start " << d.start_distance);
    CHECK(d.start_distance < 1e-4);  // the drive from standstill has settled at x*
    CHECK(d.psi < 0.005);
    CHECK(d.theta < 0.005);
    // error order log2(e(delta) / e(delta / 2)) with e = relative error x delta
    CHECK(std::log2(2.0 * d.theta / h.theta) == Approx(2.0).margin(0.15));
    CHECK(std::log2(2.0 * d.psi / h.psi) == Approx(2.0).margin(0.15));
    // (38) is off by the discretisation at the same points
    CHECK(d.theta_38 > (speed < 0.75 ? 0.02 : 0.045));
    CHECK(d.theta < 0.1 * d.theta_38);
  }
}

TEST_CASE("sampled PMSM drive: the equivalent s-plane eigenvalues converge to (38) as T_s -> 0, order 1",
          "[sim][sampled]") {
  // Target (b). (38)'s five eigenvalues against the nearest s = ln(z) / (M T_s) of the sampled
  // model (28 states: the others are the current control's -R_s/L_d, -R_s/L_q modes, the
  // band-pass filters and moving averages, far left). Measured relative gaps at 5, 10, 20, 40 kHz:
  // 0.072, 0.035, 0.017, 0.0087: halved per halving of T_s (forward-Euler observer, delay
  // compensation to first order).
  std::vector<double> gaps;
  for (double f_s : {5000.0, 10000.0, 20000.0, 40000.0}) {
    const PmsmSimulation sim = pmsm_sampled_setup({}, {}, 0.5, 1.0, 1, f_s);
    const SampledLinearization r = linearize_pmsm_sampled(sim);
    REQUIRE(r.converged);
    CHECK(r.stable);
    gaps.push_back(eigenvalue_gap(eigenvalues(continuous_38(sim, 1.0)), r.s));
  }
  INFO("gaps " << gaps[0] << " " << gaps[1] << " " << gaps[2] << " " << gaps[3]);
  for (std::size_t i = 0; i + 1 < gaps.size(); ++i)
    CHECK(std::log2(gaps[i] / gaps[i + 1]) == Approx(1.0).margin(0.15));
  CHECK(gaps.back() < 0.02);
}

TEST_CASE("sampled PMSM drive, non-paper motors: fixed point, prediction within 0.5 %, convergence to (38)",
          "[sim][sampled]") {
  // small IPMSM with the injection; large surface PMSM without (L_d = L_q: no saliency to inject
  // on). Both at 0.5 p.u. and rated current, the drives started at x*. Measured at 5 kHz
  // (psi_pm_err, theta_m_err): IPMSM sampled 0.006 % / 0.087 %, (38) 1.3 % / 6.1 %; SPMSM 0.002 % /
  // 0.051 %, (38) 0.42 % / 2.4 %. Eigenvalue gaps to (38) at 5, 10, 20, 40 kHz: IPMSM 0.26, 0.084,
  // 0.037, 0.017 (order 1 from 10 kHz on: omega_m T_s = 0.063 rad at 5 kHz); SPMSM 0.047, 0.022,
  // 0.011, 0.0053.
  for (int motor = 0; motor < 2; ++motor) {
    const obstab::pmsm::MotorParameters m = motor == 0 ? small_ipmsm() : large_spmsm();
    std::vector<double> gaps;
    for (double f_s : {5000.0, 10000.0, 20000.0, 40000.0}) {
      const PmsmSimulation sim = pmsm_sampled_setup(m, {}, 0.5, 1.0, 1, f_s);
      CHECK(sim.controller.control.injection == (motor == 0));
      const PmsmPeriodMap map(sim, 0.3);
      const SampledLinearization r = map.linearize({});
      INFO("motor " << motor << " f_s " << f_s << " residual " << r.fixed_point_residual << " radius "
                    << r.spectral_radius);
      REQUIRE(r.converged);
      gaps.push_back(eigenvalue_gap(eigenvalues(continuous_38(sim, 1.0)), r.s));
      if (f_s == 5000.0) {
        const Discrepancy d = pmsm_discrepancy(map, r, 0.002, true);
        INFO("sampled " << d.psi << " " << d.theta << ", (38) " << d.psi_38 << " " << d.theta_38);
        CHECK(d.start_distance < 1e-12);
        CHECK(d.psi < 0.005);
        CHECK(d.theta < 0.005);
      }
    }
    INFO("motor " << motor << " gaps " << gaps[0] << " " << gaps[1] << " " << gaps[2] << " " << gaps[3]);
    for (std::size_t i = 0; i + 1 < gaps.size(); ++i) CHECK(gaps[i + 1] < gaps[i]);
    CHECK(std::log2(gaps[2] / gaps[3]) == Approx(1.0).margin(0.15));
  }
}

TEST_CASE("sampled IM drive: fixed point, Phi^n dx0 against the drive, convergence to the IM closed loop",
          "[sim][sampled][im]") {
  // Table I drive at 1800 r/min and half load, with the mechanics and the speed controller
  ImDriveOptions o;
  const double T_half = 0.5 * o.plant.rated_torque();
  const ImPeriodMap map(o, 1800.0, T_half, 0.5);
  const SampledLinearization r = map.linearize({});
  REQUIRE(r.converged);
  CHECK(r.period_samples == 1);
  CHECK(r.state_names.size() == 14);
  CHECK(r.stable);
  // target (a): a 0.2 % rotor-flux step, the whole state over 50 ms; measured 0.30 % (0.15 % at
  // 0.1 %: error order 2, the nonlinearity)
  const double e1 = im_discrepancy(map, r, 0.002, 0.05), e2 = im_discrepancy(map, r, 0.001, 0.05);
  INFO("relative errors " << e1 << " " << e2);
  CHECK(e1 < 0.005);
  CHECK(std::log2(2.0 * e1 / e2) == Approx(2.0).margin(0.2));
  // target (b): speed held (as the IM analysis), the five eigenvalues of the analysis' closed
  // loop against the nearest s at 10, 20, 40 kHz; measured gaps 0.032, 0.016, 0.0081
  std::vector<double> gaps;
  for (double T_s : {100e-6, 50e-6, 25e-6}) {
    ImDriveOptions q = o;
    q.T_s = T_s;
    const SampledLinearization h = linearize_im_sampled(q, 1800.0, T_half, {}, true);
    REQUIRE(h.converged);
    CHECK(h.held_states == std::vector<std::string>{"omega_m", "x_speed"});
    const obstab::im::OperatingPoint op =
        obstab::im::operating_point_from_torque(q.plant,
                                                1800.0 * 2.0 * obstab::pi<double> / 60.0 *
                                                    q.plant.pole_pairs(),
                                                T_half, q.control.rotor_flux_ref);
    const Eigen::Matrix<double, 5, 5> A =
        im_held_linear_model(im_held_observer(q.plant, q.observer, q.speed, op));
    gaps.push_back(eigenvalue_gap(eigenvalues(A), h.s));
  }
  INFO("gaps " << gaps[0] << " " << gaps[1] << " " << gaps[2]);
  for (std::size_t i = 0; i + 1 < gaps.size(); ++i)
    CHECK(std::log2(gaps[i] / gaps[i + 1]) == Approx(1.0).margin(0.15));
}

TEST_CASE("sampled IM drive: the unstable regenerating point of the conventional gains is unstable in z too",
          "[sim][sampled][im]") {
  // The point of scenario unstable-regen (test_im_drive: the full drive's error grows at 9.94 1/s,
  // the continuous analysis says +10.05 1/s). Newton finds the unstable fixed point from a short
  // settling; the sampled verdict: |z| > 1 with Re s near the continuous growth rate. The
  // proposed gains at the same point: |z| < 1.
  ImDriveOptions o;
  o.observer.method = obstab::im::ObserverMethod::conventional;
  const ImMapChoice point = im_unstable_regen_point(o);
  const double T_L = point.load_pu * o.plant.rated_torque();
  SampledLinearOptions lo;
  lo.settle_time = 0.05;
  const SampledLinearization c = linearize_im_sampled(o, point.speed_rpm, T_L, lo);
  REQUIRE(c.converged);
  CHECK_FALSE(c.stable);
  CHECK(c.s.front().real() == Approx(point.max_real_part).epsilon(0.1));
  o.observer.method = obstab::im::ObserverMethod::proposed;
  const SampledLinearization p = linearize_im_sampled(o, point.speed_rpm, T_L, lo);
  REQUIRE(p.converged);
  CHECK(p.stable);
}

TEST_CASE("sampled IM drive, non-paper motors: fixed point and prediction within 0.5 %",
          "[sim][sampled][im]") {
  // 2.2 kW (J 0.01 kg m^2) and 30 kW (J 0.3 kg m^2) at 80 % of rated speed and half load; measured
  // relative errors 0.22 % and 0.32 % for a 0.2 % flux step.
  for (int motor = 0; motor < 2; ++motor) {
    const obstab::im::MotorParameters m = motor == 0 ? im_2k2() : im_30k();
    const ImDriveOptions o = im_drive(m, motor == 0 ? 0.01 : 0.3);
    const ImPeriodMap map(o, 0.8 * m.rated_rpm, 0.5 * m.rated_torque(), 0.3);
    const SampledLinearization r = map.linearize({});
    INFO("motor " << motor << " residual " << r.fixed_point_residual << " radius " << r.spectral_radius);
    REQUIRE(r.converged);
    const double e1 = im_discrepancy(map, r, 0.002, 0.05);
    INFO("relative error " << e1);
    CHECK(e1 < 0.005);
  }
}

TEST_CASE("sampled linearization: bad options throw InputError naming the option", "[sim][sampled]") {
  SampledLinearOptions o;
  o.step = 0;
  CHECK(o.validate() == "sim::SampledLinearOptions::step = 0: must be in [1e-09, 0.01] (p.u.)");
  o = {};
  o.settle_time = -1;
  CHECK_THROWS_AS(linearize_pmsm_sampled(pmsm_sampled_setup({}, {}, 0.5), o), obstab::InputError);
  CHECK_THROWS_AS(pmsm_sampled_setup({}, {}, std::nan("")), obstab::InputError);
  CHECK_THROWS_AS(pmsm_sampled_setup({}, {}, 0.5, 1.0, 0), obstab::InputError);
  ImDriveOptions im;
  im.dead_time = 3e-6;
  CHECK_THROWS_AS(ImPeriodMap(im, 900.0, 0.0, 0.1), obstab::InputError);
}

TEST_CASE("sampled PMSM drive at 3 kHz: unstable where (38) is stable, and the time-domain drive confirms it",
          "[sim][sampled]") {
  // At 1 p.u. (38) is stable; the drive sampled at 3 kHz (carrier 500 Hz) is not: |z| = 1.049 per
  // carrier period (measured), at 5 kHz 0.919. From x* and x* with the PM-flux estimate 1e-6 psi_pm
  // lower, the drives' difference grows by |z| per period at 3 kHz (mean over periods 60..120:
  // 1.04899 against |z| = 1.04898) and decays at 5 kHz (0.926 per period).
  for (double f_s : {3000.0, 5000.0}) {
    const PmsmSimulation sim = pmsm_sampled_setup({}, {}, 1.0, 1.0, 1, f_s);
    const Eigen::MatrixXd A = continuous_38(sim, 1.0);
    double abscissa = -INFINITY;
    for (const auto& e : eigenvalues(A)) abscissa = std::max(abscissa, e.real());
    CHECK(abscissa < 0);
    const PmsmPeriodMap map(sim, 0.1);
    const SampledLinearization r = map.linearize({});
    REQUIRE(r.converged);
    CHECK(r.stable == (f_s == 5000.0));
    PmsmPlant plant_a(sim.plant), plant_b(sim.plant);
    PmsmController ctrl_a(sim.controller), ctrl_b(sim.controller);
    PmsmPlant::State xa, xb;
    const Eigen::Vector2d u0 = map.load(r.fixed_point, 0.0, xa, ctrl_a);
    map.load(r.fixed_point, 0.0, xb, ctrl_b);
    ctrl_b.set_psi_pm_est(ctrl_b.signals().psi_pm_est - 1e-6 * sim.plant.motor.psi_pm);
    SampledDrive<PmsmPlant, PmsmController> a(plant_a, ctrl_a, xa, u0, sim.sampling);
    SampledDrive<PmsmPlant, PmsmController> b(plant_b, ctrl_b, xb, u0, sim.sampling);
    std::vector<double> norms;
    for (int n = 0; n <= 120; ++n) {
      norms.push_back(map.scaled_norm(map.state(b.state(), ctrl_b) - map.state(a.state(), ctrl_a)));
      for (int k = 0; k < r.period_samples; ++k) {
        a.step();
        b.step();
      }
    }
    // mean growth per period over periods 60..120 (the dominant mode)
    const double growth = std::pow(norms[120] / norms[60], 1.0 / 60.0);
    INFO("f_s " << f_s << " radius " << r.spectral_radius << " growth per period " << growth);
    // perturbation_growth: the period map iterated from x* + 1e-6 v (the dominant eigenvector),
    // the drive run period after period, against the eigenvalue
    const double map_growth = map.perturbation_growth(r);
    INFO("perturbation_growth " << map_growth);
    CHECK(map_growth == Approx(r.spectral_radius).epsilon(0.005));
    if (f_s == 3000.0) {
      CHECK(r.spectral_radius == Approx(1.049).epsilon(0.005));
      CHECK(norms.back() > 10 * norms.front());
      CHECK(growth == Approx(r.spectral_radius).epsilon(0.005));
    } else {
      CHECK(norms.back() < 0.1 * norms.front());
      CHECK(growth < 1);
    }
  }
}

TEST_CASE(
    "sampled drives, non-paper motors: a warm start from the neighbouring speed gives the cold path's "
    "fixed point and Phi without a Jacobian evaluation",
    "[sim][sampled]") {
  // Two paths to the same point: the cold one (0.5 s of settling, Newton) and the warm one (one
  // period of settling, chord steps from the neighbour's x* with the neighbour's Phi). Measured
  // differences (per unit): fixed point 1.1e-10, Phi 1.9e-10 (IPMSM); 2.7e-10, 8.3e-11 (IM).
  auto scaled_diff = [](const SampledLinearization& a, const SampledLinearization& b) {
    double x = 0, phi = 0;
    for (Eigen::Index i = 0; i < a.Phi.rows(); ++i) {
      x = std::max(x, std::abs(a.fixed_point(i) - b.fixed_point(i)) / a.state_scales[i]);
      for (Eigen::Index j = 0; j < a.Phi.cols(); ++j)
        phi = std::max(phi, std::abs(a.Phi(i, j) - b.Phi(i, j)) * a.state_scales[j] / a.state_scales[i]);
    }
    return std::make_pair(x, phi);
  };
  SECTION("small IPMSM, 0.5 -> 0.55 p.u.") {
    const obstab::pmsm::MotorParameters m = small_ipmsm();
    const SampledLinearization near = linearize_pmsm_sampled(pmsm_sampled_setup(m, {}, 0.5), {});
    REQUIRE(near.converged);
    const PmsmSimulation sim = pmsm_sampled_setup(m, {}, 0.55);
    const SampledLinearization cold = linearize_pmsm_sampled(sim, {});
    const SampledLinearization warm = linearize_pmsm_sampled(sim, {}, &near);
    REQUIRE(cold.converged);
    CHECK_FALSE(cold.warm_start);
    CHECK(warm.warm_start);
    CHECK(warm.jacobian_evaluations == 0);
    REQUIRE(warm.state_names == cold.state_names);
    const auto d = scaled_diff(cold, warm);
    INFO("fixed point " << d.first << " Phi " << d.second);
    CHECK(d.first < 1e-8);
    CHECK(d.second < 1e-8);
    CHECK(warm.spectral_radius == Approx(cold.spectral_radius).margin(1e-8));
    // a neighbour with other states (no computational delay: no u_delay states) is not used
    PmsmSimulation no_delay = sim;
    no_delay.sampling.computational_delay = no_delay.controller.computational_delay = false;
    CHECK_FALSE(linearize_pmsm_sampled(no_delay, {}, &near).warm_start);
  }
  SECTION("2.2 kW IM, 0.7 -> 0.75 of rated speed, half load") {
    const obstab::im::MotorParameters m = im_2k2();
    const ImDriveOptions o = im_drive(m, 0.01);
    const double T_L = 0.5 * m.rated_torque();
    const SampledLinearization near = linearize_im_sampled(o, 0.7 * m.rated_rpm, T_L, {});
    REQUIRE(near.converged);
    const SampledLinearization cold = linearize_im_sampled(o, 0.75 * m.rated_rpm, T_L, {});
    const SampledLinearization warm = linearize_im_sampled(o, 0.75 * m.rated_rpm, T_L, {}, false, &near);
    REQUIRE(cold.converged);
    CHECK(warm.warm_start);
    CHECK(warm.jacobian_evaluations == 0);
    const auto d = scaled_diff(cold, warm);
    INFO("fixed point " << d.first << " Phi " << d.second);
    CHECK(d.first < 1e-8);
    CHECK(d.second < 1e-8);
    CHECK(warm.spectral_radius == Approx(cold.spectral_radius).margin(1e-8));
  }
}
