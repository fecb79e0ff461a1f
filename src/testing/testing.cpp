// Stability requirements for users' test suites (include/obstab/testing.hpp).
#include "obstab/testing.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include <fmt/format.h>

#include "obstab/core/eigen.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"

namespace obstab::testing {
namespace {

constexpr int kMaxPoints = 1'000'000;
constexpr double kBoundaryTolerancePu = 1e-6;  // bisection width of PMSM boundaries (p.u.)

std::string num(double v) { return fmt::format("{:.6g}", v); }
std::string eig(std::complex<double> z) {
  return fmt::format("{:.6g} {} {:.6g}j", z.real(), z.imag() < 0 ? '-' : '+', std::abs(z.imag()));
}
std::string range_text(const Range& r, const char* unit) {
  return fmt::format("{}..{} {} ({} points)", num(r.lo), num(r.hi), unit, r.points);
}
std::string intervals_text(const std::vector<core::Interval>& intervals, const char* unit) {
  std::string s;
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    if (i) s += ", ";
    s += fmt::format("[{}, {}]", num(intervals[i].lo), num(intervals[i].hi));
  }
  return s + " " + unit;
}
void require_non_negative(const char* what, double v, const char* unit) {
  if (!std::isfinite(v) || v < 0)
    throw InputError(fmt::format("{} = {}: must be finite and >= 0 ({})", what, v, unit));
}
void require_valid(const Range& r, const char* what) {
  if (auto s = r.validate(); !s.empty()) throw InputError(std::string(what) + " " + s);
}
// Maximal runs of consecutive true flags as [grid[first], grid[last]] intervals.
std::vector<core::Interval> runs(const std::vector<double>& grid, const std::vector<bool>& flag) {
  std::vector<core::Interval> out;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!flag[i]) continue;
    std::size_t j = i;
    while (j + 1 < grid.size() && flag[j + 1]) ++j;
    out.push_back({grid[i], grid[j]});
    i = j;
  }
  return out;
}
std::complex<double> rightmost(const Eigen::VectorXcd& lambda) {
  Eigen::Index k = 0;
  lambda.real().maxCoeff(&k);
  return lambda(k);
}
const char* loop_name(pmsm::Loop loop) {
  return loop == pmsm::Loop::flux ? "flux loop (38)" : "resistance loop (39)";
}

}  // namespace

std::ostream& operator<<(std::ostream& out, const CheckResult& result) {
  return out << (result.ok ? "holds: " : "FAILS: ") << result.message;
}

std::string Range::validate() const {
  if (!std::isfinite(lo) || !std::isfinite(hi))
    return fmt::format("range {}..{}: ends must be finite", lo, hi);
  if (lo > hi) return fmt::format("range {}..{}: must have lo <= hi", lo, hi);
  const int min_points = lo < hi ? 2 : 1;
  if (points < min_points || points > kMaxPoints)
    return fmt::format("points = {}: must be >= {} and <= {}", points, min_points, kMaxPoints);
  return "";
}

