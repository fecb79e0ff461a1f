// Held-observer validation of the IM analysis and the unstable-point search. See
// include/obstab/sim/im_validation.hpp.
#include "obstab/sim/im_validation.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "im_common.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"
#include "obstab/sim/im_observer.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- held observer (small-signal validation) ---------------------------------------------------

ImHeldObserver im_held_observer(const im::MotorParameters& motor, const im::ObserverOptions& observer,
                                const im::SpeedLoopOptions& speed, const im::OperatingPoint& point) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(observer.validate());
  throw_if_invalid(speed.validate());
  throw_if_invalid(point.validate());
  ImHeldObserver h;
  h.model.motor = motor;
  h.model.observer = observer;
  h.model.speed = speed;
  h.model.rotor_flux = point.rotor_flux;
  h.model.omega_r = point.omega_r;
  h.model.omega_slip = point.omega_slip;
  h.a = im_coefficients(motor);
  h.omega_r = point.omega_r;
  h.omega_e = point.omega_e();
  const im::SteadyState ss = im::steady_state(motor, point);  // flux frame, lambda_r on d
  h.x0 << ss.i_s.real(), ss.i_s.imag(), ss.lambda_r.real(), ss.lambda_r.imag();
  h.v0 << ss.u_s.real(), ss.u_s.imag();
  return h;
}

double im_held_speed_error(const ImHeldObserver& held, const Eigen::Matrix<double, 5, 1>& e) {
  const Eigen::Vector2d lambda_est = held.x0.tail<2>() + e.segment<2>(2);
  const double eps = -lambda_est(1) * e(0) + lambda_est(0) * e(1);  // (J lambda_est)^T e_i
  return held.model.speed.K_P * eps + e(4);
}

Eigen::Matrix<double, 5, 1> im_held_error_derivative(const ImHeldObserver& held,
                                                     const Eigen::Matrix<double, 5, 1>& e) {
  const Eigen::Vector4d x_est = held.x0 + e.head<4>();
  const Eigen::Vector2d e_i = e.head<2>();
  const double eps = -x_est(3) * e_i(0) + x_est(2) * e_i(1);                    // (J lambda_est)^T e_i
  const double omega_r_est = held.omega_r + held.model.speed.K_P * eps + e(4);  // (8)
  const im::ObserverGains<double> g = im::observer_gains(held.model.motor, omega_r_est, held.model.observer);
  // (5) in the frame rotating at omega_e: d/dt x = f(x) - omega_e J x; the motor state is constant
  // there, so de/dt = dx_est/dt.
  Eigen::Vector4d dx = im_observer_derivative<double>(held.a, g, omega_r_est, x_est, held.v0, e_i);
  dx(0) += held.omega_e * x_est(1);
  dx(1) -= held.omega_e * x_est(0);
  dx(2) += held.omega_e * x_est(3);
  dx(3) -= held.omega_e * x_est(2);
  Eigen::Matrix<double, 5, 1> de;
  de.head<4>() = dx;
  de(4) = held.model.speed.K_I * eps;  // (8), integral part
  return de;
}

Eigen::Matrix<double, 5, 5> im_held_jacobian_numeric(const ImHeldObserver& held) {
  // steps scaled to the state magnitudes (A, Vs, rad/s)
  const double scale[5] = {1.0, 1.0, 0.1, 0.1, 10.0};
  Eigen::Matrix<double, 5, 5> A;
  for (int j = 0; j < 5; ++j) {
    Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
    d(j) = 1e-6 * scale[j];
    A.col(j) = (im_held_error_derivative(held, d) - im_held_error_derivative(held, -d)) / (2.0 * d(j));
  }
  return A;
}

ImHeldStateMap im_held_state_map(const ImHeldObserver& held) {
  // See the header: x (analysis) = T e (held) + x_eq, T = I, x_eq = [0 0 0 0 omega_r].
  ImHeldStateMap map;
  map.T.setIdentity();
  map.offset.setZero();
  map.offset(4) = held.omega_r;
  return map;
}

