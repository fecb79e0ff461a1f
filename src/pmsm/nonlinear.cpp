// Nonlinear motor and observer models of paper 001 and their linearization at an operating point.
// See include/obstab/pmsm/nonlinear.hpp.
#include "obstab/pmsm/nonlinear.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

#include <fmt/format.h>

#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

namespace {

constexpr int n_unknowns = 7;  // the observer-side states x(2) ... x(8)
using Unknowns = Eigen::Matrix<double, n_unknowns, 1>;
using NewtonJacobian = Eigen::Matrix<double, n_unknowns, n_unknowns>;
using StateVector = Eigen::Matrix<double, LoopModel::n_states, 1>;

std::string describe(const ErrorDynamicsModel& m) {
  return fmt::format("pmsm operating point omega_m0 = {} rad/s, i_s0 = [{}, {}] A, loop {}",
                     format_value(m.op.omega_m0), format_value(m.op.i_s0(0)), format_value(m.op.i_s0(1)),
                     to_string(m.loop));
}

// Which equations Newton's method replaces by "state = its initial value" (see NewtonOptions).
struct Pins {
  bool psi_pm = false, x_e = false, R_s = false;
};
Pins pinned_states(const LoopModel& loop, double omega_m0) {
  const ObserverConstants& oc = loop.observer.constants;
  Pins p;
  if (loop.observer.loop == Loop::flux) {
    p.x_e = p.R_s = true;
    p.psi_pm = !(psi_adaptation_gain(oc, omega_m0) > 0.0);
  } else {
    p.psi_pm = true;
    const bool injection = schedule_f(omega_m0, oc.omega_delta) > 0.0;
    p.x_e = !injection;
    p.R_s = !injection || !(oc.alpha_R_prime > 0.0);
  }
  return p;
}

// Residual of the equilibrium: the derivatives of the observer-side states x(2) ... x(8) of the
// loop at (x, u0), with the pinned equations replaced. Unknowns y = x(2) ... x(8).
template <class T>
Eigen::Matrix<T, n_unknowns, 1> equilibrium_residual(const LoopModel& loop,
                                                     const Eigen::Matrix<T, n_unknowns, 1>& y,
                                                     const StateVector& x_init, const Eigen::Vector3d& u0,
                                                     const Pins& pins) {
  Eigen::Matrix<T, Eigen::Dynamic, 1> x(LoopModel::n_states), u(LoopModel::n_inputs);
  x(0) = T(x_init(0));
  x(1) = T(x_init(1));
  for (int i = 0; i < n_unknowns; ++i) x(2 + i) = y(i);
  for (int i = 0; i < LoopModel::n_inputs; ++i) u(i) = T(u0(i));
  const Eigen::Matrix<T, Eigen::Dynamic, 1> f = loop(x, u);
  Eigen::Matrix<T, n_unknowns, 1> r = f.template tail<n_unknowns>();
  if (pins.psi_pm) r(4) = T(y(4) - x_init(6));
  if (pins.x_e) r(5) = T(y(5) - x_init(7));
  if (pins.R_s) r(6) = T(y(6) - x_init(8));
  return r;
}

void residual_and_jacobian(const LoopModel& loop, const Unknowns& y, const StateVector& x_init,
                           const Eigen::Vector3d& u0, const Pins& pins, Unknowns& r, NewtonJacobian& J) {
  using AD = Eigen::AutoDiffScalar<Unknowns>;
  Eigen::Matrix<AD, n_unknowns, 1> ya;
  for (int i = 0; i < n_unknowns; ++i) ya(i) = AD(y(i), n_unknowns, i);
  const Eigen::Matrix<AD, n_unknowns, 1> ra = equilibrium_residual(loop, ya, x_init, u0, pins);
  for (int i = 0; i < n_unknowns; ++i) {
    r(i) = ra(i).value();
    if (ra(i).derivatives().size() == n_unknowns)
      J.row(i) = ra(i).derivatives().transpose();
    else
      J.row(i).setZero();
  }
}

// The observer's constants: those of the model with the inductance-dependent ones from `obs`.
ObserverConstants constants_for(const ObserverConstants& c, const MotorParameters& obs) {
  ObserverConstants o = c;
  o.k_psi_prime = c.k_psi_prime * (obs.L_d / c.L_d);  // k'_psi = k_psi_pu omega_B L_d
  o.L_d = obs.L_d;
  o.L_q = obs.L_q;
  return o;
}

std::string non_salient_rule(const char* who, const MotorParameters& m) {
  return detail::rule(
      std::string(who) + ".L_q", m.L_q,
      fmt::format("must differ from {}.L_d = {} for the resistance loop (K_eps = 0 in (13): HF "
                  "signal injection gives no position information on a non-salient motor) (H)",
                  who, m.L_d));
}

}  // namespace

