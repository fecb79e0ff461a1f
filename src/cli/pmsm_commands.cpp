// `obstab pmsm matrix|poles|stability|map|bandwidth` and the PMSM section of `obstab report`
// (paper 001; docs/cli.md and docs/configuration.md document names and formats).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "cli.hpp"
#include "io/table_json.hpp"
#include "mismatch.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/nonlinear.hpp"
#include "pmsm_mismatch.hpp"
#include "pmsm_options.hpp"
#include "range_guard.hpp"
#include "shard.hpp"
#include "speeds.hpp"

namespace obstab::cli {

void add_mtpa_point_options(CLI::App& cmd, double& current, int& torque_sign) {
  cmd.add_option("--current", current, "stator-current magnitude on the MTPA locus (p.u. of I_B, >= 0)")
      ->check(finite_number())
      ->capture_default_str();
  cmd.add_option("--torque-sign", torque_sign, "sign of the electromagnetic torque: 1 or -1")
      ->check(CLI::IsMember({1, -1}))
      ->capture_default_str();
}

// ---- --mismatch (pmsm_mismatch.hpp) ----

const MismatchSpec& pmsm_mismatch_spec() {
  static const MismatchSpec spec{"pmsm", pmsm::mismatch_keys(), {}};
  return spec;
}

void add_pmsm_mismatch_option(CLI::App& cmd, PmsmMismatchOption& m, const std::string& effect) {
  m.opt = cmd.add_option("--mismatch", m.typed,
                         "KEY=REL (repeatable): the observer's parameter is (1 + REL) x the motor's, REL > "
                         "-1; KEY one of " +
                             pmsm_mismatch_spec().key_list() + "; " + effect)
              ->type_name("KEY=REL")
              ->expected(1)
              ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
              ->allow_extra_args(false);
}

pmsm::MotorParameters pmsm_observer_parameters(const pmsm::MotorParameters& motor, const Mismatch& m) {
  std::vector<pmsm::ParameterMismatch> errors;
  for (const auto& [key, rel] : m.entries) errors.push_back({key, rel});
  return pmsm::mismatched_parameters(motor, errors);
}

Json pmsm_mismatch_json(const Mismatch& m) {
  Json errors = Json::object();
  for (const auto& [key, rel] : m.entries) errors[key] = rel + 0.0;
  return errors;
}

Json pmsm_equilibrium_json(const pmsm::LoopLinearization& lin) {
  const pmsm::LoopEquilibrium& e = lin.equilibrium;
  return Json{{"theta_m_err_rad", e.theta_m_err + 0.0},
              {"omega_m_err_rad_s", e.omega_m_err + 0.0},
              {"psi_pm_err_Vs", e.psi_pm_err + 0.0},
              {"R_s_err_ohm", e.R_s_err + 0.0},
              {"omega_eps_rad_s", e.omega_eps + 0.0},
              {"psi_s_err_Vs", {e.psi_s_err(0) + 0.0, e.psi_s_err(1) + 0.0}},
              {"i_s_err_A", {e.i_s_err(0) + 0.0, e.i_s_err(1) + 0.0}},
              {"newton_iterations", lin.newton_iterations}};
}

namespace {

// The help of --mismatch on matrix, poles and map.
const char* const kMismatchEffect =
    "the matrix of motor + observer linearized at their equilibrium, with the steady-state estimation "
    "errors (\"equilibrium\")";

using pmsm::AnalysisSetup;
using pmsm::Loop;

// Options shared by the pmsm commands (the operating point and the loop).
struct PmsmOptions {
  std::string loop = "flux";
  std::string model = "closed-loop";
  double current = 1.0;
  int torque_sign = 1;
  SpeedRange speeds;  // --speed-min/-max (p.u.), --speed-pu-min/-max, --speed-rpm-min/-max
  long points = 201;
};

void add_loop_option(CLI::App& cmd, PmsmOptions& o) {
  cmd.add_option(
         "--loop", o.loop,
         "flux: speed + PM-flux adaptation (38); resistance: speed + R_s adaptation with HF injection (39)")
      ->check(one_of({"flux", "resistance"}))
      ->capture_default_str();
}
void add_model_option(CLI::App& cmd, PmsmOptions& o) {
  cmd.add_option("--model", o.model,
                 "closed-loop: (38)/(39); speed-only: the observer of [18] without parameter adaptation "
                 "(first four states of (38), --loop flux only)")
      ->check(one_of({"closed-loop", "speed-only"}))
      ->capture_default_str();
}
void add_operating_point_options(CLI::App& cmd, PmsmOptions& o) {
  add_mtpa_point_options(cmd, o.current, o.torque_sign);
}

void add_speed_range_options(CLI::App& cmd, PmsmOptions& o, const std::string& points_name) {
  o.speeds.add_options(cmd, "lowest speed", "highest speed",
                       "default -1 p.u. (flux), -omega_delta_pu (resistance)",
                       "default 1 p.u. (flux), omega_delta_pu (resistance)", "--speed-min", "--speed-max",
                       SpeedUnit::pu);
  cmd.add_option(points_name, o.points, "number of speed grid points (>= 2)")->capture_default_str();
}

AnalysisSetup read_setup(const Context& ctx, const PmsmOptions& o) {
  AnalysisSetup s;
  s.motor = pmsm::read_motor(ctx.config());
  s.tuning = pmsm::read_observer_tuning(ctx.config());
  require_finite("--current", o.current);
  if (o.current < 0) throw InputError(fmt::format("--current = {}: must be >= 0 (p.u.)", o.current));
  require_current_in_range("--current", o.current);
  s.current_pu = o.current;
  s.torque_sign = o.torque_sign;
  s.loop = pmsm::parse_loop(o.loop);
  if (s.loop == Loop::resistance && !s.motor.salient())
    throw InputError(fmt::format(
        "pmsm.L_q = {}: must differ from pmsm.L_d = {} for --loop resistance (K_eps = 0 in (13): HF signal "
        "injection gives no position information on a non-salient motor) (H)",
        s.motor.L_q, s.motor.L_d));
  throw_if_invalid(s.validate());
  return s;
}

pmsm::SweepModel read_model(const PmsmOptions& o, const AnalysisSetup& s) {
  if (o.model == "closed-loop") return pmsm::SweepModel::closed_loop;
  if (s.loop != Loop::flux) throw InputError("--model = speed-only: needs --loop flux");
  return pmsm::SweepModel::speed_only;
}

std::vector<std::string> state_names(const AnalysisSetup& s, pmsm::SweepModel model) {
  std::vector<std::string> names = pmsm::closed_loop_state_names(s.loop);
  if (model == pmsm::SweepModel::speed_only) names.resize(4);
  return names;
}

// What every speed sweep (poles, stability, map) reads first: the options, the analysis setup,
// the model and the speed range (the loop's default where not given; the grid checked in the
// unit the user gave), its ends in p.u. and its grid in p.u. and r/min.
struct SpeedSweep {
  const PmsmOptions& opt;
  AnalysisSetup setup;
  pmsm::SweepModel model;
  SpeedConversion conversion;
  SpeedRange::Resolved range;
  double speed_min = 0, speed_max = 0;  // p.u.
  std::vector<double> grid_pu() const { return range.grid(opt.points, SpeedUnit::pu, conversion); }
  std::vector<double> grid_rpm() const { return range.grid(opt.points, SpeedUnit::rpm, conversion); }
};
SpeedSweep read_speed_sweep(const Context& ctx, const PmsmOptions& options, const std::string& points_name,
                            long max_points = kMaxGridPoints) {
  AnalysisSetup s = read_setup(ctx, options);
  const pmsm::SweepModel model = read_model(options, s);
  const SpeedConversion c = SpeedConversion::of(s.motor);
  const double wd = s.tuning.omega_delta_pu;
  const bool flux = s.loop == Loop::flux;
  const SpeedRange::Resolved r = options.speeds.resolve(c, flux ? -1.0 : -wd, flux ? 1.0 : wd, SpeedUnit::pu);
  require_grid(r.min.option, r.min.value, r.max.option, r.max.value, points_name, options.points, max_points);
  SpeedSweep w{options, s, model, c, r};
  w.speed_min = r.min.in(SpeedUnit::pu, c);
  w.speed_max = r.max.in(SpeedUnit::pu, c);
  return w;
}
// The options of a one-axis speed sweep (poles, stability), in --help order.
void add_speed_sweep_options(CLI::App& cmd, PmsmOptions& o) {
  add_loop_option(cmd, o);
  add_model_option(cmd, o);
  add_speed_range_options(cmd, o, "--points");
  add_operating_point_options(cmd, o);
}

// The no-load notice: at zero current R_s is unobservable.
std::optional<std::string> no_load_note(const AnalysisSetup& s) {
  if (s.loop == Loop::resistance && s.current_pu == 0.0)
    return std::string(
        "R_s is unobservable at no load: k_R0 = 0 in (36) and the bandwidth (32) is zero "
        "(a zero eigenvalue of (39))");
  return std::nullopt;
}

// analysis.boundary_tolerance, marginal_tolerance and max_bisections (cli.cpp).
core::StabilityOptions stability_options(const Context& ctx) {
  core::StabilityOptions opt = obstab::cli::stability_options(ctx.config());
  throw_if_invalid(opt.validate());
  return opt;
}

// The range guard of the verdicts (RangeGuard, range_guard.hpp): checked only where the verdict
// is unstable (the rest is not reported as a failure of stability), and in an interval only until
// one point is resolved.

// The unstable intervals of r split by the range guard: an unstable interval none of whose grid
// points (core::linspace(lo, hi, points), r's grid) has a resolved verdict is undetermined.
struct GuardedIntervals {
  std::vector<core::Interval> unstable, undetermined;
};
GuardedIntervals guard_intervals(const core::StabilityReport& r, const AnalysisSetup& s,
                                 pmsm::SweepModel model, double lo, double hi, int points,
                                 RangeGuard& guard) {
  const std::vector<double> grid = core::linspace(lo, hi, points);
  const core::MatrixBuilder A_of = pmsm::speed_builder(s, model);
  GuardedIntervals out;
  for (const core::Interval& in : r.unstable) {
    bool any_point = false, resolved = false;
    for (std::size_t i = 0; i < grid.size() && !resolved; ++i) {
      if (grid[i] < in.lo || grid[i] > in.hi || r.grid_verdict[i] != core::Verdict::unstable) continue;
      any_point = true;
      resolved = guard.resolved(A_of(grid[i]));
    }
    (resolved || !any_point ? out.unstable : out.undetermined).push_back(in);
  }
  return out;
}

Json intervals_json(const std::vector<core::Interval>& v) {
  Json a = Json::array();
  for (const auto& i : v) a.push_back(Json::array({i.lo, i.hi}));
  return a;
}

Json eigen_json(const Eigen::VectorXcd& e) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < e.size(); ++i) a.push_back(Json{{"re", e(i).real()}, {"im", e(i).imag()}});
  return a;
}

