// Sampled-data small-signal analysis of the drives. See include/obstab/sim/sampled_linear.hpp.
#include "obstab/sim/sampled_linear.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "obstab/constants.hpp"
#include "obstab/error.hpp"
#include "obstab/sim/sampled_drive.hpp"

namespace obstab::sim {

namespace {

// Rotation by +a and by -a.
Eigen::Vector2d rotated(double a, const Eigen::Vector2d& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v(0) - s * v(1), s * v(0) + c * v(1)};
}

bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

// The private state of the drives' controllers, read and written by the period maps only.
struct detail::SampledStateAccess {
  static PmsmController& settle_speed(PmsmController& c, double omega) {
    c.x_omega_ = -omega;  // omega_est = -k_p i_q_err - x_omega (8) with zero current error
    return c;
  }
  static bool psi_adapted(const PmsmController& c) {
    return c.p_.control.flux_adaptation && pmsm::psi_adaptation_gain(c.c_, c.s_.omega_m_est) != 0.0;
  }
  static bool resistance_adapted(const PmsmController& c) {
    const PmsmControlOptions& o = c.p_.control;
    return o.resistance_adaptation && o.injection && std::abs(c.s_.omega_m_est) < c.c_.omega_delta;
  }

  // Writes (save = true) or reads the controller's dynamic states at a carrier-period boundary
  // (k % N == 0, so the circular buffers' index is 0 and the carrier phase is 0).
  template <class Visit>
  static void pmsm_controller(PmsmController& c, bool psi_adapted, bool R_s_adapted, bool speed_control,
                              bool delay, double theta_est, Visit&& v) {
    v(c.psi_s_est_(0));
    v(c.psi_s_est_(1));
    v(c.x_omega_);
    if (psi_adapted) v(c.psi_pm_est_);
    if (R_s_adapted) v(c.R_s_est_);
    v(c.x_eps_);
    if (speed_control) v(c.x_speed_);
    v(c.x_current_(0));
    v(c.x_current_(1));
    if (delay) {
      // the voltage computed at k-1, waiting in the delay: estimated frame
      Eigen::Vector2d u = rotated(-theta_est, c.u_next_);
      v(u(0));
      v(u(1));
      c.u_next_ = rotated(theta_est, u);
    }
    v(c.bpf_d_.z1);
    v(c.bpf_d_.z2);
    v(c.bpf_q_.z1);
    v(c.bpf_q_.z2);
    const int N = static_cast<int>(c.demod_buffer_.size());
    for (int i = 0; i < N; ++i) v(c.demod_buffer_[(c.demod_index_ + i) % N]);
    for (int i = 0; i < N; ++i) v(c.omega_buffer_[(c.demod_index_ + i) % N]);
  }
  static double& theta_m_est(PmsmController& c) { return c.theta_m_est_; }
  static const Eigen::Vector2d& u_next(const PmsmController& c) { return c.u_next_; }
  static void resum(PmsmController& c) {
    c.demod_sum_ = 0;
    c.omega_sum_ = 0;
    for (double d : c.demod_buffer_) c.demod_sum_ += d;
    for (double d : c.omega_buffer_) c.omega_sum_ += d;
  }

