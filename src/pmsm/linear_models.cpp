#include "obstab/pmsm/linear_models.hpp"

#include <cmath>

#include <Eigen/LU>

#include <fmt/format.h>

#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

// Written out in scalars (J = [0 -1; 1 0], L = diag(L_d, L_q)): the 2x2 products through Eigen
// expressions cost about twice as much, and this runs once per operating point of every sweep.
OpenLoopBlocks open_loop_blocks(const ErrorDynamicsModel& m) {
  const MotorParameters& mo = m.motor;
  OpenLoopBlocks b;
  const double L_d = mo.L_d, L_q = mo.L_q, iL_d = 1.0 / L_d, iL_q = 1.0 / L_q, w = m.op.omega_m0;
  b.lambda_0 = observer_gain(w, mo.R_s, m.observer.omega_B);  // (7)
  // M = R_s I + lambda_0
  const double M00 = mo.R_s + b.lambda_0(0, 0), M01 = b.lambda_0(0, 1);
  const double M10 = b.lambda_0(1, 0), M11 = mo.R_s + b.lambda_0(1, 1);
  const double psi_d = m.op.psi_s0(0), psi_q = m.op.psi_s0(1), i_d = m.op.i_s0(0), i_q = m.op.i_s0(1);
  // v_theta = J psi_s0 - L J i_s0
  const double v_d = -psi_q + L_d * i_q, v_q = psi_d - L_q * i_d;
  // A = -(M + omega_m0 J L) L^-1   (37a); J L = [0 -L_q; L_d 0]
  b.A << -M00 * iL_d, -(M01 - w * L_q) * iL_q, -(M10 + w * L_d) * iL_d, -M11 * iL_q;
  // M L^-1 v_theta, M L^-1 e_d
  const double ML00 = M00 * iL_d, ML01 = M01 * iL_q, ML10 = M10 * iL_d, ML11 = M11 * iL_q;
  b.b_theta << ML00 * v_d + ML01 * v_q, ML10 * v_d + ML11 * v_q;
  b.b_psi << ML00, ML10;
  b.b_R << -i_d, -i_q;
  b.b_eps << psi_q, -psi_d;     // -J psi_s0
  b.C << iL_d, 0.0, 0.0, iL_q;  // (37b): L^-1
  b.d_theta << -iL_d * v_d, -iL_q * v_q;
  b.d_psi << -iL_d, 0.0;
  return b;
}

OperatingGains operating_gains(const ErrorDynamicsModel& m) {
  const ObserverConstants& oc = m.observer;
  const double w0 = m.op.omega_m0;
  OperatingGains g;
  g.k_p0 = speed_gain_kp(oc.alpha_fo, m.motor.psi_pm, m.motor.L_q);  // (9)
  g.k_i0 = speed_gain_ki(oc.alpha_fo, m.motor.psi_pm, m.motor.L_q);
  g.k_psi0 = psi_adaptation_gain(oc, w0);                                                        // (35)
  g.alpha_i0 = injection_bandwidth(oc, w0);                                                      // (17)
  g.K_eps0 = injection_gain(injection_amplitude(oc, w0), oc.omega_c, m.motor.L_d, m.motor.L_q);  // (13)
  g.k_R0 = resistance_adaptation_gain(oc, w0, m.motor.psi_pm, m.op.i_s0(1));                     // (36)
  return g;
}

const std::vector<std::string>& OpenLoopModel::state_names() {
  static const std::vector<std::string> v{"psi_d_err", "psi_q_err"};
  return v;
}
const std::vector<std::string>& OpenLoopModel::input_names() {
  static const std::vector<std::string> v{"theta_m_err", "psi_pm_err", "R_s_err", "omega_eps"};
  return v;
}
const std::vector<std::string>& OpenLoopModel::output_names() {
  static const std::vector<std::string> v{"i_d_err", "i_q_err"};
  return v;
}

OpenLoopModel open_loop_model(const ErrorDynamicsModel& m) {
  const OpenLoopBlocks b = open_loop_blocks(m);
  OpenLoopModel s;
  s.A = b.A;
  s.B << b.b_theta, b.b_psi, b.b_R, b.b_eps;
  s.C = b.C;
  s.D << b.d_theta, b.d_psi, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero();
  return s;
}