Eigen::VectorXcd sorted_eigenvalues(const Eigen::MatrixXd& A) {
  Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  std::sort(e.data(), e.data() + e.size(), [](const std::complex<double>& a, const std::complex<double>& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return e;
}

// The JSON document of `pmsm poles`, {"speed_pu": [...], "re": [[...]], "im", "branch", "zeta",
// "wn_rad_s", "speed_rpm"} (rows = speeds), formatted from the locus straight into the output in
// chunks: no JSON document of the whole table is built. Every number is checked before the first
// byte, so a non-finite one writes nothing.
void write_locus_json(const Context& ctx, const std::vector<double>& grid,
                      const std::vector<double>& grid_rpm, const core::PoleLocus& locus) {
  const auto refuse = [](const std::string& where) {
    throw io::NonFiniteError("refusing to write a non-finite value at " + where);
  };
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!std::isfinite(grid[i])) refuse("/speed_pu/" + std::to_string(i));
    if (!std::isfinite(grid_rpm[i])) refuse("/speed_rpm/" + std::to_string(i));
  }
  const Eigen::Index n = locus.branches();
  for (Eigen::Index i = 0; i < locus.eigenvalues.rows(); ++i)
    for (Eigen::Index k = 0; k < n; ++k)
      if (!std::isfinite(locus.eigenvalues(i, k).real()) || !std::isfinite(locus.eigenvalues(i, k).imag()))
        refuse("/re/" + std::to_string(i) + "/" + std::to_string(k));
  io::OutputFile out(ctx.out_path());
  io::detail::JsonStream json(out);
  const auto list = [&](const std::vector<double>& v) {
    json.raw("[");
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) json.raw(",");
      json.number(v[i]);
    }
    json.raw("]");
  };
  // rows of one quantity of every eigenvalue: value(i, k)
  const auto rows = [&](const char* key, const auto& value) {
    json.raw(",\"").raw(key).raw("\":[");
    for (std::size_t i = 0; i < grid.size(); ++i) {
      json.raw(i ? ",[" : "[");
      for (Eigen::Index k = 0; k < n; ++k) {
        if (k) json.raw(",");
        value(static_cast<Eigen::Index>(i), k);
      }
      json.raw("]");
    }
    json.raw("]");
  };
  const auto eig = [&](Eigen::Index i, Eigen::Index k) { return locus.eigenvalues(i, k); };
  json.raw("{\"speed_pu\":");
  list(grid);
  rows("re", [&](Eigen::Index i, Eigen::Index k) { json.number(eig(i, k).real()); });
  rows("im", [&](Eigen::Index i, Eigen::Index k) { json.number(eig(i, k).imag()); });
  rows("branch", [&](Eigen::Index, Eigen::Index k) { json.integer(k); });
  rows("zeta", [&](Eigen::Index i, Eigen::Index k) { json.number(pole_damping(eig(i, k)).zeta); });
  rows("wn_rad_s", [&](Eigen::Index i, Eigen::Index k) { json.number(pole_damping(eig(i, k)).wn); });
  json.raw(",\"speed_rpm\":");
  list(grid_rpm);
  json.raw("}\n");
  json.finish();
  out.commit();
}