std::string NewtonOptions::validate() const {
  if (max_iterations < 1)
    return rule_message("pmsm::NewtonOptions::max_iterations", max_iterations, "must be >= 1");
  if (!(std::isfinite(step_tolerance) && step_tolerance > 0.0))
    return rule_message("pmsm::NewtonOptions::step_tolerance", step_tolerance, "must be finite and > 0");
  return "";
}

namespace {

enum class NewtonStatus { converged, not_converged, singular, non_finite };
struct NewtonResult {
  NewtonStatus status = NewtonStatus::not_converged;
  Unknowns y = Unknowns::Zero();
  int iterations = 0;
  double rcond = 0.0;  // of the last equilibrated Jacobian
};

// Newton's method on equilibrium_residual from y (x_pin: the motor flux and the pinned values).
NewtonResult newton_solve(const LoopModel& loop, Unknowns y, const StateVector& x_pin,
                          const Eigen::Vector3d& u0, const Pins& pins, const NewtonOptions& newton) {
  NewtonResult res;
  Unknowns r;
  NewtonJacobian J;
  for (int k = 1; k <= newton.max_iterations; ++k) {
    residual_and_jacobian(loop, y, x_pin, u0, pins, r, J);
    if (!r.allFinite() || !J.allFinite()) {
      res.status = NewtonStatus::non_finite;
      return res;
    }
    // Singularity test on the equilibrated Jacobian (rows, then columns scaled to unit maximum).
    Eigen::Matrix<double, n_unknowns, 1> rs = J.cwiseAbs().rowwise().maxCoeff();
    for (int i = 0; i < n_unknowns; ++i) rs(i) = rs(i) > 0.0 ? 1.0 / rs(i) : 1.0;
    NewtonJacobian S = rs.asDiagonal() * J;
    Eigen::Matrix<double, 1, n_unknowns> cs = S.cwiseAbs().colwise().maxCoeff();
    for (int i = 0; i < n_unknowns; ++i) cs(i) = cs(i) > 0.0 ? 1.0 / cs(i) : 1.0;
    S = S * cs.asDiagonal();
    const Eigen::MatrixXd Sd = S;
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Sd).singularValues();
    res.rcond = sv(n_unknowns - 1) / sv(0);
    if (!(res.rcond > 1e-12)) {
      res.status = NewtonStatus::singular;
      return res;
    }
    const Eigen::VectorXd rhs = rs.asDiagonal() * r;
    const Eigen::VectorXd sol = Eigen::PartialPivLU<Eigen::MatrixXd>(Sd).solve(rhs);
    const Unknowns dy = -(cs.transpose().asDiagonal() * sol);
    y += dy;
    res.iterations = k;
    if (!y.allFinite()) {
      res.status = NewtonStatus::non_finite;
      return res;
    }
    if (dy.cwiseAbs().maxCoeff() <= newton.step_tolerance * std::max(1.0, y.cwiseAbs().maxCoeff())) {
      res.status = NewtonStatus::converged;
      res.y = y;
      return res;
    }
  }
  return res;
}

// The motor's parameters moved the fraction t of the way to the observer's (R_s, L_d, L_q, psi_pm).
MotorParameters between(const MotorParameters& motor, const MotorParameters& obs, double t) {
  if (t >= 1.0) return obs;
  MotorParameters p = obs;
  p.R_s = motor.R_s + t * (obs.R_s - motor.R_s);
  p.L_d = motor.L_d + t * (obs.L_d - motor.L_d);
  p.L_q = motor.L_q + t * (obs.L_q - motor.L_q);
  p.psi_pm = motor.psi_pm + t * (obs.psi_pm - motor.psi_pm);
  return p;
}

