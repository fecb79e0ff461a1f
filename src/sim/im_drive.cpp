// Nonlinear time-domain drive of paper 002: plant (1)-(4) with mechanics, observer (5)-(8),
// rotor-flux-oriented speed control, scenarios of Section IV. See include/obstab/sim/im_drive.hpp.
#include "obstab/sim/im_drive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <sstream>
#include <utility>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "obstab/error.hpp"
#include "obstab/sim/sampled_drive.hpp"

namespace obstab::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
// A number in a scenario description, rounded to 10 significant digits for reading ("-175", not
// the round trip of 100 * -1.7499999999999998); error messages use obstab::format_value instead,
// which quotes the value exactly as given.
std::string describe_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

double rpm_to_rad_s(double rpm) { return rpm * 2.0 * kPi / 60.0; }
double rad_s_to_rpm(double w) { return w * 60.0 / (2.0 * kPi); }

// 2-D rotation by angle (stationary <-> rotor-flux frame).
Eigen::Vector2d rotate(const Eigen::Vector2d& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v(0) - s * v(1), s * v(0) + c * v(1)};
}

}  // namespace

// ---- machine model (formulas from im::MotorParameters) -------------------------------------------

ImCoefficients im_coefficients(const im::MotorParameters& m) {
  ImCoefficients a{};
  a.a_r11 = m.a_r11();                    // (3) A11
  a.a_r12 = m.a_r12();                    // (3) A12, real part
  a.a_i12_per_speed = m.a_i12(1.0);       // (3) A12, imaginary part per unit speed
  a.a_r21 = m.a_r21();                    // (3) A21
  a.a_r22 = m.a_r22();                    // (3) A22, real part (imaginary part: omega_r)
  a.b_1 = m.b_1();                        // (3) B1
  a.c = m.c();
  a.sigma = m.sigma();
  a.tau_r = m.tau_r();
  a.pole_pairs = m.pole_pairs();
  a.k_t = 1.5 * m.pole_pairs() * m.L_m / m.L_r;  // as im::MotorParameters::torque
  return a;
}

// ---- options ------------------------------------------------------------------------------------

std::string ImMechanics::validate() const {
  if (!finite_positive(J)) return rule_message("sim.im.J", J, "must be > 0 (kg m^2)");
  if (!std::isfinite(B) || B < 0.0) return rule_message("sim.im.B", B, "must be >= 0 (N m s)");
  return "";
}

std::string ImControlOptions::validate() const {
  if (!finite_positive(speed_bandwidth_hz))
    return rule_message("sim.im.speed_bandwidth_hz", speed_bandwidth_hz, "must be > 0 (Hz)");
  if (!finite_positive(current_bandwidth_hz))
    return rule_message("sim.im.current_bandwidth_hz", current_bandwidth_hz, "must be > 0 (Hz)");
  if (!finite_positive(rotor_flux_ref))
    return rule_message("sim.im.rotor_flux_ref", rotor_flux_ref, "must be > 0 (Vs)");
  if (!finite_positive(torque_max_pu))
    return rule_message("sim.im.torque_max_pu", torque_max_pu, "must be > 0 (p.u.)");
  if (!finite_positive(current_max)) return rule_message("sim.im.current_max", current_max, "must be > 0 (A)");
  if (!finite_positive(U_dc)) return rule_message("sim.im.U_dc", U_dc, "must be > 0 (V)");
  return "";
}