  // The IM controller's and observer's dynamic states in the estimated flux frame at angle theta
  // (the angle of lambda_r_est when reading).
  template <class Visit>
  static void im_controller(ImSensorlessController& c, bool speed_control, bool delay, double theta,
                            Visit&& v) {
    Eigen::Vector4d& x = c.observer_.x_est_;
    Eigen::Vector2d i = rotated(-theta, x.head<2>());
    Eigen::Vector2d lambda = rotated(-theta, x.tail<2>());
    v(i(0));
    v(i(1));
    v(lambda(0));
    x.head<2>() = rotated(theta, i);
    x.tail<2>() = rotated(theta, Eigen::Vector2d(lambda(0), 0.0));
    v(c.observer_.integral_);
    if (speed_control) v(c.speed_integral_);
    v(c.current_integral_(0));
    v(c.current_integral_(1));
    if (delay) {
      Eigen::Vector2d u = rotated(-theta, c.v_previous_);
      v(u(0));
      v(u(1));
      c.v_previous_ = rotated(theta, u);
    }
  }
  static const Eigen::Vector2d& v_previous(const ImSensorlessController& c) { return c.v_previous_; }
  static bool voltage_saturated(const ImSensorlessController& c) { return c.voltage_saturated_; }
};

using Access = detail::SampledStateAccess;

std::string SampledLinearOptions::validate() const {
  if (!finite_in(step, 1e-9, 1e-2))
    return rule_message("sim::SampledLinearOptions::step", step, "must be in [1e-09, 0.01] (p.u.)");
  if (!(settle_time > 0 && settle_time <= 100))
    return rule_message("sim::SampledLinearOptions::settle_time", settle_time, "must be in (0, 100] (s)");
  if (newton_iterations < 0 || newton_iterations > 100)
    return rule_message("sim::SampledLinearOptions::newton_iterations", newton_iterations,
                        "must be in 0..100");
  if (!(tolerance > 0 && tolerance <= 1e-3))
    return rule_message("sim::SampledLinearOptions::tolerance", tolerance, "must be in (0, 0.001] (p.u.)");
  return "";
}

// ---- the period map ----------------------------------------------------------------------------

double SampledPeriodMap::scaled_norm(const Eigen::VectorXd& x) const {
  double s = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (x(i) / scales_[i]) * (x(i) / scales_[i]);
  return std::sqrt(s);
}

Eigen::MatrixXd SampledPeriodMap::jacobian(const Eigen::VectorXd& x, double step) const {
  const int n = size();
  Eigen::MatrixXd J(n, n);
  for (int j = 0; j < n; ++j) {
    const double h = step * scales_[j];
    Eigen::VectorXd xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = ((*this)(xp) - (*this)(xm)) / (xp(j) - xm(j));
  }
  return J;
}

void sampled_eigenvalues(SampledLinearization& r) {
  const Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(r.Phi, false).eigenvalues();
  r.z.assign(eig.data(), eig.data() + eig.size());
  std::stable_sort(r.z.begin(), r.z.end(), [](const auto& a, const auto& b) {
    return std::abs(a) != std::abs(b) ? std::abs(a) > std::abs(b) : a.imag() > b.imag();
  });
  const double period = r.period_samples * r.sampling_period;
  r.s.clear();
  for (const auto& z : r.z)
    r.s.push_back(z == 0.0 ? std::complex<double>(-std::numeric_limits<double>::infinity(), 0.0)
                           : std::log(z) / period);
  r.spectral_radius = r.z.empty() ? 0.0 : std::abs(r.z.front());
  r.stable = r.spectral_radius < 1 - kSampledMarginalTolerance;
  r.marginal = std::abs(r.spectral_radius - 1) <= kSampledMarginalTolerance;
}

namespace {
// Chord steps at most in one fixed-point search (each one map evaluation).
constexpr int kMaxChordSteps = 40;
}  // namespace

// Newton's method on G(x) = x - F(x) from x (chord steps: G' = I - dF/dx, in scaled coordinates,
// reused while each step at least halves the residual; a step of a reused Jacobian that does not
// is taken back and the Jacobian evaluated anew), then Phi and its eigenvalues. J0: a Jacobian to
// start with (nullptr: evaluated at x when needed).
SampledLinearization SampledPeriodMap::solve(Eigen::VectorXd x, const Eigen::MatrixXd* J0,
                                             const SampledLinearOptions& options) const {
  SampledLinearization r;
  r.state_names = names_;
  r.state_scales = scales_;
  r.held_states = held_;
  r.period_samples = period_samples_;
  r.sampling_period = sampling_period_;
  const int n = size();
  const Eigen::VectorXd D = Eigen::Map<const Eigen::VectorXd>(scales_.data(), n);
  Eigen::VectorXd residual = x - (*this)(x);
  r.fixed_point_residual = scaled_norm(residual);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> G;
  bool have = false, fresh = false;
  auto factor = [&](const Eigen::MatrixXd& J) {
    G.compute(Eigen::MatrixXd::Identity(n, n) - D.asDiagonal().inverse() * J * D.asDiagonal());
    have = true;
  };
  if (J0 != nullptr) factor(*J0);
  int chord = 0;
  while (r.fixed_point_residual > options.tolerance && std::isfinite(r.fixed_point_residual)) {
    if (!have) {
      if (r.jacobian_evaluations >= options.newton_iterations) break;
      factor(jacobian(x, options.step));
      ++r.jacobian_evaluations;
      fresh = true;
    } else if (!fresh && ++chord > kMaxChordSteps) {
      break;
    }
    const Eigen::VectorXd next = x - G.solve(residual.cwiseQuotient(D)).cwiseProduct(D);
    const Eigen::VectorXd next_residual = next - (*this)(next);
    const double norm = scaled_norm(next_residual);
    if (!fresh && !(norm <= 0.5 * r.fixed_point_residual)) {
      have = false;  // the reused Jacobian no longer contracts: a Newton step
      continue;
    }
    x = next;
    residual = next_residual;
    r.fixed_point_residual = norm;
    ++r.newton_iterations;
    fresh = false;
  }
  r.converged = r.fixed_point_residual <= options.tolerance;
  r.fixed_point = x;
  r.Phi = jacobian(x, options.step);
  if (!r.Phi.allFinite() || !x.allFinite())
    throw std::runtime_error(fmt::format(
        "the period map's Jacobian is not finite at this operating point (Newton's residual {}: the drive "
        "diverged)",
        format_value(r.fixed_point_residual)));
  sampled_eigenvalues(r);
  return r;
}

SampledLinearization SampledPeriodMap::linearize(const SampledLinearOptions& options) const {
  throw_if_invalid(options.validate());
  if (!settled_.allFinite())
    throw std::runtime_error(
        "the drive's state is not finite after settling at this operating point (the drive diverged)");
  return solve(settled_, nullptr, options);
}

SampledLinearization SampledPeriodMap::linearize_from(const SampledLinearization& start,
                                                      const SampledLinearOptions& options) const {
  throw_if_invalid(options.validate());
  if (start.state_names != names_ || !start.fixed_point.allFinite() || !start.Phi.allFinite() ||
      start.Phi.rows() != size())
    return {};
  SampledLinearOptions o = options;
  o.newton_iterations = std::min(o.newton_iterations, 1);
  try {
    SampledLinearization r = solve(start.fixed_point, &start.Phi, o);
    r.warm_start = r.converged && consistent(r.fixed_point);
    return r;
  } catch (const std::runtime_error&) {
    return {};  // diverged from the neighbour's state: the cold path
  }
}

double SampledPeriodMap::perturbation_growth(const SampledLinearization& r, double amplitude,
                                             int periods) const {
  if (r.Phi.rows() != size() || periods < 2 || !(amplitude > 0)) return NAN;
  Eigen::EigenSolver<Eigen::MatrixXd> es(r.Phi);
  Eigen::Index k = 0;
  es.eigenvalues().cwiseAbs().maxCoeff(&k);
  Eigen::VectorXd v = es.eigenvectors().col(k).real();
  if (scaled_norm(v) == 0) v = es.eigenvectors().col(k).imag();
  v *= amplitude / scaled_norm(v);
  Eigen::VectorXd a = r.fixed_point, b = r.fixed_point + v;
  std::vector<double> norms{scaled_norm(b - a)};
  for (int p = 0; p < periods && norms.back() < 1e3 * norms.front(); ++p) {
    a = (*this)(a);
    b = (*this)(b);
    norms.push_back(scaled_norm(b - a));
    if (!std::isfinite(norms.back())) return NAN;
  }
  const std::size_t end = norms.size() - 1, half = end / 2;
  if (end - half < 1 || norms[half] == 0) return NAN;
  return std::pow(norms[end] / norms[half], 1.0 / static_cast<double>(end - half));
}

// ---- PMSM --------------------------------------------------------------------------------------

PmsmSimulation pmsm_sampled_operating_point(PmsmSimulation drive, double speed_pu, double current_pu,
                                            int torque_sign) {
  const pmsm::MotorParameters& motor = drive.plant.motor;
  throw_if_invalid(motor.validate());
  if (!finite_in(speed_pu, -kSampledMaxSpeedPu, kSampledMaxSpeedPu))
    throw InputError(
        rule_message("speed_pu", speed_pu,
                     fmt::format("must be in [-{0}, {0}] (p.u.)", format_value(kSampledMaxSpeedPu))));
  if (!finite_in(current_pu, 0, kSampledMaxCurrentPu))
    throw InputError(
        rule_message("current_pu", current_pu,
                     fmt::format("must be in [0, {}] (p.u.)", format_value(kSampledMaxCurrentPu))));
  if (torque_sign != 1 && torque_sign != -1)
    throw InputError(rule_message("torque_sign", torque_sign, "must be 1 or -1"));
  const pmsm::BaseValues b = pmsm::base_values(motor);
  const pmsm::OperatingPoint op = pmsm::mtpa_operating_point(motor, speed_pu, current_pu, torque_sign);
  drive.controller.motor = motor;  // no parameter error
  drive.plant.speed_imposed = true;
  drive.plant.imposed_speed = StepProfile(speed_pu * b.omega_B);
  drive.plant.load_torque = StepProfile(0.0);
  drive.plant.R_s_added = StepProfile(0.0);
  drive.controller.speed_ref = StepProfile(speed_pu * b.omega_B);
  if (!motor.salient()) drive.controller.control.injection = false;  // nothing to inject on
  drive.controller.torque_control = true;
  drive.controller.torque_ref = StepProfile(op.T_e0);
  drive.controller.control.torque_limit =
      std::max(drive.controller.control.torque_limit, 1.1 * std::abs(op.T_e0));
  drive.theta_m0 = 0;
  throw_if_invalid(drive.validate());
  return drive;
}

PmsmSimulation pmsm_sampled_setup(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& tuning,
                                  double speed_pu, double current_pu, int torque_sign, double f_s,
                                  bool computational_delay) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(tuning.validate());
  if (!(f_s > 0) || !std::isfinite(f_s))
    throw InputError(rule_message("f_s", f_s, "must be > 0 and finite (Hz)"));
  PmsmSimulation sim = pmsm_scenario(PmsmScenario::flux_adaptation, motor, tuning);
  const pmsm::MotorParameters paper;
  sim.controller.control.U_dc = 540.0 * motor.U_N / paper.U_N;
  sim.controller.control.torque_limit = 22.0 * motor.T_N / paper.T_N;
  sim.sampling.sampling_period = 1.0 / f_s;
  sim.sampling.computational_delay = computational_delay;
  sim.controller.sampling_period = sim.sampling.sampling_period;
  sim.controller.computational_delay = computational_delay;
  return pmsm_sampled_operating_point(std::move(sim), speed_pu, current_pu, torque_sign);
}