// pmsm poles --mismatch: at every grid speed motor + observer linearized at their equilibrium
// (pmsm::linearize_loop; a few Newton iterations a point), the speeds without one left out with a
// warning; the locus over the speeds kept, with the position error of the equilibrium as a column.
constexpr long kMaxMismatchPoints = 200'000;
void mismatched_poles(Context& ctx, const PmsmOptions& o, const PmsmMismatchOption& mismatch) {
  const Mismatch mm = parse_mismatch("--mismatch", mismatch.typed, pmsm_mismatch_spec());
  const SpeedSweep sweep = read_speed_sweep(ctx, o, "--points", kMaxMismatchPoints);
  const pmsm::MotorParameters observer = pmsm_observer_parameters(sweep.setup.motor, mm);
  const pmsm::ClosedLoopBuilder builder(sweep.setup);
  const std::vector<double> all_pu = sweep.grid_pu(), all_rpm = sweep.grid_rpm();
  std::vector<double> grid, grid_rpm, theta;
  std::vector<Eigen::MatrixXd> matrices;
  std::string first_reason;
  for (std::size_t i = 0; i < all_pu.size(); ++i) {
    try {
      const pmsm::ErrorDynamicsModel m = builder.model(all_pu[i]);
      const pmsm::LoopLinearization lin = sweep.model == pmsm::SweepModel::speed_only
                                              ? pmsm::linearize_speed_loop(m, observer)
                                              : pmsm::linearize_loop(m, observer);
      matrices.push_back(lin.A);
      theta.push_back(lin.equilibrium.theta_m_err);
      grid.push_back(all_pu[i]);
      grid_rpm.push_back(all_rpm[i]);
    } catch (const std::exception& e) {  // no isolated equilibrium, or the continuation lost it
      if (first_reason.empty()) first_reason = fmt::format("at {} p.u.: {}", all_pu[i], e.what());
    }
  }
  if (grid.size() < all_pu.size())
    ctx.warn(
        fmt::format("pmsm poles: {} of {} speeds left out: no equilibrium of the mismatched observer ({}; "
                    "first {})",
                    all_pu.size() - grid.size(), all_pu.size(), mm.text(), first_reason));
  if (grid.empty())
    throw std::runtime_error(
        fmt::format("pmsm poles --mismatch {}: no speed of the grid has an equilibrium", mm.text()));
  // the grid's speeds are distinct: the matrix of a speed by its position in the grid
  const core::PoleLocus locus = core::pole_locus(
      [&](double w) {
        const auto at = std::lower_bound(grid.begin(), grid.end(), w);
        if (at == grid.end() || *at != w)
          throw std::logic_error("pmsm poles --mismatch: a speed off the grid");
        return matrices[static_cast<std::size_t>(at - grid.begin())];
      },
      grid);
  if (ctx.format() == io::Format::json) {
    write_locus_json(ctx, grid, grid_rpm, locus);
    return;
  }
  io::Table columns;
  columns.add_double_column("speed_pu")
      .add_int_column("branch")
      .add_double_column("re")
      .add_double_column("im");
  columns.add_double_column("zeta").add_double_column("wn_rad_s").add_double_column("speed_rpm");
  columns.add_double_column("theta_m_err_rad");
  const std::unique_ptr<io::TableWriter> out = ctx.stream(columns);
  for (std::size_t i = 0; i < grid.size(); ++i)
    for (Eigen::Index k = 0; k < locus.branches(); ++k) {
      const std::complex<double> p = locus.eigenvalues(static_cast<Eigen::Index>(i), k);
      const Damping d = pole_damping(p);
      out->add_row({grid[i], static_cast<long>(k), p.real(), p.imag(), d.zeta, d.wn, grid_rpm[i], theta[i]});
    }
  out->finish();
}