std::string ImDriveOptions::validate() const {
  std::string why = plant.validate();
  if (!why.empty()) return "plant: " + why;
  why = observer_model.validate();
  if (!why.empty()) return "observer model: " + why;
  for (const std::string& w :
       {mechanics.validate(), observer.validate(), speed.validate(), control.validate()})
    if (!w.empty()) return w;
  if (!finite_positive(T_s) || T_s > 1e-2) return rule_message("sim.im.T_s", T_s, "must be in (0, 0.01] (s)");
  if (plant_substeps < 1) return rule_message("sim.im.plant_substeps", plant_substeps, "must be >= 1");
  if (record_every < 1) return rule_message("sim.im.record_every", record_every, "must be >= 1");
  if (!finite_positive(switching_period))
    return rule_message("sim.im.switching_period", switching_period, "must be > 0 (s)");
  if (!std::isfinite(dead_time) || dead_time < 0.0 || dead_time >= switching_period)
    return rule_message("sim.im.dead_time", dead_time, "must be in [0, switching_period) (s)");
  if (!finite_positive(divergence_speed_error))
    return rule_message("sim.im.divergence_speed_error", divergence_speed_error, "must be > 0 (rad/s)");
  return "";
}

// ---- observer (5)-(8) ---------------------------------------------------------------------------

ImAdaptiveObserver::ImAdaptiveObserver(const im::MotorParameters& model,
                                       const im::ObserverOptions& observer,
                                       const im::SpeedLoopOptions& speed, double T_s)
    : model_(model), coefficients_(), options_(observer), speed_(speed), T_s_(T_s) {
  throw_if_invalid(model.validate());
  throw_if_invalid(observer.validate());
  throw_if_invalid(speed.validate());
  if (!finite_positive(T_s)) throw InputError(rule_message("T_s", T_s, "must be > 0 (s)"));
  coefficients_ = im_coefficients(model_);
  gains_ = im::observer_gains(model_, 0.0, options_);
}

void ImAdaptiveObserver::reset(const Eigen::Vector4d& x_est, double omega_r_est) {
  x_est_ = x_est;
  integral_ = omega_r_est;
  omega_r_est_ = omega_r_est;
  e_i_.setZero();
  gains_ = im::observer_gains(model_, omega_r_est_, options_);
}

void ImAdaptiveObserver::correct(const Eigen::Vector2d& i_s) {
  e_i_ = x_est_.head<2>() - i_s;                                 // e_i = i_est - i (paper 002 sign)
  const Eigen::Vector2d J_lambda(-x_est_(3), x_est_(2));          // J lambda_est
  const double eps = J_lambda.dot(e_i_);                          // (J lambda_est)^T e_i
  omega_r_est_ = speed_.K_P * eps + integral_;                    // (8), proportional + integral
  integral_ += speed_.K_I * eps * T_s_;                           // (8), forward-Euler integral
  gains_ = im::observer_gains(model_, omega_r_est_, options_);    // (12)/(22)/(17) at omega_r_est
}

void ImAdaptiveObserver::predict(const Eigen::Vector2d& v_s) {
  // RK4 over one sampling period of (5) with v_s, omega_r_est, H and e_i held.
  const auto f = [&](const Eigen::Vector4d& x) {
    return im_observer_derivative<double>(coefficients_, gains_, omega_r_est_, x, v_s, e_i_);
  };
  const double h = T_s_;
  const Eigen::Vector4d k1 = f(x_est_);
  const Eigen::Vector4d k2 = f(x_est_ + 0.5 * h * k1);
  const Eigen::Vector4d k3 = f(x_est_ + 0.5 * h * k2);
  const Eigen::Vector4d k4 = f(x_est_ + h * k3);
  x_est_ += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// ---- held observer (small-signal validation) ---------------------------------------------------

ImHeldObserver im_held_observer(const im::MotorParameters& motor, const im::ObserverOptions& observer,
                                const im::SpeedLoopOptions& speed, const im::OperatingPoint& point) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(observer.validate());
  throw_if_invalid(speed.validate());
  throw_if_invalid(point.validate());
  ImHeldObserver h;
  h.motor = motor;
  h.point = point;
  h.a = im_coefficients(motor);
  h.observer = observer;
  h.speed = speed;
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
  return held.speed.K_P * eps + e(4);
}