PmsmPeriodMap::PmsmPeriodMap(const PmsmSimulation& simulation, double settle_time)
    : sim_(simulation), plant_(simulation.plant), controller_(simulation.controller) {
  throw_if_invalid(sim_.validate());
  if (!(settle_time > 0 && settle_time <= 100))
    throw InputError(rule_message("settle_time", settle_time, "must be in (0, 100] (s)"));
  const PmsmControllerParameters& cp = sim_.controller;
  mechanics_ = !sim_.plant.speed_imposed;
  speed_control_ = !cp.torque_control;
  delay_ = sim_.sampling.computational_delay;
  carrier_ = cp.control.carrier_samples;
  // The carrier, the band-pass demodulation and the moving averages run on k mod carrier_samples:
  // the map spans one carrier period whether the injection is on or not.
  period_samples_ = carrier_;
  sampling_period_ = sim_.sampling.sampling_period;

  // Settle: the observer starts at the actual speed and position (imposed speed), the drive runs
  // for whole carrier periods.
  PmsmPlant::State x0 = plant_.initial_state(sim_.theta_m0);
  Access::theta_m_est(controller_) = sim_.theta_m0;
  if (sim_.plant.speed_imposed) Access::settle_speed(controller_, sim_.plant.imposed_speed(0.0));
  SampledDrive<PmsmPlant, PmsmController> drive(plant_, controller_, x0, Eigen::Vector2d::Zero(),
                                                sim_.sampling);
  const double periods = std::ceil(settle_time / (period_samples_ * sampling_period_) - 1e-9);
  const long samples = static_cast<long>(std::max(1.0, periods)) * period_samples_;
  for (long k = 0; k < samples; ++k) drive.step();
  plant_state_ = drive.state();
  R_s_adapted_ = Access::resistance_adapted(controller_);
  psi_adapted_ = Access::psi_adapted(controller_);

  const pmsm::MotorParameters& m = sim_.plant.motor;
  const pmsm::BaseValues b = pmsm::base_values(m);
  auto add = [this](const std::string& name, double scale) {
    names_.push_back(name);
    scales_.push_back(scale);
  };
  add("psi_d", m.psi_pm);
  add("psi_q", m.psi_pm);
  if (mechanics_) add("omega_m", b.omega_B);
  add("theta_m_err", 1.0);
  add("psi_d_est", m.psi_pm);
  add("psi_q_est", m.psi_pm);
  add("x_omega", b.omega_B);
  if (psi_adapted_) add("psi_pm_est", m.psi_pm);
  if (R_s_adapted_) add("R_s_est", m.R_s);
  add("x_eps", b.omega_B);
  if (speed_control_) add("x_speed", m.T_N);
  add("x_cur_d", b.U_B);
  add("x_cur_q", b.U_B);
  if (delay_) {
    add("u_delay_d", b.U_B);
    add("u_delay_q", b.U_B);
  }
  add("bpf_d_1", b.I_B);
  add("bpf_d_2", b.I_B);
  add("bpf_q_1", b.I_B);
  add("bpf_q_2", b.I_B);
  for (int i = 0; i < carrier_; ++i) add(fmt::format("eps_buf_{}", i), b.I_B);
  for (int i = 0; i < carrier_; ++i) add(fmt::format("omega_buf_{}", i), b.omega_B);
  if (!mechanics_) held_.push_back("omega_m");
  if (!psi_adapted_) held_.push_back("psi_pm_est");
  if (!R_s_adapted_) held_.push_back("R_s_est");
  if (!speed_control_) held_.push_back("x_speed");
  settled_ = state(plant_state_, controller_);
}

