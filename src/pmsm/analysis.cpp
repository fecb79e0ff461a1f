#include "obstab/pmsm/analysis.hpp"

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Eigenvalues>

#include "core/parallel_for.hpp"
#include "core/routh_hurwitz_kernels.hpp"
#include "core/scan_stream.hpp"
#include "obstab/core/eigen.hpp"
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

std::string to_string(BrokenLoop where) {
  switch (where) {
    case BrokenLoop::speed:
      return "speed";
    case BrokenLoop::flux:
      return "flux";
    case BrokenLoop::resistance:
      break;
  }
  return "resistance";
}

BrokenLoop parse_broken_loop(const std::string& text, const std::string& key) {
  if (text == "speed") return BrokenLoop::speed;
  if (text == "flux") return BrokenLoop::flux;
  if (text == "resistance") return BrokenLoop::resistance;
  throw InputError(key + " = " + text + ": must be speed, flux or resistance");
}

Loop closed_loop_of(BrokenLoop where) {
  return where == BrokenLoop::resistance ? Loop::resistance : Loop::flux;
}

core::RealStateSpace broken_loop_state_space(const ErrorDynamicsModel& m, BrokenLoop where) {
  core::RealStateSpace s;
  if (where == BrokenLoop::speed) {
    // (8) with the loop opened at the speed the observer uses: theta_m_err' = u (10), and the PI
    // acting on i_q_err = C_q psi_s_err + d_theta,q theta_m_err (22b).
    const OpenLoopBlocks b = open_loop_blocks(m);
    const OperatingGains g = operating_gains(m);
    const Eigen::RowVector3d iq(b.C(1, 0), b.C(1, 1), b.d_theta(1));  // i_q_err per [psi_s_err, theta]
    s.A = Eigen::MatrixXd::Zero(4, 4);
    s.A.topLeftCorner<2, 2>() = b.A;
    s.A.block<2, 1>(0, 2) = b.b_theta;
    s.A.block<1, 3>(3, 0) = g.k_i0 * iq;  // x_w' = k_i0 i_q_err
    s.B = Eigen::MatrixXd::Zero(4, 1);
    s.B(2, 0) = 1.0;
    s.C = Eigen::MatrixXd::Zero(1, 4);
    s.C.block<1, 3>(0, 0) = -g.k_p0 * iq;  // omega_m_est = -k_p0 i_q_err - x_w
    s.C(0, 3) = -1.0;
    s.D = Eigen::MatrixXd::Zero(1, 1);
    s.state_names = {"psi_d_err", "psi_q_err", "theta_m_err", "x_w"};
    s.input_names = {"omega_m_err"};
    s.output_names = {"omega_m_est"};
    return s;
  }
  // The adaptation state e (psi_pm_err or R_s_err) is the last state of (38) / (39), with
  // e' = M_lf x + M_ll e. Opened at the observer's input e = u, with the estimate p = -e as the
  // adaptation's state: x' = M_ff x + M_fl u, p' = -M_lf x - M_ll u, y = p; u = -y gives back
  // (38) / (39) up to the sign of the last state.
  const Eigen::MatrixXd M = where == BrokenLoop::flux ? Eigen::MatrixXd(flux_loop_matrix(m))
                                                      : Eigen::MatrixXd(resistance_loop_matrix(m));
  const Eigen::Index n = M.rows(), f = n - 1;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.A.topLeftCorner(f, f) = M.topLeftCorner(f, f);
  s.A.bottomLeftCorner(1, f) = -M.bottomLeftCorner(1, f);
  s.B.resize(n, 1);
  s.B.topRows(f) = M.topRightCorner(f, 1);
  s.B(f, 0) = -M(f, f);
  s.C = Eigen::MatrixXd::Zero(1, n);
  s.C(0, f) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.state_names = closed_loop_state_names(closed_loop_of(where));
  const bool flux = where == BrokenLoop::flux;
  s.state_names.back() = flux ? "psi_pm_est" : "R_s_est";
  s.input_names = {flux ? "psi_pm_err" : "R_s_err"};
  s.output_names = {flux ? "psi_pm_est" : "R_s_est"};
  return s;
}

