// Speed-adaptive observer (5)-(8) of the IM drive. See include/obstab/sim/im_observer.hpp.
#include "obstab/sim/im_observer.hpp"

#include "im_common.hpp"
#include "obstab/error.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- observer (5)-(8) ---------------------------------------------------------------------------

ImAdaptiveObserver::ImAdaptiveObserver(const im::MotorParameters& model, const im::ObserverOptions& observer,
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
  e_i_ = x_est_.head<2>() - i_s;                                // e_i = i_est - i (paper 002 sign)
  const Eigen::Vector2d J_lambda(-x_est_(3), x_est_(2));        // J lambda_est
  const double eps = J_lambda.dot(e_i_);                        // (J lambda_est)^T e_i
  omega_r_est_ = speed_.K_P * eps + integral_;                  // (8), proportional + integral
  integral_ += speed_.K_I * eps * T_s_;                         // (8), forward-Euler integral
  gains_ = im::observer_gains(model_, omega_r_est_, options_);  // (12)/(22)/(17) at omega_r_est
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

}  // namespace obstab::sim
