#include "obstab/sim/pmsm_drive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "obstab/constants.hpp"
#include "obstab/error.hpp"
#include "pmsm_fields.hpp"

namespace obstab::sim {

namespace {

// e^{J a} x (rotation by +a) and e^{-J a} x.
inline Eigen::Vector2d rotate(double c, double s, const Eigen::Vector2d& x) {
  return {c * x(0) - s * x(1), s * x(0) + c * x(1)};
}
inline Eigen::Vector2d rotate_back(double c, double s, const Eigen::Vector2d& x) {
  return {c * x(0) + s * x(1), -s * x(0) + c * x(1)};
}

// cos and sin of a small angle (|a| <= 0.1 rad: Taylor series to a^6 / a^7, truncation error
// below 2e-11; otherwise the library functions). Used for the rotations by T_s omega_est / 2.
inline void small_angle_cos_sin(double a, double& c, double& s) {
  if (std::abs(a) > 0.1) {
    c = std::cos(a);
    s = std::sin(a);
    return;
  }
  const double a2 = a * a;
  c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0));
  s = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0)));
}

std::string positive(const char* name, double v, const char* unit) {
  if (!(v > 0) || !std::isfinite(v))
    return fmt::format("{} = {}: must be > 0 and finite ({})", name, v, unit);
  return "";
}
}  // namespace

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * pi<double>);  // [-pi, pi]
  return a <= -pi<double> ? a + 2.0 * pi<double> : a;
}

// ---- plant -------------------------------------------------------------------------------------

std::string PmsmPlantParameters::validate() const {
  for (const auto& m :
       {motor.validate(), R_s_added.validate("sim.pmsm.R_s_added"),
        load_torque.validate("sim.pmsm.load_torque"), imposed_speed.validate("sim.pmsm.imposed_speed")})
    if (!m.empty()) return m;
  // The resistance must stay positive along the profile.
  double lowest = R_s_added.initial;
  for (const auto& s : R_s_added.steps) lowest = std::min(lowest, s.second);
  if (!(motor.R_s + lowest > 0))
    return fmt::format("sim.pmsm.R_s_added = {}: R_s + R_s_added must stay > 0 (Ohm)", lowest);
  return "";
}

PmsmPlant::PmsmPlant(PmsmPlantParameters parameters) : p_(std::move(parameters)) {
  throw_if_invalid(p_.validate());
  begin_interval(0.0);
}

void PmsmPlant::begin_interval(double t_k) {
  R_s_held_ = R_s(t_k);
  T_L_held_ = p_.load_torque(t_k);
  omega_imposed_held_ = p_.imposed_speed(t_k);
}

PmsmPlant::State PmsmPlant::derivative(double, const State& x, const Input& u_s_stator) const {
  const pmsm::MotorParameters& m = p_.motor;
  const double c = std::cos(x(3)), s = std::sin(x(3));
  const Eigen::Vector2d u = rotate_back(c, s, u_s_stator);           // rotor coordinates
  const double i_d = (x(0) - m.psi_pm) / m.L_d, i_q = x(1) / m.L_q;  // (2)
  const double R = R_s_held_;
  const double omega = p_.speed_imposed ? omega_imposed_held_ : x(2);
  State dx;
  dx(0) = u(0) - R * i_d + omega * x(1);  // (1): psi' = u - R i - omega J psi
  dx(1) = u(1) - R * i_q - omega * x(0);
  if (p_.speed_imposed) {
    dx(2) = 0;
  } else {
    const double T_e = 1.5 * m.pole_pairs * (x(0) * i_q - x(1) * i_d);  // (3)
    dx(2) = m.pole_pairs * (T_e - T_L_held_) / m.J;
  }
  dx(3) = omega;
  return dx;
}

PmsmPlant::Measurement PmsmPlant::measure(double, const State& x) const {
  const double c = std::cos(x(3)), s = std::sin(x(3));
  return {rotate(c, s, current(x))};
}

PmsmPlant::State PmsmPlant::initial_state(double theta_m0) const {
  State x;
  x << p_.motor.psi_pm, 0.0, p_.speed_imposed ? p_.imposed_speed(0.0) : 0.0, theta_m0;
  return x;
}

Eigen::Vector2d PmsmPlant::current(const State& x) const {
  return {(x(0) - p_.motor.psi_pm) / p_.motor.L_d, x(1) / p_.motor.L_q};
}