// The composed model with the observer's parameters `obs` and the values Newton's method starts
// from and pins (the observer on the motor's state with its own parameters: i_s_est = i_s0).
struct Problem {
  LoopModel loop;
  StateVector x_init;
};
Problem problem(const ErrorDynamicsModel& model, const MotorParameters& obs, bool speed_only,
                const Eigen::Vector2d& psi_s0) {
  Problem p;
  p.loop.motor.parameters = model.motor;
  p.loop.observer.parameters = obs;
  p.loop.observer.constants = constants_for(model.observer, obs);
  if (speed_only) p.loop.observer.constants.k_psi_prime = 0.0;  // psi_pm_est pinned at the observer's psi_pm
  p.loop.observer.loop = model.loop;
  const Eigen::Vector2d i_s0 = model.op.i_s0;
  p.x_init << psi_s0(0), psi_s0(1), obs.L_d * i_s0(0) + obs.psi_pm, obs.L_q * i_s0(1), 0.0,
      -model.op.omega_m0, obs.psi_pm, 0.0, obs.R_s;
  return p;
}

std::string singular_message(const ErrorDynamicsModel& model, double rcond) {
  return describe(model) +
         ": no isolated equilibrium (the Jacobian of the observer is singular, smallest / largest singular "
         "value " +
         format_value(rcond) +
         "; e.g. omega_m0 = 0 in the flux loop, where the position is not observable, or no load in the "
         "resistance loop, where R_s is not)";
}

