// `obstab im gains|poles|bode|critical|map` and the IM section of `obstab report` (paper 002).
// Column and key names are part of the public interface (docs/cli.md, "obstab im").
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "cli.hpp"
#include "im_options.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/im/motor.hpp"
#include "obstab/im/nonlinear.hpp"
#include "obstab/im/observer_gains.hpp"
#include "obstab/im/transfer.hpp"
#include "range_guard.hpp"
#include "shard.hpp"
#include "speeds.hpp"

namespace obstab::cli {

void add_method_options(CLI::App& cmd, MethodOptions& m) {
  m.method_opt = cmd.add_option("--method", m.method,
                                "observer gains: conventional (12), proposed (21)-(22) or poles (15)-(17) "
                                "(default: im.observer.method)")
                     ->check(one_of({"conventional", "proposed", "poles"}));
  m.k_opt = cmd.add_option("--k", m.k,
                           "conventional: observer poles = k x motor poles, > 0 (default: im.observer.k)")
                ->check(finite_number());
  m.zeta_opt = cmd.add_option("--zeta", m.zeta, "proposed: damping, > 0 (default: im.observer.zeta)")
                   ->check(finite_number());
  m.wn_min_opt =
      cmd.add_option("--wn-min", m.wn_min,
                     "proposed: minimum natural frequency (rad/s), > 0 (default: im.observer.wn_min)")
          ->check(finite_number());
}

im::ObserverOptions observer_from(Context& ctx, const MethodOptions& m) {
  im::ObserverOptions o = im::read_observer(ctx.config());
  if (m.method_opt->count()) o.method = im::parse_observer_method(m.method, "--method");
  if (m.k_opt->count()) {
    require_positive("--k", m.k);
    o.k = m.k;
  }
  if (m.zeta_opt->count()) {
    require_positive("--zeta", m.zeta);
    o.zeta = m.zeta;
  }
  if (m.wn_min_opt->count()) {
    require_positive("--wn-min", m.wn_min);
    o.wn_min = m.wn_min;
  }
  throw_if_invalid(o.validate());
  const std::string w = o.warnings();
  if (!w.empty()) ctx.warn(w);
  // Options of another method do nothing: say so rather than accept them silently.
  const std::string method = im::to_string(o.method);
  if (m.k_opt->count() && o.method != im::ObserverMethod::conventional)
    ctx.warn("--k applies to --method conventional; ignored with method " + method);
  if (m.zeta_opt->count() && o.method != im::ObserverMethod::proposed)
    ctx.warn("--zeta applies to --method proposed; ignored with method " + method);
  if (m.wn_min_opt->count() && o.method != im::ObserverMethod::proposed)
    ctx.warn("--wn-min applies to --method proposed; ignored with method " + method);
  return o;
}

const MismatchSpec& im_mismatch_spec() {
  static const MismatchSpec spec{"im",
                                 {"im.R_s", "im.R_r", "im.L_m", "im.L_sigma", "im.L_s", "im.L_r"},
                                 {{"im.L_sigma", {"im.L_s", "im.L_r"}}}};
  return spec;
}

const std::vector<MismatchKey<im::MotorParameters>>& im_mismatch_keys() {
  using P = im::MotorParameters;
  static const std::vector<MismatchKey<P>> keys = {
      {"im.R_s", [](P& o, const P& m, double r) { o.R_s = (1.0 + r) * m.R_s; }},
      {"im.R_r", [](P& o, const P& m, double r) { o.R_r = (1.0 + r) * m.R_r; }},
      {"im.L_m",
       [](P& o, const P& m, double r) {  // the leakage inductances L_s - L_m, L_r - L_m kept
         o.L_m = (1.0 + r) * m.L_m;
         o.L_s = m.L_s - m.L_m + o.L_m;
         o.L_r = m.L_r - m.L_m + o.L_m;
       }},
      {"im.L_sigma",
       [](P& o, const P& m, double r) {
         // sigma L_s = L_s - L_m^2 / L_r = t with L_s = k L_r (k kept): k L_r^2 - t L_r - L_m^2 = 0
         const double t = (1.0 + r) * m.L_sigma(), k = o.L_s / o.L_r;
         o.L_r = (t + std::sqrt(t * t + 4.0 * k * o.L_m * o.L_m)) / (2.0 * k);
         o.L_s = k * o.L_r;
       }},
      {"im.L_s", [](P& o, const P& m, double r) { o.L_s = (1.0 + r) * m.L_s; }},
      {"im.L_r", [](P& o, const P& m, double r) { o.L_r = (1.0 + r) * m.L_r; }},
  };
  return keys;
}

im::MotorParameters im_observer_parameters(const im::MotorParameters& motor, const Mismatch& m,
                                           const std::string& option) {
  const im::MotorParameters o = apply_mismatch(motor, m, im_mismatch_keys());
  const std::string why = o.validate();
  if (!why.empty()) throw InputError(option + ": " + m.text() + ": gives the observer's " + why);
  return o;
}

void add_mismatch_option(CLI::App& cmd, MismatchOption& m) {
  m.opt =
      cmd.add_option("--mismatch", m.typed,
                     "KEY=REL (repeatable): the observer's parameter is (1 + REL) x the motor's, REL > -1; "
                     "KEY one of " +
                         im_mismatch_spec().key_list() +
                         " (im.L_m keeps the leakage inductances, im.L_sigma keeps L_m and L_s/L_r); "
                         "analyses the loop linearized at its equilibrium")
          ->type_name("KEY=REL")
          ->expected(1)
          ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
          ->allow_extra_args(false);
}

im::NewtonOptions loop_newton_options() {
  im::NewtonOptions n;
  n.continuation_steps = kContinuationSteps;
  return n;
}

LoopPoint evaluate_loop(const im::ClosedLoopModel& point, const im::MotorParameters& observer,
                        double marginal_tolerance) {
  LoopPoint p;
  try {
    p.lin = im::linearize_loop(point, observer, loop_newton_options());
  } catch (const InputError& e) {  // the exact observer has no isolated equilibrium (omega_e = 0)
    p.why = e.what();
    return p;
  } catch (const std::exception& e) {  // the continuation lost the equilibrium (or the first solve failed)
    p.why = e.what();
    if (p.why.find("the equilibrium is lost") != std::string::npos)
      p.equilibrium = LoopPoint::Equilibrium::lost;
    return p;
  }
  p.equilibrium = LoopPoint::Equilibrium::found;
  const Eigen::Matrix<double, 5, 5> A = p.lin.error.A;
  if (!A.allFinite()) {
    p.why = "non-finite linearization";
    return p;
  }
  const Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(A, false);
  if (es.info() != Eigen::Success) {
    p.why = "eigenvalues did not converge";
    return p;
  }
  p.verdict = core::classify_values(es.eigenvalues(), marginal_tolerance);
  p.determined = true;
  return p;
}

Json equilibrium_json(const im::LoopLinearization& lin, const im::MotorParameters& motor) {
  const double w_r = lin.u0(2), dw = lin.omega_r_est - w_r;
  const Eigen::Vector4d e = lin.x0.segment<4>(4) - lin.x0.head<4>();
  const double lhd = lin.x0(6), lhq = lin.x0(7);
  return Json{{"omega_r", w_r + 0.0},
              {"omega_r_est", lin.omega_r_est + 0.0},
              {"speed_error_rad_s", dw + 0.0},
              {"speed_error_rpm", motor.electrical_to_rpm(dw) + 0.0},
              {"current_error_d", e(0) + 0.0},
              {"current_error_q", e(1) + 0.0},
              {"flux_error_d", e(2) + 0.0},
              {"flux_error_q", e(3) + 0.0},
              {"flux_magnitude_error", std::hypot(lhd, lhq) - std::hypot(lin.x0(2), lin.x0(3)) + 0.0},
              {"flux_angle_error_rad", std::atan2(lhq, lhd) + 0.0},
              {"newton_iterations", lin.newton_iterations}};
}

Json mismatch_json(const Mismatch& m) {
  Json j = Json::object();
  for (const auto& [key, rel] : m.entries) j[key] = rel + 0.0;
  return j;
}

namespace {

using cd = std::complex<double>;

// The observer poles of the computed gains must be the poles the method asked for: when the
// requested poles are so far from the motor's that the gains lose the digits that place them
// (e.g. im.observer.pole1 = -1e300), the result is a failed computation (exit 1), not a number.
// Each placed pole must lie within 1e-6 |r| (at least 1e-6 rad/s) of its nearest requested pole r.
void require_placed_poles(const std::array<cd, 4>& placed, const std::array<cd, 4>& requested) {
  const auto text = [](cd z) {
    return format_value(z.real()) + (z.imag() < 0 ? " - " : " + ") + format_value(std::abs(z.imag())) + "j";
  };
  for (const cd p : placed) {
    cd nearest = requested[0];
    for (const cd r : requested)
      if (std::abs(p - r) < std::abs(p - nearest)) nearest = r;
    if (!(std::abs(p - nearest) <= 1e-6 * std::max(std::abs(nearest), 1.0)))
      throw std::runtime_error(
          fmt::format("im gains: an observer pole of the computed gains is {}, the nearest requested {}: the "
                      "gains lost the "
                      "precision that places the poles (requested poles too far from the motor's?)",
                      text(p), text(nearest)));
  }
}

Json complex_list(const std::array<cd, 4>& v) {
  Json a = Json::array();
  for (const cd& z : v) a.push_back(Json{{"re", z.real() + 0.0}, {"im", z.imag() + 0.0}});  // + 0.0: no -0
  return a;
}

Json finite_or_null(double v) { return std::isfinite(v) ? Json(v + 0.0) : Json(nullptr); }

// The range guard (RangeGuard) on the unstable points of an IM map: their verdict becomes
// undetermined where the closed-loop matrix (6)+(8) is beyond what double precision resolves.
RangeGuard guard_map(core::StabilityMap& map, const im::MotorParameters& motor, im::ClosedLoopModel model) {
  RangeGuard guard;
  for (std::size_t i = 0; i < map.p1.size(); ++i) {
    model.omega_r = motor.rpm_to_electrical(map.p1[i]);
    for (std::size_t j = 0; j < map.p2.size(); ++j) {
      core::Verdict& v = map.verdict[i * map.p2.size() + j];
      if (v != core::Verdict::unstable) continue;
      model.omega_slip = map.p2[j];
      if (!guard.resolved(im::closed_loop_matrix(model))) v = core::Verdict::undetermined;
    }
  }
  return guard;
}

// The rows [first_row, end_row) of im::stability_map (the same points, each verdict computed as
// there), in parts with progress for a long run (map_in_parts).
core::StabilityMap im_map_rows(const Context& ctx, const im::ClosedLoopModel& base,
                               const im::MapOptions& grid, std::size_t first_row, std::size_t end_row) {
  throw_if_invalid(grid.validate());
  throw_if_invalid(base.validate());
  const std::vector<double> speeds =
      core::linspace(grid.speed_rpm_min, grid.speed_rpm_max, grid.speed_points);
  const std::vector<double> slips = core::linspace(grid.slip_min, grid.slip_max, grid.slip_points);
  core::StabilityMapOptions options;
  options.marginal_tolerance = grid.marginal_tolerance;
  options.threads = grid.threads;
  return map_in_parts(ctx, "im map", end_row - first_row, slips.size(), [&](std::size_t lo, std::size_t hi) {
    return core::stability_map_verdicts(
        [&](double speed_rpm, double slip) {
          im::ClosedLoopModel model = base;
          model.omega_r = base.motor.rpm_to_electrical(speed_rpm);
          model.omega_slip = slip;
          return im::closed_loop_spectrum_verdict(model, grid.marginal_tolerance);
        },
        std::vector<double>(speeds.begin() + static_cast<std::ptrdiff_t>(first_row + lo),
                            speeds.begin() + static_cast<std::ptrdiff_t>(first_row + hi)),
        slips, options);
  });
}

// The map's `stable` column: 1 stable, 0 not stable (unstable or marginal), -1 undetermined.
int stable_column(core::Verdict v) {
  return v == core::Verdict::stable ? 1 : v == core::Verdict::undetermined ? -1 : 0;
}

io::Table bode_table(const core::FrequencyResponse& fr, const std::vector<double>& w) {
  io::Table t;
  t.add_double_column("w_rad_s").add_double_column("re").add_double_column("im");
  t.add_double_column("mag_db").add_double_column("phase_deg");
  for (std::size_t i = 0; i < w.size(); ++i)
    t.add_row({fr.w[i], fr.value[i].real(), fr.value[i].imag(), fr.mag_db[i], fr.phase_deg[i]});
  return t;
}

void add_loop_json(Json& doc, const im::SpeedLoopAnalysis& a) {
  doc["margins"] = Json{{"gain_margin_db", finite_or_null(a.margins.gain_margin_db)},
                        {"phase_crossover_w", finite_or_null(a.margins.phase_crossover_w)},
                        {"phase_margin_deg", finite_or_null(a.margins.phase_margin_deg)},
                        {"gain_crossover_w", finite_or_null(a.margins.gain_crossover_w)}};
  Json poles = Json::array();
  for (const cd& p : a.closed_loop_poles) poles.push_back(Json{{"re", p.real()}, {"im", p.imag()}});
  doc["closed_loop_poles"] = poles;
  doc["closed_loop_stable"] = a.closed_loop_stable;
}

// The speed loop (10) of a linearization with a mismatched observer, broken at the speed estimate
// the observer uses: states e (4) and omega_I, input v = omega_r - omega_r_est as the observer sees
// it, output the deviation of omega_r_est = K_P eps + omega_I, eps = lambda_d_est e_iq -
// lambda_q_est e_id with the gradient r = d eps / d e at the equilibrium (e_i(0) != 0 with a
// mismatch). L(s) = C (sI - A)^-1 B; closing v = -y gives lin.error.A.
im::SpeedLoopAnalysis linearized_speed_loop(const im::LoopLinearization& lin, const std::vector<double>& w,
                                            double marginal_tolerance) {
  const double flux = lin.x0(2);  // |lambda_r|: the motor's rotor flux along the d axis
  const double KP = lin.model.observer.speed.K_P, KI = lin.model.observer.speed.K_I;
  const Eigen::Vector4d e0 = lin.x0.segment<4>(4) - lin.x0.head<4>();
  Eigen::Matrix<double, 1, 4> r;  // d eps / d e at fixed motor states
  r << -lin.x0(7), lin.x0(6), e0(1), -e0(0);
  Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Zero();
  A.topLeftCorner<4, 4>() = lin.observer_error.A;
  A.block<1, 4>(4, 0) = KI * r;
  Eigen::Matrix<double, 5, 1> B = Eigen::Matrix<double, 5, 1>::Zero();
  B.head<4>() = lin.observer_error.B.col(0) * flux;
  Eigen::Matrix<double, 1, 5> C;
  C << KP * r, 1.0;
  const auto L = [&](double wi) -> cd {
    const Eigen::Matrix<cd, 5, 5> M = cd(0.0, wi) * Eigen::Matrix<cd, 5, 5>::Identity() - A.cast<cd>();
    const Eigen::Matrix<cd, 5, 1> x = M.partialPivLu().solve(B.cast<cd>());
    return (C.cast<cd>() * x)(0);
  };
  im::SpeedLoopAnalysis a;
  std::vector<cd> value(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) value[i] = L(w[i]);
  a.loop = core::make_frequency_response(w, std::move(value));
  a.margins = core::margins(L, w.front(), w.back(), std::max<int>(2000, static_cast<int>(w.size())));
  const Eigen::Matrix<double, 5, 5> Acl = lin.error.A;
  const Eigen::EigenSolver<Eigen::Matrix<double, 5, 5>> es(Acl, false);
  for (Eigen::Index i = 0; i < 5; ++i) a.closed_loop_poles.push_back(es.eigenvalues()(i));
  std::sort(a.closed_loop_poles.begin(), a.closed_loop_poles.end(),
            [](cd x, cd y) { return x.real() < y.real() || (x.real() == y.real() && x.imag() < y.imag()); });
  const cd* worst = &a.closed_loop_poles.front();
  for (const cd& p : a.closed_loop_poles)
    if (p.real() > worst->real()) worst = &p;
  a.closed_loop_stable = worst->real() < -marginal_tolerance * std::max(1.0, std::abs(*worst));
  return a;
}

// A stability map of motor + mismatched observer through im::linearize_loop: speed x slip with
// the errors of --mismatch, or speed x the relative error of one key (--vary) at one slip.
struct MismatchMap {
  Mismatch mismatch;
  std::optional<MismatchAxis> axis;
  std::vector<double> speeds_rpm, slips;
  im::ClosedLoopModel model;  // motor, observer gains, speed loop, rotor flux
};

void run_mismatch_map(Context& ctx, const MismatchMap& mm, Shard& shard) {
  const im::MotorParameters& motor = mm.model.motor;
  const std::vector<double> rels =
      mm.axis ? core::linspace(mm.axis->lo, mm.axis->hi, static_cast<int>(mm.axis->points))
              : std::vector<double>{0.0};
  const std::vector<double>& second = mm.axis ? rels : mm.slips;
  const core::StabilityMapOptions mo = stability_map_options(ctx.config());
  const std::size_t n1 = mm.speeds_rpm.size(), n2 = second.size();
  shard.resolve(ctx, {{"speed_rpm", n1}, {mm.axis ? "mismatch" : "slip", n2}});
  Progress progress(ctx, "im map", shard.end() - shard.begin());
  ctx.progress() << "im map: " << shard.end() - shard.begin()
                 << " points (motor + observer linearized at their equilibrium)\n";
  // The observer's parameters of each column (an invalid observer: InputError naming the value).
  std::vector<im::MotorParameters> observers;
  for (std::size_t j = 0; j < n2; ++j) {
    Mismatch m = mm.mismatch;
    if (mm.axis) m.set(mm.axis->key, rels[j], mm.axis->key + "=" + format_value(rels[j]));
    observers.push_back(im_observer_parameters(motor, m, mm.axis ? "--vary" : "--mismatch"));
  }
  std::vector<LoopPoint> points(n1 * n2);
  const auto row = [&](std::size_t i) {
    im::ClosedLoopModel point = mm.model;
    point.omega_r = motor.rpm_to_electrical(mm.speeds_rpm[i]);
    for (std::size_t j = 0; j < n2; ++j) {
      point.omega_slip = mm.axis ? mm.slips[0] : second[j];
      if (!shard.contains(i * n2 + j)) continue;
      points[i * n2 + j] = evaluate_loop(point, observers[j], mo.marginal_tolerance);
      progress.advance();
    }
  };
  const unsigned threads =
      mo.threads > 0 ? static_cast<unsigned>(mo.threads) : std::max(1u, std::thread::hardware_concurrency());
  if (threads <= 1 || n1 < 2) {
    for (std::size_t i = 0; i < n1; ++i) row(i);
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < std::min<std::size_t>(threads, n1); ++t)
      pool.emplace_back([&] {
        for (std::size_t i = next++; i < n1; i = next++) row(i);
      });
    for (std::thread& t : pool) t.join();
  }
  int unstable = 0, undetermined = 0, lost = 0;
  for (std::size_t k = shard.begin(); k < shard.end(); ++k) {
    const LoopPoint& p = points[k];
    if (p.equilibrium == LoopPoint::Equilibrium::lost)
      ++lost;
    else if (!p.determined)
      ++undetermined;
    else if (p.verdict.verdict != core::Verdict::stable)
      ++unstable;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  io::Table t;
  t.add_double_column("speed_rpm");
  if (mm.axis) t.add_double_column("mismatch");
  t.add_double_column("slip").add_double_column("omega_e");
  t.add_double_column("max_real_part", true).add_int_column("stable");
  t.add_double_column("speed_error_rad_s", true).add_double_column("speed_error_rpm", true);
  t.add_int_column("equilibrium");
  const auto rows = [&](io::RowSink& sink) {
    for (std::size_t i = 0; i < n1; ++i) {
      const double w_r = motor.rpm_to_electrical(mm.speeds_rpm[i]);
      for (std::size_t j = 0; j < n2; ++j) {
        if (!shard.contains(i * n2 + j)) continue;
        const LoopPoint& p = points[i * n2 + j];
        const double slip = mm.axis ? mm.slips[0] : second[j];
        const double alpha = p.determined ? p.verdict.max_real_part : nan;
        const double dw = p.determined ? p.lin.omega_r_est - w_r : nan;
        const long lost_here = p.equilibrium == LoopPoint::Equilibrium::lost;
        const long stable = p.determined ? stable_column(p.verdict.verdict) : lost_here ? 0 : -1;
        const double dw_rpm = p.determined ? motor.electrical_to_rpm(dw) + 0.0 : nan;
        const long eq = p.determined ? 1 : lost_here ? 0 : -1;
        if (mm.axis)
          sink.add_row({mm.speeds_rpm[i], rels[j], slip, w_r + slip, alpha, stable, dw + 0.0, dw_rpm, eq});
        else
          sink.add_row({mm.speeds_rpm[i], slip, w_r + slip, alpha, stable, dw + 0.0, dw_rpm, eq});
      }
    }
  };
  ctx.progress() << "im map: " << unstable + lost << " of " << shard.end() - shard.begin()
                 << " points not stable (" << lost << " of them with the equilibrium lost), " << undetermined
                 << " undetermined\n";
  if (ctx.format() != io::Format::json) {
    const auto out = shard.stream(ctx, t);
    rows(*out);
    out->finish();
  } else {
    rows(t);
    Json doc = obstab::cli::to_json(t);
    doc["summary"] = Json{{"unstable_points", unstable + lost},
                          {"lost_equilibrium_points", lost},
                          {"total_points", static_cast<int>(points.size())},
                          {"undetermined_points", undetermined}};
    if (mm.axis)
      doc["vary"] =
          Json{{"key", mm.axis->key},       {"lo", mm.axis->lo},   {"hi", mm.axis->hi},
               {"points", mm.axis->points}, {"slip", mm.slips[0]}, {"fixed", mismatch_json(mm.mismatch)}};
    else
      doc["mismatch"] = mismatch_json(mm.mismatch);
    ctx.write(doc);
  }
  if (undetermined > 0)
    ctx.warn(fmt::format(
        "im map: {} of {} points have no isolated equilibrium of the exact observer (omega_e "
        "= 0) or Newton's method did not converge for it: written as stable = -1 with empty values",
        undetermined, shard.end() - shard.begin()));
}

std::string fmt_interval(double lo, double hi) { return fmt::format("({:.4f}, {:.4f})", lo, hi); }

}  // namespace

// The speed range of poles, critical and map: --speed-rpm-min/-max or --speed-pu-min/-max, by
// default minus to plus the motor's synchronous speed 60 f_N / (poles / 2) (-1800..1800 r/min for
// the paper's motor; the default in r/min, so that its grid is the paper's r/min exactly).
void add_speed_range_options(CLI::App& cmd, SpeedRange& speeds) {
  speeds.add_options(cmd, "lowest speed", "highest speed",
                     "default minus the synchronous speed, -1800 r/min for the paper's motor",
                     "default the synchronous speed, 1800 r/min for the paper's motor");
}
SpeedRange::Resolved resolve_speed_range(const SpeedRange& speeds, const SpeedConversion& c,
                                         const std::string& points_option, long points) {
  const SpeedRange::Resolved r = speeds.resolve(c, -c.rpm_per_pu(), c.rpm_per_pu(), SpeedUnit::rpm);
  require_grid(r.min.option, r.min.value, r.max.option, r.max.value, points_option, points);
  return r;
}

void register_im_commands(Cli& cli) {
  im::register_config(cli.schema());
  CLI::App& group = cli.add_group("im", "induction-motor speed-adaptive full-order observer (paper 002)");

  // ------------------------------------------------------------------ gains
  {
    struct Opts {
      MethodOptions m;
      SpeedOption speed;
      MismatchOption mismatch;
      double slip = 0.0;
      CLI::Option* slip_opt = nullptr;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "gains", "observer gains h1..h4, observer and motor poles, critical frequency at one speed",
        Output::json, [o](Context& ctx) {
          const im::MotorParameters motor = im::read_motor(ctx.config());
          const Mismatch mm = parse_mismatch("--mismatch", o->mismatch.typed, im_mismatch_spec());
          const im::MotorParameters op = im_observer_parameters(motor, mm);  // the observer's copy
          require_finite("--slip", o->slip);
          const im::ObserverOptions obs = observer_from(ctx, o->m);
          const double rpm = o->speed.resolve(motor.rated_rpm, SpeedUnit::rpm)
                                 .in(SpeedUnit::rpm, SpeedConversion::of(motor));
          const double w = motor.rpm_to_electrical(rpm);
          if (o->slip_opt->count() && !o->mismatch.given())
            ctx.warn("--slip applies to the equilibrium of --mismatch; ignored without it");
          Json equilibrium;
          if (o->mismatch.given()) {
            im::ClosedLoopModel point;
            point.motor = motor;
            point.observer = obs;
            point.speed = im::read_speed_loop(ctx.config());
            point.rotor_flux = im::read_rotor_flux(ctx.config());
            point.omega_r = w;
            point.omega_slip = o->slip;
            equilibrium = equilibrium_json(im::linearize_loop(point, op, loop_newton_options()), motor);
          }
          const auto g = im::observer_gains(op, w, obs);
          const auto mp = im::motor_poles_complex(motor, w);
          std::array<cd, 4> motor_poles{mp.first, mp.second, std::conj(mp.first), std::conj(mp.second)};
          std::sort(motor_poles.begin(), motor_poles.end(), [](cd a, cd b) {
            return a.real() < b.real() || (a.real() == b.real() && a.imag() < b.imag());
          });
          Json doc;
          doc["h1"] = g.h1 + 0.0;  // + 0.0 turns -0 into 0
          doc["h2"] = g.h2 + 0.0;
          doc["h3"] = g.h3 + 0.0;
          doc["h4"] = g.h4 + 0.0;
          const std::array<cd, 4> poles = im::observer_poles(op, w, g);
          require_placed_poles(poles, im::requested_poles(op, w, obs));
          doc["observer_poles"] = complex_list(poles);
          doc["motor_poles"] = complex_list(motor_poles);
          doc["critical_frequency"] = im::critical_frequency(op, w, obs) + 0.0;
          if (o->mismatch.given()) {
            doc["mismatch"] = mismatch_json(mm);
            doc["equilibrium"] = equilibrium;
          }
          ctx.write(doc);
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    o->speed.add_options(cmd, "rotor speed", "default im.rated_rpm");
    add_mismatch_option(cmd, o->mismatch);
    o->slip_opt =
        cmd.add_option("--slip", o->slip,
                       "with --mismatch: slip frequency w_e - w_r of the equilibrium (electrical rad/s)")
            ->check(finite_number())
            ->capture_default_str();
  }

  // ------------------------------------------------------------------ poles
  {
    struct Opts {
      MethodOptions m;
      SpeedRange speeds;
      long points = 73;
      MismatchOption mismatch;
      double slip = 0.0;
      CLI::Option* slip_opt = nullptr;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "poles",
        "observer pole loci against speed beside the motor poles (Figs. 3, 6); CSV columns speed_rpm, kind, "
        "branch, "
        "re, im (1/s), zeta (-re/|p|; -1 at p = 0), wn_rad_s (|p|), speed_pu (electrical p.u.)",
        Output::data, [o](Context& ctx) {
          const im::MotorParameters motor = im::read_motor(ctx.config());
          const SpeedConversion c = SpeedConversion::of(motor);
          const SpeedRange::Resolved range = resolve_speed_range(o->speeds, c, "--points", o->points);
          const im::ObserverOptions obs = observer_from(ctx, o->m);
          const Mismatch mm = parse_mismatch("--mismatch", o->mismatch.typed, im_mismatch_spec());
          const im::MotorParameters op = im_observer_parameters(motor, mm);
          require_finite("--slip", o->slip);
          if (o->slip_opt->count() && !o->mismatch.given())
            ctx.warn("--slip applies to the equilibrium of --mismatch; ignored without it");
          auto speeds = range.grid(o->points, SpeedUnit::rpm, c);
          auto speeds_pu = range.grid(o->points, SpeedUnit::pu, c);
          im::ObserverPoleLoci loci;
          if (!o->mismatch.given()) {
            loci = im::observer_pole_loci(motor, obs, speeds);
          } else {
            // The observer's poles with its own parameters, gains scheduled at the speed estimate of
            // the equilibrium at (speed, --slip); speeds without an equilibrium are left out.
            im::ClosedLoopModel point;
            point.motor = motor;
            point.observer = obs;
            point.speed = im::read_speed_loop(ctx.config());
            point.rotor_flux = im::read_rotor_flux(ctx.config());
            point.omega_slip = o->slip;
            std::vector<double> kept, kept_pu, estimate;
            for (std::size_t i = 0; i < speeds.size(); ++i) {
              point.omega_r = motor.rpm_to_electrical(speeds[i]);
              const LoopPoint lp =
                  evaluate_loop(point, op, stability_map_options(ctx.config()).marginal_tolerance);
              if (!lp.determined) continue;
              kept.push_back(speeds[i]);
              kept_pu.push_back(speeds_pu[i]);
              estimate.push_back(lp.lin.omega_r_est);
            }
            if (kept.size() < speeds.size())
              ctx.warn(
                  fmt::format("im poles: {} of {} speeds left out: no equilibrium of the mismatched observer "
                              "there at slip {} rad/s (omega_e = 0 or the equilibrium lost)",
                              speeds.size() - kept.size(), speeds.size(), format_value(o->slip)));
            if (kept.empty()) throw std::runtime_error("im poles: no speed of the range has an equilibrium");
            loci.motor = im::observer_pole_loci(motor, obs, kept).motor;
            loci.observer = core::pole_locus(
                                [&](double rpm) -> Eigen::MatrixXd {
                                  const auto at = std::lower_bound(kept.begin(), kept.end(), rpm);
                                  const double w = estimate[static_cast<std::size_t>(at - kept.begin())];
                                  return im::observer_error_matrix(op, w, im::observer_gains(op, w, obs));
                                },
                                kept)
                                .eigenvalues;
            speeds = kept;
            speeds_pu = kept_pu;
          }
          io::Table columns;
          columns.add_double_column("speed_rpm").add_string_column("kind").add_int_column("branch");
          columns.add_double_column("re").add_double_column("im");
          columns.add_double_column("zeta").add_double_column("wn_rad_s").add_double_column("speed_pu");
          const std::unique_ptr<io::TableWriter> out = ctx.stream(columns);
          auto add = [&](std::size_t i, const char* kind, Eigen::Index b, cd p) {
            const Damping d = pole_damping(p);
            out->add_row(
                {speeds[i], kind, static_cast<long>(b), p.real(), p.imag(), d.zeta, d.wn, speeds_pu[i]});
          };
          for (std::size_t i = 0; i < speeds.size(); ++i) {
            const auto row = static_cast<Eigen::Index>(i);
            for (Eigen::Index b = 0; b < loci.motor.cols(); ++b) add(i, "motor", b, loci.motor(row, b));
            for (Eigen::Index b = 0; b < loci.observer.cols(); ++b)
              add(i, "observer", b, loci.observer(row, b));
          }
          out->finish();
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    add_speed_range_options(cmd, o->speeds);
    cmd.add_option("--points", o->points, "number of speeds, >= 2")->capture_default_str();
    add_mismatch_option(cmd, o->mismatch);
    o->slip_opt =
        cmd.add_option("--slip", o->slip,
                       "with --mismatch: slip frequency w_e - w_r of the equilibrium (electrical rad/s)")
            ->check(finite_number())
            ->capture_default_str();
  }

  // ------------------------------------------------------------------ bode
  {
    struct Opts {
      MethodOptions m;
      SpeedOption speed;
      double slip = 0.0, w_min = 0.1, w_max = 1e4;
      long points = 400;
      bool loop = false;
      MismatchOption mismatch;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "bode", "frequency response of G'22 (9) (Figs. 4, 7) or, with --loop, of the speed loop (10)",
        Output::data, [o](Context& ctx) {
          require_finite("--slip", o->slip);
          require_positive("--w-min", o->w_min);
          require_positive("--w-max", o->w_max);
          require_grid("--w-min", o->w_min, "--w-max", o->w_max, "--points", o->points);
          const im::MotorParameters motor = im::read_motor(ctx.config());
          const im::ObserverOptions obs = observer_from(ctx, o->m);
          im::OperatingPoint op;
          op.omega_r = motor.rpm_to_electrical(o->speed.resolve(motor.rated_rpm, SpeedUnit::rpm)
                                                   .in(SpeedUnit::rpm, SpeedConversion::of(motor)));
          op.omega_slip = o->slip;
          op.rotor_flux = im::read_rotor_flux(ctx.config());
          const auto w = core::logspace(o->w_min, o->w_max, static_cast<int>(o->points));
          core::FrequencyResponse fr;
          im::SpeedLoopAnalysis a;
          const Mismatch mm = parse_mismatch("--mismatch", o->mismatch.typed, im_mismatch_spec());
          Json equilibrium;
          if (o->mismatch.given()) {
            im::ClosedLoopModel point;
            point.motor = motor;
            point.observer = obs;
            point.speed = im::read_speed_loop(ctx.config());
            point.rotor_flux = op.rotor_flux;
            point.omega_r = op.omega_r;
            point.omega_slip = op.omega_slip;
            const im::LoopLinearization lin =
                im::linearize_loop(point, im_observer_parameters(motor, mm), loop_newton_options());
            equilibrium = equilibrium_json(lin, motor);
            if (o->loop)
              a = linearized_speed_loop(lin, w, stability_map_options(ctx.config()).marginal_tolerance);
            fr = o->loop ? a.loop : core::frequency_response(lin.observer_error, w);
          } else if (o->loop) {
            a = im::analyze_speed_loop(motor, obs, im::read_speed_loop(ctx.config()), op, w,
                                       stability_map_options(ctx.config()).marginal_tolerance);
            fr = a.loop;
          } else {
            fr = im::bode_G22(motor, obs, op, w);
          }
          if (o->mismatch.given() && ctx.format() == io::Format::json) {
            Json doc = obstab::cli::to_json(bode_table(fr, w));
            if (o->loop) add_loop_json(doc, a);
            doc["mismatch"] = mismatch_json(mm);
            doc["equilibrium"] = equilibrium;
            ctx.write(doc);
            return;
          }
          io::Table t = bode_table(fr, w);
          if (!o->loop) {
            ctx.write(t);
            return;
          }
          if (ctx.format() == io::Format::json) {
            Json doc = obstab::cli::to_json(t);
            add_loop_json(doc, a);
            ctx.write(doc);
          } else {
            // margins repeated on every row (empty field = none: no crossover in [w-min, w-max])
            const std::size_t n = w.size();
            t.add_column("gain_margin_db", std::vector<double>(n, a.margins.gain_margin_db), true);
            t.add_column("phase_crossover_w", std::vector<double>(n, a.margins.phase_crossover_w), true);
            t.add_column("phase_margin_deg", std::vector<double>(n, a.margins.phase_margin_deg), true);
            t.add_column("gain_crossover_w", std::vector<double>(n, a.margins.gain_crossover_w), true);
            // the closed-loop verdict from the poles: a normal-looking margin with an unstable
            // closed loop (an unstable open loop) shows as 0
            t.add_column("closed_loop_stable", std::vector<std::int64_t>(n, a.closed_loop_stable ? 1 : 0));
            ctx.write(t);
          }
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    o->speed.add_options(cmd, "rotor speed", "default im.rated_rpm");
    cmd.add_option("--slip", o->slip, "slip frequency w_e - w_r (electrical rad/s)")
        ->check(finite_number())
        ->capture_default_str();
    cmd.add_option("--w-min", o->w_min, "lowest frequency (rad/s), > 0")
        ->check(finite_number())
        ->capture_default_str();
    cmd.add_option("--w-max", o->w_max, "highest frequency (rad/s)")
        ->check(finite_number())
        ->capture_default_str();
    cmd.add_option("--points", o->points, "number of frequencies (log spaced), >= 2")->capture_default_str();
    cmd.add_flag("--loop", o->loop,
                 "the speed loop L = |lambda_r|^2 G'22 (K_P + K_I/s) of (10), with margins");
    add_mismatch_option(cmd, o->mismatch);
  }

  // ------------------------------------------------------------------ critical
  {
    struct Opts {
      MethodOptions m;
      SpeedRange speeds;
      long points = 73;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        group, "critical",
        "critical frequency w_c (14)/(19) over speed; condition (13) is w_e (w_e - w_c) > 0; CSV columns "
        "speed_rpm (mechanical r/min), omega_r, omega_c (electrical rad/s)",
        Output::data, [o](Context& ctx) {
          const im::MotorParameters motor = im::read_motor(ctx.config());
          const SpeedConversion c = SpeedConversion::of(motor);
          const SpeedRange::Resolved range = resolve_speed_range(o->speeds, c, "--points", o->points);
          const im::ObserverOptions obs = observer_from(ctx, o->m);
          io::Table t;
          t.add_double_column("speed_rpm").add_double_column("omega_r").add_double_column("omega_c");
          for (const auto& p :
               im::critical_frequency_over_speed(motor, obs, range.grid(o->points, SpeedUnit::rpm, c)))
            t.add_row({p.speed_rpm, p.omega_r + 0.0, p.omega_c + 0.0});
          ctx.write(t);
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    add_speed_range_options(cmd, o->speeds);
    cmd.add_option("--points", o->points, "number of speeds, >= 2")->capture_default_str();
  }

  // ------------------------------------------------------------------ map
  {
    struct Opts {
      MethodOptions m;
      SpeedRange speeds;
      double slip_min = -30.0, slip_max = 30.0;  // rad/s at 60 Hz: scaled by im.f_N / 60 Hz unless given
      long speed_points = 73, slip_points = 61;
      CLI::Option *slip_min_opt = nullptr, *slip_max_opt = nullptr, *slip_points_opt = nullptr;
      MismatchOption mismatch;
      std::string vary;
      double slip = 0.0;
      CLI::Option *vary_opt = nullptr, *slip_opt = nullptr;
    };
    auto o = std::make_shared<Opts>();
    auto shard = std::make_shared<Shard>();
    CLI::App& cmd = cli.add_command(
        group, "map",
        "stability of the 5-state closed loop (6)+(8) over speed x slip, compared with condition (13)",
        Output::data, [o, shard](Context& ctx) {
          const im::MotorParameters motor = im::read_motor(ctx.config());
          const SpeedConversion c = SpeedConversion::of(motor);
          const SpeedRange::Resolved range =
              resolve_speed_range(o->speeds, c, "--speed-points", o->speed_points);
          if (o->mismatch.given() || o->vary_opt->count()) {
            MismatchMap mm;
            mm.mismatch = parse_mismatch("--mismatch", o->mismatch.typed, im_mismatch_spec());
            if (o->vary_opt->count()) {
              for (CLI::Option* opt : {o->slip_min_opt, o->slip_max_opt, o->slip_points_opt})
                if (opt->count())
                  throw InputError(opt->get_name() +
                                   ": not with --vary (the map's second axis is the "
                                   "mismatch; give the slip with --slip)");
              mm.axis = parse_mismatch_axis("--vary", o->vary, im_mismatch_spec());
              std::vector<std::string> given;
              for (const auto& e : mm.mismatch.entries) given.push_back(e.first);
              require_compatible("--vary", o->vary, mm.axis->key, given, im_mismatch_spec());
              require_grid_product("--speed-points", o->speed_points, "--vary", mm.axis->points);
              require_finite("--slip", o->slip);
              mm.slips = {o->slip};
            } else {
              if (o->slip_opt->count())
                throw InputError("--slip = " + format_value(o->slip) +
                                 ": only with --vary (the map without it is over --slip-min..--slip-max)");
              const double slip_min = default_slip(o->slip_min, o->slip_min_opt, motor);
              const double slip_max = default_slip(o->slip_max, o->slip_max_opt, motor);
              require_grid("--slip-min", slip_min, "--slip-max", slip_max, "--slip-points", o->slip_points);
              require_grid_product("--speed-points", o->speed_points, "--slip-points", o->slip_points);
              require_slip_in_range("--slip-min", slip_min, motor);
              require_slip_in_range("--slip-max", slip_max, motor);
              mm.slips = core::linspace(slip_min, slip_max, static_cast<int>(o->slip_points));
            }
            im_observer_parameters(motor, mm.mismatch);  // the fixed errors alone make a valid observer
            mm.speeds_rpm = core::linspace(range.min.in(SpeedUnit::rpm, c), range.max.in(SpeedUnit::rpm, c),
                                           static_cast<int>(o->speed_points));
            mm.model.motor = motor;
            mm.model.observer = observer_from(ctx, o->m);
            mm.model.speed = im::read_speed_loop(ctx.config());
            mm.model.rotor_flux = im::read_rotor_flux(ctx.config());
            run_mismatch_map(ctx, mm, *shard);
            return;
          }
          if (o->slip_opt->count())
            throw InputError("--slip = " + format_value(o->slip) + ": only with --vary");
          const double slip_min = default_slip(o->slip_min, o->slip_min_opt, motor);
          const double slip_max = default_slip(o->slip_max, o->slip_max_opt, motor);
          require_grid("--slip-min", slip_min, "--slip-max", slip_max, "--slip-points", o->slip_points);
          require_grid_product("--speed-points", o->speed_points, "--slip-points", o->slip_points);
          require_slip_in_range("--slip-min", slip_min, motor);
          require_slip_in_range("--slip-max", slip_max, motor);
          const im::ObserverOptions obs = observer_from(ctx, o->m);
          im::MapOptions grid;
          grid.speed_rpm_min = range.min.in(SpeedUnit::rpm, c);
          grid.speed_rpm_max = range.max.in(SpeedUnit::rpm, c);
          grid.speed_points = static_cast<int>(o->speed_points);
          grid.slip_min = slip_min;
          grid.slip_max = slip_max;
          grid.slip_points = static_cast<int>(o->slip_points);
          const core::StabilityMapOptions mo = stability_map_options(ctx.config());  // analysis.* keys
          grid.marginal_tolerance = mo.marginal_tolerance;
          grid.threads = mo.threads;
          const std::size_t n2 = static_cast<std::size_t>(grid.slip_points);
          shard->resolve(ctx, {{"speed_rpm", static_cast<std::size_t>(grid.speed_points)}, {"slip", n2}});
          ctx.progress() << "im map: " << shard->end() - shard->begin() << " points\n";
          im::ClosedLoopModel model;
          model.motor = motor;
          model.observer = obs;
          model.speed = im::read_speed_loop(ctx.config());
          model.rotor_flux = im::read_rotor_flux(ctx.config());
          // the speed rows the shard's points touch (all without --shard); map.p1[i] is row first_row + i
          const std::size_t first_row = shard->begin() / n2, end_row = (shard->end() - 1) / n2 + 1;
          core::StabilityMap map =
              !shard->given() && grid.speed_points * grid.slip_points < static_cast<int>(kProgressMinPoints)
                  ? im::stability_map(motor, obs, model.speed, model.rotor_flux, grid)
                  : im_map_rows(ctx, model, grid, first_row, end_row);
          const RangeGuard guard = guard_map(map, motor, model);
          const im::CriticalConditionMap cc = im::critical_condition_map(motor, obs, map);
          const int unstable_points = im::not_stable_points(map) - guard.undetermined;
          const int total_points = static_cast<int>(map.verdict.size());
          io::Table t;
          t.add_double_column("speed_rpm").add_double_column("slip").add_double_column("omega_e");
          t.add_double_column("max_real_part").add_int_column("stable").add_int_column("critical_condition");
          const auto rows = [&](io::RowSink& sink) {
            for (std::size_t i = 0; i < map.p1.size(); ++i) {
              const double w_r = motor.rpm_to_electrical(map.p1[i]);
              for (std::size_t j = 0; j < map.p2.size(); ++j) {
                const std::size_t k = i * map.p2.size() + j;
                if (!shard->contains((first_row + i) * n2 + j)) continue;
                sink.add_row({map.p1[i], map.p2[j], w_r + map.p2[j],
                              map.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)),
                              stable_column(map.verdict[k]), cc.holds[k] ? 1 : 0});
              }
            }
          };
          ctx.progress() << "im map: " << unstable_points << " of " << total_points
                         << " points unstable; agreement with (13): " << cc.agreement << "\n";
          if (ctx.format() != io::Format::json) {
            const auto out = shard->stream(ctx, t);
            rows(*out);
            out->finish();
          } else {
            rows(t);
            Json doc = obstab::cli::to_json(t);
            doc["summary"] = Json{{"unstable_points", unstable_points},
                                  {"total_points", total_points},
                                  {"critical_condition_agreement", cc.agreement}};
            if (guard.undetermined > 0) doc["summary"]["undetermined_points"] = guard.undetermined;
            ctx.write(doc);
          }
          if (guard.undetermined > 0)
            ctx.warn(
                guard.warning(fmt::format("im map: {} of {} unstable points (written as stable = -1) are",
                                          guard.undetermined, guard.checked),
                              ctx.inputs()));
        });
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    add_speed_range_options(cmd, o->speeds);
    cmd.add_option("--speed-points", o->speed_points, "number of speeds, >= 2")->capture_default_str();
    o->slip_min_opt = cmd.add_option("--slip-min", o->slip_min,
                                     "lowest slip frequency (electrical rad/s; default -30 x im.f_N / 60 Hz)")
                          ->check(finite_number());
    o->slip_max_opt = cmd.add_option("--slip-max", o->slip_max,
                                     "highest slip frequency (electrical rad/s; default 30 x im.f_N / 60 Hz)")
                          ->check(finite_number());
    o->slip_points_opt = cmd.add_option("--slip-points", o->slip_points, "number of slip frequencies, >= 2")
                             ->capture_default_str();
    add_mismatch_option(cmd, o->mismatch);
    o->vary_opt =
        cmd.add_option("--vary", o->vary,
                       "KEY=LO:HI:N: the second map axis, N relative errors LO..HI of the observer's KEY "
                       "(the keys of --mismatch), at the slip --slip")
            ->type_name("KEY=LO:HI:N");
    o->slip_opt =
        cmd.add_option("--slip", o->slip, "with --vary: slip frequency w_e - w_r (electrical rad/s)")
            ->check(finite_number())
            ->capture_default_str();
    shard->add_option(cmd);
  }

  register_im_robust_command(cli, group);

  // ------------------------------------------------------------------ report
  cli.add_report_section("IM (paper 002)", [](Context& ctx, std::ostream& out) {
    const im::MotorParameters motor = im::read_motor(ctx.config());
    const im::ObserverOptions obs = im::read_observer(ctx.config());
    const im::SpeedLoopOptions pi = im::read_speed_loop(ctx.config());
    const double flux = im::read_rotor_flux(ctx.config());
    out << "  motor: " << im::motor_identity(ctx.config()) << "\n";
    out << fmt::format(
        "  derived: L_s = {:.4f} mH, L_r = {:.4f} mH, sigma = {:.4f}, tau_r = {:.4f} s, rotor flux {:.4f} "
        "Vs\n",
        motor.L_s * 1e3, motor.L_r * 1e3, motor.sigma(), motor.tau_r(), flux);
    out << fmt::format(
        "  observer: {} (k = {}, zeta = {}, wn_min = {:.2f} rad/s, wn_factor = {}), K_P = {}, K_I = {}\n",
        im::to_string(obs.method), obs.k, obs.zeta, obs.wn_min, obs.wn_factor, pi.K_P, pi.K_I);
    // Paper 002's speeds are r/min of its 1800 r/min (synchronous) motor and its slips rad/s of
    // 2 pi 60 Hz: for another motor the same fractions of its synchronous speed and rated
    // frequency (exact for the paper's motor: the factors are 1800 / 1800 and 60 / 60).
    const double sync_rpm = 60.0 * motor.f_N / motor.pole_pairs();
    const auto rpm = [&](double paper_rpm) { return paper_rpm * sync_rpm / 1800.0; };
    const auto slip = [&](double paper_slip) { return paper_slip * motor.f_N / 60.0; };
    const auto text = [](double v) {  // "100", "1800" (paper); "83.33", "1500" (a 1500 r/min motor)
      return std::abs(v) >= 100 ? fmt::format("{:.0f}", v) : fmt::format("{:.4g}", v);
    };
    // critical frequency and the unstable band at 100 r/min (paper) for the configured and the
    // proposed gains
    im::ObserverOptions conv = obs;
    conv.method = im::ObserverMethod::conventional;
    im::ObserverOptions prop = obs;
    prop.method = im::ObserverMethod::proposed;
    const double w100 = motor.rpm_to_electrical(rpm(100.0));
    for (const im::ObserverOptions* o : {&conv, &prop}) {
      const double wc = im::critical_frequency(motor, w100, *o);
      out << fmt::format("  {:<12} at {} r/min: w_c = {:.4f} rad/s (w_c/w_r = {:.4f})",
                         im::to_string(o->method), text(rpm(100.0)), wc, wc / w100);
      if (std::abs(wc) > 1e-9 * w100)
        out << ", (13) violated for slip in "
            << fmt_interval(std::min(-w100, wc - w100), std::max(-w100, wc - w100)) << " rad/s\n";
      else
        out << ", (13) holds for every w_e != 0\n";
    }
    // map summaries on the grid of speed -1800..1800 r/min x slip -30..30 rad/s (paper), 37 x 31
    im::MapOptions grid;
    grid.speed_rpm_min = rpm(-1800.0);
    grid.speed_rpm_max = rpm(1800.0);
    grid.slip_min = slip(-30.0);
    grid.slip_max = slip(30.0);
    grid.speed_points = 37;
    grid.slip_points = 31;
    const core::StabilityMapOptions mo = stability_map_options(ctx.config());  // analysis.* keys
    grid.marginal_tolerance = mo.marginal_tolerance;
    grid.threads = mo.threads;
    RangeGuard guard;
    for (const im::ObserverOptions* o : {&conv, &prop}) {
      core::StabilityMap map = im::stability_map(motor, *o, pi, flux, grid);
      im::ClosedLoopModel model;
      model.motor = motor;
      model.observer = *o;
      model.speed = pi;
      model.rotor_flux = flux;
      const RangeGuard g = guard_map(map, motor, model);
      out << fmt::format(
          "  {:<12} map 37 x 31 (+-{} r/min, +-{} rad/s): {} of {} unstable, agreement with (13) "
          "{:.4f}{}\n",
          im::to_string(o->method), text(grid.speed_rpm_max), text(grid.slip_max),
          im::not_stable_points(map) - g.undetermined, map.verdict.size(),
          im::critical_condition_map(motor, *o, map).agreement,
          g.undetermined > 0 ? fmt::format(", {} undetermined", g.undetermined) : "");
      guard.merge(g);
    }
    if (guard.undetermined > 0)
      ctx.warn(guard.warning(fmt::format("report (IM): {} of {} unstable map points are", guard.undetermined,
                                         guard.checked),
                             ctx.inputs()));
    im::OperatingPoint op;
    op.omega_r = motor.rated_omega_r();
    op.omega_slip = motor.rated_slip();
    op.rotor_flux = flux;
    const auto a =
        im::analyze_speed_loop(motor, obs, pi, op, core::logspace(0.01, 1e5, 400), mo.marginal_tolerance);
    out << fmt::format(
        "  speed loop at rated speed and slip ({}): PM = {:.2f} deg at {:.2f} rad/s, GM = {:.2f} dB, closed "
        "loop {}\n",
        im::to_string(obs.method), a.margins.phase_margin_deg, a.margins.gain_crossover_w,
        a.margins.gain_margin_db, a.closed_loop_stable ? "stable" : "unstable");
  });
}

}  // namespace obstab::cli