double PmsmPlant::torque(const State& x) const {
  const Eigen::Vector2d i = current(x);
  return 1.5 * p_.motor.pole_pairs * (x(0) * i(1) - x(1) * i(0));
}

double PmsmPlant::omega_m(double t, const State& x) const {
  return p_.speed_imposed ? p_.imposed_speed(t) : x(2);
}

// ---- controller --------------------------------------------------------------------------------

std::string PmsmControlOptions::validate() const {
  return io::fields::check_fields(detail::pmsm_control_fields(), *this,
                                  detail::kPmsmFieldStyle);  // src/sim/pmsm_fields.hpp
}

std::string PmsmControllerParameters::validate() const {
  for (const auto& m : {motor.validate(), tuning.validate(), control.validate(),
                        speed_ref.validate("sim.pmsm.speed_ref"), torque_ref.validate("sim.pmsm.torque_ref"),
                        positive("sim.pmsm.sampling_period", sampling_period, "s")})
    if (!m.empty()) return m;
  if (control.injection && !motor.salient())
    return fmt::format(
        "pmsm.L_q = {}: must differ from pmsm.L_d = {} when the HF injection is on (K_eps = 0 in "
        "(13): a non-salient motor gives no position information)",
        motor.L_q, motor.L_d);
  return "";
}

PmsmController::PmsmController(PmsmControllerParameters parameters) : p_(std::move(parameters)) {
  throw_if_invalid(p_.validate());
  T_s_ = p_.sampling_period;
  const int N = p_.control.carrier_samples;
  pmsm::ObserverTuning tuning = p_.tuning;
  tuning.f_c = 1.0 / (T_s_ * N);  // synchronized carrier (Section V: f_s = 6 f_c)
  c_ = pmsm::observer_constants(p_.motor, tuning);
  omega_c_ = c_.omega_c;
  const pmsm::BaseValues b = pmsm::base_values(p_.motor);
  // (13) at the zero-speed amplitude u'_c; (16) with alpha_i = f alpha'_i and K_eps = f K'_eps:
  // gamma_p = alpha'_i / (2 K'_eps) does not depend on f, gamma_i = f alpha'_i^2 / (6 K'_eps).
  if (p_.control.injection) {
    K_eps_prime_ = pmsm::injection_gain(c_.u_c_prime, omega_c_, p_.motor.L_d, p_.motor.L_q);
    gamma_p_ = pmsm::injection_gamma_p(c_.alpha_i_prime, K_eps_prime_);
    gamma_i_prime_ = pmsm::injection_gamma_i(c_.alpha_i_prime, K_eps_prime_);
  }
  // Carrier (11) u_c cos(omega_c t_k) and the demodulation reference of (12). The voltage
  // computed at t_k is held over [t_k + d T_s, t_k + (d + 1) T_s) (d = 1 with the computational
  // delay), so its fundamental lags by (d + 1/2) T_s and so does the sampled HF current
  // (u integrated by the winding): the reference sin(omega_c t - phase) carries that lag.
  const double d = p_.computational_delay ? 1.0 : 0.0;
  demod_phase_ = omega_c_ * (d + 0.5) * T_s_;
  carrier_cos_.resize(N);
  carrier_sin_.resize(N);
  for (int n = 0; n < N; ++n) {
    const double a = 2.0 * pi<double> * n / N;
    carrier_cos_[n] = std::cos(a);
    carrier_sin_[n] = std::sin(a - demod_phase_);
  }
  demod_buffer_.assign(N, 0.0);
  omega_buffer_.assign(N, 0.0);
  // Band-pass filter of the HF current: second-order, unity gain and zero phase at omega_c
  // (bilinear transform with prewarping, "constant 0 dB peak gain" biquad).
  const double w0 = 2.0 * pi<double> / N, alpha = std::sin(w0) / (2.0 * p_.control.bpf_quality);
  const double a0 = 1.0 + alpha;
  for (Biquad* f : {&bpf_d_, &bpf_q_}) {
    f->b0 = alpha / a0;
    f->b1 = 0;
    f->b2 = -alpha / a0;
    f->a1 = -2.0 * std::cos(w0) / a0;
    f->a2 = (1.0 - alpha) / a0;
  }
  // Speed PI with active damping (Harnefors): with J' = J / p per electrical rad/s,
  // k_p = alpha_s J', k_i = alpha_s^2 J', b_a = alpha_s J' give omega / omega_ref = alpha_s / (s + alpha_s).
  const double alpha_s = p_.control.speed_bandwidth_pu * b.omega_B;
  const double J_el = p_.motor.J / p_.motor.pole_pairs;
  k_p_speed_ = alpha_s * J_el;
  k_i_speed_ = alpha_s * alpha_s * J_el;
  b_a_ = alpha_s * J_el;
  // Current PI (internal model control) in estimated coordinates: K_p = alpha_c L, K_i = alpha_c R_s,
  // with cross-coupling and back-emf feed-forward: i / i_ref = alpha_c / (s + alpha_c) ideally.
  const double alpha_c = p_.control.current_bandwidth_pu * b.omega_B;
  k_p_current_ = Eigen::Vector2d(alpha_c * p_.motor.L_d, alpha_c * p_.motor.L_q);
  k_i_current_ = Eigen::Vector2d::Constant(alpha_c * p_.motor.R_s);
  u_max_ = p_.control.U_dc / std::sqrt(3.0);
  // Observer initial state: estimates from the controller's motor model, zero current.
  psi_pm_est_ = p_.motor.psi_pm;
  R_s_est_ = p_.motor.R_s;
  psi_s_est_ = Eigen::Vector2d(psi_pm_est_, 0.0);
  s_.psi_pm_est = psi_pm_est_;
  s_.R_s_est = R_s_est_;
}