int SampledPeriodMap::index(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : static_cast<int>(it - names_.begin());
}

Eigen::VectorXd PmsmPeriodMap::state(const PmsmPlant::State& x, const PmsmController& controller) const {
  PmsmController c = controller;
  Eigen::VectorXd out(size());
  int i = 0;
  const double theta_est = Access::theta_m_est(c);
  out(i++) = x(0);
  out(i++) = x(1);
  if (mechanics_) out(i++) = x(2);
  out(i++) = wrap_angle(x(3) - theta_est);
  Access::pmsm_controller(c, psi_adapted_, R_s_adapted_, speed_control_, delay_, theta_est,
                          [&](double& v) { out(i++) = v; });
  return out;
}

Eigen::Vector2d PmsmPeriodMap::load(const Eigen::VectorXd& x, double theta_m_est0,
                                    PmsmPlant::State& plant_state, PmsmController& controller) const {
  controller = controller_;
  plant_state = plant_state_;
  int i = 0;
  plant_state(0) = x(i++);
  plant_state(1) = x(i++);
  if (mechanics_) plant_state(2) = x(i++);
  plant_state(3) = theta_m_est0 + x(i++);
  Access::theta_m_est(controller) = theta_m_est0;
  Access::pmsm_controller(controller, psi_adapted_, R_s_adapted_, speed_control_, delay_, theta_m_est0,
                          [&](double& v) { v = x(i++); });
  Access::resum(controller);
  return Access::u_next(controller);
}