Eigen::Matrix<double, 5, 1> im_held_error_derivative(const ImHeldObserver& held,
                                                     const Eigen::Matrix<double, 5, 1>& e) {
  const Eigen::Vector4d x_est = held.x0 + e.head<4>();
  const Eigen::Vector2d e_i = e.head<2>();
  const double eps = -x_est(3) * e_i(0) + x_est(2) * e_i(1);  // (J lambda_est)^T e_i
  const double omega_r_est = held.omega_r + held.speed.K_P * eps + e(4);  // (8)
  const im::ObserverGains<double> g = im::observer_gains(held.motor, omega_r_est, held.observer);
  // (5) in the frame rotating at omega_e: d/dt x = f(x) - omega_e J x; the motor state is constant
  // there, so de/dt = dx_est/dt.
  Eigen::Vector4d dx = im_observer_derivative<double>(held.a, g, omega_r_est, x_est, held.v0, e_i);
  dx(0) += held.omega_e * x_est(1);
  dx(1) -= held.omega_e * x_est(0);
  dx(2) += held.omega_e * x_est(3);
  dx(3) -= held.omega_e * x_est(2);
  Eigen::Matrix<double, 5, 1> de;
  de.head<4>() = dx;
  de(4) = held.speed.K_I * eps;  // (8), integral part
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

im::ClosedLoopModel im_held_closed_loop_model(const ImHeldObserver& held) {
  im::ClosedLoopModel model;
  model.motor = held.motor;
  model.observer = held.observer;
  model.speed = held.speed;
  model.op = held.point;
  return model;
}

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
  if (!std::isfinite(slip)) return rule_message("sim::ImValidationOptions::slip", slip, "must be finite (rad/s)");
  if (!std::isfinite(rotor_flux) || rotor_flux < 0.0)
    return rule_message("sim::ImValidationOptions::rotor_flux", rotor_flux, "must be >= 0 (Vs; 0 = rated)");
  if (!finite_positive(size)) return rule_message("sim::ImValidationOptions::size", size, "must be > 0");
  if (!finite_positive(t_end)) return rule_message("sim::ImValidationOptions::t_end", t_end, "must be > 0 (s)");
  if (!finite_positive(dt) || dt > t_end)
    return rule_message("sim::ImValidationOptions::dt", dt, "must be > 0 and <= t_end (s)");
  // Work bound: each of the 10 trajectories takes ceil(t_end / dt) RK4 steps.
  if (t_end / dt > static_cast<double>(kMaxSteps))
    return rule_message("sim::ImValidationOptions::t_end", t_end,
                        fmt::format("must be <= {} (s; at most {} RK4 steps of {} s per trajectory)",
                                    format_value(static_cast<double>(kMaxSteps) * dt), kMaxSteps, format_value(dt)));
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
        V * (es.eigenvalues().array() * t).exp().matrix().asDiagonal() * (V_inv * e0.cast<std::complex<double>>());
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

// ---- profiles and scenarios ---------------------------------------------------------------------

std::string ImScenario::validate() const {
  std::string why = speed_ref_rpm.validate("speed_ref_rpm");
  if (!why.empty()) return why;
  why = load_torque.validate("load_torque");
  if (!why.empty()) return why;
  if (!finite_positive(t_end)) return rule_message("t_end", t_end, "must be > 0 (s)");
  if (!finite_positive(initial_flux_estimate_scale))
    return rule_message("initial_flux_estimate_scale", initial_flux_estimate_scale, "must be > 0");
  return "";
}

std::vector<std::string> im_scenario_names() { return embedded_scenario_names("im"); }

ImScenario im_scenario(const Scenario& scenario, const ImDriveOptions& options) {
  if (scenario.drive != "im")
    throw InputError("scenario " + scenario.name + ": drive = \"" + scenario.drive +
                     "\": must be \"im\" for the IM drive");
  const double T_N = options.plant.rated_torque();
  // 1 p.u. = electrical 2 pi f_N: the synchronous speed 60 f_N / p (r/min).
  const double rpm_base = 60.0 * options.plant.f_N / options.plant.pole_pairs();
  ImScenario s;
  s.name = scenario.name;
  s.description = scenario.description;
  s.speed_ref_rpm = scenario_profile(scenario, ScenarioSignal::speed, rpm_base);
  s.load_torque = scenario_profile(scenario, ScenarioSignal::load, T_N);
  s.t_end = scenario.t_end;
  s.initial_flux_estimate_scale = scenario.flux_est_factor;
  if (scenario.operating_point == "most-unstable-regenerating") {
    // Table I drive: 200 r/min, -175 % load, w_e = w_r + w_slip ~ 41.9 - 21.4 = 20.5 rad/s, where
    // the linear closed loop of the conventional gains (k = 1.3) has a pole at +10.2 1/s.
    const ImMapChoice point = im_unstable_regen_point(options);
    s.description += ": " + describe_number(point.speed_rpm) + " r/min, " +
                     describe_number(100.0 * point.load_pu) + " % load";
    s.speed_ref_rpm.initial = point.speed_rpm;
    s.load_torque.initial = point.load_pu * T_N;
  }
  return s;
}

ImScenario im_scenario(const std::string& name, const ImDriveOptions& options) {
  return im_scenario(embedded_scenario("im", name), options);
}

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
  grid.slip_points = 7;    // 25 % load steps
  im::ObserverOptions conventional = options.observer;
  conventional.method = im::ObserverMethod::conventional;
  const im::StabilityMapResult map = im::stability_map(motor, conventional, options.speed, flux, grid);
  ImMapChoice c;
  c.unstable_points = map.unstable_points;
  c.total_points = map.total_points;
  const im::MapPoint* best = nullptr;
  for (const im::MapPoint& p : map.points)
    if (!p.stable && (best == nullptr || p.max_real_part > best->max_real_part)) best = &p;
  if (best == nullptr)
    throw InputError(rule_message("im.observer.k", conventional.k,
                          "scenario unstable-regen: the conventional gains have no unstable point in the "
                          "regenerating region 25-400 r/min x 25-175 % load of this drive"));
  const int j = static_cast<int>((best - map.points.data()) % grid.slip_points);
  c.speed_rpm = best->speed_rpm;
  c.load_pu = kLoadMin + (kLoadMax - kLoadMin) * j / (grid.slip_points - 1);
  c.slip = best->slip;
  c.max_real_part = best->max_real_part;
  im::ClosedLoopModel proposed{motor, options.observer, options.speed, {}};
  proposed.observer.method = im::ObserverMethod::proposed;
  proposed.op.omega_r = best->omega_r;
  proposed.op.omega_slip = best->slip;
  proposed.op.rotor_flux = flux;
  c.max_real_part_proposed = im::closed_loop_verdict(proposed).max_real_part;
  return c;
}