// pmsm stability --mismatch: the unstable and marginal speed intervals of motor + observer
// linearized at their equilibrium. The grid speeds without an equilibrium (zero speed in the flux
// loop, beyond a fold) split the grid into runs of speeds with one; the intervals of each run are
// refined by bisection inside it (core::stability_intervals_spectrum), the speeds without an
// equilibrium reported as intervals of grid points ("no_equilibrium").
void mismatched_stability(Context& ctx, const PmsmOptions& o, const PmsmMismatchOption& mismatch) {
  const Mismatch mm = parse_mismatch("--mismatch", mismatch.typed, pmsm_mismatch_spec());
  const SpeedSweep sweep = read_speed_sweep(ctx, o, "--points", kMaxMismatchPoints);
  const pmsm::MotorParameters observer = pmsm_observer_parameters(sweep.setup.motor, mm);
  const pmsm::ClosedLoopBuilder builder(sweep.setup);
  const core::StabilityOptions options = stability_options(ctx);
  const auto A_of = [&](double speed_pu) {
    const pmsm::ErrorDynamicsModel m = builder.model(speed_pu);
    return (sweep.model == pmsm::SweepModel::speed_only ? pmsm::linearize_speed_loop(m, observer)
                                                        : pmsm::linearize_loop(m, observer))
        .A;
  };
  const std::vector<double> grid = sweep.grid_pu();
  std::vector<char> has(grid.size(), 0);
  std::string first_reason;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    try {
      A_of(grid[i]);
      has[i] = 1;
    } catch (const std::exception& e) {  // no isolated equilibrium, or the continuation lost it
      if (first_reason.empty()) first_reason = fmt::format("at {} p.u.: {}", grid[i], e.what());
    }
  }
  std::vector<core::Interval> unstable, marginal, lost;
  double max_real_part = -std::numeric_limits<double>::infinity(), at_max = 0.0;
  std::size_t without = 0;
  for (std::size_t i = 0; i < grid.size();) {
    std::size_t j = i;
    while (j < grid.size() && has[j] == has[i]) ++j;
    if (!has[i]) {
      lost.push_back({grid[i], grid[j - 1]});
      without += j - i;
    } else {
      const std::vector<double> run(grid.begin() + static_cast<std::ptrdiff_t>(i),
                                    grid.begin() + static_cast<std::ptrdiff_t>(j));
      core::StabilityReport r;
      try {
        r = core::stability_intervals_spectrum([&](double p) { return core::eigenvalues(A_of(p)); }, run,
                                               options);
      } catch (const InputError&) {
        throw;
      } catch (const std::exception& e) {  // an equilibrium lost between two grid speeds
        throw std::runtime_error(
            fmt::format("pmsm stability --mismatch {}: refining a stability boundary in [{}, {}] p.u.: {}; "
                        "refine the grid "
                        "(--points)",
                        mm.text(), run.front(), run.back(), e.what()));
      }
      unstable.insert(unstable.end(), r.unstable.begin(), r.unstable.end());
      marginal.insert(marginal.end(), r.marginal.begin(), r.marginal.end());
      if (r.max_real_part > max_real_part) {
        max_real_part = r.max_real_part;
        at_max = r.parameter_at_max;
      }
    }
    i = j;
  }
  if (without == grid.size())
    throw std::runtime_error(
        fmt::format("pmsm stability --mismatch {}: no speed of the grid has an equilibrium (first {})",
                    mm.text(), first_reason));
  Json doc;
  doc["unstable"] = intervals_json(unstable);
  doc["marginal"] = intervals_json(marginal);
  doc["no_equilibrium"] = intervals_json(lost);
  doc["max_real_part"] = max_real_part;
  doc["speed_pu_at_max"] = at_max;
  doc["mismatch"] = pmsm_mismatch_json(mm);
  if (auto note = no_load_note(sweep.setup)) {
    doc["note"] = *note;
    ctx.warn(*note);
  }
  ctx.write(doc);
  if (without > 0)
    ctx.warn(fmt::format(
        "pmsm stability: {} of {} speeds without an equilibrium of the mismatched observer ({}; first {})",
        without, grid.size(), mm.text(), first_reason));
}