im::ClosedLoopModel im_held_closed_loop_model(const ImHeldObserver& held) { return held.model; }

Eigen::Matrix<double, 5, 5> im_held_linear_model(const ImHeldObserver& held) {
  const ImHeldStateMap map = im_held_state_map(held);
  const Eigen::Matrix<double, 5, 5> A = im::closed_loop_linear(im_held_closed_loop_model(held)).A;
  return map.T.inverse() * A * map.T;  // similarity transform (exact: T = I)
}

ImHeldTrajectory simulate_im_held(const ImHeldObserver& held, const Eigen::Matrix<double, 5, 1>& e0,
                                  double t_end, double dt, int record_every) {
  if (!finite_positive(t_end)) throw InputError(rule_message("t_end", t_end, "must be > 0 (s)"));
  if (!finite_positive(dt)) throw InputError(rule_message("dt", dt, "must be > 0 (s)"));
  if (record_every < 1) throw InputError(rule_message("record_every", record_every, "must be >= 1"));
  ImHeldTrajectory out;
  Eigen::Matrix<double, 5, 1> e = e0;
  const long n = static_cast<long>(std::ceil(t_end / dt - 1e-9));
  const double h = t_end / static_cast<double>(n);
  out.t.push_back(0.0);
  out.e.push_back(e);
  for (long k = 1; k <= n; ++k) {
    const auto k1 = im_held_error_derivative(held, e);
    const auto k2 = im_held_error_derivative(held, e + 0.5 * h * k1);
    const auto k3 = im_held_error_derivative(held, e + 0.5 * h * k2);
    const auto k4 = im_held_error_derivative(held, e + h * k3);
    e += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (k % record_every == 0 || k == n) {
      out.t.push_back(k * h);
      out.e.push_back(e);
    }
    if (!e.allFinite()) break;
  }
  return out;
}

// ---- small-signal validation -----------------------------------------------------------------

std::string ImValidationOptions::validate() const {
  if (!std::isfinite(speed_rpm))
    return rule_message("sim::ImValidationOptions::speed_rpm", speed_rpm, "must be finite (r/min)");
  if (!std::isfinite(slip))
    return rule_message("sim::ImValidationOptions::slip", slip, "must be finite (rad/s)");
  if (!std::isfinite(rotor_flux) || rotor_flux < 0.0)
    return rule_message("sim::ImValidationOptions::rotor_flux", rotor_flux, "must be >= 0 (Vs; 0 = rated)");
  if (!finite_positive(size)) return rule_message("sim::ImValidationOptions::size", size, "must be > 0");
  if (!finite_positive(t_end))
    return rule_message("sim::ImValidationOptions::t_end", t_end, "must be > 0 (s)");
  if (!finite_positive(dt)) return rule_message("sim::ImValidationOptions::dt", dt, "must be > 0 (s)");
  if (dt > t_end)
    return rule_message("sim::ImValidationOptions::t_end", t_end,
                        "must be >= the integration step of " + format_value(dt) + " s");
  // Work bound: each of the 10 trajectories takes ceil(t_end / dt) RK4 steps.
  if (t_end / dt > static_cast<double>(kMaxSteps))
    return rule_message("sim::ImValidationOptions::t_end", t_end,
                        fmt::format("must be <= {} (s; at most {} RK4 steps of {} s per trajectory)",
                                    format_value(static_cast<double>(kMaxSteps) * dt), kMaxSteps,
                                    format_value(dt)));
  return "";
}