std::vector<double> Range::grid() const {
  throw_if_invalid(validate());
  if (points == 1) return {lo};
  std::vector<double> g(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) g[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (points - 1);
  g.back() = hi;
  return g;
}

std::string describe(const pmsm::AnalysisSetup& s) {
  return fmt::format(
      "PMSM R_s={} L_d={} L_q={} psi_pm={}, alpha_fo={} k_psi={} ({}) alpha_i={} alpha_R={} p.u., current={} "
      "p.u., "
      "torque sign {:+d}, {}",
      num(s.motor.R_s), num(s.motor.L_d), num(s.motor.L_q), num(s.motor.psi_pm), num(s.tuning.alpha_fo_pu),
      num(s.tuning.k_psi_pu), pmsm::to_string(s.tuning.psi_schedule), num(s.tuning.alpha_i_pu),
      num(s.tuning.alpha_R_pu), num(s.current_pu), s.torque_sign, loop_name(s.loop));
}

std::string describe(const ImSetup& s) {
  std::string obs = im::to_string(s.observer.method);
  if (s.observer.method == im::ObserverMethod::conventional) obs += " k=" + num(s.observer.k);
  if (s.observer.method == im::ObserverMethod::proposed)
    obs += " zeta=" + num(s.observer.zeta) + " wn_min=" + num(s.observer.wn_min) +
           " wn_factor=" + num(s.observer.wn_factor);
  if (s.observer.method == im::ObserverMethod::poles)
    obs += " poles " + eig(s.observer.pole1) + ", " + eig(s.observer.pole2);
  return fmt::format("IM R_s={} R_r={} L_m={} L_s={} L_r={}, observer {}, K_P={} K_I={}, |lambda_r|={} Vs",
                     num(s.motor.R_s), num(s.motor.R_r), num(s.motor.L_m), num(s.motor.L_s), num(s.motor.L_r),
                     obs, num(s.speed.K_P), num(s.speed.K_I), num(s.rotor_flux));
}

// ---- PMSM --------------------------------------------------------------------------------------

core::StabilityOptions default_check_stability_options() {
  core::StabilityOptions options;
  options.tolerance = kBoundaryTolerancePu;
  return options;
}

CheckResult pmsm_loop_stable(const pmsm::AnalysisSetup& setup, const Range& speeds_pu, double sigma_min,
                             const core::StabilityOptions& options) {
  require_valid(speeds_pu, "speed");
  throw_if_invalid(options.validate());
  require_non_negative("margin", sigma_min, "rad/s");
  const pmsm::ClosedLoopBuilder builder(setup);  // throws InputError when invalid
  const int n = builder.size();
  // Re(lambda(A)) <= -sigma  <=>  A + sigma I has no eigenvalue with positive real part.
  const core::MatrixBuilder shifted = [&](double w) -> Eigen::MatrixXd {
    return builder(w) + sigma_min * Eigen::MatrixXd::Identity(n, n);
  };
  const auto report = core::stability_intervals(shifted, speeds_pu.grid(), options);
  const auto worst = rightmost(core::eigenvalues(builder(report.parameter_at_max)));

  const std::string requirement =
      fmt::format("{} stable with margin {} rad/s over speed {}", loop_name(setup.loop), num(sigma_min),
                  range_text(speeds_pu, "p.u."));
  CheckResult r;
  r.ok = report.unstable.empty() && report.marginal.empty();
  if (r.ok) {
    r.message =
        fmt::format("{}: holds; worst eigenvalue {} 1/s at speed {} p.u. ({} rad/s beyond the margin)",
                    requirement, eig(worst), num(report.parameter_at_max), num(-sigma_min - worst.real()));
    return r;
  }
  r.message = requirement + ": FAILS: ";
  if (!report.unstable.empty())
    r.message += fmt::format("Re(lambda) > {} rad/s for speed in {}", num(0.0 - sigma_min),
                             intervals_text(report.unstable, "p.u."));
  if (!report.marginal.empty())
    r.message +=
        fmt::format("{}Re(lambda) = {} rad/s (marginal) for speed in {}", report.unstable.empty() ? "" : "; ",
                    num(0.0 - sigma_min), intervals_text(report.marginal, "p.u."));
  r.message += fmt::format("; worst eigenvalue {} 1/s at speed {} p.u.; {}", eig(worst),
                           num(report.parameter_at_max), describe(setup));
  return r;
}

CheckResult flux_loop_stable(pmsm::AnalysisSetup setup, const Range& speeds_pu, double sigma_min,
                             const core::StabilityOptions& options) {
  setup.loop = pmsm::Loop::flux;
  return pmsm_loop_stable(setup, speeds_pu, sigma_min, options);
}

CheckResult pmsm_damping_at_least(const pmsm::AnalysisSetup& setup, const Range& speeds_pu, double zeta_min) {
  require_valid(speeds_pu, "speed");
  if (!std::isfinite(zeta_min) || zeta_min < -1 || zeta_min > 1)
    throw InputError(fmt::format("damping = {}: must be in [-1, 1]", zeta_min));
  const pmsm::ClosedLoopBuilder builder(setup);
  const auto grid = speeds_pu.grid();
  std::vector<bool> low(grid.size(), false);
  double worst_zeta = std::numeric_limits<double>::infinity(), worst_speed = grid.front();
  std::complex<double> worst_pole;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    for (const auto& p : core::poles(builder(grid[i]))) {
      if (p.damping < zeta_min) low[i] = true;
      if (p.damping < worst_zeta) {
        worst_zeta = p.damping;
        worst_speed = grid[i];
        worst_pole = p.value;
      }
    }
  }
  const std::string requirement = fmt::format("{} damping >= {} over speed {}", loop_name(setup.loop),
                                              num(zeta_min), range_text(speeds_pu, "p.u."));
  const auto bad = runs(grid, low);
  CheckResult r;
  r.ok = bad.empty();
  const std::string least = fmt::format("least damped eigenvalue {} 1/s (damping {}) at speed {} p.u.",
                                        eig(worst_pole), num(worst_zeta), num(worst_speed));
  if (r.ok) {
    r.message = requirement + ": holds; " + least;
  } else {
    r.message = fmt::format("{}: FAILS: damping < {} at grid speeds in {}; {}; {}", requirement,
                            num(zeta_min), intervals_text(bad, "p.u."), least, describe(setup));
  }
  return r;
}