// ---- time series --------------------------------------------------------------------------------

const std::vector<std::string>& im_time_series_columns() {
  static const std::vector<std::string> names = {
      "t",        "speed_rpm", "speed_rpm_est", "speed_rpm_ref", "T_L",            "T_e",
      "i_ds",     "i_qs",      "i_ds_est",      "i_qs_est",      "rotor_flux",     "rotor_flux_est",
      "current_error"};
  return names;
}

// ---- plant --------------------------------------------------------------------------------------

ImPlant::ImPlant(const ImDriveOptions& options, StepProfile load_torque)
    : a_(im_coefficients(options.plant)),
      mechanics_(options.mechanics),
      load_(std::move(load_torque)),
      dead_time_voltage_(options.control.U_dc * options.dead_time / options.switching_period) {}

Eigen::Vector2d ImPlant::dead_time_voltage(const Eigen::Vector2d& i) const {
  // Phase error -dV sign(i_phase), to the stationary frame (amplitude-invariant Clarke).
  if (dead_time_voltage_ == 0.0) return Eigen::Vector2d::Zero();
  const double s3 = 0.5 * std::sqrt(3.0), dV = dead_time_voltage_;
  const auto sgn = [](double v) { return static_cast<double>((v > 0.0) - (v < 0.0)); };
  const double ea = -dV * sgn(i(0)), eb = -dV * sgn(-0.5 * i(0) + s3 * i(1)),
               ec = -dV * sgn(-0.5 * i(0) - s3 * i(1));
  return {(2.0 / 3.0) * (ea - 0.5 * eb - 0.5 * ec), (2.0 / 3.0) * s3 * (eb - ec)};
}