core::MatrixBuilder speed_builder(const AnalysisSetup& setup, SweepModel model) {
  const ClosedLoopBuilder b(setup);  // validates once
  if (model == SweepModel::speed_only)
    return [b](double speed_pu) -> Eigen::MatrixXd { return b.speed_only(speed_pu); };
  return [b](double speed_pu) -> Eigen::MatrixXd { return b(speed_pu); };
}

namespace {

// Calls f(std::integral_constant<int, N>, builder) with the fixed-size builder of the model:
// speed_only 4x4, (38) 5x5, (39) 6x6.
template <class F>
decltype(auto) with_fixed_builder(const ClosedLoopBuilder& b, SweepModel model, F&& f) {
  if (model == SweepModel::speed_only)
    return f(std::integral_constant<int, 4>{}, [&b](double w) { return b.speed_only(w); });
  if (b.setup().loop == Loop::flux)
    return f(std::integral_constant<int, 5>{}, [&b](double w) { return b.flux(w); });
  return f(std::integral_constant<int, 6>{}, [&b](double w) { return b.resistance(w); });
}

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

// x * 0 is 0 for finite x and NaN for inf or NaN: one vectorised sum instead of allFinite()'s
// comparisons per entry (this runs at every point of a scan)
template <class Matrix>
bool all_finite(const Matrix& A) {
  return std::isfinite((A.array() * 0.0).sum());
}

template <class Matrix>
void check_finite(const Matrix& A, double speed_pu) {
  if (!all_finite(A))
    throw std::runtime_error("stability: the linear model at speed " + format_value(speed_pu) +
                             " p.u. is not finite (overflow; are the pmsm.* parameters in range?)");
}

}  // namespace

core::PoleLocus speed_pole_locus(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                 SweepModel model) {
  const ClosedLoopBuilder b(setup);
  return with_fixed_builder(b, model, [&](auto n, const auto& build) {
    constexpr int N = decltype(n)::value;
    Eigen::VectorXcd lambda(N);
    core::detail::LocusWarmStart<N> warm;
    return core::detail::pole_locus_impl(
        [&](double w, const Eigen::VectorXcd* hint) -> const Eigen::VectorXcd& {
          core::detail::locus_eigenvalues<N>(build(w), w, hint, warm, lambda);  // warm-started hqr
          return lambda;
        },
        speeds_pu, core::LocusOptions{});
  });
}

void speed_pole_locus_stream(const AnalysisSetup& setup, std::size_t points,
                             const std::function<double(std::size_t)>& speed_pu,
                             const LocusPointSink& on_point, SweepModel model) {
  const ClosedLoopBuilder b(setup);
  with_fixed_builder(b, model, [&](auto n, const auto& build) {
    constexpr int N = decltype(n)::value;
    Eigen::VectorXcd lambda(N);
    core::detail::LocusWarmStart<N> warm;
    core::detail::pole_locus_stream(
        [&](double w, const Eigen::VectorXcd* hint) -> const Eigen::VectorXcd& {
          core::detail::locus_eigenvalues<N>(build(w), w, hint, warm, lambda);  // warm-started hqr
          return lambda;
        },
        points, speed_pu, core::LocusOptions{}, on_point, "speed grid");
  });
}

core::StabilityReport unstable_speed_intervals(const AnalysisSetup& setup, double speed_min, double speed_max,
                                               int points, const core::StabilityOptions& options,
                                               SweepModel model) {
  if (!(speed_min < speed_max) || points < 2)
    throw InputError("speed range [" + format_value(speed_min) + ", " + format_value(speed_max) + "] with " +
                     std::to_string(points) + " points: need min < max and >= 2 points");
  const ClosedLoopBuilder b(setup);
  const std::vector<double> grid = core::linspace(speed_min, speed_max, points);
  const double mt = options.marginal_tolerance;
  return with_fixed_builder(b, model, [&](auto n, const auto& build) {
    constexpr int N = decltype(n)::value;
    return core::detail::stability_intervals_verdicts(
        [&](double w) {
          const Eigen::Matrix<double, N, N> A = build(w);
          check_finite(A, w);
          return core::classify_values(core::eigenvalues<N>(A), mt);
        },
        grid, options);
  });
}

