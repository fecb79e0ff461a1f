#pragma once
// Full linearized closed loop of paper 002: observer error dynamics (6) + PI speed adaptation (8),
// in the rotor-flux frame, as a real 5-state model; stability maps over rotor speed x slip
// frequency compared with condition (13); observer pole loci against speed (Figs. 3, 6).
//
// Error sign (paper 002): e_i = i_s_est - i_s, e_lambda = lambda_r_est - lambda_r,
// Delta_omega_r = omega_r_est - omega_r.
//
// Model. The motor is at the steady state of the operating point (rotor speed omega_r, slip
// omega_slip, rotor flux |lambda_r| along the d axis of the frame rotating at omega_e =
// omega_r + omega_slip); the error dynamics (6) do not depend on the voltage or the control, so the
// plant's closed loop with the field-oriented controller is not part of this model (as in (9)-(10)).
// States x = [e_id, e_iq, e_lambda_d, e_lambda_q, omega_I] in the rotor-flux frame (e_*_flux_frame),
// omega_I = K_I integral of eps (the integral part of (8)); input u = omega_r (actual speed);
// output omega_r_est = K_P eps + omega_I, with eps = (J lambda_r_est)^T e_i (8).
// Nonlinear (exact for the steady-state plant), complex notation, lambda_est = |lambda_r| + e_lambda:
//   e_i'      = (a11 - H1(w_est) - j w_e) e_i + a12(w_r) e_lambda - j (Delta_w / c) lambda_est
//   e_lambda' = (a21 - H2(w_est)) e_i + (a22(w_r) - j w_e) e_lambda + j Delta_w lambda_est
//   omega_I'  = K_I eps,   eps = Im(conj(lambda_est) e_i),  w_est = K_P eps + omega_I,
//   Delta_w = w_est - w_r,  w_e = w_r + omega_slip.
// Linearized at x0 = [0 0 0 0 omega_r], u0 = omega_r (closed form, closed_loop_state_space):
//   A = [A4 + b K_P r, b; K_I r, 0],  B = [-b; 0],  C = [K_P r, 1],
//   A4 = [blk(a11 - H1 - j w_e), blk(a12); blk(a21 - H2), blk(a22 - j w_e)],
//   b = [0, -|lambda_r|/c, 0, |lambda_r|]^T,  r = [0, |lambda_r|, 0, 0]   (blk(a + jb) = aI + bJ).
// Its eigenvalues are the roots of 1 + L(s) of (10), and C (sI - A)^-1 B = L/(1 + L).
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "obstab/core/stability.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"

namespace obstab::im {

// Everything an IM analysis needs besides the operating point's speed and slip: the motor, the
// observer gain design, the speed adaptation (8) and the rotor-flux magnitude (as
// pmsm::AnalysisSetup for the PMSM). Used by the closed loop here, the requirement checks
// (testing.hpp), the tuner (tune/im_problems.hpp) and the drive's validation (sim).
struct AnalysisSetup {
  MotorParameters motor;
  ObserverOptions observer;
  SpeedLoopOptions speed;                                   // K_P, K_I of (8)
  double rotor_flux = rated_rotor_flux(MotorParameters{});  // |lambda_r| (Vs), finite, > 0
  // First non-empty validate() of motor, observer, speed, then "im.rotor_flux = ...".
  std::string validate() const;
};

// One linearization point: the setup at rotor speed omega_r and slip frequency omega_slip.
struct ClosedLoopModel : AnalysisSetup {
  double omega_r = 0.0;     // electrical rotor speed (rad/s), finite
  double omega_slip = 0.0;  // slip frequency omega_e - omega_r (electrical rad/s), finite
  double omega_e() const { return omega_r + omega_slip; }  // rad/s
  OperatingPoint op() const { return OperatingPoint{omega_r, omega_slip, rotor_flux}; }
  std::string validate() const;  // AnalysisSetup::validate(), then op().validate()