// ---- IM ----------------------------------------------------------------------------------------

namespace {
struct ImPoint {
  im::TransferCoefficients t;
  double omega_e;
};
ImPoint im_point(const ImSetup& s, double rpm, double slip) {
  const double omega_r = s.motor.rpm_to_electrical(rpm);
  const auto g = im::observer_gains(s.motor, omega_r, s.observer);
  return {im::transfer_coefficients(s.motor, omega_r, g), omega_r + slip};
}
void require_im(const ImSetup& s) { throw_if_invalid(s.validate()); }
}  // namespace

CheckResult im_phase_margin_at_least(const ImSetup& setup, const Range& speeds_rpm, double pm_min_deg,
                                     double omega_slip, const FrequencyBand& band) {
  require_im(setup);
  require_valid(speeds_rpm, "speed");
  if (!std::isfinite(pm_min_deg) || pm_min_deg < -180 || pm_min_deg > 180)
    throw InputError(fmt::format("phase margin = {}: must be in [-180, 180] (deg)", pm_min_deg));
  if (!std::isfinite(omega_slip))
    throw InputError(fmt::format("slip = {}: must be finite (rad/s)", omega_slip));
  if (!(band.w_min > 0) || !(band.w_max > band.w_min) || !std::isfinite(band.w_max) || band.points < 2)
    throw InputError(
        fmt::format("frequency band {}..{} rad/s ({} points): must have 0 < w_min < w_max, points >= 2",
                    band.w_min, band.w_max, band.points));
  const auto grid = speeds_rpm.grid();
  std::vector<bool> low(grid.size(), false);
  double worst_pm = std::numeric_limits<double>::infinity(), worst_speed = grid.front(),
         worst_w = std::nan("");
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const auto p = im_point(setup, grid[i], omega_slip);
    const auto L = im::speed_loop(setup.motor, p.t, p.omega_e, setup.rotor_flux, setup.speed);
    const auto m = core::margins([&](double w) { return L(std::complex<double>(0, w)); }, band.w_min,
                                 band.w_max, band.points);
    for (std::size_t k = 0; k < m.phase_margins_deg.size(); ++k) {
      const double pm = m.phase_margins_deg[k];
      if (pm < pm_min_deg) low[i] = true;
      if (pm < worst_pm) {
        worst_pm = pm;
        worst_speed = grid[i];
        worst_w = m.gain_crossovers[k];
      }
    }
  }
  const std::string requirement =
      fmt::format("IM speed loop (10) phase margin >= {} deg over speed {} at slip {} rad/s", num(pm_min_deg),
                  range_text(speeds_rpm, "r/min"), num(omega_slip));
  const std::string smallest =
      std::isfinite(worst_pm)
          ? fmt::format("smallest phase margin {} deg at speed {} r/min (gain crossover {} rad/s)",
                        num(worst_pm), num(worst_speed), num(worst_w))
          : fmt::format("no gain crossover in {}..{} rad/s (infinite phase margin)", num(band.w_min),
                        num(band.w_max));
  const auto bad = runs(grid, low);
  CheckResult r;
  r.ok = bad.empty();
  if (r.ok) {
    r.message = requirement + ": holds; " + smallest;
  } else {
    r.message = fmt::format("{}: FAILS: phase margin < {} deg at grid speeds in {}; {}; {}", requirement,
                            num(pm_min_deg), intervals_text(bad, "r/min"), smallest, describe(setup));
  }
  return r;
}