// pmsm map --mismatch / --vary: the verdict of motor + observer linearized at their equilibrium
// over speed x current (--mismatch) or speed x the relative error of one key (--vary KEY=LO:HI:N,
// at --current); "no_equilibrium" where there is none (zero speed in the flux loop, a fold).
void mismatched_map(Context& ctx, const PmsmOptions& o, const PmsmMismatchOption& mismatch,
                    const std::string& vary_typed, const std::vector<double>& currents, Shard& shard) {
  const MismatchSpec& spec = pmsm_mismatch_spec();
  const Mismatch mm = parse_mismatch("--mismatch", mismatch.typed, spec);
  std::optional<MismatchAxis> axis;
  if (!vary_typed.empty()) {
    axis = parse_mismatch_axis("--vary", vary_typed, spec);
    std::vector<std::string> given;
    for (const auto& entry : mm.entries) given.push_back(entry.first);
    require_compatible("--vary", vary_typed, axis->key, given, spec);
  }
  const SpeedSweep sweep = read_speed_sweep(ctx, o, "--speed-points");
  const std::vector<double> second =
      axis ? core::linspace(axis->lo, axis->hi, static_cast<int>(axis->points)) : currents;
  require_grid_product("--speed-points", o.points, axis ? "--vary" : "--current-points",
                       static_cast<long>(second.size()));
  if (static_cast<double>(o.points) * static_cast<double>(second.size()) > kMaxMismatchPoints)
    throw InputError(fmt::format("--speed-points x {} = {} x {}: at most {} points with --mismatch or --vary",
                                 axis ? "--vary" : "--current-points", o.points, second.size(),
                                 kMaxMismatchPoints));
  const std::vector<double> speeds = sweep.grid_pu();
  shard.resolve(ctx, {{"speed_pu", speeds.size()}, {axis ? "mismatch" : "current_pu", second.size()}});
  Progress progress(ctx, "pmsm map", shard.end() - shard.begin());
  const double mt = ctx.config().get_double("analysis.marginal_tolerance");
  struct Point {
    double max_real_part = std::numeric_limits<double>::quiet_NaN();
    std::string verdict = "no_equilibrium";
    double theta_m_err = std::numeric_limits<double>::quiet_NaN();
  };
  std::vector<Point> points(speeds.size() * second.size());  // speed-major, as the map without mismatch
  long not_stable = 0, lost = 0;
  for (std::size_t j = 0; j < second.size(); ++j) {
    AnalysisSetup s = sweep.setup;
    Mismatch m = mm;
    if (axis)
      m.set(axis->key, second[j], fmt::format("{}={}", axis->key, second[j]));
    else
      s.current_pu = second[j];
    const pmsm::MotorParameters observer = pmsm_observer_parameters(s.motor, m);
    const pmsm::ClosedLoopBuilder builder(s);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      if (!shard.contains(i * second.size() + j)) continue;
      Point& p = points[i * second.size() + j];
      progress.advance();
      try {
        const pmsm::ErrorDynamicsModel model = builder.model(speeds[i]);
        const pmsm::LoopLinearization lin = sweep.model == pmsm::SweepModel::speed_only
                                                ? pmsm::linearize_speed_loop(model, observer)
                                                : pmsm::linearize_loop(model, observer);
        const core::SpectrumVerdict v = core::classify(core::eigenvalues(lin.A), mt);
        p = {v.max_real_part, core::to_string(v.verdict), lin.equilibrium.theta_m_err};
        if (v.verdict != core::Verdict::stable) ++not_stable;
      } catch (const std::exception&) {  // no isolated equilibrium, or the continuation lost it
        ++not_stable;
        ++lost;
      }
    }
  }
  ctx.progress() << "pmsm map: " << not_stable << " of " << shard.end() - shard.begin()
                 << " points not stable (" << lost << " of them without an equilibrium)\n";
  io::Table rows;
  rows.add_double_column("speed_pu").add_double_column(axis ? "mismatch" : "current_pu");
  rows.add_double_column("max_real_part", true).add_string_column("verdict");
  rows.add_double_column("theta_m_err_rad", true);
  const auto fill = [&](io::RowSink& sink) {
    for (std::size_t i = 0; i < speeds.size(); ++i)
      for (std::size_t j = 0; j < second.size(); ++j) {
        if (!shard.contains(i * second.size() + j)) continue;
        const Point& p = points[i * second.size() + j];
        sink.add_row({speeds[i], second[j], p.max_real_part, p.verdict, p.theta_m_err});
      }
  };
  if (ctx.format() != io::Format::json) {
    const auto out = shard.stream(ctx, rows);
    fill(*out);
    out->finish();
    return;
  }
  fill(rows);
  Json doc = obstab::cli::to_json(rows);
  Json errors = Json::object();
  for (const auto& [key, rel] : mm.entries) errors[key] = rel + 0.0;
  doc["mismatch"] = errors;
  if (axis)
    doc["vary"] = Json{{"key", axis->key}, {"lo", axis->lo}, {"hi", axis->hi}, {"points", axis->points}};
  doc["summary"] = Json{{"not_stable_points", not_stable}, {"no_equilibrium_points", lost}};
  ctx.write(doc);
}

}  // namespace

void register_pmsm_loop_commands(Cli& cli, CLI::App& group);   // pmsm_bode_commands.cpp
void register_pmsm_robust_command(Cli& cli, CLI::App& group);  // robust_commands.cpp