namespace {
// Rows psi_s_err, theta_m_err, omega_m_err (the first four rows) share one structure in (38) and
// (39); `extra` are the columns of the inputs closed by the loop (b_psi for (38); b_eps, b_R for
// (39)) and `extra_d` the matching output coefficients (d_psi; 0, 0).
template <int N>
void fill_speed_rows(Eigen::Matrix<double, N, N>& A, const OpenLoopBlocks& b, const OperatingGains& g,
                     const Eigen::Matrix<double, 2, N - 4>& extra,
                     const Eigen::Matrix<double, 2, N - 4>& extra_d) {
  // k_p = [0 k_p0], k_i = [0 k_i0] act on the q row only; u = k_p C (scalars, see open_loop_blocks)
  const double u0 = g.k_p0 * b.C(1, 0), u1 = g.k_p0 * b.C(1, 1);
  A.setZero();
  // rows psi_s_err: (22a) with (22b) substituted, i.e. (37a)
  A.template block<2, 2>(0, 0) = b.A;
  A.template block<2, 1>(0, 2) = b.b_theta;
  A.template block<2, N - 4>(0, 4) = extra;
  // row theta_m_err: (10)
  A(2, 3) = 1.0;
  // row omega_m_err: (33), omega_m_err' = k_p0 i_s_err' + k_i0 i_s_err
  A(3, 0) = u0 * b.A(0, 0) + u1 * b.A(1, 0) + g.k_i0 * b.C(1, 0);  // k_p C A + k_i C
  A(3, 1) = u0 * b.A(0, 1) + u1 * b.A(1, 1) + g.k_i0 * b.C(1, 1);
  A(3, 2) = u0 * b.b_theta(0) + u1 * b.b_theta(1) + g.k_i0 * b.d_theta(1);  // k_p C b_theta + k_i d_theta
  A(3, 3) = g.k_p0 * b.d_theta(1);  // k_p d_theta; derived: not legible in the extracted (38), (39)
  for (int j = 0; j < N - 4; ++j)   // k_p C extra + k_i extra_d
    A(3, 4 + j) = u0 * extra(0, j) + u1 * extra(1, j) + g.k_i0 * extra_d(1, j);
}
}  // namespace

FluxLoopMatrix flux_loop_matrix(const ErrorDynamicsModel& m) {
  const OpenLoopBlocks b = open_loop_blocks(m);
  const OperatingGains g = operating_gains(m);
  FluxLoopMatrix A;
  fill_speed_rows<5>(A, b, g, b.b_psi, b.d_psi);  // k_p0 d_psi = k_i0 d_psi = 0 (no d component)
  // row psi_pm_err: (26) with (22b): k_psi = [k_psi0 0] acts on the d row
  A(4, 0) = g.k_psi0 * b.C(0, 0);
  A(4, 1) = g.k_psi0 * b.C(0, 1);
  A(4, 2) = g.k_psi0 * b.d_theta(0);
  A(4, 3) = 0.0;
  A(4, 4) = g.k_psi0 * b.d_psi(0);
  return A;
}

ResistanceLoopMatrix resistance_loop_matrix(const ErrorDynamicsModel& m) {
  if (!m.motor.salient())
    throw InputError(detail::rule("pmsm.L_q", m.motor.L_q,
                                  fmt::format("must differ from pmsm.L_d = {} for the resistance loop "
                                              "(K_eps = 0 in (13): HF signal injection gives no position "
                                              "information on a non-salient motor) (H)",
                                              m.motor.L_d)));
  const OpenLoopBlocks b = open_loop_blocks(m);
  const OperatingGains g = operating_gains(m);
  ResistanceLoopMatrix A;
  Eigen::Matrix<double, 2, 2> extra, extra_d = Eigen::Matrix2d::Zero();
  extra << b.b_eps, b.b_R;
  fill_speed_rows<6>(A, b, g, extra, extra_d);
  // row omega_eps: (34) with (16): 2 K_eps0 gamma_i0 = alpha_i0^2 / 3, 2 K_eps0 gamma_p0 = alpha_i0
  A(4, 2) = g.alpha_i0 * g.alpha_i0 / 3.0;
  A(4, 3) = g.alpha_i0;
  // row R_s_err: (31)
  A(5, 4) = g.k_R0;
  return A;
}

SpeedLoopMatrix speed_loop_matrix(const ErrorDynamicsModel& m) {
  return flux_loop_matrix(m).topLeftCorner<4, 4>();
}

std::vector<int> closed_loop_state_indices(Loop loop) {
  if (loop == Loop::flux) return {psi_d_err, psi_q_err, theta_m_err, omega_m_err, psi_pm_err};
  return {psi_d_err, psi_q_err, theta_m_err, omega_m_err, omega_eps, R_s_err};
}

std::vector<std::string> closed_loop_state_names(Loop loop) {
  std::vector<std::string> names;
  for (int i : closed_loop_state_indices(loop)) names.push_back(error_state_names()[i]);
  return names;
}

