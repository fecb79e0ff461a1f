#pragma once
// Rotor-flux-oriented sensorless speed controller of the IM drive (sim/im_drive.hpp), with the
// observer (sim/im_observer.hpp) inside.
#include <Eigen/Core>

#include "obstab/sim/im_observer.hpp"
#include "obstab/sim/im_options.hpp"
#include "obstab/sim/im_plant.hpp"
#include "obstab/sim/profile.hpp"

namespace obstab::sim {

// The discrete controller for sim::SampledDrive, once per sampling period on the measured current:
// observer correction (8), speed PI -> torque -> i_q reference, i_d = lambda_ref / L_m,
// synchronous-frame current PI in the ESTIMATED rotor-flux frame with decoupling feedforward,
// voltage limit U_dc / sqrt(3) with conditional integration, delay-compensated back-rotation,
// then the observer prediction (5) with the voltage that the inverter applies over the period.
class ImSensorlessController {
 public:
  ImSensorlessController(const ImDriveOptions& options, StepProfile speed_ref_rpm);
  Eigen::Vector2d update(double t_k, const Eigen::Vector2d& i_s);
  // Steady-state start: observer state, speed estimate, integrators from the operating point.
  void initialise(const Eigen::Vector4d& x_est, double omega_r_est, double torque_ref,
                  const Eigen::Vector2d& v_dq, const Eigen::Vector2d& i_dq, double lambda, double omega_e,
                  const Eigen::Vector2d& v_applied_initial);
  // Estimates at the last sampling instant t_k (before the prediction to t_k+1).
  struct Sample {
    Eigen::Vector4d x_est = Eigen::Vector4d::Zero();
    double omega_r_est = 0.0;
    Eigen::Vector2d e_i = Eigen::Vector2d::Zero();
    double speed_ref_rpm = 0.0;
  };
  const Sample& last_sample() const { return sample_; }
  const ImAdaptiveObserver& observer() const { return observer_; }

 private:
  friend struct detail::SampledStateAccess;  // src/sim/sampled_linear.cpp
  Eigen::Vector2d feedforward(const Eigen::Vector2d& i_dq, double lambda, double omega_e,
                              double omega_r) const;
  ImDriveOptions o_;
  ImCoefficients a_;
  ImAdaptiveObserver observer_;
  StepProfile speed_ref_rpm_;
  double K_p_speed_ = 0, K_i_speed_ = 0, K_p_current_ = 0, K_i_current_ = 0;
  double T_max_ = 0, V_max_ = 0;
  double speed_integral_ = 0;                                   // N m
  Eigen::Vector2d current_integral_ = Eigen::Vector2d::Zero();  // V, estimated flux frame
  Eigen::Vector2d v_previous_ = Eigen::Vector2d::Zero();        // last command (for the delay)
  bool voltage_saturated_ = false;
  Sample sample_;
};

}  // namespace obstab::sim