core::ScanSummary speed_stability_scan(const AnalysisSetup& setup, double speed_min, double speed_max,
                                       std::size_t points, const core::ScanOptions& options,
                                       SweepModel model) {
  if (!(speed_min < speed_max) || points < 2)
    throw InputError("speed range [" + format_value(speed_min) + ", " + format_value(speed_max) + "] with " +
                     std::to_string(points) + " points: need min < max and >= 2 points");
  const ClosedLoopBuilder b(setup);
  const double mt = options.marginal_tolerance;
  return with_fixed_builder(b, model, [&](auto n, const auto& build) {
    constexpr int N = decltype(n)::value;
    const auto one = [&](double w) {
      const Eigen::Matrix<double, N, N> A = build(w);
      check_finite(A, w);
      return core::stability_verdict<N>(A, mt);
    };
    const auto two = [&](double w0, double w1) {  // the grid in pairs (core::stability_verdict_pair)
      const Eigen::Matrix<double, N, N> A0 = build(w0);
      check_finite(A0, w0);
      const Eigen::Matrix<double, N, N> A1 = build(w1);
      check_finite(A1, w1);
      return core::stability_verdict_pair<N>(A0, A1, mt);
    };
    return core::detail::stream_scan(Overloaded{one, two}, speed_min, speed_max, points, options);
  });
}

core::StabilityMap speed_current_map(const AnalysisSetup& setup, const std::vector<double>& speeds_pu,
                                     const std::vector<double>& currents_pu,
                                     const core::StabilityMapOptions& options, SweepModel model) {
  throw_if_invalid(setup.validate());
  for (double c : currents_pu)
    if (!std::isfinite(c) || c < 0)
      throw InputError("current = " + format_value(c) + ": must be finite and >= 0 (p.u.)");
  // One builder per current column (the MTPA current is computed once per column).
  std::vector<ClosedLoopBuilder> builders;
  builders.reserve(currents_pu.size());
  for (double c : currents_pu) {
    AnalysisSetup s = setup;
    s.current_pu = c;
    builders.emplace_back(s);
  }
  throw_if_invalid(core::validate_grid(speeds_pu, "stability_map grid1"));
  throw_if_invalid(core::validate_grid(currents_pu, "stability_map grid2"));
  throw_if_invalid(options.validate());
  core::StabilityMap map;
  map.p1 = speeds_pu;
  map.p2 = currents_pu;
  const std::size_t n1 = speeds_pu.size(), n2 = currents_pu.size();
  map.max_real_part.resize(static_cast<Eigen::Index>(n1), static_cast<Eigen::Index>(n2));
  map.verdict.assign(n1 * n2, core::Verdict::stable);
  const double mt = options.marginal_tolerance;
  const auto classify_at = [&](std::size_t i, std::size_t j, const auto& A) {
    constexpr int N = std::decay_t<decltype(A)>::RowsAtCompileTime;
    if (!all_finite(A))
      throw std::runtime_error("stability: the linear model at speed " + format_value(speeds_pu[i]) +
                               " p.u., current " + format_value(currents_pu[j]) +
                               " p.u. is not finite (overflow; are the pmsm.* parameters in range?)");
    const core::SpectrumVerdict v = core::classify_values(core::eigenvalues<N>(A), mt);
    map.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = v.max_real_part;
    map.verdict[i * n2 + j] = v.verdict;
  };
  core::detail::parallel_for(n1, options.threads, [&](std::size_t i) {
    for (std::size_t j = 0; j < n2; ++j) {
      const ClosedLoopBuilder& b = builders[j];
      const double w = speeds_pu[i];
      if (model == SweepModel::speed_only)
        classify_at(i, j, b.speed_only(w));
      else if (setup.loop == Loop::flux)
        classify_at(i, j, b.flux(w));
      else
        classify_at(i, j, b.resistance(w));
    }
  });
  return map;
}

int zero_eigenvalue_count(const Eigen::MatrixXd& A, double tolerance) {
  const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  const double scale = std::max(1.0, A.cwiseAbs().rowwise().sum().maxCoeff());
  int n = 0;
  for (Eigen::Index i = 0; i < e.size(); ++i) n += std::abs(e(i)) <= tolerance * scale;
  return n;
}

}  // namespace obstab::pmsm