Eigen::Vector2d PmsmController::mtpa_reference(double T_ref) {
  // MTPA current of magnitude I (pmsm::mtpa_current) with the estimated PM flux; the magnitude
  // giving |T_ref| is found by the secant method, warm-started from the previous sample (two or
  // three iterations in steady operation). T(I) is monotonic and smooth on the MTPA locus.
  const double target = std::abs(T_ref);
  const int sign = T_ref < 0 ? -1 : 1;
  if (target == 0) {
    mtpa_current_ = 0;
    return Eigen::Vector2d::Zero();
  }
  pmsm::MotorParameters m = p_.motor;
  m.psi_pm = psi_pm_est_;
  auto torque_error = [&](double I) {
    const Eigen::Vector2d i = pmsm::mtpa_current(m, I, 1);
    return pmsm::electromagnetic_torque(m, pmsm::stator_flux(m, i), i) - target;
  };
  // Initial guesses: previous magnitude and the non-salient estimate I = T / (1.5 p psi_pm).
  double I1 = mtpa_current_ > 0 ? mtpa_current_ : target / (1.5 * m.pole_pairs * m.psi_pm);
  double I0 = I1 > 0 ? 1.02 * I1 + 1e-3 : 1e-3;
  double e0 = torque_error(I0), e1 = torque_error(I1);
  for (int it = 0; it < 30 && std::abs(e1) > 1e-12 * std::max(1.0, target); ++it) {
    if (e1 == e0) break;
    double I2 = I1 - e1 * (I1 - I0) / (e1 - e0);
    if (!(I2 > 0)) I2 = 0.5 * I1;
    I0 = I1;
    e0 = e1;
    I1 = I2;
    e1 = torque_error(I1);
  }
  mtpa_current_ = I1;
  return pmsm::mtpa_current(m, I1, sign);
}