namespace {

enum class MarginKind { phase, gain };

const char* broken_loop_name(pmsm::BrokenLoop loop) {
  switch (loop) {
    case pmsm::BrokenLoop::speed:
      return "PMSM speed loop (8) broken at the speed estimate";
    case pmsm::BrokenLoop::flux:
      return "PMSM flux loop (38) broken at the PM-flux estimate";
    case pmsm::BrokenLoop::resistance:
      return "PMSM resistance loop (39) broken at the R_s estimate";
  }
  return "";
}

CheckResult pmsm_margin_at_least(pmsm::AnalysisSetup setup, pmsm::BrokenLoop loop, const Range& speeds_pu,
                                 double threshold, MarginKind kind, const FrequencyBand& band,
                                 double marginal_tolerance) {
  setup.loop = pmsm::closed_loop_of(loop);
  throw_if_invalid(setup.validate());
  require_valid(speeds_pu, "speed");
  const bool phase = kind == MarginKind::phase;
  if (phase && (!std::isfinite(threshold) || threshold < -180 || threshold > 180))
    throw InputError(fmt::format("phase margin = {}: must be in [-180, 180] (deg)", threshold));
  if (!phase && !std::isfinite(threshold))
    throw InputError(fmt::format("gain margin = {}: must be finite (dB)", threshold));
  if (!(band.w_min > 0) || !(band.w_max > band.w_min) || !std::isfinite(band.w_max) || band.points < 2)
    throw InputError(
        fmt::format("frequency band {}..{} rad/s ({} points): must have 0 < w_min < w_max, points >= 2",
                    band.w_min, band.w_max, band.points));
  require_non_negative("marginal tolerance", marginal_tolerance, "relative");
  const pmsm::ClosedLoopBuilder builder(setup);
  const auto grid = speeds_pu.grid();
  std::vector<bool> low(grid.size(), false), not_stable(grid.size(), false);
  double worst = std::numeric_limits<double>::infinity(), worst_speed = grid.front(), worst_w = std::nan("");
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const pmsm::ErrorDynamicsModel m = builder.model(grid[i]);
    const pmsm::LoopMargins a = pmsm::loop_margins(pmsm::broken_loop_state_space(m, loop), band.w_min,
                                                   band.w_max, band.points, marginal_tolerance);
    not_stable[i] = !a.closed_loop_stable;
    const std::vector<double>& values = phase ? a.margins.phase_margins_deg : a.margins.gain_margins_db;
    const std::vector<double>& at = phase ? a.margins.gain_crossovers : a.margins.phase_crossovers;
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (values[k] < threshold) low[i] = true;
      if (values[k] < worst) {
        worst = values[k];
        worst_speed = grid[i];
        worst_w = at[k];
      }
    }
  }
  const char* what = phase ? "phase margin" : "gain margin";
  const char* unit = phase ? "deg" : "dB";
  const std::string requirement =
      fmt::format("{}: {} >= {} {} and closed loop stable over speed {}", broken_loop_name(loop), what,
                  num(threshold), unit, range_text(speeds_pu, "p.u."));
  const std::string smallest =
      std::isfinite(worst)
          ? fmt::format("smallest {} {} {} at speed {} p.u. ({} crossover {} rad/s)", what, num(worst), unit,
                        num(worst_speed), phase ? "gain" : "phase", num(worst_w))
          : fmt::format("no {} crossover in {}..{} rad/s (infinite {})", phase ? "gain" : "phase",
                        num(band.w_min), num(band.w_max), what);
  const auto bad = runs(grid, low), unstable = runs(grid, not_stable);
  CheckResult r;
  r.ok = bad.empty() && unstable.empty();
  if (r.ok) {
    r.message = requirement + ": holds; " + smallest;
    return r;
  }
  std::string where;
  if (!bad.empty())
    where += fmt::format("{} < {} {} at grid speeds in {}; ", what, num(threshold), unit,
                         intervals_text(bad, "p.u."));
  if (!unstable.empty())
    where += fmt::format("closed loop not stable at grid speeds in {}; ", intervals_text(unstable, "p.u."));
  r.message = fmt::format("{}: FAILS: {}{}; {}", requirement, where, smallest, describe(setup));
  return r;
}

}  // namespace

