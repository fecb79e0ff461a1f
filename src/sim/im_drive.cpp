// Nonlinear time-domain drive of paper 002: option checks, the time series and the sampled drive
// (plant, controller and observer in sim/im_plant, im_controller, im_observer). See
// include/obstab/sim/im_drive.hpp.
#include "obstab/sim/im_drive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "im_common.hpp"
#include "im_drive_fields.hpp"
#include "obstab/error.hpp"
#include "obstab/sim/sampled_drive.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- options ------------------------------------------------------------------------------------

// The field checks come from the sim.im.* field list (src/sim/im_drive_fields.hpp). A part is
// checked inside default options, whose other fields pass, so the first failure is the part's.
std::string ImMechanics::validate() const {
  ImDriveOptions o;
  o.mechanics = *this;
  return io::fields::check_fields(detail::im_drive_fields(), o, detail::kImFieldStyle);
}

std::string ImControlOptions::validate() const {
  ImDriveOptions o;
  o.control = *this;
  const std::string why = io::fields::check_fields(detail::im_drive_fields(), o, detail::kImFieldStyle);
  if (!why.empty()) return why;
  // Not a key of its own: the flux reference is im.rotor_flux (read by the drive's reader).
  if (!finite_positive(rotor_flux_ref))
    return rule_message("sim.im.rotor_flux_ref", rotor_flux_ref, "must be > 0 (Vs)");
  return "";
}

std::string ImDriveOptions::validate() const {
  std::string why = plant.validate();
  if (!why.empty()) return "plant: " + why;
  why = observer_model.validate();
  if (!why.empty()) return "observer model: " + why;
  for (const std::string& w : {observer.validate(), speed.validate()})
    if (!w.empty()) return w;
  why = io::fields::check_fields(detail::im_drive_fields(), *this, detail::kImFieldStyle);
  if (!why.empty()) return why;
  if (!finite_positive(control.rotor_flux_ref))
    return rule_message("sim.im.rotor_flux_ref", control.rotor_flux_ref, "must be > 0 (Vs)");
  if (dead_time >= switching_period)  // cross-field rule
    return rule_message("sim.im.dead_time", dead_time, "must be in [0, switching_period) (s)");
  return "";
}

// ---- time series --------------------------------------------------------------------------------

const std::vector<std::string>& im_time_series_columns() {
  static const std::vector<std::string> names =
      {"t",        "speed_rpm", "speed_rpm_est", "speed_rpm_ref",  "T_L",          "T_e", "i_ds", "i_qs",
       "i_ds_est", "i_qs_est",  "rotor_flux",    "rotor_flux_est", "current_error"};
  return names;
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
  controller.initialise(x_est0, omega_r0, T_e0, v0, Eigen::Vector2d(i_d0, i_q0), lambda0, omega_e0, v_first);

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
    result.message = "speed estimate lost at t = " + format_value(t_lost) +
                     " s: omega_r_est - omega_r = " + format_value(speed_error_lost) + " rad/s (limit " +
                     format_value(options.divergence_speed_error) + ")";
  } else {
    result.message = "completed";
  }
  result.simulated_seconds = drive.time();
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace obstab::sim