  // The nonlinear model above, templated on the scalar (AutoDiff, double). x has 5 entries,
  // u = [omega_r]. Follows the core::linearize callable convention.
  template <class T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
                                                 const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const;
  Eigen::VectorXd equilibrium_state() const;  // [0 0 0 0 omega_r]
  Eigen::VectorXd equilibrium_input() const;  // [omega_r]
};

// Closed-form 4-state observer error matrix in the rotor-flux frame (A4 above).
Eigen::Matrix4d error_matrix_flux_frame(const ClosedLoopModel& model);

// Closed-form 5-state linearization: A (5x5), B (5x1, input omega_r), C (1x5, output omega_r_est).
struct ClosedLoopLinear {
  Eigen::Matrix<double, 5, 5> A;
  Eigen::Matrix<double, 5, 1> B;
  Eigen::Matrix<double, 1, 5> C;
};
ClosedLoopLinear closed_loop_linear(const ClosedLoopModel& model);
Eigen::Matrix<double, 5, 5> closed_loop_matrix(const ClosedLoopModel& model);

// The speed loop (10) broken at the speed estimate the observer uses, as a single-input
// single-output state space for unit negative feedback: states e_id, e_iq, e_lambda_d,
// e_lambda_q, omega_I (as above), input u = omega_r - omega_r_est seen by the observer (the speed
// error of the input of (9)), output the deviation of omega_r_est = K_P eps + omega_I:
//   A = [A4, 0; K_I r, 0],  B = [-b; 0],  C = [K_P r, 1],  D = 0,
// so that C (sI - A)^-1 B = L(s) = |lambda_r|^2 G'22(s) (K_P + K_I/s) of (10), and closing it with
// u = -y gives A - B C = closed_loop_linear(model).A. Throws InputError for an invalid model.
core::RealStateSpace speed_loop_state_space(const ClosedLoopModel& model);

// Stability verdict of the 5-state model: spectral abscissa alpha and threshold
// m = 1e-9 max(1, |lambda*|) (as core::classify): stable iff alpha < -m.
struct ClosedLoopVerdict {
  double max_real_part;  // 1/s
  bool stable;
};
// stable: alpha < -marginal_tolerance max(1, |lambda_max|) (the band of core::classify; a point
// inside the band is marginal and counts as not stable), marginal_tolerance >= 0.
ClosedLoopVerdict closed_loop_verdict(const ClosedLoopModel& model, double marginal_tolerance = 1e-9);
// The same as a core verdict (core::classify_values of the eigenvalues above): stable, marginal
// (|alpha| <= m) or unstable.
core::SpectrumVerdict closed_loop_spectrum_verdict(const ClosedLoopModel& model,
                                                   double marginal_tolerance = 1e-9);

// ---- stability map over rotor speed x slip frequency ----
struct MapOptions {
  double speed_rpm_min = -1800.0;  // mechanical r/min, finite
  double speed_rpm_max = 1800.0;   // > speed_rpm_min
  int speed_points = 73;           // >= 2 (or 1 with min == max)
  double slip_min = -30.0;         // electrical rad/s, finite
  double slip_max = 30.0;          // > slip_min
  int slip_points = 61;            // >= 2 (or 1 with min == max)
  double marginal_tolerance =
      1e-9;  // relative band of closed_loop_verdict, >= 0 (CLI: analysis.marginal_tolerance)
  int threads =
      1;  // worker threads over speed rows, >= 0 and <= 256; 0 = hardware threads (CLI: analysis.threads)
  std::string validate() const;  // fields named "im::MapOptions::speed_rpm_min = ..."
};
// Spectral abscissa and verdict of the 5-state model over the grid p1 = speed (r/min,
// core::linspace(speed_rpm_min, speed_rpm_max, speed_points)) x p2 = slip (electrical rad/s,
// core::linspace(slip_min, slip_max, slip_points)), with the verdicts of
// closed_loop_spectrum_verdict (stable iff closed_loop_verdict(...).stable; a marginal point is not
// stable), grid.threads threads over speed rows.
core::StabilityMap stability_map(const MotorParameters& motor, const ObserverOptions& observer,
                                 const SpeedLoopOptions& speed, double rotor_flux, const MapOptions& grid);

// Condition (13) at every point of such a map, w_e (w_e - w_c) > 0 with w_e = omega_r + slip and
// w_c of the observer at omega_r, and how often it agrees with the map's verdicts.
struct CriticalConditionMap {
  std::vector<bool> holds;  // row-major as map.verdict: index i * map.p2.size() + j
  double agreement = 0.0;   // fraction of points with (verdict == stable) == holds
};
CriticalConditionMap critical_condition_map(const MotorParameters& motor, const ObserverOptions& observer,
                                            const core::StabilityMap& map);
// Points of the map that are not stable (marginal or unstable).
int not_stable_points(const core::StabilityMap& map);

// ---- observer pole loci against speed (Figs. 3 and 6) ----
// Eigenvalues of the observer error matrix (6) (gains scheduled at omega_r_est = omega_r) and of
// the motor matrix A(omega_r) (3) over a strictly increasing speed grid (r/min), branches matched
// between neighbouring speeds by core::pole_locus (minimum total distance with extrapolation).
struct ObserverPoleLoci {
  std::vector<double> speed_rpm;
  Eigen::MatrixXcd motor;     // rows = speeds, cols = branch (4), 1/s
  Eigen::MatrixXcd observer;  // rows = speeds, cols = branch (4), 1/s
};
ObserverPoleLoci observer_pole_loci(const MotorParameters& motor, const ObserverOptions& observer,
                                    const std::vector<double>& speeds_rpm);

}  // namespace obstab::im

