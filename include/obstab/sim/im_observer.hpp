#pragma once
// Speed-adaptive full-order observer (5)-(8) of paper 002 for the IM drive (sim/im_drive.hpp):
// the model equation (5) and the discretised observer with speed adaptation (8).
#include <Eigen/Core>

#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/sim/im_plant.hpp"

namespace obstab::sim {

namespace detail {
struct SampledStateAccess;  // the drives' full state for the sampled-data linearization
}

// (5): derivative of x_est = [i_ds_est, i_qs_est, lambda_dr_est, lambda_qr_est] with the gains
// and estimated speed given: A(omega_r_est) x_est + B v_s - [H1; H2] e_i, e_i = i_est - i.
template <class T>
Eigen::Matrix<T, 4, 1> im_observer_derivative(const ImCoefficients& a, const im::ObserverGains<double>& gains,
                                              const T& omega_r_est, const Eigen::Matrix<T, 4, 1>& x_est,
                                              const Eigen::Matrix<T, 2, 1>& v_s,
                                              const Eigen::Matrix<T, 2, 1>& e_i);

// Speed-adaptive full-order observer (5)-(8), discretised once per sampling period:
//   correct(i_s): e_i = i_est - i_s, eps = (J lambda_est)^T e_i,
//                 omega_r_est = K_P eps + I,  I <- I + K_I eps T_s (8);
//   predict(v_s): x_est propagated over T_s by RK4 of (5) with v_s, omega_r_est, the gains and the
//                 correction -H e_i held over the period (so a perfect estimate stays perfect).
// The gains are recomputed from omega_r_est at every correct().
class ImAdaptiveObserver {
 public:
  // Throws InputError when an argument is invalid.
  ImAdaptiveObserver(const im::MotorParameters& model, const im::ObserverOptions& observer,
                     const im::SpeedLoopOptions& speed, double T_s);
  void reset(const Eigen::Vector4d& x_est, double omega_r_est);
  void correct(const Eigen::Vector2d& i_s);
  void predict(const Eigen::Vector2d& v_s);

  Eigen::Vector2d i_s_est() const { return x_est_.head<2>(); }
  Eigen::Vector2d lambda_r_est() const { return x_est_.tail<2>(); }
  const Eigen::Vector4d& state() const { return x_est_; }
  double omega_r_est() const { return omega_r_est_; }
  const Eigen::Vector2d& e_i() const { return e_i_; }
  const im::ObserverGains<double>& gains() const { return gains_; }
  const im::MotorParameters& model() const { return model_; }

 private:
  friend struct detail::SampledStateAccess;  // src/sim/sampled_linear.cpp
  im::MotorParameters model_;
  ImCoefficients coefficients_;
  im::ObserverOptions options_;
  im::SpeedLoopOptions speed_;
  double T_s_;
  Eigen::Vector4d x_est_ = Eigen::Vector4d::Zero();
  double integral_ = 0.0;     // integral part of (8) (rad/s, electrical)
  double omega_r_est_ = 0.0;  // (8) (rad/s, electrical)
  Eigen::Vector2d e_i_ = Eigen::Vector2d::Zero();
  im::ObserverGains<double> gains_{};
};

// ---- template definitions ------------------------------------------------------------------
template <class T>
Eigen::Matrix<T, 4, 1> im_observer_derivative(const ImCoefficients& a, const im::ObserverGains<double>& gains,
                                              const T& omega_r_est, const Eigen::Matrix<T, 4, 1>& x_est,
                                              const Eigen::Matrix<T, 2, 1>& v_s,
                                              const Eigen::Matrix<T, 2, 1>& e_i) {
  // a: the observer's model coefficients (speed-independent entries); omega_r_est gives the rest.
  const T a_i12 = a.a_i12_per_speed * omega_r_est;  // hat a_i12 of (5)
  Eigen::Matrix<T, 4, 1> dx;
  // (5): A(omega_r_est) x_est + B v_s - H e_i;  H1 e = h1 e + h2 J e, H2 e = h3 e + h4 J e
  dx(0) = a.a_r11 * x_est(0) + a.a_r12 * x_est(2) - a_i12 * x_est(3) + a.b_1 * v_s(0) -
          (gains.h1 * e_i(0) - gains.h2 * e_i(1));
  dx(1) = a.a_r11 * x_est(1) + a.a_r12 * x_est(3) + a_i12 * x_est(2) + a.b_1 * v_s(1) -
          (gains.h1 * e_i(1) + gains.h2 * e_i(0));
  dx(2) = a.a_r21 * x_est(0) + a.a_r22 * x_est(2) - omega_r_est * x_est(3) -
          (gains.h3 * e_i(0) - gains.h4 * e_i(1));
  dx(3) = a.a_r21 * x_est(1) + a.a_r22 * x_est(3) + omega_r_est * x_est(2) -
          (gains.h3 * e_i(1) + gains.h4 * e_i(0));
  return dx;
}

}  // namespace obstab::sim