Eigen::Vector2d PmsmController::update(double t_k, const PmsmPlant::Measurement& y) {
  const pmsm::MotorParameters& m = p_.motor;
  const PmsmControlOptions& o = p_.control;
  const int N = o.carrier_samples;
  const int n = static_cast<int>(k_ % N);

  // Measured current in estimated rotor coordinates; HF part by the band-pass filters, the
  // fundamental (for current control and torque) is the rest.
  const double c = std::cos(theta_m_est_), s = std::sin(theta_m_est_);
  const Eigen::Vector2d i_s = rotate_back(c, s, y.i_s_stator);
  const Eigen::Vector2d i_c(bpf_d_(i_s(0)), bpf_q_(i_s(1)));
  const Eigen::Vector2d i_f = i_s - i_c;

  // (5), (6)
  const Eigen::Vector2d i_s_est((psi_s_est_(0) - psi_pm_est_) / m.L_d, psi_s_est_(1) / m.L_q);
  const Eigen::Vector2d i_err = i_s - i_s_est;
  // (8), (9): omega_est = -k_p i_q_err - x_omega, x_omega' = k_i i_q_err
  const double k_p = pmsm::speed_gain_kp(c_.alpha_fo, psi_pm_est_, m.L_q);
  const double k_i = pmsm::speed_gain_ki(c_.alpha_fo, psi_pm_est_, m.L_q);
  const double omega_est = -k_p * i_err(1) - x_omega_;

  // (12): demodulation of the band-passed q current, low-pass = moving average over one carrier
  // period (removes every harmonic of the synchronized carrier exactly in steady state).
  const double product = i_c(1) * carrier_sin_[n];
  demod_sum_ += product - demod_buffer_[demod_index_];
  demod_buffer_[demod_index_] = product;
  const double eps = o.injection ? demod_sum_ / N : 0.0;
  // (17): f of Fig. 3 at the estimated speed
  const double f = o.injection ? pmsm::schedule_f(omega_est, c_.omega_delta) : 0.0;
  // (15), (16)
  double omega_eps = 0;
  if (f > 0) {
    omega_eps = gamma_p_ * eps + x_eps_;
    x_eps_ += T_s_ * f * gamma_i_prime_ * eps;
  } else {
    x_eps_ = 0;  // injection not used above omega_Delta: omega_eps removed
  }

  // Speed estimate for the control loops: moving average over one carrier period. omega_est
  // carries a ripple at the carrier frequency (k_p of (8) times the HF part of i_q_err); fed to
  // the speed controller unfiltered it becomes a q-axis HF voltage through the current reference
  // and corrupts the demodulated error (12). The average notches omega_c and its harmonics.
  omega_sum_ += omega_est - omega_buffer_[demod_index_];
  omega_buffer_[demod_index_] = omega_est;
  demod_index_ = (demod_index_ + 1) % N;
  const double omega_ctrl = omega_sum_ / N;

  // Speed control: PI with active damping, anti-windup by back-calculation.
  const double omega_ref = p_.speed_ref(t_k);
  const double e_speed = omega_ref - omega_ctrl;
  const double T_unlimited = k_p_speed_ * e_speed + x_speed_ - b_a_ * omega_ctrl;
  double T_ref = std::clamp(T_unlimited, -o.torque_limit, o.torque_limit);
  if (p_.torque_control) {
    T_ref = std::clamp(p_.torque_ref(t_k), -o.torque_limit, o.torque_limit);
  } else {
    x_speed_ += T_s_ * k_i_speed_ * (e_speed + (T_ref - T_unlimited) / k_p_speed_);
  }

  // MTPA references with the estimated parameters. A non-finite torque reference or PM-flux
  // estimate means the controller's state overflowed (e.g. gains beyond what double precision
  // carries): a computation failure, reported as such.
  if (!std::isfinite(T_ref) || !std::isfinite(psi_pm_est_))
    throw std::runtime_error(fmt::format(
        "the drive's controller state is no longer finite at t = {} s: torque reference {} N m, PM-flux "
        "estimate {} Vs",
        format_value(t_k), format_value(T_ref), format_value(psi_pm_est_)));
  const Eigen::Vector2d i_ref = mtpa_reference(T_ref);

  // Current control in estimated coordinates on the fundamental current.
  const Eigen::Vector2d e_i = i_ref - i_f;
  const Eigen::Vector2d feed_forward(-omega_ctrl * m.L_q * i_f(1),
                                     omega_ctrl * (m.L_d * i_f(0) + psi_pm_est_));
  const Eigen::Vector2d u_unlimited = k_p_current_.cwiseProduct(e_i) + x_current_ + feed_forward;
  // (11), (17): carrier on the estimated d axis
  const double u_c = f * c_.u_c_prime * carrier_cos_[n];
  Eigen::Vector2d u_ref = u_unlimited + Eigen::Vector2d(u_c, 0.0);
  const double magnitude = u_ref.norm();
  if (magnitude > u_max_) u_ref *= u_max_ / magnitude;  // inverter: |u_s| <= U_dc / sqrt(3)
  const Eigen::Vector2d u_fundamental = u_ref - Eigen::Vector2d(u_c, 0.0);
  x_current_ +=
      T_s_ * k_i_current_.cwiseProduct(e_i + (u_fundamental - u_unlimited).cwiseQuotient(k_p_current_));

  // Reference to stationary coordinates at the angle expected in the middle of the interval in
  // which it is applied (delay compensation).
  // (cos, sin of theta_m_est + delta by the angle-sum formulas.)
  const double d = p_.computational_delay ? 1.0 : 0.0;
  double c_d, s_d;
  small_angle_cos_sin((d + 0.5) * T_s_ * omega_est, c_d, s_d);
  const Eigen::Vector2d u_out = rotate(c * c_d - s * s_d, s * c_d + c * s_d, u_ref);
  // Voltage applied over [t_k, t_k+1): the one computed at k-1 with the delay.
  const Eigen::Vector2d u_applied = p_.computational_delay ? u_next_ : u_out;
  u_next_ = u_out;

  // Observer (14) (forward Euler over the sampling period) with the applied voltage in estimated
  // coordinates at the middle of the interval; (7); (8)-(10); (18), (35); (19), (36).
  small_angle_cos_sin(0.5 * T_s_ * omega_est, c_d, s_d);
  const Eigen::Vector2d u_est = rotate_back(c * c_d - s * s_d, s * c_d + c * s_d, u_applied);
  const Eigen::Matrix2d lambda = pmsm::observer_gain(omega_est, R_s_est_, c_.omega_B);
  const double w = omega_est - omega_eps;
  const Eigen::Vector2d dpsi =
      u_est - R_s_est_ * i_s_est - w * Eigen::Vector2d(-psi_s_est_(1), psi_s_est_(0)) + lambda * i_err;

  // Recorded signals: values at t_k.
  s_.omega_m_est = omega_est;
  s_.theta_m_est = theta_m_est_;
  s_.omega_m_ref = omega_ref;
  s_.psi_pm_est = psi_pm_est_;
  s_.R_s_est = R_s_est_;
  s_.eps = eps;
  s_.omega_eps = omega_eps;
  s_.T_e_est = 1.5 * m.pole_pairs * (psi_pm_est_ * i_f(1) + (m.L_d - m.L_q) * i_f(0) * i_f(1));
  s_.T_ref = T_ref;
  s_.i_s_ref = i_ref;

  psi_s_est_ += T_s_ * dpsi;
  x_omega_ += T_s_ * k_i * i_err(1);
  theta_m_est_ += T_s_ * omega_est;
  if (o.flux_adaptation) psi_pm_est_ -= T_s_ * pmsm::psi_adaptation_gain(c_, omega_est) * i_err(0);
  if (o.resistance_adaptation && o.injection)
    R_s_est_ -= T_s_ * pmsm::resistance_adaptation_gain(c_, omega_est, psi_pm_est_, i_f(1)) * omega_eps;
  ++k_;
  return u_out;
}

