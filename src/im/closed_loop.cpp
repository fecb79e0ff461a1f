// Linearized closed loop of paper 002, (6) + (8). See include/obstab/im/closed_loop.hpp.
#include "obstab/im/closed_loop.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <sstream>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>

#include "obstab/core/sweep.hpp"
#include "obstab/error.hpp"

namespace obstab::im {
std::string ClosedLoopModel::validate() const {
  for (const std::string& s : {motor.validate(), observer.validate(), speed.validate(), op.validate()})
    if (!s.empty()) return s;
  return "";
}

Eigen::VectorXd ClosedLoopModel::equilibrium_state() const {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(5);
  x(4) = op.omega_r;
  return x;
}

Eigen::VectorXd ClosedLoopModel::equilibrium_input() const { return Eigen::VectorXd::Constant(1, op.omega_r); }

Eigen::Matrix4d error_matrix_flux_frame(const ClosedLoopModel& model) {
  const MotorParameters& m = model.motor;
  const double w_r = model.op.omega_r, w_e = model.op.omega_e();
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
  const double flux = model.op.rotor_flux, c = model.motor.c();
  const Eigen::Vector4d b(0.0, -flux / c, 0.0, flux);          // j Delta_w |lambda| input direction
  const Eigen::RowVector4d r(0.0, flux, 0.0, 0.0);             // eps = |lambda| e_iq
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

Eigen::Matrix<double, 5, 5> closed_loop_matrix(const ClosedLoopModel& model) { return closed_loop_linear(model).A; }

ClosedLoopVerdict closed_loop_verdict(const ClosedLoopModel& model, double marginal_tolerance) {
  Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(closed_loop_matrix(model), false);
  const auto& ev = es.eigenvalues();
  Eigen::Index k = 0;
  for (Eigen::Index i = 1; i < ev.size(); ++i)
    if (ev(i).real() > ev(k).real()) k = i;
  const double alpha = ev(k).real();
  const double threshold = marginal_tolerance * std::max(1.0, std::abs(ev(k)));
  return {alpha, alpha < -threshold};
}

std::string MapOptions::validate() const {
  auto finite = [](const char* key, double v) -> std::string {
    return std::isfinite(v) ? "" : std::string(key) + " = " + format_value(v) + ": must be finite";
  };
  for (const std::string& s :
       {finite("im::MapOptions::speed_rpm_min", speed_rpm_min), finite("im::MapOptions::speed_rpm_max", speed_rpm_max),
        finite("im::MapOptions::slip_min", slip_min), finite("im::MapOptions::slip_max", slip_max)})
    if (!s.empty()) return s;
  if (!(marginal_tolerance >= 0) || !std::isfinite(marginal_tolerance))
    return "analysis.marginal_tolerance = " + format_value(marginal_tolerance) + ": must be >= 0 and finite (relative)";
  if (threads < 0 || threads > 256)
    return "analysis.threads = " + std::to_string(threads) + ": must be >= 0 and <= 256";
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

std::vector<double> even_grid(double lo, double hi, int n) {
  std::vector<double> g;
  if (n == 1) return {lo};
  g.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) g.push_back(i == n - 1 ? hi : lo + (hi - lo) * i / (n - 1));
  return g;
}

StabilityMapResult stability_map(const MotorParameters& motor, const ObserverOptions& observer,
                                 const SpeedLoopOptions& speed, double rotor_flux, const MapOptions& grid) {
  throw_if_invalid(grid.validate());
  ClosedLoopModel base{motor, observer, speed, OperatingPoint{}};
  base.op.rotor_flux = rotor_flux;
  throw_if_invalid(base.validate());
  const std::vector<double> speeds = even_grid(grid.speed_rpm_min, grid.speed_rpm_max, grid.speed_points);
  const std::vector<double> slips = even_grid(grid.slip_min, grid.slip_max, grid.slip_points);
  StabilityMapResult res;
  res.points.resize(speeds.size() * slips.size());
  // One speed row per task; rows are independent and each writes only its own points.
  auto row = [&](std::size_t i) {
    ClosedLoopModel model = base;
    const double rpm = speeds[i];
    const double w_r = motor.rpm_to_electrical(rpm);
    const double w_c = critical_frequency(motor, w_r, observer);
    for (std::size_t j = 0; j < slips.size(); ++j) {
      model.op.omega_r = w_r;
      model.op.omega_slip = slips[j];
      const ClosedLoopVerdict v = closed_loop_verdict(model, grid.marginal_tolerance);
      res.points[i * slips.size() + j] = MapPoint{rpm, w_r, slips[j], model.op.omega_e(), v.max_real_part, v.stable,
                                                  condition_13(model.op.omega_e(), w_c)};
    }
  };
  std::size_t threads = grid.threads == 0 ? std::max(1u, std::thread::hardware_concurrency())
                                          : static_cast<std::size_t>(grid.threads);
  threads = std::min(threads, speeds.size());
  if (threads <= 1) {
    for (std::size_t i = 0; i < speeds.size(); ++i) row(i);
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<std::exception_ptr> errors(threads);
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        try {
          for (std::size_t i; (i = next++) < speeds.size();) row(i);
        } catch (...) {
          errors[t] = std::current_exception();
          next = speeds.size();
        }
      });
    for (auto& th : pool) th.join();
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
  }
  int agree = 0;
  for (const MapPoint& p : res.points) {
    if (!p.stable) ++res.unstable_points;
    if (p.stable == p.critical_condition) ++agree;
  }
  res.total_points = static_cast<int>(res.points.size());
  res.critical_condition_agreement = res.total_points ? double(agree) / res.total_points : 0.0;
  return res;
}

ObserverPoleLoci observer_pole_loci(const MotorParameters& motor, const ObserverOptions& observer,
                                    const std::vector<double>& speeds_rpm) {
  throw_if_invalid(motor.validate());
  throw_if_invalid(observer.validate());
  ObserverPoleLoci loci;
  loci.speed_rpm = speeds_rpm;
  const core::PoleLocus m = core::pole_locus(
      [&motor](double rpm) -> Eigen::MatrixXd { return motor.A(motor.rpm_to_electrical(rpm)); }, speeds_rpm);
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
