#pragma once
// Sampled-data small-signal analysis: the digital drives of pmsm_drive.hpp and im_drive.hpp as
// they are implemented (sampling, zero-order hold, computational delay, discrete observer,
// adaptation, controllers), linearized in the z-plane.
//
// The period map F: x_k -> x_(k+M) takes the drive's full state at a sampling instant (plant and
// controller, every value the next samples depend on) over M sampling periods of the actual
// SampledDrive, PmsmPlant / ImPlant and PmsmController / ImSensorlessController. M is the carrier
// period in samples for the PMSM (sim.pmsm.carrier_samples) and 1 for the IM. The state is
// expressed in the estimated rotor frame (PMSM: angle theta_m_est) or the estimated rotor-flux
// frame (IM: angle of lambda_r_est), so that the periodic steady state of the drive is a fixed
// point x* = F(x*): vectors of the stationary frame (the voltage waiting in the delay) are rotated
// into that frame, the angle of the frame itself is not a state (the drive is invariant to a
// common rotation), and the plant's angle enters as theta_m_err = theta_m - theta_m_est.
//
// x* is found by running the drive to its steady state and then Newton's method on x - F(x)
// (chord steps: the Jacobian is reused while each step at least halves the residual). Along a
// sweep, a point can start instead from its neighbour's fixed point and Jacobian (warm start: a
// settling of one period, then the chord steps from the neighbour's x* with its Phi), which
// spares the settling run; the cold path is taken when the neighbour's states differ or the warm
// steps do not converge.
// Phi = dF/dx at x* is computed by central differences with a state-scaled step
// (h_j = step x scale_j): the drive's step has branches (limits, the injection schedule), a secant
// solver (MTPA) and is not templated on the scalar type, so AutoDiff through it is not available.
// The truncation error of the differences is O(h^2) (tested). The eigenvalues z of Phi give the
// verdict (stable: every |z| < 1 - kSampledMarginalTolerance; marginal: the largest within it of
// 1) and the equivalent continuous eigenvalues s = ln(z) / (M T_s) (principal branch; z = 0 gives
// s = -inf), which converge to those of the continuous models as T_s -> 0.
//
// States the drive holds constant at the operating point are not states of the map (listed in
// held_states): the speed when it is imposed, the speed integrator under torque control, R_s_est
// where (19) does not act (no injection, resistance adaptation off, or |omega_m_est| >=
// omega_Delta), psi_pm_est where (18) does not act (off, or k_psi of (35) = 0: |omega_m_est| <=
// omega_Delta with the scheduled k_psi).
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obstab/pmsm/motor.hpp"
#include "obstab/pmsm/observer.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_drive.hpp"

namespace obstab::sim {

// |z| within this of 1 is marginal (a state the drive does not move back, e.g. R_s_est at no
// load, where (36) has no gain); the differences' error is far below it.
inline constexpr double kSampledMarginalTolerance = 1e-9;

struct SampledLinearOptions {
  double step = 1e-5;            // central-difference step relative to each state's scale, [1e-9, 1e-2]
  double settle_time = 0.5;      // drive time (s) run before Newton's method, (0, 100]
  int newton_iterations = 10;    // Jacobian evaluations of Newton's method at most, 0..100 (0: the
                                 // settled state is taken as it is); chord steps in between
  double tolerance = 1e-10;      // accepted fixed-point residual ||x - F(x)||_s (p.u.), (0, 1e-3]
  std::string validate() const;  // "" when valid
};

struct SampledLinearization {
  std::vector<std::string> state_names;  // the map's states, in the order of Phi
  std::vector<double> state_scales;      // their scales (SI units; the norm ||x||_s is per unit)
  std::vector<std::string> held_states;  // drive states held constant at this operating point
  int period_samples = 1;                // M
  double sampling_period = 0;            // T_s (s)
  Eigen::VectorXd fixed_point;           // x*
  double fixed_point_residual = 0;       // ||x* - F(x*)||_s (p.u.)
  int newton_iterations = 0;             // steps taken (Newton and chord)
  int jacobian_evaluations = 0;          // of the fixed-point search (Phi not counted)
  bool warm_start = false;               // started from a neighbour's fixed point (and converged)
  bool converged = false;                // residual <= tolerance
  Eigen::MatrixXd Phi;                   // dF/dx at x*
  std::vector<std::complex<double>> z;   // eigenvalues of Phi, by |z| descending
  std::vector<std::complex<double>> s;   // ln(z) / (M T_s), in the order of z (1/s)
  double spectral_radius = 0;            // max |z|
  bool stable = false;                   // spectral_radius < 1 - kSampledMarginalTolerance
  bool marginal = false;                 // |spectral_radius - 1| <= kSampledMarginalTolerance
};

// ---- the period map, for any drive -------------------------------------------------------------

// A period map x -> F(x) on scaled states, with its linearization tools.
class SampledPeriodMap {
 public:
  virtual ~SampledPeriodMap() = default;
  virtual Eigen::VectorXd operator()(const Eigen::VectorXd& x) const = 0;
  // Whether the drive's discrete internal state that is not a state of the map (the IM's
  // voltage-limit flag) is, after one period from x, what the map holds it at.
  virtual bool consistent(const Eigen::VectorXd& /*x*/) const { return true; }
  const std::vector<std::string>& state_names() const { return names_; }
  const std::vector<double>& state_scales() const { return scales_; }
  const std::vector<std::string>& held_states() const { return held_; }
  int size() const { return static_cast<int>(names_.size()); }
  int period_samples() const { return period_samples_; }
  double sampling_period() const { return sampling_period_; }
  // The settled drive's state (the starting point of Newton's method).
  const Eigen::VectorXd& settled_state() const { return settled_; }
  double scaled_norm(const Eigen::VectorXd& x) const;
  int index(const std::string& name) const;  // of a state by name, -1 when absent
  // Central differences, column j with x_j +- step scale_j.
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& x, double step) const;
  // Newton's method from the settled state, then Phi and its eigenvalues.
  SampledLinearization linearize(const SampledLinearOptions& options) const;
  // The same from the fixed point and Jacobian of `start` (a neighbouring operating point with the
  // same states); the result has warm_start = false and converged = false when its steps did not
  // reach the tolerance (the caller then takes the cold path).
  SampledLinearization linearize_from(const SampledLinearization& start,
                                      const SampledLinearOptions& options) const;
  // The map iterated from x* + amplitude v (v: the real part of Phi's dominant eigenvector, ||v||_s = 1)
  // and from x*, for at most `periods` periods (stopping when the difference has grown 1000-fold):
  // the growth per period of the difference over the second half of the periods run, the
  // time-domain counterpart of the spectral radius.
  double perturbation_growth(const SampledLinearization& r, double amplitude = 1e-6, int periods = 120) const;

