#include "obstab/pmsm/analysis.hpp"

#include <Eigen/Eigenvalues>

#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

core::RealStateSpace open_loop_state_space(const ErrorDynamicsModel& m) {
  const OpenLoopModel ol = open_loop_model(m);
  core::RealStateSpace s;
  s.A = ol.A;
  s.B = ol.B;
  s.C = ol.C;
  s.D = ol.D;
  s.state_names = OpenLoopModel::state_names();
  s.input_names = OpenLoopModel::input_names();
  s.output_names = OpenLoopModel::output_names();
  return s;
}

core::MatrixBuilder speed_builder(const AnalysisSetup& setup, SweepModel model) {
  const ClosedLoopBuilder b(setup);  // validates once
  if (model == SweepModel::speed_only)
    return [b](double speed_pu) -> Eigen::MatrixXd { return b.speed_only(speed_pu); };
  return [b](double speed_pu) -> Eigen::MatrixXd { return b(speed_pu); };
}

core::PoleLocus speed_pole_locus(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                 SweepModel model) {
  return core::pole_locus(speed_builder(setup, model), speeds_pu);
}

core::StabilityReport unstable_speed_intervals(const AnalysisSetup& setup, double speed_min,
                                               double speed_max, int points,
                                               const core::StabilityOptions& options,
                                               SweepModel model) {
  if (!(speed_min < speed_max) || points < 2)
    throw InputError("speed range [" + std::to_string(speed_min) + ", " + std::to_string(speed_max) +
                     "] with " + std::to_string(points) + " points: need min < max and >= 2 points");
  return core::stability_intervals(speed_builder(setup, model), core::linspace(speed_min, speed_max, points),
                                   options);
}

core::StabilityMap speed_current_map(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                     const std::vector<double>& currents_pu,
                                     const core::StabilityMapOptions& options, SweepModel model) {
  throw_if_invalid(setup.validate());
  for (double c : currents_pu)
    if (!std::isfinite(c) || c < 0) throw InputError("current = " + std::to_string(c) + ": must be finite and >= 0 (p.u.)");
  // One builder per current column (the MTPA current is computed once per column).
  std::vector<ClosedLoopBuilder> builders;
  builders.reserve(currents_pu.size());
  for (double c : currents_pu) {
    AnalysisSetup s = setup;
    s.current_pu = c;
    builders.emplace_back(s);
  }
  const auto index_of = [&currents_pu](double c) {
    for (std::size_t j = 0; j < currents_pu.size(); ++j)
      if (currents_pu[j] == c) return j;
    throw std::logic_error("speed_current_map: current not on the grid");
  };
  return core::stability_map(
      [&](double speed, double current) -> Eigen::MatrixXd {
        const ClosedLoopBuilder& b = builders[index_of(current)];
        if (model == SweepModel::speed_only) return b.speed_only(speed);
        return b(speed);
      },
      speeds_pu, currents_pu, options);
}

int zero_eigenvalue_count(const Eigen::MatrixXd& A, double tolerance) {
  const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  const double scale = std::max(1.0, A.cwiseAbs().rowwise().sum().maxCoeff());
  int n = 0;
  for (Eigen::Index i = 0; i < e.size(); ++i) n += std::abs(e(i)) <= tolerance * scale;
  return n;
}

}  // namespace obstab::pmsm
