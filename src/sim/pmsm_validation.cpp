#include "obstab/sim/pmsm_validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "obstab/error.hpp"
#include "obstab/pmsm/linear_models.hpp"
#include "obstab/sim/integrators.hpp"

namespace obstab::sim {

std::string PmsmValidationOptions::validate() const {
  if (!std::isfinite(speed_pu))
    return rule_message("sim::PmsmValidationOptions::speed_pu", speed_pu, "must be finite (p.u.)");
  if (!(std::abs(speed_pu) <= kMaxSpeedPu))
    return rule_message("sim::PmsmValidationOptions::speed_pu", speed_pu,
                        "must be within +-" + format_value(kMaxSpeedPu) +
                            " (p.u.; beyond it the models lose their precision or overflow)");
  if (!(current_pu >= 0) || !std::isfinite(current_pu))
    return rule_message("sim::PmsmValidationOptions::current_pu", current_pu,
                        "must be finite and >= 0 (p.u.)");
  if (current_pu > kMaxCurrentPu)
    return rule_message("sim::PmsmValidationOptions::current_pu", current_pu,
                        "must be <= " + format_value(kMaxCurrentPu) +
                            " (p.u.; beyond it the models lose their precision or overflow)");
  if (torque_sign != 1 && torque_sign != -1)
    return rule_message("sim::PmsmValidationOptions::torque_sign", torque_sign, "must be 1 or -1");
  // Below 1e-6 the O(size^2) effect measured is at the integrator's tolerance (and the absolute
  // tolerance, proportional to size, underflows towards zero: steps without end).
  if (!(size >= 1e-6 && size <= 0.1))
    return rule_message("sim::PmsmValidationOptions::size", size, "must be in [1e-06, 0.1] (p.u.)");
  if (!(t_end >= 0) || !std::isfinite(t_end))
    return rule_message("sim::PmsmValidationOptions::t_end", t_end,
                        "must be finite and >= 0, 0 = automatic (s)");
  if (points < 2 || points > 100000)
    return rule_message("sim::PmsmValidationOptions::points", points, "must be in 2..100000");
  if (!(rel_tol >= 1e-14 && rel_tol <= 1e-4))
    return rule_message("sim::PmsmValidationOptions::rel_tol", rel_tol, "must be in [1e-14, 1e-4]");
  return "";
}

namespace {

using State7 = pmsm::ErrorVector<double>;

double scaled_norm(const Eigen::VectorXd& x, const std::vector<double>& scale) {
  double s = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (x(i) / scale[i]) * (x(i) / scale[i]);
  return std::sqrt(s);
}

struct Trajectory {
  std::vector<Eigen::VectorXd> x;  // closed-loop states at the output times
  bool ok = true;
  std::string message;
};

}  // namespace

PmsmValidationResult validate_pmsm_small_signal(const pmsm::MotorParameters& motor,
                                                const pmsm::ObserverTuning& tuning,
                                                const PmsmValidationOptions& options) {
  throw_if_invalid(options.validate());
  pmsm::AnalysisSetup setup;
  setup.motor = motor;
  setup.tuning = tuning;
  setup.current_pu = options.current_pu;
  setup.torque_sign = options.torque_sign;
  setup.loop = options.loop;
  const pmsm::ClosedLoopBuilder builder(setup);  // validates motor and tuning
  const pmsm::ErrorDynamicsModel model = builder.model(options.speed_pu);
  const pmsm::BaseValues& base = builder.base();

  PmsmValidationResult r;
  r.options = options;
  r.A = builder(options.speed_pu);
  const std::vector<int> index = pmsm::closed_loop_state_indices(options.loop);
  r.state_names = pmsm::closed_loop_state_names(options.loop);
  const int n = static_cast<int>(index.size());
  for (int i : index) {
    switch (i) {
      case pmsm::psi_d_err:
      case pmsm::psi_q_err:
      case pmsm::psi_pm_err:
        r.state_scales.push_back(motor.psi_pm);
        break;
      case pmsm::theta_m_err:
        r.state_scales.push_back(1.0);
        break;
      case pmsm::omega_m_err:
      case pmsm::omega_eps:
        r.state_scales.push_back(base.omega_B);
        break;
      default:
        r.state_scales.push_back(motor.R_s);
        break;  // R_s_err
    }
  }
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(r.A, false).eigenvalues();
  for (Eigen::Index i = 0; i < eig.size(); ++i) r.eigenvalues.push_back(eig(i));
  std::sort(r.eigenvalues.begin(), r.eigenvalues.end(),
            [](const auto& a, const auto& b) { return a.real() > b.real(); });
  r.spectral_abscissa = r.eigenvalues.front().real();
  r.linear_unstable = r.spectral_abscissa > 0;
  // Horizon: long enough to see the slowest mode decay (or grow) several time constants.
  r.t_end = options.t_end;
  if (r.t_end == 0) {
    const double sigma = std::abs(r.spectral_abscissa);
    r.t_end = sigma > 0 ? (r.linear_unstable ? 3.0 : 5.0) / sigma : 1.0;
    r.t_end = std::clamp(r.t_end, 5e-3, 5.0);
  }
  // Work bound, before integrating: the integrator's steps grow with the horizon measured in time
  // constants of the fastest mode of A (about 2 s of CPU per 1000 at the default tolerance).
  double fastest = 0;
  for (const auto& e : r.eigenvalues) fastest = std::max(fastest, std::abs(e));
  if (options.t_end > 0 && fastest > 0 && r.t_end * fastest > PmsmValidationOptions::kMaxTimeConstants)
    throw_if_invalid(rule_message(
        "sim::PmsmValidationOptions::t_end", options.t_end,
        fmt::format("must be <= {} (s; at most {} time constants 1 / |lambda| = {} s of the fastest "
                    "eigenvalue of the linear model; 0 = automatic)",
                    format_value(PmsmValidationOptions::kMaxTimeConstants / fastest),
                    format_value(PmsmValidationOptions::kMaxTimeConstants), format_value(1.0 / fastest))));
  long steps_left = PmsmValidationOptions::kMaxSteps;  // over all trajectories
  const int points = options.points;
  const double dt = r.t_end / (points - 1);
  const Eigen::MatrixXd Phi = (r.A * dt).exp();  // exp(A dt): x_lin(t_k+1) = Phi x_lin(t_k)

  AdaptiveOptions ao;
  ao.rel_tol = options.rel_tol;
  auto rhs = [&model](double, const State7& x) { return State7(pmsm::error_dynamics<double>(model, x)); };

  auto run = [&](int state, double size, Trajectory& nl, std::vector<Eigen::VectorXd>& lin) {
    State7 x7 = State7::Zero();
    x7(index[state]) = size * r.state_scales[state];
    // Absolute tolerance per component: a fraction of the perturbation, far below the O(size^2)
    // effect measured (1e-3 rel_tol of the smallest scaled size).
    ao.abs_tol =
        options.rel_tol * 1e-3 * size * *std::min_element(r.state_scales.begin(), r.state_scales.end());
    ao.initial_step = 0;
    Eigen::VectorXd xl(n);
    for (int i = 0; i < n; ++i) xl(i) = x7(index[i]);
    nl.x.assign(1, xl);
    lin.assign(1, xl);
    for (int k = 1; k < points; ++k) {
      ao.max_steps = steps_left;
      const auto step = integrate_adaptive(rhs, (k - 1) * dt, x7, k * dt, ao);
      steps_left -= step.accepted + step.rejected;
      if (!step.success) {
        nl.ok = false;
        nl.message = steps_left <= 0 ? fmt::format(
                                           "the integration took more than {} steps in all (the dynamics "
                                           "are too stiff for this horizon; a shorter "
                                           "sim::PmsmValidationOptions::t_end runs faster)",
                                           PmsmValidationOptions::kMaxSteps)
                                     : step.message;
        return;
      }
      x7 = step.x;
      ao.initial_step = step.last_step;
      Eigen::VectorXd xk(n);
      for (int i = 0; i < n; ++i) xk(i) = x7(index[i]);
      nl.x.push_back(xk);
      lin.push_back(Phi * lin.back());
    }
  };

  r.min_error_order = std::numeric_limits<double>::infinity();
  r.max_error_order = -std::numeric_limits<double>::infinity();
  r.all_grow_linear = r.all_grow_nonlinear = true;
  for (int s = 0; s < n; ++s) {
    double errors[2] = {0, 0};
    for (int j = 0; j < 2; ++j) {
      const double size = j == 0 ? options.size : options.size / 2;
      Trajectory nl;
      std::vector<Eigen::VectorXd> lin;
      run(s, size, nl, lin);
      if (!nl.ok) {
        r.integration_ok = false;
        r.message = fmt::format("state {}: {}", r.state_names[s], nl.message);
        return r;
      }
      PmsmValidationCase c;
      c.state = r.state_names[s];
      c.size = size;
      double lin_max = 0;
      for (int k = 0; k < points; ++k) {
        c.error = std::max(c.error, scaled_norm(nl.x[k] - lin[k], r.state_scales));
        lin_max = std::max(lin_max, scaled_norm(lin[k], r.state_scales));
      }
      c.relative_error = c.error / lin_max;
      const int half = (points - 1) / 2;
      const double t_half = r.t_end - half * dt;
      auto growth = [&](const std::vector<Eigen::VectorXd>& x) {
        return std::log(scaled_norm(x.back(), r.state_scales) / scaled_norm(x[half], r.state_scales)) /
               (r.t_end - t_half);
      };
      c.growth_nonlinear = growth(nl.x);
      c.growth_linear = growth(lin);
      const double n0 = scaled_norm(lin.front(), r.state_scales);
      c.final_norm_nonlinear = scaled_norm(nl.x.back(), r.state_scales) / n0;
      c.final_norm_linear = scaled_norm(lin.back(), r.state_scales) / n0;
      r.all_grow_linear = r.all_grow_linear && c.final_norm_linear > 1;
      r.all_grow_nonlinear = r.all_grow_nonlinear && c.final_norm_nonlinear > 1;
      errors[j] = c.error;
      if (j == 0) r.max_relative_error = std::max(r.max_relative_error, c.relative_error);
      r.cases.push_back(c);
    }
    // Errors at the integration-accuracy floor (relative 1e-8, e.g. a mode that has decayed to
    // roundoff) carry no order information: such a state counts as exact.
    const bool at_floor = errors[0] < 1e-8 * options.size;
    const double order =
        at_floor ? std::numeric_limits<double>::quiet_NaN() : std::log2(errors[0] / errors[1]);
    r.cases[r.cases.size() - 2].error_order = order;
    r.cases.back().error_order = order;
    if (!at_floor) {
      r.min_error_order = std::min(r.min_error_order, order);
      r.max_error_order = std::max(r.max_error_order, order);
    }
  }
  return r;
}

}  // namespace obstab::sim
