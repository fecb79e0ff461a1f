#pragma once
// Shared fixtures of the PMSM tests: random motors and operating points from fixed seeds.
#include <random>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "obstab/pmsm/error_dynamics.hpp"
#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"

namespace obstab::pmsm::testing {

/// Table I motor with L_d, L_q, R_s, psi_pm scaled randomly (saliency of either sign, or none).
inline MotorParameters random_motor(std::mt19937& rng, bool salient = true) {
  std::uniform_real_distribution<double> scale(0.6, 1.6);
  MotorParameters m;
  m.R_s *= scale(rng);
  m.psi_pm *= scale(rng);
  m.L_d *= scale(rng);
  m.L_q = salient ? m.L_q * scale(rng) : m.L_d;
  if (salient && std::abs(m.L_d - m.L_q) < 1e-3 * m.L_d) m.L_q = 1.3 * m.L_d;
  return m;
}

/// Speed uniformly in [-lim, lim] p.u., current magnitude in [0, 1.5] p.u., random torque sign.
inline OperatingPoint random_operating_point(std::mt19937& rng, const MotorParameters& motor,
                                             double speed_limit_pu) {
  std::uniform_real_distribution<double> speed(-speed_limit_pu, speed_limit_pu);
  std::uniform_real_distribution<double> current(0.0, 1.5);
  std::bernoulli_distribution negative(0.5);
  return mtpa_operating_point(motor, speed(rng), current(rng), negative(rng) ? -1 : 1);
}

/// Jacobian of error_dynamics at x by forward-mode AutoDiff (Eigen's AutoDiffScalar).
inline Eigen::Matrix<double, 7, 7> autodiff_jacobian(const ErrorDynamicsModel& m,
                                                     const ErrorVector<double>& x) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 7, 1>>;
  ErrorVector<AD> xa;
  for (int i = 0; i < 7; ++i) xa(i) = AD(x(i), 7, i);
  const ErrorVector<AD> f = error_dynamics<AD>(m, xa);
  Eigen::Matrix<double, 7, 7> J;
  for (int i = 0; i < 7; ++i) J.row(i) = f(i).derivatives().transpose();
  return J;
}

}  // namespace obstab::pmsm::testing
