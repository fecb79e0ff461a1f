// Rotor-flux-oriented sensorless controller of the IM drive. See include/obstab/sim/im_controller.hpp.
#include "obstab/sim/im_controller.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "im_common.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- rotor-flux-oriented sensorless controller --------------------------------------------------

ImSensorlessController::ImSensorlessController(const ImDriveOptions& o, StepProfile speed_ref_rpm)
    : o_(o),
      a_(im_coefficients(o.observer_model)),
      observer_(o.observer_model, o.observer, o.speed, o.T_s),
      speed_ref_rpm_(std::move(speed_ref_rpm)) {
  const double J = o.mechanics.J;  // the controller is tuned for the bench inertia
  const double ws = 2.0 * pi<double> * o.control.speed_bandwidth_hz;
  K_p_speed_ = J * ws;  // J s^2 + K_p s + K_i = J (s + ws/2)^2: double pole at ws/2
  K_i_speed_ = J * ws * ws / 4.0;
  const double wc = 2.0 * pi<double> * o.control.current_bandwidth_hz;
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

void ImSensorlessController::initialise(const Eigen::Vector4d& x_est, double omega_r_est, double torque_ref,
                                        const Eigen::Vector2d& v_dq, const Eigen::Vector2d& i_dq,
                                        double lambda, double omega_e,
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

}  // namespace obstab::sim