ImValidationResult validate_im_small_signal(const im::MotorParameters& motor,
                                            const im::ObserverOptions& observer,
                                            const im::SpeedLoopOptions& speed,
                                            const ImValidationOptions& options) {
  throw_if_invalid(options.validate());
  im::OperatingPoint op;
  op.omega_r = motor.rpm_to_electrical(options.speed_rpm);
  op.omega_slip = options.slip;
  op.rotor_flux = options.rotor_flux > 0.0 ? options.rotor_flux : im::rated_rotor_flux(motor);
  const ImHeldObserver held = im_held_observer(motor, observer, speed, op);
  ImValidationResult r;
  // Linear model: the IM analysis' own closed form (im::closed_loop_linear), mapped to the held
  // error coordinates by the similarity transform of im_held_state_map (5th state omega_I ->
  // omega_I - omega_r). The nonlinear side is the drive's observer (5) + adaptation (8)
  // (im_observer_derivative), an implementation independent of the analysis' model.
  r.A = im_held_linear_model(held);
  r.linear_model =
      "im::closed_loop_linear (IM analysis, 5-state closed loop) in held coordinates: "
      "e_5 = omega_I - omega_r, T = I";
  Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(r.A);
  r.spectral_abscissa = -INFINITY;
  for (int i = 0; i < 5; ++i) {
    r.eigenvalues.push_back(es.eigenvalues()(i));
    r.spectral_abscissa = std::max(r.spectral_abscissa, es.eigenvalues()(i).real());
  }
  r.linear_unstable = r.spectral_abscissa > 0.0;
  const Eigen::Matrix<std::complex<double>, 5, 5> V = es.eigenvectors();
  const Eigen::Matrix<std::complex<double>, 5, 5> V_inv = V.inverse();
  const auto exp_At = [&](double t, const Eigen::Matrix<double, 5, 1>& e0) {
    const Eigen::Matrix<std::complex<double>, 5, 1> z =
        V * (es.eigenvalues().array() * t).exp().matrix().asDiagonal() *
        (V_inv * e0.cast<std::complex<double>>());
    return Eigen::Matrix<double, 5, 1>(z.real());
  };
  const double scale[5] = {0.5, 0.5, 0.02, 0.02, 5.0};
  const char* names[5] = {"e_id", "e_iq", "e_lambda_d", "e_lambda_q", "omega_I"};
  // About 200 recorded samples per trajectory; the step count is bounded by validate().
  const long steps = static_cast<long>(std::ceil(options.t_end / options.dt - 1e-9));
  const int record_every = static_cast<int>(std::max(1L, steps / 200));
  r.min_error_order = INFINITY;
  r.max_error_order = -INFINITY;
  r.all_grow_nonlinear = r.all_decay_nonlinear = true;
  for (int j = 0; j < 5; ++j) {
    double errors[2] = {0, 0};
    for (int half = 0; half < 2; ++half) {
      Eigen::Matrix<double, 5, 1> e0 = Eigen::Matrix<double, 5, 1>::Zero();
      e0(j) = options.size * scale[j] * (half ? 0.5 : 1.0);
      const ImHeldTrajectory tr = simulate_im_held(held, e0, options.t_end, options.dt, record_every);
      double err = 0, ref = 0;
      Eigen::Matrix<double, 5, 1> lin_end = e0;
      for (std::size_t i = 0; i < tr.t.size(); ++i) {
        const Eigen::Matrix<double, 5, 1> lin = exp_At(tr.t[i], e0);
        Eigen::Matrix<double, 5, 1> d = tr.e[i] - lin, ls = lin;
        for (int q = 0; q < 5; ++q) {
          d(q) /= scale[q];
          ls(q) /= scale[q];
        }
        err = std::max(err, d.norm());
        ref = std::max(ref, ls.norm());
        lin_end = lin;
      }
      const auto scaled_norm = [&](const Eigen::Matrix<double, 5, 1>& v) {
        double n2 = 0;
        for (int q = 0; q < 5; ++q) n2 += (v(q) / scale[q]) * (v(q) / scale[q]);
        return std::sqrt(n2);
      };
      ImValidationCase c;
      c.state = names[j];
      c.size = e0(j);
      c.error = std::isfinite(err) ? err : INFINITY;
      c.relative_error = ref > 0 ? c.error / ref : INFINITY;
      c.error_order = NAN;
      c.growth_linear = scaled_norm(lin_end) / scaled_norm(e0);
      c.growth_nonlinear = tr.e.back().allFinite() ? scaled_norm(tr.e.back()) / scaled_norm(e0) : INFINITY;
      r.all_grow_nonlinear = r.all_grow_nonlinear && c.growth_nonlinear > 1.0;
      r.all_decay_nonlinear = r.all_decay_nonlinear && c.growth_nonlinear < 1.0;
      r.max_relative_error = std::max(r.max_relative_error, c.relative_error);
      errors[half] = c.error;
      r.cases.push_back(c);
    }
    const double order = std::log2(errors[0] / errors[1]);
    r.cases[r.cases.size() - 2].error_order = order;  // both cases of the state carry it
    r.cases[r.cases.size() - 1].error_order = order;
    r.min_error_order = std::min(r.min_error_order, order);
    r.max_error_order = std::max(r.max_error_order, order);
  }
  return r;
}