ImPlant::State ImPlant::derivative(double t, const State& x, const Input& v_s) const {
  const Eigen::Vector2d v = dead_time_voltage_ == 0.0 ? v_s : Eigen::Vector2d(v_s + dead_time_voltage(x.head<2>()));
  return im_plant_derivative<double>(a_, mechanics_, x, v, load_(t));
}

double ImPlant::torque(const State& x) const {
  return im_torque<double>(a_, Eigen::Vector2d(x.head<2>()), Eigen::Vector2d(x.segment<2>(2)));
}

// ---- rotor-flux-oriented sensorless controller --------------------------------------------------

ImSensorlessController::ImSensorlessController(const ImDriveOptions& o, StepProfile speed_ref_rpm)
    : o_(o),
      a_(im_coefficients(o.observer_model)),
      observer_(o.observer_model, o.observer, o.speed, o.T_s),
      speed_ref_rpm_(std::move(speed_ref_rpm)) {
  const double J = o.mechanics.J;  // the controller is tuned for the bench inertia
  const double ws = 2.0 * kPi * o.control.speed_bandwidth_hz;
  K_p_speed_ = J * ws;  // J s^2 + K_p s + K_i = J (s + ws/2)^2: double pole at ws/2
  K_i_speed_ = J * ws * ws / 4.0;
  const double wc = 2.0 * kPi * o.control.current_bandwidth_hz;
  const double sigma_L_s = 1.0 / a_.b_1;
  const double g = o.observer_model.L_m / o.observer_model.L_r;
  const double R_sigma = o.observer_model.R_s + g * g * o.observer_model.R_r;
  K_p_current_ = wc * sigma_L_s;  // IMC: PI / (sigma L_s s + R_sigma) = wc / s
  K_i_current_ = wc * R_sigma;
  T_max_ = o.control.torque_max_pu * o.observer_model.rated_torque();
  V_max_ = o.control.U_dc / std::sqrt(3.0);
}

Eigen::Vector2d ImSensorlessController::feedforward(const Eigen::Vector2d& i_dq, double lambda,
                                                    double omega_e, double omega_r) const {
  // Flux frame: v = R_sigma i + sigma L_s di/dt + j w_e sigma L_s i - (L_m/L_r)(1/tau_r - j w_r) lambda
  // (from (1)); the PI handles R_sigma i and sigma L_s di/dt, the rest is fed forward.
  const double sigma_L_s = 1.0 / a_.b_1;
  const double g = o_.observer_model.L_m / o_.observer_model.L_r;
  return {-omega_e * sigma_L_s * i_dq(1) - g * lambda / a_.tau_r,
          omega_e * sigma_L_s * i_dq(0) + g * omega_r * lambda};
}

void ImSensorlessController::initialise(const Eigen::Vector4d& x_est, double omega_r_est,
                                        double torque_ref, const Eigen::Vector2d& v_dq,
                                        const Eigen::Vector2d& i_dq, double lambda, double omega_e,
                                        const Eigen::Vector2d& v_applied_initial) {
  observer_.reset(x_est, omega_r_est);
  speed_integral_ = torque_ref;
  current_integral_ = v_dq - feedforward(i_dq, lambda, omega_e, omega_r_est);
  v_previous_ = v_applied_initial;
}