// ---- scenarios ---------------------------------------------------------------------------------

std::string to_string(PmsmScenario scenario) {
  switch (scenario) {
    case PmsmScenario::flux_adaptation:
      return "flux-adaptation";
    case PmsmScenario::resistance_adaptation:
      return "resistance-adaptation";
    case PmsmScenario::resistance_error:
      return "resistance-error";
  }
  return "";
}

PmsmScenario parse_pmsm_scenario(const std::string& text) {
  for (auto s :
       {PmsmScenario::flux_adaptation, PmsmScenario::resistance_adaptation, PmsmScenario::resistance_error})
    if (text == to_string(s)) return s;
  throw InputError("scenario = " + text +
                   ": must be flux-adaptation, resistance-adaptation or resistance-error");
}

std::string PmsmSimulation::validate() const {
  for (const auto& m : {plant.validate(), controller.validate(), sampling.validate()})
    if (!m.empty()) return m;
  if (!(t_end > 0) || !std::isfinite(t_end))
    return fmt::format("t_end = {}: must be > 0 and finite (s)", t_end);
  if (!std::isfinite(theta_m0)) return fmt::format("theta_m0 = {}: must be finite (rad)", theta_m0);
  if (std::abs(sampling.sampling_period - controller.sampling_period) > 1e-15)
    return fmt::format("controller sampling_period = {}: must equal the drive's {} (s)",
                       controller.sampling_period, sampling.sampling_period);
  if (sampling.computational_delay != controller.computational_delay)
    return "controller computational_delay: must equal the drive's";
  return "";
}

