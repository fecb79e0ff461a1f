// Linearized closed loop of paper 002, (6) + (8). See include/obstab/im/closed_loop.hpp.
#include "obstab/im/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/error.hpp"

namespace obstab::im {
std::string AnalysisSetup::validate() const {
  for (const std::string& s : {motor.validate(), observer.validate(), speed.validate()})
    if (!s.empty()) return s;
  if (!(std::isfinite(rotor_flux) && rotor_flux > 0.0))
    return rule_message("im.rotor_flux", rotor_flux, "must be finite and > 0 (Vs)");
  return "";
}

std::string ClosedLoopModel::validate() const {
  const std::string s = AnalysisSetup::validate();
  return s.empty() ? op().validate() : s;
}

Eigen::VectorXd ClosedLoopModel::equilibrium_state() const {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(5);
  x(4) = omega_r;
  return x;
}

Eigen::VectorXd ClosedLoopModel::equilibrium_input() const { return Eigen::VectorXd::Constant(1, omega_r); }

Eigen::Matrix4d error_matrix_flux_frame(const ClosedLoopModel& model) {
  const MotorParameters& m = model.motor;
  const double w_r = model.omega_r, w_e = model.omega_e();
  const ObserverGains<double> g = observer_gains(m, w_r, model.observer);
  const std::complex<double> j(0.0, 1.0);
  const std::complex<double> H1(g.h1, g.h2), H2(g.h3, g.h4);
  const std::complex<double> a11 = m.a_r11(), a12(m.a_r12(), m.a_i12(w_r)), a21 = m.a_r21(),
                             a22(m.a_r22(), m.a_i22(w_r));
  Eigen::Matrix4d a;
  a.block<2, 2>(0, 0) = complex_block(a11 - H1 - j * w_e);
  a.block<2, 2>(0, 2) = complex_block(a12);
  a.block<2, 2>(2, 0) = complex_block(a21 - H2);
  a.block<2, 2>(2, 2) = complex_block(a22 - j * w_e);
  return a;
}

ClosedLoopLinear closed_loop_linear(const ClosedLoopModel& model) {
  const double flux = model.rotor_flux, c = model.motor.c();
  const Eigen::Vector4d b(0.0, -flux / c, 0.0, flux);  // j Delta_w |lambda| input direction
  const Eigen::RowVector4d r(0.0, flux, 0.0, 0.0);     // eps = |lambda| e_iq
  const Eigen::Matrix4d A4 = error_matrix_flux_frame(model);
  ClosedLoopLinear lin;
  lin.A.setZero();
  lin.A.topLeftCorner<4, 4>() = A4 + model.speed.K_P * b * r;  // Delta_w = K_P eps + omega_I - omega_r
  lin.A.topRightCorner<4, 1>() = b;
  lin.A.bottomLeftCorner<1, 4>() = model.speed.K_I * r;
  lin.B.setZero();
  lin.B.head<4>() = -b;
  lin.C.setZero();
  lin.C.head<4>() = model.speed.K_P * r;
  lin.C(4) = 1.0;
  return lin;
}

Eigen::Matrix<double, 5, 5> closed_loop_matrix(const ClosedLoopModel& model) {
  return closed_loop_linear(model).A;
}

core::RealStateSpace speed_loop_state_space(const ClosedLoopModel& model) {
  throw_if_invalid(model.validate());
  const double flux = model.rotor_flux, c = model.motor.c();
  const Eigen::Vector4d b(0.0, -flux / c, 0.0, flux);  // as in closed_loop_linear
  const Eigen::RowVector4d r(0.0, flux, 0.0, 0.0);
  core::RealStateSpace s;
  s.A = Eigen::MatrixXd::Zero(5, 5);
  s.A.topLeftCorner<4, 4>() = error_matrix_flux_frame(model);
  s.A.bottomLeftCorner<1, 4>() = model.speed.K_I * r;  // omega_I' = K_I eps
  s.B = Eigen::MatrixXd::Zero(5, 1);
  s.B.topRows<4>() = -b;  // Delta_w = omega_r_est - omega_r = -u
  s.C = Eigen::MatrixXd::Zero(1, 5);
  s.C.leftCols<4>() = model.speed.K_P * r;  // omega_r_est = K_P eps + omega_I
  s.C(0, 4) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.state_names = {"e_id", "e_iq", "e_lambda_d", "e_lambda_q", "omega_I"};
  s.input_names = {"omega_r_err"};
  s.output_names = {"omega_r_est"};
  return s;
}

core::SpectrumVerdict closed_loop_spectrum_verdict(const ClosedLoopModel& model, double marginal_tolerance) {
  Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(closed_loop_matrix(model), false);
  return core::classify_values(es.eigenvalues(), marginal_tolerance);
}

ClosedLoopVerdict closed_loop_verdict(const ClosedLoopModel& model, double marginal_tolerance) {
  const core::SpectrumVerdict v = closed_loop_spectrum_verdict(model, marginal_tolerance);
  return {v.max_real_part, v.verdict == core::Verdict::stable};
}

std::string MapOptions::validate() const {
  auto finite = [](const char* key, double v) -> std::string {
    return std::isfinite(v) ? "" : std::string(key) + " = " + format_value(v) + ": must be finite";
  };
  for (const std::string& s :
       {finite("im::MapOptions::speed_rpm_min", speed_rpm_min),
        finite("im::MapOptions::speed_rpm_max", speed_rpm_max), finite("im::MapOptions::slip_min", slip_min),
        finite("im::MapOptions::slip_max", slip_max)})
    if (!s.empty()) return s;
  if (!(marginal_tolerance >= 0) || !std::isfinite(marginal_tolerance))
    return "im::MapOptions::marginal_tolerance = " + format_value(marginal_tolerance) +
           ": must be >= 0 and finite (relative)";
  if (threads < 0 || threads > 256)
    return "im::MapOptions::threads = " + std::to_string(threads) + ": must be >= 0 and <= 256";
  if (speed_points < 1) return rule_message("im::MapOptions::speed_points", speed_points, "must be >= 1");
  if (slip_points < 1) return rule_message("im::MapOptions::slip_points", slip_points, "must be >= 1");
  if (speed_points == 1 ? speed_rpm_max != speed_rpm_min : !(speed_rpm_max > speed_rpm_min))
    return rule_message("im::MapOptions::speed_rpm_max", speed_rpm_max,
                        "must be > im::MapOptions::speed_rpm_min = " + format_value(speed_rpm_min) +
                            " (equal only with im::MapOptions::speed_points = 1) (r/min)");
  if (slip_points == 1 ? slip_max != slip_min : !(slip_max > slip_min))
    return rule_message("im::MapOptions::slip_max", slip_max,
                        "must be > im::MapOptions::slip_min = " + format_value(slip_min) +
                            " (equal only with im::MapOptions::slip_points = 1) (rad/s)");
  return "";
}

core::StabilityMap stability_map(const MotorParameters& motor, const ObserverOptions& observer,
                                 const SpeedLoopOptions& speed, double rotor_flux, const MapOptions& grid) {
  throw_if_invalid(grid.validate());
  ClosedLoopModel base;
  base.motor = motor;
  base.observer = observer;
  base.speed = speed;
  base.rotor_flux = rotor_flux;
  throw_if_invalid(base.validate());
  const double tolerance = grid.marginal_tolerance;
  core::StabilityMapOptions options;
  options.marginal_tolerance = tolerance;
  options.threads = grid.threads;
  // Each point works on its own copy of the model (the function is called from grid.threads
  // threads); the verdict is the 5-state model's own (closed_loop_spectrum_verdict).
  return core::stability_map_verdicts(
      [&](double speed_rpm, double slip) {
        ClosedLoopModel model = base;
        model.omega_r = motor.rpm_to_electrical(speed_rpm);
        model.omega_slip = slip;
        return closed_loop_spectrum_verdict(model, tolerance);
      },
      core::linspace(grid.speed_rpm_min, grid.speed_rpm_max, grid.speed_points),
      core::linspace(grid.slip_min, grid.slip_max, grid.slip_points), options);
}

CriticalConditionMap critical_condition_map(const MotorParameters& motor, const ObserverOptions& observer,
                                            const core::StabilityMap& map) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(observer.validate());
  CriticalConditionMap out;
  out.holds.resize(map.p1.size() * map.p2.size());
  int agree = 0;
  for (std::size_t i = 0; i < map.p1.size(); ++i) {
    const double w_r = motor.rpm_to_electrical(map.p1[i]);
    const double w_c = critical_frequency(motor, w_r, observer);
    for (std::size_t j = 0; j < map.p2.size(); ++j) {
      const std::size_t k = i * map.p2.size() + j;
      out.holds[k] = condition_13(w_r + map.p2[j], w_c);
      if ((map.verdict[k] == core::Verdict::stable) == out.holds[k]) ++agree;
    }
  }
  const int total = static_cast<int>(out.holds.size());
  out.agreement = total ? double(agree) / total : 0.0;
  return out;
}

int not_stable_points(const core::StabilityMap& map) {
  return static_cast<int>(map.verdict.size() - map.count(core::Verdict::stable));
}

ObserverPoleLoci observer_pole_loci(const MotorParameters& motor, const ObserverOptions& observer,
                                    const std::vector<double>& speeds_rpm) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(observer.validate());
  ObserverPoleLoci loci;
  loci.speed_rpm = speeds_rpm;
  const core::PoleLocus m =
      core::pole_locus([&motor](
                           double rpm) -> Eigen::MatrixXd { return motor.A(motor.rpm_to_electrical(rpm)); },
                       speeds_rpm);
  const core::PoleLocus o = core::pole_locus(
      [&motor, &observer](double rpm) -> Eigen::MatrixXd {
        const double w = motor.rpm_to_electrical(rpm);
        return observer_error_matrix(motor, w, observer_gains(motor, w, observer));
      },
      speeds_rpm);
  loci.motor = m.eigenvalues;
  loci.observer = o.eigenvalues;
  return loci;
}

}  // namespace obstab::im
