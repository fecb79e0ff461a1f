// Nonlinear motor and observer models of paper 002 and their linearization at an operating
// point. See include/obstab/im/nonlinear.hpp.
#include "obstab/im/nonlinear.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

#include "obstab/error.hpp"

namespace obstab::im {

namespace {

constexpr int n_unknowns = 11;  // motor states (4), u_d, u_q, observer states (5)
using Unknowns = Eigen::Matrix<double, n_unknowns, 1>;
using NewtonJacobian = Eigen::Matrix<double, n_unknowns, n_unknowns>;

std::string describe(const ClosedLoopModel& p) {
  return "im operating point omega_r = " + format_value(p.omega_r) +
         " rad/s, omega_slip = " + format_value(p.omega_slip) +
         " rad/s, rotor_flux = " + format_value(p.rotor_flux) + " Vs";
}

// Residual of the equilibrium: the 9 state derivatives of the loop at input [u_d u_q omega_r],
// then lambda_d - |lambda_r| and lambda_q. Unknowns z = [x_motor (4), u_d, u_q, x_observer (5)].
template <class T>
Eigen::Matrix<T, n_unknowns, 1> equilibrium_residual(const AdaptiveLoopModel& loop,
                                                     const Eigen::Matrix<T, n_unknowns, 1>& z, double omega_r,
                                                     double rotor_flux) {
  const Eigen::Matrix<T, 4, 1> xm = z.template head<4>();
  const Eigen::Matrix<T, 5, 1> xo = z.template segment<5>(6);
  const T u_d = z(4), u_q = z(5), w_r = T(omega_r);
  Eigen::Matrix<T, n_unknowns, 1> r;
  r.template head<4>() = loop.motor.derivative(xm, u_d, u_q, w_r, loop.omega_k);
  r(4) = xm(2) - rotor_flux;
  r(5) = xm(3);
  r.template segment<5>(6) = loop.observer.derivative(xo, xm(0), xm(1), u_d, u_q, loop.omega_k);
  // K_I = 0: omega_I is constant; pin it at omega_r.
  if (!(loop.observer.speed.K_I > 0.0)) r(10) = xo(4) - omega_r;
  return r;
}

// Value and AutoDiff Jacobian of the residual at z.
void residual_and_jacobian(const AdaptiveLoopModel& loop, const Unknowns& z, double omega_r,
                           double rotor_flux, Unknowns& r, NewtonJacobian& J) {
  using AD = Eigen::AutoDiffScalar<Unknowns>;
  Eigen::Matrix<AD, n_unknowns, 1> za;
  for (int i = 0; i < n_unknowns; ++i) za(i) = AD(z(i), n_unknowns, i);
  const Eigen::Matrix<AD, n_unknowns, 1> ra = equilibrium_residual(loop, za, omega_r, rotor_flux);
  for (int i = 0; i < n_unknowns; ++i) {
    r(i) = ra(i).value();
    J.row(i) = ra(i).derivatives().transpose();
  }
}

enum class NewtonStatus { converged, singular, non_finite, not_converged };

// Newton's method on the equilibrium residual from z (updated in place). Singular when the row-
// and column-equilibrated Jacobian has smallest / largest singular value <= 1e-12 (rcond).
NewtonStatus newton_solve(const AdaptiveLoopModel& loop, Unknowns& z, double w_r, double flux,
                          int max_iterations, double step_tolerance, int& iterations, double& rcond,
                          bool damped = false) {
  Unknowns r;
  NewtonJacobian J;
  for (int k = 1; k <= max_iterations; ++k) {
    residual_and_jacobian(loop, z, w_r, flux, r, J);
    if (!r.allFinite() || !J.allFinite()) return NewtonStatus::non_finite;
    // Singularity test on the equilibrated Jacobian (rows, then columns scaled to unit maximum).
    Eigen::Matrix<double, n_unknowns, 1> rs = J.cwiseAbs().rowwise().maxCoeff();
    for (int i = 0; i < n_unknowns; ++i) rs(i) = rs(i) > 0.0 ? 1.0 / rs(i) : 1.0;
    NewtonJacobian S = rs.asDiagonal() * J;
    Eigen::Matrix<double, 1, n_unknowns> cs = S.cwiseAbs().colwise().maxCoeff();
    for (int i = 0; i < n_unknowns; ++i) cs(i) = cs(i) > 0.0 ? 1.0 / cs(i) : 1.0;
    S = S * cs.asDiagonal();
    const Eigen::MatrixXd Sd = S;
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Sd).singularValues();
    rcond = sv(n_unknowns - 1) / sv(0);
    if (!(rcond > 1e-12)) return NewtonStatus::singular;
    const Eigen::VectorXd rhs = rs.asDiagonal() * r;
    const Eigen::VectorXd y = Eigen::PartialPivLU<Eigen::MatrixXd>(Sd).solve(rhs);
    Unknowns dz = -(cs.transpose().asDiagonal() * y);
    if (damped) {
      // Backtracking: halve the step until the row-scaled residual decreases (at most 10 times).
      const double r0 = (rs.asDiagonal() * r).norm();
      for (int h = 0; h < 10; ++h) {
        const Unknowns trial = z + dz;
        const Unknowns rt = equilibrium_residual<double>(loop, trial, w_r, flux);
        if (rt.allFinite() && (rs.asDiagonal() * rt).norm() < r0) break;
        dz *= 0.5;
      }
    }
    z += dz;
    iterations = k;
    if (!z.allFinite()) return NewtonStatus::non_finite;
    if (dz.cwiseAbs().maxCoeff() <= step_tolerance * std::max(1.0, z.cwiseAbs().maxCoeff()))
      return NewtonStatus::converged;
  }
  return NewtonStatus::not_converged;
}

// x = P [x_motor; e; rest] with e = x_observer - x_motor (the first 4 observer states).
Eigen::MatrixXd error_coordinates(int n) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < 4; ++i) P(4 + i, i) = 1.0;
  return P;
}
Eigen::MatrixXd error_coordinates_inverse(int n) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < 4; ++i) P(4 + i, i) = -1.0;
  return P;
}

}  // namespace