Eigen::Vector2d ImSensorlessController::update(double t_k, const Eigen::Vector2d& i_s) {
  observer_.correct(i_s);  // (8) at t_k
  sample_.x_est = observer_.state();
  sample_.omega_r_est = observer_.omega_r_est();
  sample_.e_i = observer_.e_i();
  sample_.speed_ref_rpm = speed_ref_rpm_(t_k);

  const Eigen::Vector2d lambda_est = observer_.lambda_r_est();
  const double lambda = std::max(lambda_est.norm(), 1e-3 * o_.control.rotor_flux_ref);
  const double theta = std::atan2(lambda_est(1), lambda_est(0));
  const double omega_r = observer_.omega_r_est();
  // speed PI (mechanical rad/s)
  const double e_w = rpm_to_rad_s(sample_.speed_ref_rpm) - omega_r / a_.pole_pairs;
  const double T_ref = std::clamp(K_p_speed_ * e_w + speed_integral_, -T_max_, T_max_);
  // clamped integrator; frozen while the voltage is saturated (the torque cannot follow anyway)
  if (!voltage_saturated_)
    speed_integral_ = std::clamp(speed_integral_ + K_i_speed_ * e_w * o_.T_s, -T_max_, T_max_);
  // current references
  const double i_d_ref = o_.control.rotor_flux_ref / o_.observer_model.L_m;
  const double i_q_max =
      std::sqrt(std::max(0.0, o_.control.current_max * o_.control.current_max - i_d_ref * i_d_ref));
  const double i_q_ref = std::clamp(T_ref / (a_.k_t * lambda), -i_q_max, i_q_max);
  // current PI in the estimated flux frame
  const Eigen::Vector2d i_dq = rotate(i_s, -theta);
  const double omega_e = omega_r + a_.a_r21 * i_dq(1) / lambda;  // slip from (2), q row
  const Eigen::Vector2d err(i_d_ref - i_dq(0), i_q_ref - i_dq(1));
  Eigen::Vector2d v_dq = K_p_current_ * err + current_integral_ + feedforward(i_dq, lambda, omega_e, omega_r);
  voltage_saturated_ = v_dq.norm() > V_max_;
  if (voltage_saturated_) {
    // Saturated: d-axis (flux) priority, the q axis gets the rest; no integration (anti-windup).
    v_dq(0) = std::clamp(v_dq(0), -V_max_, V_max_);
    v_dq(1) = std::copysign(std::sqrt(V_max_ * V_max_ - v_dq(0) * v_dq(0)), v_dq(1));
  } else {
    current_integral_ += K_i_current_ * o_.T_s * err;
  }
  // back to the stationary frame at the mean angle of the interval the voltage is applied on
  const bool delay = o_.control.computational_delay;
  const Eigen::Vector2d v_cmd = rotate(v_dq, theta + omega_e * o_.T_s * (delay ? 1.5 : 0.5));
  // observer prediction (5) to t_k+1 with the voltage the inverter applies on [t_k, t_k+1)
  const Eigen::Vector2d v_applied = delay ? v_previous_ : v_cmd;
  observer_.predict(v_applied);
  v_previous_ = v_cmd;
  return v_cmd;
}

// ---- the sampled drive --------------------------------------------------------------------------

