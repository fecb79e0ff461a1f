// Plant of the IM drive: machine coefficients, inverter, ImPlant. See include/obstab/sim/im_plant.hpp.
#include "obstab/sim/im_plant.hpp"

#include <cmath>
#include <utility>

#include "im_common.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- machine model (formulas from im::MotorParameters) -------------------------------------------

ImCoefficients im_coefficients(const im::MotorParameters& m) {
  ImCoefficients a{};
  a.a_r11 = m.a_r11();               // (3) A11
  a.a_r12 = m.a_r12();               // (3) A12, real part
  a.a_i12_per_speed = m.a_i12(1.0);  // (3) A12, imaginary part per unit speed
  a.a_r21 = m.a_r21();               // (3) A21
  a.a_r22 = m.a_r22();               // (3) A22, real part (imaginary part: omega_r)
  a.b_1 = m.b_1();                   // (3) B1
  a.c = m.c();
  a.sigma = m.sigma();
  a.tau_r = m.tau_r();
  a.pole_pairs = m.pole_pairs();
  a.k_t = 1.5 * m.pole_pairs() * m.L_m / m.L_r;  // as im::MotorParameters::torque
  return a;
}

// ---- plant --------------------------------------------------------------------------------------

ImInverter::ImInverter(const ImDriveOptions& options)
    : dead_time_voltage_(options.control.U_dc * options.dead_time / options.switching_period) {}

Eigen::Vector2d ImInverter::voltage_error(const Eigen::Vector2d& i) const {
  // Phase error -dV sign(i_phase), to the stationary frame (amplitude-invariant Clarke).
  if (dead_time_voltage_ == 0.0) return Eigen::Vector2d::Zero();
  const double s3 = 0.5 * std::sqrt(3.0), dV = dead_time_voltage_;
  const auto sgn = [](double v) { return static_cast<double>((v > 0.0) - (v < 0.0)); };
  const double ea = -dV * sgn(i(0)), eb = -dV * sgn(-0.5 * i(0) + s3 * i(1)),
               ec = -dV * sgn(-0.5 * i(0) - s3 * i(1));
  return {(2.0 / 3.0) * (ea - 0.5 * eb - 0.5 * ec), (2.0 / 3.0) * s3 * (eb - ec)};
}

ImPlant::ImPlant(const ImDriveOptions& options, StepProfile load_torque)
    : a_(im_coefficients(options.plant)),
      mechanics_(options.mechanics),
      inverter_(options),
      load_(std::move(load_torque)) {}

ImPlant::State ImPlant::derivative(double t, const State& x, const Input& v_s) const {
  const Eigen::Vector2d v = inverter_.applied_voltage(v_s, x.head<2>());
  return im_plant_derivative<double>(a_, mechanics_, x, v, load_(t));
}

double ImPlant::torque(const State& x) const {
  return im_torque<double>(a_, Eigen::Vector2d(x.head<2>()), Eigen::Vector2d(x.segment<2>(2)));
}

}  // namespace obstab::sim