 protected:
  std::vector<std::string> names_, held_;
  std::vector<double> scales_;
  int period_samples_ = 1;
  double sampling_period_ = 0;
  Eigen::VectorXd settled_;

 private:
  SampledLinearization solve(Eigen::VectorXd x, const Eigen::MatrixXd* J0,
                             const SampledLinearOptions& options) const;
};

// Eigenvalues z of Phi, s = ln(z) / (M T_s), radius and verdict into r (r.Phi set).
void sampled_eigenvalues(SampledLinearization& r);

// ---- PMSM --------------------------------------------------------------------------------------

// Range of the operating points of the sampled analyses (p.u.).
inline constexpr double kSampledMaxSpeedPu = 10;
inline constexpr double kSampledMaxCurrentPu = 10;

// A PMSM drive (motor, observer tuning, control options, sampling: e.g. read_pmsm_simulation's)
// at an operating point: the actual motor at the imposed electrical speed speed_pu x omega_B, the
// torque reference of the MTPA current current_pu x I_B (sign torque_sign) with the speed
// controller off (torque control; the torque limit raised to 1.1 |T| if below), no parameter
// error (the controller's model = the motor), no load or resistance steps; the HF injection off
// for a non-salient motor (L_d = L_q gives no position information). Throws InputError for
// |speed_pu| > kSampledMaxSpeedPu, current_pu outside [0, kSampledMaxCurrentPu], a torque sign
// other than +-1 or an invalid drive.
PmsmSimulation pmsm_sampled_operating_point(PmsmSimulation drive, double speed_pu, double current_pu = 1.0,
                                            int torque_sign = 1);

// The paper's drive (pmsm_simulation of the flux-adaptation scenario: HF injection, both
// adaptation laws, k_psi scheduled by (35), substeps 1) for a motor and tuning, with f_s (Hz) and
// the delay as given, U_dc and the torque limit in the paper drive's ratios to U_N and T_N, at the
// operating point of pmsm_sampled_operating_point.
PmsmSimulation pmsm_sampled_setup(const pmsm::MotorParameters& motor, const pmsm::ObserverTuning& tuning,
                                  double speed_pu, double current_pu = 1.0, int torque_sign = 1,
                                  double f_s = 5000.0, bool computational_delay = true);

// The period map of the PMSM drive of `simulation` (its profiles are taken at t = 0 and must be
// constant). States (scales): psi_d, psi_q (psi_pm; actual stator flux, rotor frame), omega_m
// (omega_B; with the mechanics), theta_m_err (1 rad), psi_d_est, psi_q_est (psi_pm), x_omega
// (omega_B; integral of (8)), psi_pm_est (psi_pm), R_s_est (R_s), x_eps (omega_B; integral of
// (15)), x_speed (T_N; speed PI, with speed control), x_cur_d, x_cur_q (U_B; current PI),
// u_delay_d, u_delay_q (U_B; the voltage waiting in the delay, estimated frame), bpf_d_1, bpf_d_2,
// bpf_q_1, bpf_q_2 (I_B; band-pass filter states), eps_buf_0.. (I_B; moving average of (12)),
// omega_buf_0.. (omega_B; moving average of the speed estimate). M = carrier_samples: the
// carrier, its demodulation and the moving averages run on k mod carrier_samples (with the
// injection off too). The constructor runs the drive for settle_time (rounded up to whole
// periods), the observer started at the actual speed (imposed speed) and position.
class PmsmPeriodMap : public SampledPeriodMap {
 public:
  PmsmPeriodMap(const PmsmSimulation& simulation, double settle_time);
  Eigen::VectorXd operator()(const Eigen::VectorXd& x) const override;
  // The state of a drive at a sampling instant k with k % M == 0 (plant state and controller).
  Eigen::VectorXd state(const PmsmPlant::State& x, const PmsmController& controller) const;
  // The map's state x into a plant state and a controller (a copy of the settled one), for
  // running an independent drive from it; theta_m_est is set to theta_m_est0. Returns the
  // voltage waiting in the delay (stationary frame; the drive's initial input).
  Eigen::Vector2d load(const Eigen::VectorXd& x, double theta_m_est0, PmsmPlant::State& plant_state,
                       PmsmController& controller) const;
  const PmsmSimulation& simulation() const { return sim_; }
  const PmsmController& settled_controller() const { return controller_; }

