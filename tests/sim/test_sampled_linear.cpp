#include <catch2/catch.hpp>

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "obstab/pmsm/linear_models.hpp"
#include "obstab/sim/sampled_linear.hpp"

using namespace obstab::sim;

namespace {

std::vector<std::complex<double>> continuous_38(const PmsmSimulation& sim, double speed_pu,
                                                double current_pu) {
  obstab::pmsm::AnalysisSetup setup;
  setup.motor = sim.plant.motor;
  setup.tuning = sim.controller.tuning;
  setup.tuning.f_c = 1.0 / (sim.sampling.sampling_period * sim.controller.control.carrier_samples);
  setup.current_pu = current_pu;
  const Eigen::MatrixXd A = obstab::pmsm::ClosedLoopBuilder(setup)(speed_pu);
  const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  return {e.data(), e.data() + e.size()};
}

}  // namespace

TEST_CASE("explore sampled pmsm", "[.explore]") {
  for (double f_s : {5000.0, 10000.0, 20000.0, 40000.0}) {
    const PmsmSimulation sim = pmsm_sampled_setup({}, {}, 0.5, 1.0, 1, f_s);
    const SampledLinearization r = linearize_pmsm_sampled(sim);
    WARN("f_s " << f_s << " n " << r.state_names.size() << " residual " << r.fixed_point_residual << " it "
                << r.newton_iterations << " radius " << r.spectral_radius);
    std::string held;
    for (auto& h : r.held_states) held += h + " ";
    WARN("held " << held);
    std::string zs;
    for (std::size_t i = 0; i < r.z.size(); ++i)
      zs += fmt::format("{:.6f}{:+.6f}i |{:.6f}| s={:.3f}{:+.3f}i\n", r.z[i].real(), r.z[i].imag(),
                        std::abs(r.z[i]), r.s[i].real(), r.s[i].imag());
    WARN(zs);
    std::string cs;
    for (auto e : continuous_38(sim, 0.5, 1.0)) cs += fmt::format("{:.3f}{:+.3f}i\n", e.real(), e.imag());
    WARN("38:\n" << cs);
  }
}

#include <unsupported/Eigen/MatrixFunctions>

namespace {
struct Discrepancy {
  double psi = 0, theta = 0;        // sampled model
  double psi_38 = 0, theta_38 = 0;  // (38)
  double start_distance = 0;        // ||state(a) - x*||_s
};
// Two drives of `sim` from standstill (public API), run for `settle` s (whole carrier periods);
// the PM-flux estimate of b lowered by delta psi_pm; the responses (b - a) of psi_pm_err and
// theta_m_err over `horizon` s against Phi^n dx0 (every M-th sample) and exp(A t) x0 of (38).
Discrepancy sampled_discrepancy(const PmsmSimulation& sim, const SampledLinearization& r,
                                const PmsmPeriodMap& map, double delta, double settle = 0.5,
                                double horizon = 0.2) {
  PmsmPlant plant_a(sim.plant), plant_b(sim.plant);
  PmsmController ctrl_a(sim.controller), ctrl_b(sim.controller);
  SampledDrive<PmsmPlant, PmsmController> a(plant_a, ctrl_a, plant_a.initial_state(), Eigen::Vector2d::Zero(),
                                            sim.sampling);
  SampledDrive<PmsmPlant, PmsmController> b(plant_b, ctrl_b, plant_b.initial_state(), Eigen::Vector2d::Zero(),
                                            sim.sampling);
  const int M = r.period_samples;
  const double T_s = sim.sampling.sampling_period;
  const long k0 = static_cast<long>(std::ceil(settle / T_s / M)) * M;
  for (long k = 0; k < k0; ++k) {
    a.step();
    b.step();
  }
  const double psi_pm = sim.plant.motor.psi_pm;
  Discrepancy d;
  d.start_distance = map.scaled_norm(map.state(a.state(), ctrl_a) - r.fixed_point);
  ctrl_b.set_psi_pm_est(ctrl_b.signals().psi_pm_est - delta * psi_pm);
  const Eigen::VectorXd dx0 = map.state(b.state(), ctrl_b) - map.state(a.state(), ctrl_a);
  const int i_psi = map.index("psi_pm_est"), i_th = map.index("theta_m_err");
  // (38) at the drive's current
  obstab::pmsm::AnalysisSetup setup;
  setup.motor = sim.plant.motor;
  setup.tuning = sim.controller.tuning;
  const auto base = obstab::pmsm::base_values(sim.plant.motor);
  setup.current_pu = plant_a.current(a.state()).norm() / base.I_B;
  const Eigen::MatrixXd A = obstab::pmsm::ClosedLoopBuilder(setup)(sim.plant.imposed_speed(0) / base.omega_B);
  Eigen::VectorXd x38 = Eigen::VectorXd::Zero(5);
  x38(4) = delta * psi_pm;
  const Eigen::MatrixXd Phi38 = (A * (M * T_s)).exp();
  Eigen::VectorXd x = dx0;
  double max_psi = 0, max_th = 0, max38_psi = 0, max38_th = 0;
  const long periods = static_cast<long>(std::ceil(horizon / (M * T_s)));
  for (long n = 0; n <= periods; ++n) {
    const double dpsi = -(ctrl_b.signals().psi_pm_est - ctrl_a.signals().psi_pm_est);
    (void)dpsi;
    // states at the period boundary, before the update of that sample
    const Eigen::VectorXd xa = map.state(a.state(), ctrl_a), xb = map.state(b.state(), ctrl_b);
    const double meas_psi = -(xb(i_psi) - xa(i_psi));
    const double meas_th = xb(i_th) - xa(i_th);
    d.psi = std::max(d.psi, std::abs(meas_psi - (-x(i_psi))));
    d.theta = std::max(d.theta, std::abs(meas_th - x(i_th)));
    max_psi = std::max(max_psi, std::abs(x(i_psi)));
    max_th = std::max(max_th, std::abs(x(i_th)));
    d.psi_38 = std::max(d.psi_38, std::abs(meas_psi - x38(4)));
    d.theta_38 = std::max(d.theta_38, std::abs(meas_th - x38(2)));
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
}  // namespace

TEST_CASE("explore accuracy", "[.explore]") {
  for (double speed : {0.3, 0.5, 1.0}) {
    const PmsmSimulation sim = pmsm_sampled_setup({}, {}, speed, 1.0, 1);
    const PmsmPeriodMap map(sim, 0.5);
    const SampledLinearization r = map.linearize({});
    for (double delta : {0.02, 0.01, 0.005, 0.002}) {
      const Discrepancy d = sampled_discrepancy(sim, r, map, delta);
      WARN("speed " << speed << " delta " << delta << " sampled psi " << d.psi << " theta " << d.theta
                    << " (38) psi " << d.psi_38 << " theta " << d.theta_38 << " start " << d.start_distance);
    }
  }
}