void register_pmsm_commands(Cli& cli) {
  pmsm::register_config(cli.schema());
  CLI::App& group = cli.add_group("pmsm", "PMSM adaptive observer with parameter adaptation (paper 001)");

  // ---- matrix ----
  {
    auto o = std::make_shared<PmsmOptions>();
    auto speed_option = std::make_shared<SpeedOption>();
    auto mismatch = std::make_shared<PmsmMismatchOption>();
    CLI::App& cmd =
        cli.add_command(group, "matrix", "state matrix of (38) or (39) at one operating point", Output::json,
                        [o, speed_option, mismatch](Context& ctx) {
                          const GivenSpeed given = speed_option->required();
                          const AnalysisSetup s = read_setup(ctx, *o);
                          const double speed = given.in(SpeedUnit::pu, SpeedConversion::of(s.motor));
                          const pmsm::SweepModel model = read_model(*o, s);
                          Eigen::MatrixXd A;
                          Json equilibrium, errors;
                          if (mismatch->given()) {
                            const Mismatch mm =
                                parse_mismatch("--mismatch", mismatch->typed, pmsm_mismatch_spec());
                            const pmsm::MotorParameters observer = pmsm_observer_parameters(s.motor, mm);
                            const pmsm::ErrorDynamicsModel m = pmsm::ClosedLoopBuilder(s).model(speed);
                            const pmsm::LoopLinearization lin = model == pmsm::SweepModel::speed_only
                                                                    ? pmsm::linearize_speed_loop(m, observer)
                                                                    : pmsm::linearize_loop(m, observer);
                            A = lin.A;
                            equilibrium = pmsm_equilibrium_json(lin);
                            errors = Json::object();
                            for (const auto& [key, rel] : mm.entries) errors[key] = rel + 0.0;
                          } else {
                            A = pmsm::speed_builder(s, model)(speed);
                          }
                          Json doc;
                          doc["loop"] = o->loop;
                          doc["speed_pu"] = speed;
                          doc["current_pu"] = s.current_pu;
                          doc["states"] = state_names(s, model);
                          Json rows = Json::array();
                          for (Eigen::Index i = 0; i < A.rows(); ++i) {
                            Json row = Json::array();
                            for (Eigen::Index j = 0; j < A.cols(); ++j) row.push_back(A(i, j));
                            rows.push_back(row);
                          }
                          doc["A"] = rows;
                          if (mismatch->given()) {
                            doc["mismatch"] = errors;
                            doc["equilibrium"] = equilibrium;
                          }
                          if (auto note = no_load_note(s)) {
                            doc["note"] = *note;
                            ctx.warn(*note);
                          }
                          ctx.write(doc);
                        });
    add_loop_option(cmd, *o);
    add_model_option(cmd, *o);
    speed_option->add_options(cmd, "speed", "required, in one of the three forms", "--speed", SpeedUnit::pu);
    add_operating_point_options(cmd, *o);
    add_pmsm_mismatch_option(cmd, *mismatch, kMismatchEffect);
  }

  // ---- poles ----
  {
    auto o = std::make_shared<PmsmOptions>();
    auto mismatch = std::make_shared<PmsmMismatchOption>();
    CLI::App& cmd = cli.add_command(
        group, "poles",
        "eigenvalue loci of (38) or (39) against speed (Fig. 5); CSV columns speed_pu, branch, re, im (1/s), "
        "zeta "
        "(-re/|p|; -1 at p = 0), wn_rad_s (|p|), speed_rpm (mechanical r/min)",
        Output::data, [o, mismatch](Context& ctx) {
          // CSV rows are streamed as the locus is computed; npy and mat keep the columns (8 bytes a
          // value); JSON is written from the computed locus arrays, without a document tree.
          const bool table = ctx.format() != io::Format::json;
          if (mismatch->given()) {
            mismatched_poles(ctx, *o, *mismatch);
            return;
          }
          const SpeedSweep sweep =
              read_speed_sweep(ctx, *o, "--points",
                               ctx.format() == io::Format::csv ? kMaxStreamedPoints : kMaxGridPoints);
          const AnalysisSetup& s = sweep.setup;
          const pmsm::SweepModel model = sweep.model;
          if (table) {
            const SpeedRange::Resolved& r = sweep.range;
            const SpeedConversion& c = sweep.conversion;
            r.min.in(SpeedUnit::rpm, c);  // both ends finite in r/min, hence every point between them
            r.max.in(SpeedUnit::rpm, c);
            io::Table columns;
            columns.add_double_column("speed_pu")
                .add_int_column("branch")
                .add_double_column("re")
                .add_double_column("im");
            columns.add_double_column("zeta").add_double_column("wn_rad_s").add_double_column("speed_rpm");
            const std::unique_ptr<io::TableWriter> out = ctx.stream(columns);
            const long points = sweep.opt.points;
            pmsm::speed_pole_locus_stream(
                s, static_cast<std::size_t>(points),
                [&](std::size_t i) { return r.point(points, i, SpeedUnit::pu, c); },
                [&](std::size_t i, double speed_pu, const Eigen::VectorXcd& poles) {
                  const double rpm = r.point(points, i, SpeedUnit::rpm, c);
                  for (Eigen::Index k = 0; k < poles.size(); ++k) {
                    const std::complex<double> p = poles(k);
                    const Damping d = pole_damping(p);
                    out->add_row({speed_pu, static_cast<long>(k), p.real(), p.imag(), d.zeta, d.wn, rpm});
                  }
                },
                model);
            if (auto note = no_load_note(s)) ctx.warn(*note);
            out->finish();
            return;
          }
          const std::vector<double> grid = sweep.grid_pu(), grid_rpm = sweep.grid_rpm();
          const core::PoleLocus locus = pmsm::speed_pole_locus(s, grid, model);
          if (auto note = no_load_note(s)) ctx.warn(*note);
          write_locus_json(ctx, grid, grid_rpm, locus);
        });
    add_speed_sweep_options(cmd, *o);
    add_pmsm_mismatch_option(cmd, *mismatch, kMismatchEffect);
  }

  // ---- stability ----
  {
    auto o = std::make_shared<PmsmOptions>();
    o->points = 2001;
    auto mismatch = std::make_shared<PmsmMismatchOption>();
    CLI::App& cmd = cli.add_command(
        group, "stability", "unstable and marginal speed intervals of (38) or (39)", Output::json,
        [o, mismatch](Context& ctx) {
          if (mismatch->given()) {
            mismatched_stability(ctx, *o, *mismatch);
            return;
          }
          const SpeedSweep sweep = read_speed_sweep(ctx, *o, "--points");
          const PmsmOptions& opt = sweep.opt;
          const AnalysisSetup& s = sweep.setup;
          const pmsm::SweepModel model = sweep.model;
          const core::StabilityReport r =
              pmsm::unstable_speed_intervals(s, sweep.speed_min, sweep.speed_max,
                                             static_cast<int>(opt.points), stability_options(ctx), model);
          RangeGuard guard;
          const GuardedIntervals g = guard_intervals(r, s, model, sweep.speed_min, sweep.speed_max,
                                                     static_cast<int>(opt.points), guard);
          const std::vector<core::Interval>&unstable = g.unstable, &undetermined = g.undetermined;
          Json doc;
          doc["unstable"] = intervals_json(unstable);
          doc["marginal"] = intervals_json(r.marginal);
          if (!undetermined.empty()) doc["undetermined"] = intervals_json(undetermined);
          doc["max_real_part"] = r.max_real_part;
          doc["speed_pu_at_max"] = r.parameter_at_max;
          if (auto note = no_load_note(s)) {
            doc["note"] = *note;
            ctx.warn(*note);
          }
          ctx.write(doc);
          if (!undetermined.empty())
            ctx.warn(guard.warning(fmt::format("pmsm stability: {} of {} unstable speed intervals are",
                                               undetermined.size(), r.unstable.size()),
                                   ctx.inputs()));
        });
    add_speed_sweep_options(cmd, *o);
    add_pmsm_mismatch_option(cmd, *mismatch,
                             "the intervals of motor + observer linearized at their equilibrium, with the "
                             "grid speeds that have none (\"no_equilibrium\")");
  }

  // ---- map ----
  {
    auto o = std::make_shared<PmsmOptions>();
    o->points = 101;
    struct Currents {
      double min = 0.0, max = 1.5;
      long points = 16;
      std::vector<CLI::Option*> options;  // --current-min, --current-max, --current-points
    };
    auto c = std::make_shared<Currents>();
    auto mismatch = std::make_shared<PmsmMismatchOption>();
    auto vary = std::make_shared<std::string>();
    auto vary_opt = std::make_shared<CLI::Option*>(nullptr);
    auto shard = std::make_shared<Shard>();
    CLI::App& cmd = cli.add_command(
        group, "map", "spectral abscissa of (38) or (39) over a speed x current grid", Output::data,
        [o, c, mismatch, vary, vary_opt, shard](Context& ctx) {
          if ((*vary_opt)->count() == 0 && c->options.back()->count() > 0)
            throw InputError("--current = " + c->options.back()->results().front() +
                             ": only with --vary (the map's current axis is --current-min .. --current-max)");
          if (mismatch->given() || (*vary_opt)->count() > 0) {
            std::vector<double> currents;
            if ((*vary_opt)->count() > 0) {
              for (const CLI::Option* given : c->options)
                if (given->get_name() != "--current" && given->count() > 0)
                  throw InputError(given->get_name() +
                                   ": not with --vary (the map is speed x relative error at "
                                   "--current)");
            } else {
              require_grid("--current-min", c->min, "--current-max", c->max, "--current-points", c->points);
              if (c->min < 0)
                throw InputError(fmt::format("--current-min = {}: must be >= 0 (p.u.)", c->min));
              require_current_in_range("--current-max", c->max);
              currents = core::linspace(c->min, c->max, static_cast<int>(c->points));
            }
            mismatched_map(ctx, *o, *mismatch, (*vary_opt)->count() > 0 ? *vary : std::string(), currents,
                           *shard);
            return;
          }
          const SpeedSweep sweep = read_speed_sweep(ctx, *o, "--speed-points");
          const PmsmOptions& opt = sweep.opt;
          const AnalysisSetup& s = sweep.setup;
          const pmsm::SweepModel model = sweep.model;
          require_grid("--current-min", c->min, "--current-max", c->max, "--current-points", c->points);
          if (c->min < 0) throw InputError(fmt::format("--current-min = {}: must be >= 0 (p.u.)", c->min));
          require_current_in_range("--current-max", c->max);
          require_grid_product("--speed-points", opt.points, "--current-points", c->points);
          const auto all_speeds = sweep.grid_pu();
          const auto currents = core::linspace(c->min, c->max, static_cast<int>(c->points));
          const core::StabilityMapOptions mo = stability_map_options(ctx.config());  // analysis.* keys
          shard->resolve(ctx, {{"speed_pu", all_speeds.size()}, {"current_pu", currents.size()}});
          ctx.progress() << "pmsm map: " << shard->end() - shard->begin() << " operating points\n";
          // the speed rows the shard's points touch (all of them without --shard), in chunks for
          // the progress; speeds[i] is the grid's row first_row + i
          const std::size_t first_row = shard->begin() / currents.size();
          const std::vector<double> speeds(all_speeds.begin() + static_cast<std::ptrdiff_t>(first_row),
                                           all_speeds.begin() +
                                               static_cast<std::ptrdiff_t>(
                                                   (shard->end() - 1) / currents.size() + 1));
          core::StabilityMap map =
              map_in_parts(ctx, "pmsm map", speeds.size(), currents.size(),
                           [&](std::size_t lo, std::size_t hi) {
                             return pmsm::speed_current_map(
                                 s,
                                 std::vector<double>(speeds.begin() + static_cast<std::ptrdiff_t>(lo),
                                                     speeds.begin() + static_cast<std::ptrdiff_t>(hi)),
                                 currents, mo, model);
                           });
          // Range guard (see RangeGuard) on the unstable points.
          RangeGuard guard;
          for (std::size_t j = 0; j < currents.size(); ++j) {
            std::optional<core::MatrixBuilder> A_of;
            for (std::size_t i = 0; i < speeds.size(); ++i) {
              core::Verdict& v = map.verdict[i * currents.size() + j];
              if (v != core::Verdict::unstable || !shard->contains((first_row + i) * currents.size() + j))
                continue;
              if (!A_of) {
                AnalysisSetup at = s;
                at.current_pu = currents[j];
                A_of = pmsm::speed_builder(at, model);
              }
              if (!guard.resolved((*A_of)(speeds[i]))) v = core::Verdict::undetermined;
            }
          }
          const auto warn_undetermined = [&] {
            if (guard.undetermined > 0)
              ctx.warn(guard.warning(fmt::format("pmsm map: {} of {} unstable points are", guard.undetermined,
                                                 guard.checked),
                                     ctx.inputs()));
          };
          if (s.loop == Loop::resistance && c->min == 0.0)
            ctx.warn(
                "R_s is unobservable at no load: the current_pu = 0 column of (39) has a zero eigenvalue");
          if (ctx.format() != io::Format::json) {
            io::Table columns;
            columns.add_double_column("speed_pu")
                .add_double_column("current_pu")
                .add_double_column("max_real_part")
                .add_string_column("verdict");
            const auto out = shard->stream(ctx, columns);
            for (std::size_t i = 0; i < speeds.size(); ++i)
              for (std::size_t j = 0; j < currents.size(); ++j)
                if (shard->contains((first_row + i) * currents.size() + j))
                  out->add_row(
                      {speeds[i], currents[j], map.max_real_part(i, j), core::to_string(map.at(i, j))});
            out->finish();
            warn_undetermined();
            return;
          }
          Json doc;
          doc["speed_pu"] = speeds;
          doc["current_pu"] = currents;
          Json mr = Json::array(), vd = Json::array();
          for (std::size_t i = 0; i < speeds.size(); ++i) {
            Json r = Json::array(), v = Json::array();
            for (std::size_t j = 0; j < currents.size(); ++j) {
              r.push_back(map.max_real_part(i, j));
              v.push_back(core::to_string(map.at(i, j)));
            }
            mr.push_back(r);
            vd.push_back(v);
          }
          doc["max_real_part"] = mr;
          doc["verdict"] = vd;
          ctx.write(doc);
          warn_undetermined();
        });
    add_loop_option(cmd, *o);
    add_model_option(cmd, *o);
    add_speed_range_options(cmd, *o, "--speed-points");
    c->options.push_back(
        cmd.add_option("--current-min", c->min, "lowest current magnitude (p.u. of I_B, >= 0)")
            ->check(finite_number())
            ->capture_default_str());
    c->options.push_back(cmd.add_option("--current-max", c->max, "highest current magnitude (p.u. of I_B)")
                             ->check(finite_number())
                             ->capture_default_str());
    c->options.push_back(cmd.add_option("--current-points", c->points, "number of current grid points (>= 2)")
                             ->capture_default_str());
    add_pmsm_mismatch_option(cmd, *mismatch, kMismatchEffect);
    *vary_opt = cmd.add_option(
        "--vary", *vary,
        "KEY=LO:HI:N: the second axis of the map is N relative errors LO..HI of the observer's "
        "KEY (as --mismatch) at the current --current, instead of the current");
    (*vary_opt)->type_name("KEY=LO:HI:N");
    c->options.push_back(
        cmd.add_option("--current", o->current,
                       "with --vary: the current magnitude on the MTPA locus (p.u. of I_B, >= 0)")
            ->check(finite_number())
            ->capture_default_str());
    cmd.add_option("--torque-sign", o->torque_sign, "sign of the electromagnetic torque: 1 or -1")
        ->check(CLI::IsMember({1, -1}))
        ->capture_default_str();
    shard->add_option(cmd);
  }

  // ---- bandwidth ----
  {
    auto o = std::make_shared<PmsmOptions>();
    auto speed_option = std::make_shared<SpeedOption>();
    CLI::App& cmd =
        cli.add_command(group, "bandwidth",
                        "quasi-steady bandwidths (27), (32) beside the eigenvalues of (38), (39)",
                        Output::json, [o, speed_option](Context& ctx) {
                          const GivenSpeed given = speed_option->required();
                          PmsmOptions opt = *o;
                          opt.loop = "flux";
                          AnalysisSetup s = read_setup(ctx, opt);
                          const double speed_pu = given.in(SpeedUnit::pu, SpeedConversion::of(s.motor));
                          const pmsm::ClosedLoopBuilder flux(s);
                          const pmsm::ErrorDynamicsModel m = flux.model(speed_pu);
                          const pmsm::QuasiSteadyBandwidths q = pmsm::quasi_steady_bandwidths(m);
                          const double wB = flux.base().omega_B;
                          Json doc;
                          doc["speed_pu"] = speed_pu;
                          doc["current_pu"] = s.current_pu;
                          doc["omega_B"] = wB;
                          Json f;
                          f["alpha_psi0"] = q.alpha_psi0;
                          f["alpha_psi0_pu"] = q.alpha_psi0 / wB;
                          f["alpha_psi0_dc"] = q.alpha_psi0_dc ? Json(*q.alpha_psi0_dc) : Json(nullptr);
                          f["eigenvalues"] = eigen_json(sorted_eigenvalues(flux.flux(speed_pu)));
                          doc["flux"] = f;
                          Json r;
                          if (s.motor.salient()) {
                            s.loop = Loop::resistance;
                            const pmsm::ClosedLoopBuilder res(s);
                            r["alpha_R0"] = q.alpha_R0;
                            r["alpha_R0_pu"] = q.alpha_R0 / wB;
                            r["alpha_R0_dc"] = q.alpha_R0_dc ? Json(*q.alpha_R0_dc) : Json(nullptr);
                            r["eigenvalues"] = eigen_json(sorted_eigenvalues(res.resistance(speed_pu)));
                            if (auto note = no_load_note(s)) {
                              r["note"] = *note;
                              ctx.warn(*note);
                            }
                          } else {
                            r["note"] = "non-salient motor (L_d = L_q): K_eps = 0, no HF-injection loop (39)";
                          }
                          doc["resistance"] = r;
                          ctx.write(doc);
                        });
    speed_option->add_options(cmd, "speed", "required, in one of the three forms", "--speed", SpeedUnit::pu);
    add_operating_point_options(cmd, *o);
  }

  register_pmsm_loop_commands(cli, group);  // bode, margins
  register_pmsm_robust_command(cli, group);

  // ---- report ----
  cli.add_report_section("PMSM (paper 001)", [](Context& ctx, std::ostream& out) {
    PmsmOptions o;
    AnalysisSetup s = read_setup(ctx, o);
    out << "  motor: " << pmsm::motor_identity(ctx.config()) << "\n";
    const core::StabilityOptions opt = stability_options(ctx);
    // The range guard (RangeGuard) on the unstable intervals, as in `pmsm stability`.
    RangeGuard guard;
    int undetermined = 0, unstable_intervals = 0;
    const auto undetermined_text = [](const GuardedIntervals& g) {
      return g.undetermined.empty() ? std::string() : "; undetermined " + intervals_text(g.undetermined, 6);
    };
    for (auto sched : {pmsm::PsiSchedule::constant, pmsm::PsiSchedule::scheduled}) {
      s.tuning.psi_schedule = sched;
      const auto r = pmsm::unstable_speed_intervals(s, -1.0, 1.0, 2001, opt);
      const GuardedIntervals g = guard_intervals(r, s, pmsm::SweepModel::closed_loop, -1.0, 1.0, 2001, guard);
      undetermined += static_cast<int>(g.undetermined.size());
      unstable_intervals += static_cast<int>(r.unstable.size());
      out << "  (38) k_psi " << pmsm::to_string(sched) << ", current " << s.current_pu
          << " p.u.: unstable speeds (p.u.) " << intervals_text(g.unstable, 6) << "; marginal "
          << intervals_text(r.marginal, 6) << undetermined_text(g) << "\n";
    }
    if (s.motor.salient()) {
      s.loop = Loop::resistance;
      const double wd = s.tuning.omega_delta_pu;
      const auto r = pmsm::unstable_speed_intervals(s, -wd, wd, 1001, opt);
      const GuardedIntervals g = guard_intervals(r, s, pmsm::SweepModel::closed_loop, -wd, wd, 1001, guard);
      undetermined += static_cast<int>(g.undetermined.size());
      unstable_intervals += static_cast<int>(r.unstable.size());
      const pmsm::ClosedLoopBuilder b(s);
      const int lost = pmsm::zero_eigenvalue_count(b(wd));
      out << "  (39) on [" << -wd << ", " << wd
          << "] p.u.: " << (g.unstable.empty() ? "stable" : "UNSTABLE on " + intervals_text(g.unstable, 6))
          << (r.marginal.empty() ? "" : "; marginal " + intervals_text(r.marginal, 6)) << undetermined_text(g)
          << "; order at |w| = omega_Delta: " << 6 - lost << " of 6\n";
    } else {
      out << "  (39): not applicable to a non-salient motor (K_eps = 0)\n";
    }
    if (undetermined > 0)
      ctx.warn(guard.warning(fmt::format("report (PMSM): {} of {} unstable speed intervals are", undetermined,
                                         unstable_intervals),
                             ctx.inputs()));
  });
}

}  // namespace obstab::cli