ImSimulationResult simulate_im_drive(const ImDriveOptions& options, const ImScenario& scenario) {
  throw_if_invalid(options.validate());
  throw_if_invalid(scenario.validate());
  const auto wall_start = std::chrono::steady_clock::now();

  ImPlant plant(options, scenario.load_torque);
  const ImCoefficients& a = plant.coefficients();
  const double T_s = options.T_s;
  const double p = a.pole_pairs;

  // Steady state of the initial condition in the flux frame at angle 0 (plant's own parameters).
  const double omega_m0 = rpm_to_rad_s(scenario.speed_ref_rpm(0.0));
  const double lambda0 = options.control.rotor_flux_ref;
  const double T_e0 = scenario.load_torque(0.0) + options.mechanics.B * omega_m0;
  const double omega_r0 = p * omega_m0;
  // A finite T_L(0) and B whose product with the initial speed overflows: a computation failure
  // of this drive's inputs, not a bad argument of operating_point_from_torque.
  if (!std::isfinite(T_e0) || !std::isfinite(omega_r0))
    throw std::runtime_error(fmt::format(
        "the initial state is not finite: torque T_L(0) + B omega_m(0) = {} N m at omega_m(0) = {} rad/s "
        "(B = {} N m s)",
        format_value(T_e0), format_value(omega_m0), format_value(options.mechanics.B)));
  const im::OperatingPoint op0 = im::operating_point_from_torque(options.plant, omega_r0, T_e0, lambda0);
  const im::SteadyState ss0 = im::steady_state(options.plant, op0);
  const double omega_e0 = op0.omega_e();
  const double i_d0 = ss0.i_s.real(), i_q0 = ss0.i_s.imag();
  const Eigen::Vector2d v0(ss0.u_s.real(), ss0.u_s.imag());
  ImPlant::State x0;
  x0 << i_d0, i_q0, lambda0, 0.0, omega_m0;

  ImSensorlessController controller(options, scenario.speed_ref_rpm);
  Eigen::Vector4d x_est0 = x0.head<4>();
  x_est0.tail<2>() *= scenario.initial_flux_estimate_scale;
  // the voltage over the first period: the steady voltage at its mid-point angle
  const Eigen::Vector2d v_first = rotate(v0, 0.5 * omega_e0 * T_s);
  controller.initialise(x_est0, omega_r0, T_e0, v0, Eigen::Vector2d(i_d0, i_q0), lambda0, omega_e0,
                        v_first);

  SampledDriveOptions drive_options;
  drive_options.sampling_period = T_s;
  drive_options.substeps = options.plant_substeps;
  drive_options.computational_delay = options.control.computational_delay;
  drive_options.record_every = options.record_every;
  SampledDrive<ImPlant, ImSensorlessController> drive(plant, controller, x0, v_first, drive_options);

  ImSimulationResult result;
  result.series = TimeSeries(im_time_series_columns());
  TimeSeries& ts = result.series;
  // Capacity hint only (the CLI bounds the recorded samples); saturated so that a long t_end
  // cannot overflow the conversion.
  ts.reserve(static_cast<std::size_t>(std::min(scenario.t_end / T_s / options.record_every, 2e6)) + 2);
  bool lost = false;
  double speed_error_lost = 0.0, t_lost = 0.0;
  const auto recorder = [&](double t, const ImPlant::State& x, const Eigen::Vector2d&) {
    const auto& s = controller.last_sample();
    const double row[13] = {t,
                            rad_s_to_rpm(x(4)),
                            rad_s_to_rpm(s.omega_r_est / p),
                            s.speed_ref_rpm,
                            plant.load_torque(t),
                            plant.torque(x),
                            x(0),
                            x(1),
                            s.x_est(0),
                            s.x_est(1),
                            x.segment<2>(2).norm(),
                            s.x_est.tail<2>().norm(),
                            s.e_i.norm()};
    ts.add_row(row);
    const double speed_error = s.omega_r_est - p * x(4);
    if (!lost && (!(std::abs(speed_error) <= options.divergence_speed_error) || !x.allFinite() ||
                  !s.x_est.allFinite())) {
      lost = true;
      speed_error_lost = speed_error;
      t_lost = t;
    }
  };
  // Run in chunks of 10 ms so that a lost estimate stops the run early.
  const double chunk = std::max(0.01, T_s * options.record_every);
  while (drive.time() < scenario.t_end - 0.5 * T_s && !lost) {
    drive.run_until(std::min(scenario.t_end, drive.time() + chunk), recorder);
  }
  if (lost) {
    result.diverged = true;
    result.t_diverged = t_lost;
    std::ostringstream os;
    os << "speed estimate lost at t = " << t_lost << " s: omega_r_est - omega_r = " << speed_error_lost
       << " rad/s (limit " << options.divergence_speed_error << ")";
    result.message = os.str();
  } else {
    result.message = "completed";
  }
  result.simulated_seconds = drive.time();
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace obstab::sim