std::string AnalysisSetup::validate() const {
  if (auto s = motor.validate(); !s.empty()) return s;
  if (auto s = tuning.validate(); !s.empty()) return s;
  if (!std::isfinite(current_pu) || current_pu < 0)
    return detail::rule("current", current_pu, "must be finite and >= 0 (p.u.)");
  if (torque_sign != 1 && torque_sign != -1)
    return detail::rule("torque-sign", torque_sign, "must be 1 or -1");
  if (loop == Loop::resistance && !motor.salient())
    return detail::rule("pmsm.L_q", motor.L_q,
                        fmt::format("must differ from pmsm.L_d = {} for the resistance loop (K_eps = 0 "
                                    "in (13): HF signal injection gives no position information on a "
                                    "non-salient motor) (H)",
                                    motor.L_d));
  return "";
}

ClosedLoopBuilder::ClosedLoopBuilder(const AnalysisSetup& setup) : setup_(setup) {
  throw_if_invalid(setup.validate());
  base_ = base_values(setup.motor);
  observer_ = observer_constants(setup.motor, setup.tuning);
  i_s0_ = mtpa_current(setup.motor, setup.current_pu * base_.I_B, setup.torque_sign);
  psi_s0_ = stator_flux(setup.motor, i_s0_);
  T_e0_ = electromagnetic_torque(setup.motor, psi_s0_, i_s0_);
}

ErrorDynamicsModel ClosedLoopBuilder::model(double speed_pu) const {
  if (!std::isfinite(speed_pu)) throw InputError(detail::rule("speed", speed_pu, "must be finite (p.u.)"));
  ErrorDynamicsModel m;
  m.motor = setup_.motor;
  m.observer = observer_;
  m.loop = setup_.loop;
  m.op.omega_m0 = speed_pu * base_.omega_B;
  m.op.i_s0 = i_s0_;
  m.op.psi_s0 = psi_s0_;
  m.op.T_e0 = T_e0_;
  m.op.speed_pu = speed_pu;
  m.op.current_pu = setup_.current_pu;
  return m;
}

FluxLoopMatrix ClosedLoopBuilder::flux(double speed_pu) const { return flux_loop_matrix(model(speed_pu)); }
ResistanceLoopMatrix ClosedLoopBuilder::resistance(double speed_pu) const {
  return resistance_loop_matrix(model(speed_pu));
}
SpeedLoopMatrix ClosedLoopBuilder::speed_only(double speed_pu) const {
  return speed_loop_matrix(model(speed_pu));
}
Eigen::MatrixXd ClosedLoopBuilder::operator()(double speed_pu) const {
  if (setup_.loop == Loop::flux) return flux(speed_pu);
  return resistance(speed_pu);
}

QuasiSteadyBandwidths quasi_steady_bandwidths(const ErrorDynamicsModel& m) {
  const OperatingGains g = operating_gains(m);
  QuasiSteadyBandwidths q;
  q.alpha_psi0 = g.k_psi0 / m.motor.L_d;                // (27)
  q.alpha_R0 = m.op.i_s0(1) * g.k_R0 / m.motor.psi_pm;  // (32)
  // dc-gain (singular-perturbation) values: G0 = d - c A_f^{-1} b of the fast subsystem A_f
  // (rank-revealing full-pivot LU with its default threshold decides singularity).
  {
    const FluxLoopMatrix A = flux_loop_matrix(m);
    const OpenLoopBlocks b = open_loop_blocks(m);
    const Eigen::Matrix4d Af = A.topLeftCorner<4, 4>();
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(Af);
    if (lu.isInvertible()) {
      Eigen::RowVector4d c(b.C(0, 0), b.C(0, 1), b.d_theta(0), 0.0);  // i_d_err of (22b)
      const double G0 = b.d_psi(0) - c * lu.solve(Eigen::Vector4d(A.block<4, 1>(0, 4)));
      q.alpha_psi0_dc = -g.k_psi0 * G0;
    }
  }
  if (m.motor.salient()) {
    const ResistanceLoopMatrix A = resistance_loop_matrix(m);
    using M5 = Eigen::Matrix<double, 5, 5>;
    using V5 = Eigen::Matrix<double, 5, 1>;
    const M5 Af = A.topLeftCorner<5, 5>();
    const Eigen::FullPivLU<M5> lu(Af);
    if (lu.isInvertible()) {
      const double G0 = -lu.solve(V5(A.block<5, 1>(0, 5)))(4);  // omega_eps per R_s_err
      q.alpha_R0_dc = -g.k_R0 * G0;
    }
  }
  return q;
}

}  // namespace obstab::pmsm