LoopLinearization build(const ErrorDynamicsModel& model, const MotorParameters& observer_parameters,
                        const NewtonOptions& newton, bool speed_only) {
  throw_if_invalid(model.motor.validate());
  throw_if_invalid(observer_parameters.validate());
  throw_if_invalid(newton.validate());
  if (!std::isfinite(model.op.omega_m0) || !model.op.i_s0.allFinite())
    throw InputError("operating point: omega_m0 and i_s0 must be finite");
  if (!(model.observer.L_d > 0.0 && model.observer.omega_B > 0.0 && model.observer.I_B > 0.0))
    throw InputError("pmsm observer constants: L_d, omega_B and I_B must be > 0 (use observer_constants())");
  if (model.loop == Loop::resistance) {
    if (!model.motor.salient()) throw InputError(non_salient_rule("pmsm", model.motor));
    if (!observer_parameters.salient())
      throw InputError(non_salient_rule("observer pmsm", observer_parameters));
    if ((observer_parameters.L_q > observer_parameters.L_d) != (model.motor.L_q > model.motor.L_d))
      throw InputError(detail::rule(
          "observer pmsm.L_q", observer_parameters.L_q,
          fmt::format("must be on the same side of observer pmsm.L_d = {} as pmsm.L_q = {} of pmsm.L_d = {} "
                      "(the sign of K_eps in (13) and (16)) (H)",
                      observer_parameters.L_d, model.motor.L_q, model.motor.L_d)));
  }

  // The motor held at the operating point: psi_s0 of (2), u_s0 with psi_s0' = 0 in (1).
  const double w_m = model.op.omega_m0;
  const Eigen::Vector2d i_s0 = model.op.i_s0;
  const Eigen::Vector2d psi_s0 = stator_flux(model.motor, i_s0);
  const Eigen::Vector3d u0(model.motor.R_s * i_s0(0) - w_m * psi_s0(1),
                           model.motor.R_s * i_s0(1) + w_m * psi_s0(0), w_m);

  const Problem target = problem(model, observer_parameters, speed_only, psi_s0);
  const Pins pins = pinned_states(target.loop, w_m);  // the same for every parameter set (see Pins)
  int iterations = 0;
  Unknowns y;
  const bool equal =
      observer_parameters.R_s == model.motor.R_s && observer_parameters.L_d == model.motor.L_d &&
      observer_parameters.L_q == model.motor.L_q && observer_parameters.psi_pm == model.motor.psi_pm;
  if (equal) {
    const NewtonResult r =
        newton_solve(target.loop, target.x_init.tail<n_unknowns>(), target.x_init, u0, pins, newton);
    iterations = r.iterations;
    if (r.status == NewtonStatus::singular) throw InputError(singular_message(model, r.rcond));
    if (r.status != NewtonStatus::converged)
      throw std::runtime_error(describe(model) +
                               ": Newton's method for the equilibrium did not converge in " +
                               std::to_string(newton.max_iterations) + " iterations");
    y = r.y;
  } else {
    // Continuation in the parameter error: from the exact observer (t = 0), whose equilibrium is the
    // motor's state, to the given one (t = 1) along the straight line of the four parameters. A step
    // is accepted when Newton's method converges from the last equilibrium and the position error
    // moves by at most 0.1 rad (so that the branch connected to the exact equilibrium is followed);
    // otherwise the step is halved, down to 1/1024 of the error.
    const Problem start = problem(model, model.motor, speed_only, psi_s0);
    const NewtonResult r0 =
        newton_solve(start.loop, start.x_init.tail<n_unknowns>(), start.x_init, u0, pins, newton);
    iterations = r0.iterations;
    if (r0.status == NewtonStatus::singular) throw InputError(singular_message(model, r0.rcond));
    if (r0.status != NewtonStatus::converged)
      throw std::runtime_error(
          describe(model) + ": Newton's method for the equilibrium did not converge in " +
          std::to_string(newton.max_iterations) + " iterations with exact observer parameters");
    y = r0.y;
    double t = 0.0, h = 1.0;
    constexpr double h_min = 1.0 / 1024.0, max_theta_step = 0.1;
    while (t < 1.0) {
      const double t_next = std::min(1.0, t + h);
      const Problem p = t_next >= 1.0 ? target
                                      : problem(model, between(model.motor, observer_parameters, t_next),
                                                speed_only, psi_s0);
      const NewtonResult r = newton_solve(p.loop, y, p.x_init, u0, pins, newton);
      iterations += r.iterations;
      const bool ok = r.status == NewtonStatus::converged && std::abs(r.y(2) - y(2)) <= max_theta_step;
      if (ok) {
        y = r.y;
        t = t_next;
        h = std::min(2.0 * h, 1.0);
        continue;
      }
      h *= 0.5;
      if (h < h_min)
        throw NoEquilibriumError(
            describe(model) + ": no equilibrium found: Newton's method (" +
                std::to_string(newton.max_iterations) +
                " iterations at most) followed the equilibrium from the exact observer parameters to " +
                fmt::format("{:.4g}", 100.0 * t) +
                " % of the parameter error (theta_m_err = " + fmt::format("{:.4g}", y(2)) +
                " rad there) and did not converge beyond; the equilibrium may end there (a fold: a larger "
                "parameter error leaves the observer without a steady state)",
            t, y(2));
    }
  }

  LoopLinearization out;
  LoopModel& loop = out.model;
  loop = target.loop;
  out.newton_iterations = iterations;
  out.x0.resize(LoopModel::n_states);
  out.x0 << psi_s0, y;
  out.u0 = u0;
  out.full = core::linearize_fixed<LoopModel::n_states, LoopModel::n_inputs>(loop, out.x0, out.u0);

  // The error coordinates w = phi(x, u) and their Jacobian T = dphi/dx at the equilibrium; at an
  // equilibrium the linearization in w is T A T^{-1} (the u-dependence of phi only shifts B).
  const Eigen::VectorXd xu =
      (Eigen::VectorXd(LoopModel::n_states + LoopModel::n_inputs) << out.x0, out.u0).finished();
  const auto phi = [&loop](const Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1>& v) {
    const Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1> x = v.head(LoopModel::n_states);
    const Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1> u = v.tail(LoopModel::n_inputs);
    return loop.error_coordinates(x, u);
  };
  const Eigen::MatrixXd Tx = core::jacobian(phi, xu).leftCols(LoopModel::n_states);
  const Eigen::PartialPivLU<Eigen::MatrixXd> Tlu(Tx);
  const Eigen::MatrixXd Tinv = Tlu.inverse();
  const Eigen::MatrixXd Aw = Tx * out.full.A * Tinv;
  out.error = Aw.bottomRightCorner<7, 7>();
  out.motor_coupling = Aw.block<7, 2>(2, 0);
  std::vector<int> idx = closed_loop_state_indices(model.loop);
  if (speed_only) idx.resize(4);
  out.A.resize(static_cast<Eigen::Index>(idx.size()), static_cast<Eigen::Index>(idx.size()));
  for (size_t i = 0; i < idx.size(); ++i)
    for (size_t j = 0; j < idx.size(); ++j)
      out.A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = out.error(idx[i], idx[j]);
  out.state_names = closed_loop_state_names(model.loop);
  if (speed_only) out.state_names.resize(4);

  // (37): the psi_s_err rows, and the current error (6) as a function of w.
  const Eigen::MatrixXd Ci = core::jacobian(
                                 [&loop](const Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1>& x) {
                                   const ObserverModel::State<core::AutoDiff> z = loop.observer_state(x);
                                   const Vector2T<core::AutoDiff> e =
                                       loop.observer.current_error(z, loop.measured_current(x));
                                   Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1> v(2);
                                   v << e(0), e(1);
                                   return v;
                                 },
                                 out.x0) *
                             Tinv;
  // error-state columns of the inputs of (37): theta_m_err, psi_pm_err, R_s_err, omega_eps
  const int in[4] = {theta_m_err, psi_pm_err, R_s_err, omega_eps};
  OpenLoopModel& ol = out.open_loop;
  ol.A = out.error.topLeftCorner<2, 2>();
  ol.C = Ci.block<2, 2>(0, 2);
  for (int j = 0; j < 4; ++j) {
    ol.B.col(j) = out.error.block<2, 1>(0, in[j]);
    ol.D.col(j) = Ci.block<2, 1>(0, 2 + in[j]);
  }

  // The steady-state errors.
  {
    const Eigen::VectorXd w = loop.error_coordinates(out.x0, out.u0);
    LoopEquilibrium& e = out.equilibrium;
    e.psi_s_err = w.segment<2>(2);
    e.theta_m_err = w(2 + theta_m_err);
    e.omega_m_err = w(2 + omega_m_err);
    e.psi_pm_err = w(2 + psi_pm_err);
    e.omega_eps = w(2 + omega_eps);
    e.R_s_err = w(2 + R_s_err);
    const ObserverModel::State<double> z = loop.observer_state(out.x0);
    e.i_s_err = loop.observer.current_error(z, loop.measured_current(out.x0));
  }
  return out;
}

}  // namespace