Eigen::VectorXd PmsmPeriodMap::operator()(const Eigen::VectorXd& x) const {
  PmsmPlant plant = plant_;
  PmsmController controller = controller_;
  PmsmPlant::State x0;
  const Eigen::Vector2d u_pending = load(x, 0.0, x0, controller);
  SampledDrive<PmsmPlant, PmsmController> drive(plant, controller, x0, u_pending, sim_.sampling);
  for (int k = 0; k < period_samples_; ++k) drive.step();
  return state(drive.state(), controller);
}

SampledLinearization linearize_pmsm_sampled(const PmsmSimulation& simulation,
                                            const SampledLinearOptions& options) {
  throw_if_invalid(options.validate());
  return PmsmPeriodMap(simulation, options.settle_time).linearize(options);
}

SampledLinearization linearize_pmsm_sampled(const PmsmSimulation& simulation,
                                            const SampledLinearOptions& options,
                                            const SampledLinearization* previous) {
  throw_if_invalid(options.validate());
  if (previous != nullptr && previous->converged) {
    const double period = simulation.controller.control.carrier_samples * simulation.sampling.sampling_period;
    const PmsmPeriodMap warm(simulation, std::min(period, options.settle_time));
    SampledLinearization r = warm.linearize_from(*previous, options);
    if (r.warm_start) return r;
  }
  return linearize_pmsm_sampled(simulation, options);
}