// ---------------------------------------------------------------------------------------------
namespace obstab::im {

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, 1> ClosedLoopModel::operator()(
    const Eigen::Matrix<T, Eigen::Dynamic, 1>& x, const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
  const MotorParameters& m = motor;
  const T w_r = u(0);
  const T w_e = w_r + omega_slip;
  const T eid = x(0), eiq = x(1), eld = x(2), elq = x(3), w_int = x(4);
  const T lhd = rotor_flux + eld, lhq = elq;  // lambda_est in the rotor-flux frame
  const T eps = lhd * eiq - lhq * eid;        // (J lambda_est)^T e_i = Im(conj(lambda_est) e_i)
  const T w_est = speed.K_P * eps + w_int;    // (8)
  const T dw = w_est - w_r;                   // Delta_omega_r
  const ObserverGains<T> g = observer_gains(m, w_est, observer);  // gains scheduled on the estimate
  const double c = m.c();
  // complex coefficients (re, im)
  const T a11r = m.a_r11() - g.h1, a11i = -g.h2 - w_e;     // a11 - H1 - j w_e
  const T a12r = T(m.a_r12()), a12i = m.a_i12(w_r);        // a12(w_r)
  const T a21r = m.a_r21() - g.h3, a21i = -g.h4;           // a21 - H2
  const T a22r = T(m.a_r22()), a22i = m.a_i22(w_r) - w_e;  // a22(w_r) - j w_e
  Eigen::Matrix<T, Eigen::Dynamic, 1> f(5);
  // (6) with j Delta_w lambda_est = Delta_w (-lhq + j lhd)
  f(0) = a11r * eid - a11i * eiq + a12r * eld - a12i * elq + (dw / c) * lhq;
  f(1) = a11i * eid + a11r * eiq + a12i * eld + a12r * elq - (dw / c) * lhd;
  f(2) = a21r * eid - a21i * eiq + a22r * eld - a22i * elq - dw * lhq;
  f(3) = a21i * eid + a21r * eiq + a22i * eld + a22r * elq + dw * lhd;
  f(4) = speed.K_I * eps;  // (8), integral part
  return f;
}

}  // namespace obstab::im