PmsmSimulation pmsm_simulation(const Scenario& scenario, const pmsm::MotorParameters& motor,
                               const pmsm::ObserverTuning& tuning, bool adaptation) {
  throw_if_invalid(motor.validate());
  if (scenario.drive != "pmsm")
    throw InputError("scenario " + scenario.name + ": drive = \"" + scenario.drive +
                     "\": must be \"pmsm\" for the PMSM drive");
  const pmsm::BaseValues b = pmsm::base_values(motor);
  PmsmSimulation sim;
  sim.plant.motor = motor;
  sim.controller.motor = motor;
  sim.controller.tuning = tuning;
  sim.controller.tuning.psi_schedule = pmsm::PsiSchedule::scheduled;  // (35) in the drive
  sim.controller.control.resistance_adaptation = adaptation;
  sim.controller.control.flux_adaptation = adaptation;
  sim.sampling.sampling_period = 200e-6;  // f_s = 5 kHz
  sim.sampling.substeps = 1;              // one RK4 step per period suffices (test_pmsm_drive.cpp)
  sim.sampling.computational_delay = true;
  sim.controller.sampling_period = sim.sampling.sampling_period;
  sim.controller.computational_delay = sim.sampling.computational_delay;
  sim.controller.motor.psi_pm = scenario.psi_pm_est_factor * motor.psi_pm;
  sim.controller.motor.R_s = scenario.R_s_est_factor * motor.R_s;
  sim.controller.speed_ref = scenario_profile(scenario, ScenarioSignal::speed, b.omega_B);
  sim.plant.load_torque = scenario_profile(scenario, ScenarioSignal::load, motor.T_N);
  sim.plant.R_s_added = scenario_profile(scenario, ScenarioSignal::R_s_factor, motor.R_s, -1.0);
  sim.t_end = scenario.t_end;
  return sim;
}

PmsmSimulation pmsm_scenario(PmsmScenario scenario, const pmsm::MotorParameters& motor,
                             const pmsm::ObserverTuning& tuning, bool adaptation,
                             double resistance_error_factor) {
  Scenario s = embedded_scenario("pmsm", to_string(scenario));
  if (scenario == PmsmScenario::resistance_error) s.R_s_est_factor = resistance_error_factor;
  return pmsm_simulation(s, motor, tuning, adaptation);
}

const std::vector<std::string>& pmsm_time_series_columns() {
  static const std::vector<std::string> columns{"t",           "omega_m",    "omega_m_est", "omega_m_ref",
                                                "theta_m_err", "T_L",        "T_e",         "T_e_est",
                                                "psi_pm",      "psi_pm_est", "R_s",         "R_s_est",
                                                "eps",         "omega_eps",  "i_d",         "i_q"};
  return columns;
}

TimeSeries simulate_pmsm(const PmsmSimulation& simulation) {
  throw_if_invalid(simulation.validate());
  PmsmPlant plant(simulation.plant);
  PmsmController controller(simulation.controller);
  SampledDrive<PmsmPlant, PmsmController> drive(plant, controller, plant.initial_state(simulation.theta_m0),
                                                Eigen::Vector2d::Zero(), simulation.sampling);
  TimeSeries ts(pmsm_time_series_columns());
  // Capacity hint only (the CLI bounds the recorded samples); saturated so that a long t_end
  // cannot overflow the conversion.
  const double samples =
      simulation.t_end / simulation.sampling.sampling_period / simulation.sampling.record_every;
  ts.reserve(static_cast<std::size_t>(std::min(samples, 2e6)) + 2);
  const double psi_pm = simulation.plant.motor.psi_pm;
  drive.run_until(simulation.t_end, [&](double t, const PmsmPlant::State& x, const Eigen::Vector2d&) {
    const PmsmControllerSignals& s = controller.signals();
    const Eigen::Vector2d i = plant.current(x);
    const double row[16] = {t,
                            plant.omega_m(t, x),
                            s.omega_m_est,
                            s.omega_m_ref,
                            wrap_angle(x(3) - s.theta_m_est),
                            plant.load_torque(t),
                            plant.torque(x),
                            s.T_e_est,
                            psi_pm,
                            s.psi_pm_est,
                            plant.R_s(t),
                            s.R_s_est,
                            s.eps,
                            s.omega_eps,
                            i(0),
                            i(1)};
    ts.add_row(row);
  });
  return ts;
}

}  // namespace obstab::sim