// ---- the most unstable regenerating point ------------------------------------------------------

ImMapChoice im_unstable_regen_point(const ImDriveOptions& options) {
  throw_if_invalid(options.validate());
  const im::MotorParameters& motor = options.plant;
  const double flux = options.control.rotor_flux_ref;
  const double T_N = motor.rated_torque();
  const auto slip_of_load = [&](double load_pu) {  // at constant flux: linear in the torque
    return im::operating_point_from_torque(motor, 0.0, load_pu * T_N, flux).omega_slip;
  };
  constexpr double kLoadMin = -1.75, kLoadMax = -0.25;  // p.u. of rated torque
  im::MapOptions grid;
  grid.speed_rpm_min = 25.0;
  grid.speed_rpm_max = 400.0;
  grid.speed_points = 16;  // 25 r/min steps
  grid.slip_min = slip_of_load(kLoadMin);
  grid.slip_max = slip_of_load(kLoadMax);
  grid.slip_points = 7;  // 25 % load steps
  im::ObserverOptions conventional = options.observer;
  conventional.method = im::ObserverMethod::conventional;
  const core::StabilityMap map = im::stability_map(motor, conventional, options.speed, flux, grid);
  ImMapChoice c;
  c.unstable_points = im::not_stable_points(map);
  c.total_points = static_cast<int>(map.verdict.size());
  // the most unstable point: largest spectral abscissa among the points that are not stable
  std::size_t best_i = 0, best_j = 0;
  bool found = false;
  for (std::size_t i = 0; i < map.p1.size(); ++i)
    for (std::size_t j = 0; j < map.p2.size(); ++j) {
      const double alpha = map.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      if (map.at(i, j) != core::Verdict::stable &&
          (!found ||
           alpha > map.max_real_part(static_cast<Eigen::Index>(best_i), static_cast<Eigen::Index>(best_j)))) {
        best_i = i;
        best_j = j;
        found = true;
      }
    }
  if (!found)
    throw InputError(
        rule_message("im.observer.k", conventional.k,
                     "scenario unstable-regen: the conventional gains have no unstable point in the "
                     "regenerating region 25-400 r/min x 25-175 % load of this drive"));
  const int j = static_cast<int>(best_j);
  c.speed_rpm = map.p1[best_i];
  c.load_pu = kLoadMin + (kLoadMax - kLoadMin) * j / (grid.slip_points - 1);
  c.slip = map.p2[best_j];
  c.max_real_part = map.max_real_part(static_cast<Eigen::Index>(best_i), static_cast<Eigen::Index>(best_j));
  im::ClosedLoopModel proposed;
  proposed.motor = motor;
  proposed.observer = options.observer;
  proposed.speed = options.speed;
  proposed.observer.method = im::ObserverMethod::proposed;
  proposed.omega_r = motor.rpm_to_electrical(c.speed_rpm);
  proposed.omega_slip = c.slip;
  proposed.rotor_flux = flux;
  c.max_real_part_proposed = im::closed_loop_verdict(proposed).max_real_part;
  return c;
}

}  // namespace obstab::sim