// ---- induction motor ---------------------------------------------------------------------------

namespace {
double im_settled_angle(const ImSensorlessController& c) {
  const Eigen::Vector2d lambda = c.observer().lambda_r_est();
  return std::atan2(lambda(1), lambda(0));
}
// The IM plant with the rotor speed held (the mechanics not integrated).
struct ImSpeedHeldPlant {
  using State = ImPlant::State;
  using Input = ImPlant::Input;
  using Measurement = ImPlant::Measurement;
  const ImPlant* plant;
  State derivative(double t, const State& x, const Input& v) const {
    State dx = plant->derivative(t, x, v);
    dx(4) = 0;
    return dx;
  }
  Measurement measure(double t, const State& x) const { return plant->measure(t, x); }
};

// n sampling periods of the drive from x (the plant's state in place, the controller's in c).
void run_im(const ImPlant& plant, bool hold_speed, ImSensorlessController& c, ImPlant::State& x,
            const Eigen::Vector2d& v_initial, const SampledDriveOptions& sampling, long n) {
  ImPlant p = plant;
  ImSpeedHeldPlant held{&p};
  auto run = [&](auto& drive) {
    for (long k = 0; k < n; ++k) drive.step();
    x = drive.state();
  };
  if (hold_speed) {
    SampledDrive<ImSpeedHeldPlant, ImSensorlessController> drive(held, c, x, v_initial, sampling);
    run(drive);
  } else {
    SampledDrive<ImPlant, ImSensorlessController> drive(p, c, x, v_initial, sampling);
    run(drive);
  }
}

SampledDriveOptions im_sampling(const ImDriveOptions& o) {
  SampledDriveOptions d;
  d.sampling_period = o.T_s;
  d.substeps = o.plant_substeps;
  d.computational_delay = o.control.computational_delay;
  return d;
}
}  // namespace

ImPeriodMap::ImPeriodMap(const ImDriveOptions& options, double speed_rpm, double load_torque,
                         double settle_time, bool hold_speed)
    : o_(options),
      hold_speed_(hold_speed),
      plant_((throw_if_invalid(options.validate()), options), StepProfile(load_torque)),
      controller_(options, StepProfile(speed_rpm)) {
  if (o_.dead_time != 0)
    throw InputError(rule_message("sim.im.dead_time", o_.dead_time,
                                  "must be 0 for the sampled-data linearization (s; the dead-time voltage is "
                                  "not differentiable in the current)"));
  if (!std::isfinite(speed_rpm))
    throw InputError(rule_message("speed_rpm", speed_rpm, "must be finite (r/min)"));
  if (!std::isfinite(load_torque))
    throw InputError(rule_message("load_torque", load_torque, "must be finite (N m)"));
  if (!(settle_time > 0 && settle_time <= 100))
    throw InputError(rule_message("settle_time", settle_time, "must be in (0, 100] (s)"));
  period_samples_ = 1;
  sampling_period_ = o_.T_s;
  const ImCoefficients& a = plant_.coefficients();
  const double p = a.pole_pairs;
  // The steady state of the operating point (as simulate_im_drive starts a scenario).
  const double omega_m0 = speed_rpm * 2.0 * pi<double> / 60.0;
  const double lambda0 = o_.control.rotor_flux_ref;
  const double T_e0 = load_torque + o_.mechanics.B * omega_m0;
  const im::OperatingPoint op0 = im::operating_point_from_torque(o_.plant, p * omega_m0, T_e0, lambda0);
  const im::SteadyState ss0 = im::steady_state(o_.plant, op0);
  const double omega_e0 = op0.omega_e();
  const Eigen::Vector2d i0(ss0.i_s.real(), ss0.i_s.imag()), v0(ss0.u_s.real(), ss0.u_s.imag());
  ImPlant::State x0;
  x0 << i0(0), i0(1), lambda0, 0.0, omega_m0;
  const Eigen::Vector2d v_first = rotated(0.5 * omega_e0 * o_.T_s, v0);
  controller_.initialise(x0.head<4>(), p * omega_m0, T_e0, v0, i0, lambda0, omega_e0, v_first);
  const long samples = std::max(1L, static_cast<long>(std::ceil(settle_time / o_.T_s - 1e-9)));
  plant_state_ = x0;
  run_im(plant_, hold_speed_, controller_, plant_state_, v_first, im_sampling(o_), samples);

  const double I = std::sqrt(2.0) * o_.plant.I_N, psi = im::rated_rotor_flux(o_.plant);
  const double omega_B = 2.0 * pi<double> * o_.plant.f_N, U_B = std::sqrt(2.0 / 3.0) * o_.plant.U_N;
  auto add = [this](const char* name, double scale) {
    names_.push_back(name);
    scales_.push_back(scale);
  };
  add("i_d", I);
  add("i_q", I);
  add("lambda_d", psi);
  add("lambda_q", psi);
  if (!hold_speed_) add("omega_m", omega_B / p);
  add("i_d_est", I);
  add("i_q_est", I);
  add("lambda_est", psi);
  add("omega_I", omega_B);
  if (!hold_speed_) add("x_speed", o_.plant.rated_torque());
  add("x_cur_d", U_B);
  add("x_cur_q", U_B);
  if (o_.control.computational_delay) {
    add("v_delay_d", U_B);
    add("v_delay_q", U_B);
  }
  if (hold_speed_) held_ = {"omega_m", "x_speed"};
  settled_ = state(plant_state_, controller_);
}