CheckResult pmsm_phase_margin_at_least(const pmsm::AnalysisSetup& setup, pmsm::BrokenLoop loop,
                                       const Range& speeds_pu, double pm_min_deg, const FrequencyBand& band,
                                       double marginal_tolerance) {
  return pmsm_margin_at_least(setup, loop, speeds_pu, pm_min_deg, MarginKind::phase, band,
                              marginal_tolerance);
}

CheckResult pmsm_gain_margin_at_least(const pmsm::AnalysisSetup& setup, pmsm::BrokenLoop loop,
                                      const Range& speeds_pu, double gm_min_db, const FrequencyBand& band,
                                      double marginal_tolerance) {
  return pmsm_margin_at_least(setup, loop, speeds_pu, gm_min_db, MarginKind::gain, band, marginal_tolerance);
}

CheckResult im_critical_frequency_zero(const ImSetup& setup, const Range& speeds_rpm, double tolerance) {
  require_im(setup);
  require_valid(speeds_rpm, "speed");
  require_non_negative("tolerance", tolerance, "rad/s");
  const auto grid = speeds_rpm.grid();
  std::vector<bool> nonzero(grid.size(), false);
  double worst = -1, worst_speed = grid.front();
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const double wc =
        im::critical_frequency(setup.motor, setup.motor.rpm_to_electrical(grid[i]), setup.observer);
    if (!std::isfinite(wc) || std::abs(wc) > tolerance) nonzero[i] = true;
    if (!(std::abs(wc) <= worst)) {
      worst = std::isfinite(wc) ? std::abs(wc) : std::numeric_limits<double>::infinity();
      worst_speed = grid[i];
    }
  }
  const std::string requirement = fmt::format("IM critical frequency (14) |w_c| <= {} rad/s over speed {}",
                                              num(tolerance), range_text(speeds_rpm, "r/min"));
  const auto bad = runs(grid, nonzero);
  CheckResult r;
  r.ok = bad.empty();
  const std::string largest =
      fmt::format("largest |w_c| {} rad/s at speed {} r/min", num(worst), num(worst_speed));
  if (r.ok) {
    r.message = requirement + ": holds; " + largest;
  } else {
    r.message = fmt::format("{}: FAILS: |w_c| > {} rad/s at grid speeds in {}; {}; {}", requirement,
                            num(tolerance), intervals_text(bad, "r/min"), largest, describe(setup));
  }
  return r;
}