std::string NewtonOptions::validate() const {
  if (max_iterations < 1)
    return rule_message("im::NewtonOptions::max_iterations", max_iterations, "must be >= 1");
  if (!(std::isfinite(step_tolerance) && step_tolerance > 0.0))
    return rule_message("im::NewtonOptions::step_tolerance", step_tolerance, "must be finite and > 0");
  if (continuation_steps < 0 || continuation_steps > 1000)
    return rule_message("im::NewtonOptions::continuation_steps", continuation_steps,
                        "must be >= 0 and <= 1000");
  return "";
}

LoopLinearization linearize_loop(const ClosedLoopModel& point, const MotorParameters& observer_parameters,
                                 const NewtonOptions& newton) {
  throw_if_invalid(point.validate());
  throw_if_invalid(observer_parameters.validate());
  throw_if_invalid(newton.validate());
  LoopLinearization out;
  AdaptiveLoopModel& loop = out.model;
  loop.motor.parameters = point.motor;
  loop.observer.parameters = observer_parameters;
  loop.observer.gains = point.observer;
  loop.observer.speed = point.speed;
  loop.omega_k = point.omega_e();
  const double w_r = point.omega_r, flux = point.rotor_flux;

  // Initial guess: magnetizing current only, back-EMF voltage, observer at the motor's state.
  Unknowns z;
  const double i0 = flux / point.motor.L_m;
  z << i0, 0.0, flux, 0.0, 0.0, point.omega_e() * flux, i0, 0.0, flux, 0.0, w_r;
  const int steps = newton.continuation_steps;
  if (steps == 0) {
    double rcond = 0.0;
    const NewtonStatus st = newton_solve(loop, z, w_r, flux, newton.max_iterations, newton.step_tolerance,
                                         out.newton_iterations, rcond);
    if (st == NewtonStatus::singular)
      throw InputError(describe(point) +
                       ": no isolated equilibrium (the Jacobian of the motor and observer is " +
                       "singular, smallest / largest singular value " + format_value(rcond) +
                       "; e.g. omega_e = 0, where the speed is not observable)");
    if (st == NewtonStatus::non_finite)
      throw std::runtime_error(describe(point) +
                               ": Newton's method for the equilibrium reached a non-finite value");
    if (st != NewtonStatus::converged)
      throw std::runtime_error(describe(point) +
                               ": Newton's method for the equilibrium did not converge in " +
                               std::to_string(newton.max_iterations) + " iterations");
  } else {
    // The exact observer's equilibrium, then steps along the straight line of the parameters;
    // a step whose Newton solve does not converge in kStepIterations iterations (or meets a
    // singular Jacobian) is halved, down to 1/256 of the nominal step.
    constexpr int kStepIterations = 20;
    const MotorParameters& from = point.motor;
    const MotorParameters& to = observer_parameters;
    MotorParameters& o = loop.observer.parameters;
    const auto at = [&](double t) {
      o.R_s = from.R_s + t * (to.R_s - from.R_s);
      o.R_r = from.R_r + t * (to.R_r - from.R_r);
      o.L_m = from.L_m + t * (to.L_m - from.L_m);
      o.L_s = from.L_s + t * (to.L_s - from.L_s);
      o.L_r = from.L_r + t * (to.L_r - from.L_r);
      if (t == 1.0) o = to;
    };
    at(0.0);
    double rcond = 0.0;
    const NewtonStatus st0 = newton_solve(loop, z, w_r, flux, newton.max_iterations, newton.step_tolerance,
                                          out.newton_iterations, rcond);
    if (st0 == NewtonStatus::singular)
      throw InputError(describe(point) +
                       ": no isolated equilibrium (the Jacobian of the motor and the exact " +
                       "observer is singular, smallest / largest singular value " + format_value(rcond) +
                       "; e.g. omega_e = 0, where the speed is not observable)");
    if (st0 != NewtonStatus::converged)
      throw std::runtime_error(describe(point) +
                               ": Newton's method for the exact observer's equilibrium did not "
                               "converge in " +
                               std::to_string(newton.max_iterations) + " iterations");
    // A step may move the speed estimate (omega_I) by at most 0.1 max(1, |omega_r|, |omega_e|) rad/s
    // and the observer's flux by at most 0.1 |lambda_r|: a larger move is a jump to another
    // branch of equilibria, not the continuation of this one. At most 16 n solves in all.
    const double nominal = 1.0 / steps, smallest = nominal / 256.0;
    const double max_speed_move = 0.1 * std::max({1.0, std::abs(w_r), std::abs(point.omega_e())});
    const double max_flux_move = 0.1 * flux;
    double t = 0.0, dt = nominal;
    int solves = 0;
    while (t < 1.0) {
      const double t_next = std::min(1.0, t + dt);
      at(t_next);
      Unknowns trial = z;
      int iterations = 0;
      if (++solves <= 16 * steps &&
          newton_solve(loop, trial, w_r, flux, kStepIterations, newton.step_tolerance, iterations, rcond,
                       true) == NewtonStatus::converged &&
          std::abs(trial(10) - z(10)) <= max_speed_move &&
          std::hypot(trial(8) - z(8), trial(9) - z(9)) <= max_flux_move) {
        z = trial;
        t = t_next;
        out.newton_iterations += iterations;
        dt = std::min(nominal, 2.0 * dt);
        continue;
      }
      dt *= 0.5;
      if (dt < smallest || solves >= 16 * steps)
        throw std::runtime_error(describe(point) + ": the equilibrium is lost " + format_value(t) +
                                 " of the way from the exact observer's parameters to the given ones " +
                                 "(continuation: no equilibrium near the previous one)");
    }
  }

  out.x0.resize(9);
  out.x0 << z.head<4>(), z.segment<5>(6);
  out.u0 = Eigen::Vector3d(z(4), z(5), w_r);
  out.full = core::linearize_fixed<9, 3>(loop, out.x0, out.u0);
  {
    const Eigen::Matrix<double, 5, 1> xo = out.x0.segment<5>(4);
    out.omega_r_est = loop.observer.speed_estimate(xo, out.x0(0), out.x0(1));
  }

  // Error coordinates [x_motor; e; omega_I].
  const Eigen::MatrixXd P = error_coordinates(9), Pinv = error_coordinates_inverse(9);
  const Eigen::MatrixXd Az = Pinv * out.full.A * P, Bz = Pinv * out.full.B;
  // omega_r_est = K_P eps + omega_I as a function of x, by AutoDiff.
  const Eigen::MatrixXd Cx = core::jacobian(
      [&loop](const Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1>& x) {
        const Eigen::Matrix<core::AutoDiff, 5, 1> xo = x.segment<5>(4);
        Eigen::Matrix<core::AutoDiff, Eigen::Dynamic, 1> y(1);
        y(0) = loop.observer.speed_estimate(xo, x(0), x(1));
        return y;
      },
      out.x0);
  const Eigen::MatrixXd Cz = Cx * P;
  out.error.A = Az.bottomRightCorner<5, 5>();
  out.error.B = Bz.bottomRows<5>().col(2);
  out.error.C = Cz.rightCols<5>();
  out.motor_coupling = Az.bottomLeftCorner<5, 4>();

  // The observer error system of (9): speed estimate as an input, e in the rotor-flux frame.
  OpenEstimatorModel open;
  open.motor = loop.motor;
  open.observer = loop.observer;
  open.omega_k = loop.omega_k;
  const Eigen::VectorXd xo0 = out.x0.head<8>();
  const Eigen::Vector4d uo0(out.u0(0), out.u0(1), w_r, out.omega_r_est);
  const core::Linearization lo = core::linearize_fixed<8, 4>(open, xo0, uo0);
  const Eigen::MatrixXd Ao = error_coordinates_inverse(8) * lo.A * error_coordinates(8);
  const Eigen::MatrixXd Bo = error_coordinates_inverse(8) * lo.B;
  core::RealStateSpace& s = out.observer_error;
  s.A = Ao.bottomRightCorner<4, 4>();
  // input (omega_r - omega_r_est) |lambda_r| at fixed omega_r: d/du = -(1/|lambda_r|) d/d omega_r_est
  s.B = -Bo.bottomRows<4>().col(3) / flux;
  s.C = Eigen::MatrixXd::Zero(1, 4);
  s.C(0, 1) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.state_names = {"e_id", "e_iq", "e_lambda_d", "e_lambda_q"};
  s.input_names = {"speed_error_flux"};
  s.output_names = {"e_iq"};
  return out;
}

LoopLinearization linearize_loop(const ClosedLoopModel& point, const NewtonOptions& newton) {
  return linearize_loop(point, point.motor, newton);
}

}  // namespace obstab::im