Eigen::VectorXd ImPeriodMap::state(const ImPlant::State& x, const ImSensorlessController& controller) const {
  ImSensorlessController c = controller;
  const double theta = im_settled_angle(c);
  Eigen::VectorXd out(size());
  const Eigen::Vector2d i = rotated(-theta, x.head<2>()), lambda = rotated(-theta, x.segment<2>(2));
  out.head<4>() << i(0), i(1), lambda(0), lambda(1);
  int k = 4;
  if (!hold_speed_) out(k++) = x(4);
  Access::im_controller(c, !hold_speed_, o_.control.computational_delay, theta,
                        [&](double& v) { out(k++) = v; });
  return out;
}

Eigen::Vector2d ImPeriodMap::load(const Eigen::VectorXd& x, double theta0, ImPlant::State& plant_state,
                                  ImSensorlessController& controller) const {
  controller = controller_;
  plant_state = plant_state_;
  plant_state.head<2>() = rotated(theta0, x.head<2>());
  plant_state.segment<2>(2) = rotated(theta0, x.segment<2>(2));
  int k = 4;
  if (!hold_speed_) plant_state(4) = x(k++);
  Access::im_controller(controller, !hold_speed_, o_.control.computational_delay, theta0,
                        [&](double& v) { v = x(k++); });
  return Access::v_previous(controller);
}

Eigen::VectorXd ImPeriodMap::operator()(const Eigen::VectorXd& x) const {
  ImSensorlessController controller = controller_;
  ImPlant::State x0;
  const Eigen::Vector2d v_pending = load(x, 0.0, x0, controller);
  run_im(plant_, hold_speed_, controller, x0, v_pending, im_sampling(o_), 1);
  return state(x0, controller);
}

bool ImPeriodMap::consistent(const Eigen::VectorXd& x) const {
  ImSensorlessController controller = controller_;
  ImPlant::State x0;
  const Eigen::Vector2d v_pending = load(x, 0.0, x0, controller);
  run_im(plant_, hold_speed_, controller, x0, v_pending, im_sampling(o_), 1);
  return Access::voltage_saturated(controller) == Access::voltage_saturated(controller_);
}

SampledLinearization linearize_im_sampled(const ImDriveOptions& drive, double speed_rpm, double load_torque,
                                          const SampledLinearOptions& options, bool hold_speed) {
  throw_if_invalid(options.validate());
  return ImPeriodMap(drive, speed_rpm, load_torque, options.settle_time, hold_speed).linearize(options);
}

SampledLinearization linearize_im_sampled(const ImDriveOptions& drive, double speed_rpm, double load_torque,
                                          const SampledLinearOptions& options, bool hold_speed,
                                          const SampledLinearization* previous) {
  throw_if_invalid(options.validate());
  if (previous != nullptr && previous->converged) {
    const ImPeriodMap warm(drive, speed_rpm, load_torque, std::min(drive.T_s, options.settle_time),
                           hold_speed);
    SampledLinearization r = warm.linearize_from(*previous, options);
    if (r.warm_start) return r;
  }
  return linearize_im_sampled(drive, speed_rpm, load_torque, options, hold_speed);
}

}  // namespace obstab::sim