CheckResult im_map_stable(const ImSetup& setup, const Range& speeds_rpm, const Range& slips,
                          double marginal_tolerance) {
  require_im(setup);
  if (!(marginal_tolerance >= 0) || !std::isfinite(marginal_tolerance))
    throw InputError(
        fmt::format("marginal tolerance = {}: must be >= 0 and finite (relative)", marginal_tolerance));
  require_valid(speeds_rpm, "speed");
  require_valid(slips, "slip");
  if (static_cast<long long>(speeds_rpm.points) * slips.points > kMaxPoints)
    throw InputError(fmt::format("speed points x slip points = {} x {}: must be <= {}", speeds_rpm.points,
                                 slips.points, kMaxPoints));
  const auto speeds = speeds_rpm.grid();
  const auto slip_grid = slips.grid();
  std::size_t bad_count = 0;
  double worst = -std::numeric_limits<double>::infinity(), worst_speed = speeds.front(),
         worst_slip = slip_grid.front();
  std::complex<double> worst_pole;
  double s_lo = 0, s_hi = 0, l_lo = 0, l_hi = 0;
  std::vector<std::string> rows;  // per slip: the speed intervals that are not stable
  for (double slip : slip_grid) {
    std::vector<bool> flag(speeds.size(), false);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      const auto p = im_point(setup, speeds[i], slip);
      const auto poles =
          im::speed_loop_closed_loop_poles(setup.motor, p.t, p.omega_e, setup.rotor_flux, setup.speed);
      Eigen::VectorXcd lambda(static_cast<Eigen::Index>(poles.size()));
      for (std::size_t k = 0; k < poles.size(); ++k) lambda(static_cast<Eigen::Index>(k)) = poles[k];
      const auto v = core::classify(lambda, marginal_tolerance);
      if (v.max_real_part > worst) {
        worst = v.max_real_part;
        worst_speed = speeds[i];
        worst_slip = slip;
        worst_pole = rightmost(lambda);
      }
      if (v.verdict == core::Verdict::stable) continue;
      flag[i] = true;
      if (bad_count == 0) {
        s_lo = s_hi = speeds[i];
        l_lo = l_hi = slip;
      }
      s_lo = std::min(s_lo, speeds[i]);
      s_hi = std::max(s_hi, speeds[i]);
      l_lo = std::min(l_lo, slip);
      l_hi = std::max(l_hi, slip);
      ++bad_count;
    }
    const auto bad = runs(speeds, flag);
    if (!bad.empty())
      rows.push_back(fmt::format("slip {} rad/s: speed {}", num(slip), intervals_text(bad, "r/min")));
  }
  const std::string requirement =
      fmt::format("IM speed loop (10) stable at every point of speed {} x slip {}",
                  range_text(speeds_rpm, "r/min"), range_text(slips, "rad/s"));
  const std::string worst_text = fmt::format("worst point speed {} r/min, slip {} rad/s: pole {} 1/s",
                                             num(worst_speed), num(worst_slip), eig(worst_pole));
  CheckResult r;
  r.ok = bad_count == 0;
  if (r.ok) {
    r.message = requirement + ": holds; " + worst_text;
    return r;
  }
  constexpr std::size_t kRowsShown = 6;
  std::string detail;
  for (std::size_t i = 0; i < rows.size() && i < kRowsShown; ++i) detail += (i ? "; " : "") + rows[i];
  if (rows.size() > kRowsShown) detail += fmt::format("; ... ({} more slips)", rows.size() - kRowsShown);
  r.message = fmt::format(
      "{}: FAILS: {} of {} points not stable, within speed [{}, {}] r/min x slip [{}, {}] rad/s ({}); {}; {}",
      requirement, bad_count, speeds.size() * slip_grid.size(), num(s_lo), num(s_hi), num(l_lo), num(l_hi),
      detail, worst_text, describe(setup));
  return r;
}

}  // namespace obstab::testing
