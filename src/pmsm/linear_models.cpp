#include "obstab/pmsm/linear_models.hpp"

#include <cmath>

#include <Eigen/LU>

#include <fmt/format.h>

#include "format_rule.hpp"
#include "obstab/error.hpp"

namespace obstab::pmsm {

namespace {
const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();
}

OpenLoopBlocks open_loop_blocks(const ErrorDynamicsModel& m) {
  const MotorParameters& mo = m.motor;
  OpenLoopBlocks b;
  const Eigen::Matrix2d L = Eigen::Vector2d(mo.L_d, mo.L_q).asDiagonal();
  const Eigen::Matrix2d Linv = Eigen::Vector2d(1.0 / mo.L_d, 1.0 / mo.L_q).asDiagonal();
  b.lambda_0 = observer_gain(m.op.omega_m0, mo.R_s, m.observer.omega_B);  // (7)
  const Eigen::Matrix2d M = mo.R_s * Eigen::Matrix2d::Identity() + b.lambda_0;
  const Eigen::Vector2d v_theta = kJ * m.op.psi_s0 - L * kJ * m.op.i_s0;
  const Eigen::Vector2d e_d(1.0, 0.0);
  b.A = -(M + m.op.omega_m0 * kJ * L) * Linv;  // (37a)
  b.b_theta = M * Linv * v_theta;
  b.b_psi = M * Linv * e_d;
  b.b_R = -m.op.i_s0;
  b.b_eps = -kJ * m.op.psi_s0;
  b.C = Linv;  // (37b)
  b.d_theta = -Linv * v_theta;
  b.d_psi = -Linv * e_d;
  return b;
}

OperatingGains operating_gains(const ErrorDynamicsModel& m) {
  const ObserverConstants& oc = m.observer;
  const double w0 = m.op.omega_m0;
  OperatingGains g;
  g.k_p0 = speed_gain_kp(oc.alpha_fo, m.motor.psi_pm, m.motor.L_q);  // (9)
  g.k_i0 = speed_gain_ki(oc.alpha_fo, m.motor.psi_pm, m.motor.L_q);
  g.k_psi0 = psi_adaptation_gain(oc, w0);                             // (35)
  g.alpha_i0 = injection_bandwidth(oc, w0);                           // (17)
  g.K_eps0 = injection_gain(injection_amplitude(oc, w0), oc.omega_c, m.motor.L_d, m.motor.L_q);  // (13)
  g.k_R0 = resistance_adaptation_gain(oc, w0, m.motor.psi_pm, m.op.i_s0(1));  // (36)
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
  const Eigen::RowVector2d k_p(0.0, g.k_p0), k_i(0.0, g.k_i0);
  A.setZero();
  // rows psi_s_err: (22a) with (22b) substituted, i.e. (37a)
  A.template block<2, 2>(0, 0) = b.A;
  A.template block<2, 1>(0, 2) = b.b_theta;
  A.template block<2, N - 4>(0, 4) = extra;
  // row theta_m_err: (10)
  A(2, 3) = 1.0;
  // row omega_m_err: (33), omega_m_err' = k_p0 i_s_err' + k_i0 i_s_err
  A.template block<1, 2>(3, 0) = k_p * b.C * b.A + k_i * b.C;
  A(3, 2) = (k_p * b.C * b.b_theta + k_i * b.d_theta).value();
  A(3, 3) = k_p.dot(b.d_theta.transpose());  // derived: not legible in the extracted (38), (39)
  A.template block<1, N - 4>(3, 4) = k_p * b.C * extra + k_i * extra_d;
}
}  // namespace

FluxLoopMatrix flux_loop_matrix(const ErrorDynamicsModel& m) {
  const OpenLoopBlocks b = open_loop_blocks(m);
  const OperatingGains g = operating_gains(m);
  FluxLoopMatrix A;
  fill_speed_rows<5>(A, b, g, b.b_psi, b.d_psi);  // k_p0 d_psi = k_i0 d_psi = 0 (no d component)
  // row psi_pm_err: (26) with (22b)
  const Eigen::RowVector2d k_psi(g.k_psi0, 0.0);
  A.block<1, 2>(4, 0) = k_psi * b.C;
  A(4, 2) = k_psi.dot(b.d_theta.transpose());
  A(4, 3) = 0.0;
  A(4, 4) = k_psi.dot(b.d_psi.transpose());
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
  m.op.T_e0 = electromagnetic_torque(setup_.motor, psi_s0_, i_s0_);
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
  q.alpha_psi0 = g.k_psi0 / m.motor.L_d;                   // (27)
  q.alpha_R0 = m.op.i_s0(1) * g.k_R0 / m.motor.psi_pm;     // (32)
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