 private:
  PmsmSimulation sim_;
  PmsmPlant plant_;
  PmsmController controller_;  // settled, at a sample k with k % M == 0
  PmsmPlant::State plant_state_;
  bool mechanics_ = false, speed_control_ = false, R_s_adapted_ = false, psi_adapted_ = false;
  bool delay_ = false;
  int carrier_ = 0;
};

// PmsmPeriodMap(simulation, options.settle_time).linearize(options). Throws InputError.
SampledLinearization linearize_pmsm_sampled(const PmsmSimulation& simulation,
                                            const SampledLinearOptions& options = {});
// Warm start from `previous` (a neighbouring point of a sweep; nullptr or not converged: the cold
// path): the map settled for one period, linearize_from(*previous); the cold path when the states
// differ or the warm steps do not converge.
SampledLinearization linearize_pmsm_sampled(const PmsmSimulation& simulation,
                                            const SampledLinearOptions& options,
                                            const SampledLinearization* previous);

// ---- induction motor ---------------------------------------------------------------------------

// The period map (M = 1) of the IM drive of `options` (speed control with the mechanics, the
// observer (5)-(8), current PI in the estimated flux frame) at the speed reference speed_rpm
// (mechanical r/min) and the load torque load_torque (N m), both constant. States (scales), in
// the estimated rotor-flux frame (angle of lambda_r_est): i_d, i_q (sqrt2 I_N), lambda_d,
// lambda_q (|lambda_r| reference; actual rotor flux), omega_m (2 pi f_N / p; mechanical speed),
// i_d_est, i_q_est (sqrt2 I_N), lambda_est (|lambda_r_est|; its q component is 0 by the choice
// of frame), omega_I (2 pi f_N; integral of (8)), x_speed (rated torque; speed PI), x_cur_d,
// x_cur_q (U_B = sqrt(2/3) U_N; current PI), v_delay_d, v_delay_q (U_B; the voltage waiting in
// the delay, with the delay on). hold_speed: the rotor speed is held at speed_rpm (the mechanics
// are not integrated, as in the IM analysis' closed loop and `validate im`); omega_m and the speed
// integrator x_speed (whose torque reference then does not move the speed) are held states. The
// drive starts at the steady state of the operating point (as simulate_im_drive) and runs for
// settle_time. Throws InputError for invalid options, a dead
// time (its voltage is not differentiable in the current) or a non-finite operating point.
class ImPeriodMap : public SampledPeriodMap {
 public:
  ImPeriodMap(const ImDriveOptions& options, double speed_rpm, double load_torque, double settle_time,
              bool hold_speed = false);
  Eigen::VectorXd operator()(const Eigen::VectorXd& x) const override;
  bool consistent(const Eigen::VectorXd& x) const override;
  // The state of a drive at a sampling instant.
  Eigen::VectorXd state(const ImPlant::State& x, const ImSensorlessController& controller) const;
  // The map's state into a plant state and a controller (a copy of the settled one), with the
  // estimated flux at the angle theta0 (rad) of the stationary frame. Returns the voltage waiting
  // in the delay (stationary frame; the drive's initial input).
  Eigen::Vector2d load(const Eigen::VectorXd& x, double theta0, ImPlant::State& plant_state,
                       ImSensorlessController& controller) const;
  const ImDriveOptions& options() const { return o_; }
  const ImPlant& plant() const { return plant_; }
  const ImSensorlessController& settled_controller() const { return controller_; }

 private:
  ImDriveOptions o_;
  bool hold_speed_ = false;
  ImPlant plant_;
  ImSensorlessController controller_;  // settled
  ImPlant::State plant_state_;
};

// ImPeriodMap(drive, speed_rpm, load_torque, options.settle_time, hold_speed).linearize(options).
SampledLinearization linearize_im_sampled(const ImDriveOptions& drive, double speed_rpm, double load_torque,
                                          const SampledLinearOptions& options = {}, bool hold_speed = false);
// Warm start from `previous` as linearize_pmsm_sampled's (the map settled for one sample).
SampledLinearization linearize_im_sampled(const ImDriveOptions& drive, double speed_rpm, double load_torque,
                                          const SampledLinearOptions& options, bool hold_speed,
                                          const SampledLinearization* previous);

}  // namespace obstab::sim