LoopLinearization linearize_loop(const ErrorDynamicsModel& model, const MotorParameters& observer_parameters,
                                 const NewtonOptions& newton) {
  return build(model, observer_parameters, newton, false);
}

LoopLinearization linearize_loop(const ErrorDynamicsModel& model, const NewtonOptions& newton) {
  return build(model, model.motor, newton, false);
}

LoopLinearization linearize_speed_loop(const ErrorDynamicsModel& model,
                                       const MotorParameters& observer_parameters,
                                       const NewtonOptions& newton) {
  if (model.loop != Loop::flux)
    throw InputError("loop = " + to_string(model.loop) +
                     ": the observer without parameter adaptation needs the flux loop (no HF injection)");
  return build(model, observer_parameters, newton, true);
}

const std::vector<std::string>& mismatch_keys() {
  static const std::vector<std::string> keys{"pmsm.R_s", "pmsm.L_d", "pmsm.L_q", "pmsm.psi_pm"};
  return keys;
}

MotorParameters mismatched_parameters(const MotorParameters& motor,
                                      const std::vector<ParameterMismatch>& mismatches) {
  MotorParameters obs = motor;
  std::vector<std::string> seen;
  for (const ParameterMismatch& m : mismatches) {
    double* field = nullptr;
    if (m.key == "pmsm.R_s") field = &obs.R_s;
    if (m.key == "pmsm.L_d") field = &obs.L_d;
    if (m.key == "pmsm.L_q") field = &obs.L_q;
    if (m.key == "pmsm.psi_pm") field = &obs.psi_pm;
    if (field == nullptr)
      throw InputError(detail::rule(m.key, m.relative,
                                    "unknown mismatch key: must be one of pmsm.R_s, pmsm.L_d, pmsm.L_q, "
                                    "pmsm.psi_pm"));
    if (std::find(seen.begin(), seen.end(), m.key) != seen.end())
      throw InputError(detail::rule(m.key, m.relative, "mismatch given more than once"));
    seen.push_back(m.key);
    if (!(std::isfinite(m.relative) && m.relative > -1.0))
      throw InputError(detail::rule(m.key, m.relative,
                                    "must be finite and > -1 (relative error: the observer's value is "
                                    "(1 + value) times the motor's)"));
    *field *= 1.0 + m.relative;
  }
  throw_if_invalid(obs.validate());
  return obs;
}

}  // namespace obstab::pmsm
