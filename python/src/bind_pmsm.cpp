// obstab._obstab.pmsm: the PMSM commands of the obstab program (matrix, poles, stability, map,
// bode / margins through loop objects) on the library functions those commands call, and the
// PMSM predicates of obstab/testing.hpp.
#include <pybind11/stl.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <optional>

#include <fmt/format.h>

#include "bindings.hpp"
#include "cli.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/polynomial.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/loop_response.hpp"
#include "obstab/testing.hpp"
#include "pmsm_options.hpp"
#include "range_guard.hpp"
#include "speeds.hpp"

namespace obstab::python {

pmsm::AnalysisSetup pmsm_setup(const io::Config& config, const std::string& loop, double current,
                               int torque_sign) {
  const io::Config& c = validated(config);
  pmsm::AnalysisSetup s;
  s.motor = pmsm::read_motor(c);
  s.tuning = pmsm::read_observer_tuning(c);
  cli::require_finite("current", current);
  if (current < 0) throw InputError("current = " + format_value(current) + ": must be >= 0 (p.u.)");
  cli::require_current_in_range("current", current);
  if (torque_sign != 1 && torque_sign != -1)
    throw InputError("torque_sign = " + std::to_string(torque_sign) + ": must be 1 or -1");
  s.current_pu = current;
  s.torque_sign = torque_sign;
  if (loop != "flux" && loop != "resistance")
    throw InputError("loop = " + loop + ": must be flux or resistance");
  s.loop = pmsm::parse_loop(loop);
  if (s.loop == pmsm::Loop::resistance && !s.motor.salient())
    throw InputError(fmt::format(
        "pmsm.L_q = {}: must differ from pmsm.L_d = {} for loop resistance (K_eps = 0 in (13): HF signal "
        "injection gives no position information on a non-salient motor) (H)",
        s.motor.L_q, s.motor.L_d));
  throw_if_invalid(s.validate());
  return s;
}

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

pmsm::SweepModel sweep_model(const std::string& model, const pmsm::AnalysisSetup& s) {
  if (model == "closed-loop") return pmsm::SweepModel::closed_loop;
  if (model != "speed-only") throw InputError("model = " + model + ": must be closed-loop or speed-only");
  if (s.loop != pmsm::Loop::flux) throw InputError("model = speed-only: needs loop flux");
  return pmsm::SweepModel::speed_only;
}

// The speed grid (p.u.) of a sweep: speed_pu when given (strictly increasing), else the CLI's
// linspace(speed_min, speed_max, points) with the loop's default ends (flux: -1 .. 1 p.u.,
// resistance: -omega_delta_pu .. omega_delta_pu).
std::vector<double> speed_grid(const pmsm::AnalysisSetup& s, const std::optional<double>& speed_min,
                               const std::optional<double>& speed_max, long points,
                               const std::optional<Array>& speed_pu, const std::string& points_name) {
  if (speed_pu) {
    if (speed_min || speed_max) throw InputError("speed_pu: not with speed_min or speed_max");
    std::vector<double> grid = to_vector(*speed_pu);
    throw_if_invalid(core::validate_grid(grid, "speed_pu"));
    for (double v : grid)
      if (std::abs(v) > cli::kMaxSpeedPu)
        throw InputError(fmt::format("speed_pu = {}: must be within +-{} p.u.", format_value(v),
                                     format_value(cli::kMaxSpeedPu)));
    return grid;
  }
  const double wd = s.tuning.omega_delta_pu;
  const bool flux = s.loop == pmsm::Loop::flux;
  const double lo = speed_min.value_or(flux ? -1.0 : -wd), hi = speed_max.value_or(flux ? 1.0 : wd);
  cli::require_grid("speed_min", lo, "speed_max", hi, points_name, points, cli::kMaxGridPoints);
  for (const auto& [name, v] : {std::pair<const char*, double>{"speed_min", lo}, {"speed_max", hi}})
    if (std::abs(v) > cli::kMaxSpeedPu)
      throw InputError(fmt::format("{} = {}: must be within +-{} p.u.", name, format_value(v),
                                   format_value(cli::kMaxSpeedPu)));
  return core::linspace(lo, hi, static_cast<int>(points));
}

std::vector<double> in_rpm(const std::vector<double>& speeds_pu, const pmsm::MotorParameters& motor) {
  const cli::SpeedConversion c = cli::SpeedConversion::of(motor);
  std::vector<double> rpm(speeds_pu.size());
  for (std::size_t i = 0; i < rpm.size(); ++i)
    rpm[i] = c.convert(speeds_pu[i], cli::SpeedUnit::pu, cli::SpeedUnit::rpm);
  return rpm;
}

core::StabilityOptions stability_options(const io::Config& config) {
  core::StabilityOptions o = cli::stability_options(config);
  throw_if_invalid(o.validate());
  return o;
}

py::array_t<double> intervals(const std::vector<core::Interval>& v) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(v.size()), 2);
  for (std::size_t i = 0; i < v.size(); ++i) {
    a(static_cast<Eigen::Index>(i), 0) = v[i].lo;
    a(static_cast<Eigen::Index>(i), 1) = v[i].hi;
  }
  return to_array(std::move(a));
}

// pole damping (zeta, wn) of every entry, as the program's zeta and wn_rad_s columns
std::pair<py::array_t<double>, py::array_t<double>> damping(const Eigen::MatrixXcd& poles) {
  Eigen::MatrixXd zeta(poles.rows(), poles.cols()), wn(poles.rows(), poles.cols());
  for (Eigen::Index j = 0; j < poles.cols(); ++j)
    for (Eigen::Index i = 0; i < poles.rows(); ++i) {
      const cli::Damping d = cli::pole_damping(poles(i, j));
      zeta(i, j) = d.zeta;
      wn(i, j) = d.wn;
    }
  return {to_array(std::move(zeta)), to_array(std::move(wn))};
}

py::array_t<std::int64_t> branch_ids(Eigen::Index n) {
  std::vector<std::int64_t> b(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) b[static_cast<std::size_t>(k)] = k;
  return to_int_array(std::move(b));
}

py::dict margins_dict(const core::Margins& mg) {
  py::dict d;
  d["gain_margin_db"] = mg.gain_margin_db;
  d["phase_crossover_w"] = mg.phase_crossover_w;
  d["phase_margin_deg"] = mg.phase_margin_deg;
  d["gain_crossover_w"] = mg.gain_crossover_w;
  d["phase_crossovers"] = to_array(std::vector<double>(mg.phase_crossovers));
  d["gain_margins_db"] = to_array(std::vector<double>(mg.gain_margins_db));
  d["gain_crossovers"] = to_array(std::vector<double>(mg.gain_crossovers));
  d["phase_margins_deg"] = to_array(std::vector<double>(mg.phase_margins_deg));
  return d;
}

void require_band(double w_min, double w_max) {
  cli::require_positive("w_min", w_min);
  cli::require_positive("w_max", w_max);
  if (w_min < cli::kMinLoopFrequency)
    throw InputError(fmt::format("w_min = {}: must be >= {} rad/s (L(s) has integrators at s = 0)",
                                 format_value(w_min), format_value(cli::kMinLoopFrequency)));
  if (w_max > cli::kMaxLoopFrequency)
    throw InputError(fmt::format("w_max = {}: must be <= {} rad/s", format_value(w_max),
                                 format_value(cli::kMaxLoopFrequency)));
  if (!(w_min < w_max))
    throw InputError(
        fmt::format("w_max = {}: must be > w_min = {}", format_value(w_max), format_value(w_min)));
}

// An adaptation loop broken at its input at one speed (the program's `pmsm bode` / `pmsm margins`).
struct PmsmLoop {
  core::RealStateSpace L;
  std::string loop;
  double speed_pu = 0, current_pu = 0, marginal_tolerance = 1e-9;
};

PmsmLoop make_loop(const io::Config& config, double speed, const std::string& loop, double current,
                   int torque_sign) {
  const pmsm::BrokenLoop where = pmsm::parse_broken_loop(loop, "loop");
  const pmsm::Loop closed = pmsm::closed_loop_of(where);
  pmsm::AnalysisSetup s =
      pmsm_setup(config, closed == pmsm::Loop::flux ? "flux" : "resistance", current, torque_sign);
  cli::require_finite("speed", speed);
  if (std::abs(speed) > cli::kMaxSpeedPu)
    throw InputError(fmt::format("speed = {}: must be within +-{} p.u.", format_value(speed),
                                 format_value(cli::kMaxSpeedPu)));
  const pmsm::ErrorDynamicsModel m = pmsm::ClosedLoopBuilder(s).model(speed);
  // as the program's `pmsm bode`: a loop whose adaptation gain is zero at this point is no loop
  const pmsm::OperatingGains g = pmsm::operating_gains(m);
  std::string why;
  if (where == pmsm::BrokenLoop::flux && g.k_psi0 == 0.0)
    why =
        "the PM-flux adaptation gain k_psi of (35) is 0 at this speed (scheduled, |speed| <= "
        "pmsm.observer.omega_delta_pu)";
  if (where == pmsm::BrokenLoop::resistance && g.k_R0 == 0.0)
    why = m.op.i_s0(1) == 0.0 ? "the R_s adaptation gain k_R of (36) is 0 at no load (i_q = 0)"
                              : "the R_s adaptation gain k_R of (36) is 0 at this speed (|speed| >= "
                                "pmsm.observer.omega_delta_pu)";
  if (!why.empty())
    throw InputError(
        fmt::format("loop {} at speed = {}: {}; the loop is open, L(s) = 0", loop, format_value(speed), why));
  PmsmLoop out{pmsm::broken_loop_state_space(m, where), loop, speed, current,
               stability_options(config).marginal_tolerance};
  return out;
}

}  // namespace

void bind_pmsm(py::module_& m) {
  m.def(
      "setup_summary",
      [](const io::Config& c) { return pmsm::motor_summary(pmsm::read_motor(validated(c))); },
      py::arg("config"), "The motor keys in one line (R_s in Ohm, L in H, psi_pm in Vs, J in kg m^2).");

  m.def(
      "matrix",
      [](const io::Config& c, double speed, const std::string& loop, const std::string& model, double current,
         int torque_sign) {
        const pmsm::AnalysisSetup s = pmsm_setup(c, loop, current, torque_sign);
        const pmsm::SweepModel sm = sweep_model(model, s);
        cli::require_finite("speed", speed);
        Eigen::MatrixXd A = pmsm::speed_builder(s, sm)(speed);
        std::vector<std::string> names = pmsm::closed_loop_state_names(s.loop);
        if (sm == pmsm::SweepModel::speed_only) names.resize(4);
        py::dict d;
        d["A"] = to_array(std::move(A));
        d["states"] = names;
        d["speed_pu"] = speed;
        d["current_pu"] = current;
        return d;
      },
      py::arg("config"), py::kw_only(), py::arg("speed"), py::arg("loop") = "flux",
      py::arg("model") = "closed-loop", py::arg("current") = 1.0, py::arg("torque_sign") = 1);

  m.def(
      "_poles",
      [](const io::Config& c, const std::string& loop, const std::string& model,
         std::optional<double> speed_min, std::optional<double> speed_max, long points, double current,
         int torque_sign, std::optional<Array> speed_pu) {
        const pmsm::AnalysisSetup s = pmsm_setup(c, loop, current, torque_sign);
        const pmsm::SweepModel sm = sweep_model(model, s);
        std::vector<double> grid = speed_grid(s, speed_min, speed_max, points, speed_pu, "points");
        std::vector<double> rpm = in_rpm(grid, s.motor);
        core::PoleLocus locus;
        {
          py::gil_scoped_release release;
          locus = pmsm::speed_pole_locus(s, grid, sm);
        }
        auto [zeta, wn] = damping(locus.eigenvalues);
        py::dict d;
        d["branch"] = branch_ids(locus.branches());
        d["poles"] = to_array(std::move(locus.eigenvalues));
        d["zeta"] = zeta;
        d["wn_rad_s"] = wn;
        d["speed_pu"] = to_array(std::move(grid));
        d["speed_rpm"] = to_array(std::move(rpm));
        return d;
      },
      py::arg("config"), py::arg("loop"), py::arg("model"), py::arg("speed_min"), py::arg("speed_max"),
      py::arg("points"), py::arg("current"), py::arg("torque_sign"), py::arg("speed_pu"));

  m.def(
      "_stability",
      [](const io::Config& c, const std::string& loop, const std::string& model,
         std::optional<double> speed_min, std::optional<double> speed_max, long points, double current,
         int torque_sign) {
        const pmsm::AnalysisSetup s = pmsm_setup(c, loop, current, torque_sign);
        const pmsm::SweepModel sm = sweep_model(model, s);
        const std::vector<double> grid = speed_grid(s, speed_min, speed_max, points, std::nullopt, "points");
        const core::StabilityOptions opt = stability_options(c);
        core::StabilityReport r;
        std::vector<core::Interval> unstable, undetermined;
        {
          py::gil_scoped_release release;
          r = pmsm::unstable_speed_intervals(s, grid.front(), grid.back(), static_cast<int>(points), opt, sm);
          // the program's range guard: an unstable interval none of whose grid points has a
          // resolved verdict is undetermined
          const core::MatrixBuilder A_of = pmsm::speed_builder(s, sm);
          cli::RangeGuard guard;
          for (const core::Interval& in : r.unstable) {
            bool any_point = false, resolved = false;
            for (std::size_t i = 0; i < grid.size() && !resolved; ++i) {
              if (grid[i] < in.lo || grid[i] > in.hi || r.grid_verdict[i] != core::Verdict::unstable)
                continue;
              any_point = true;
              resolved = guard.resolved(A_of(grid[i]));
            }
            (resolved || !any_point ? unstable : undetermined).push_back(in);
          }
        }
        py::dict d;
        d["unstable"] = intervals(unstable);
        d["marginal"] = intervals(r.marginal);
        d["undetermined"] = intervals(undetermined);
        d["max_real_part"] = r.max_real_part;
        d["speed_pu_at_max"] = r.parameter_at_max;
        d["speed_pu"] = to_array(std::vector<double>(grid));
        d["grid_max_real_part"] = to_array(std::move(r.grid_max_real_part));
        return d;
      },
      py::arg("config"), py::arg("loop"), py::arg("model"), py::arg("speed_min"), py::arg("speed_max"),
      py::arg("points"), py::arg("current"), py::arg("torque_sign"));

  m.def(
      "_map",
      [](const io::Config& c, const std::string& loop, const std::string& model,
         std::optional<double> speed_min, std::optional<double> speed_max, long speed_points,
         double current_min, double current_max, long current_points, int torque_sign) {
        const pmsm::AnalysisSetup s = pmsm_setup(c, loop, 1.0, torque_sign);
        const pmsm::SweepModel sm = sweep_model(model, s);
        std::vector<double> speeds =
            speed_grid(s, speed_min, speed_max, speed_points, std::nullopt, "speed_points");
        cli::require_grid("current_min", current_min, "current_max", current_max, "current_points",
                          current_points, cli::kMaxGridPoints);
        if (current_min < 0)
          throw InputError("current_min = " + format_value(current_min) + ": must be >= 0 (p.u.)");
        cli::require_current_in_range("current_max", current_max);
        cli::require_grid_product("speed_points", speed_points, "current_points", current_points);
        std::vector<double> currents =
            core::linspace(current_min, current_max, static_cast<int>(current_points));
        const core::StabilityMapOptions mo = cli::stability_map_options(c);
        core::StabilityMap map;
        std::vector<std::int64_t> verdict;
        {
          py::gil_scoped_release release;
          map = pmsm::speed_current_map(s, speeds, currents, mo, sm);
          cli::RangeGuard guard;  // the program's range guard on the unstable points
          for (std::size_t j = 0; j < currents.size(); ++j) {
            std::optional<core::MatrixBuilder> A_of;
            for (std::size_t i = 0; i < speeds.size(); ++i) {
              core::Verdict& v = map.verdict[i * currents.size() + j];
              if (v != core::Verdict::unstable) continue;
              if (!A_of) {
                pmsm::AnalysisSetup at = s;
                at.current_pu = currents[j];
                A_of = pmsm::speed_builder(at, sm);
              }
              if (!guard.resolved((*A_of)(speeds[i]))) v = core::Verdict::undetermined;
            }
          }
          verdict.reserve(map.verdict.size());
          for (core::Verdict v : map.verdict) verdict.push_back(static_cast<std::int64_t>(v));
        }
        py::dict d;
        d["speed_pu"] = to_array(std::move(speeds));
        d["current_pu"] = to_array(std::move(currents));
        d["max_real_part"] = to_array(std::move(map.max_real_part));
        d["verdict_code"] = to_int_array(std::move(verdict));
        return d;
      },
      py::arg("config"), py::arg("loop"), py::arg("model"), py::arg("speed_min"), py::arg("speed_max"),
      py::arg("speed_points"), py::arg("current_min"), py::arg("current_max"), py::arg("current_points"),
      py::arg("torque_sign"));

  py::class_<PmsmLoop>(
      m, "Loop",
      "An adaptation loop broken at its adaptation input at one speed: L(s) = C (sI - A)^-1 B "
      "for unit negative feedback (speeds p.u., frequencies rad/s).")
      .def(py::init(&make_loop), py::arg("config"), py::kw_only(), py::arg("speed"),
           py::arg("loop") = "speed", py::arg("current") = 1.0, py::arg("torque_sign") = 1)
      .def_readonly("loop", &PmsmLoop::loop)
      .def_readonly("speed_pu", &PmsmLoop::speed_pu)
      .def_readonly("current_pu", &PmsmLoop::current_pu)
      .def_property_readonly("state_space", [](const PmsmLoop& l) { return l.L; })
      .def(
          "frequency_response",
          [](const PmsmLoop& l, const Array& w) {
            const std::vector<double> grid = to_vector(w);
            core::FrequencyResponse fr;
            {
              py::gil_scoped_release release;
              fr = core::frequency_response(l.L, grid);
            }
            py::dict d;
            d["w_rad_s"] = to_array(std::move(fr.w));
            d["value"] = to_array(fr.value);
            d["mag_db"] = to_array(std::move(fr.mag_db));
            d["phase_deg"] = to_array(std::move(fr.phase_deg));
            return d;
          },
          py::arg("w"), "L(j w) at the frequencies w (rad/s): w_rad_s, value (complex), mag_db, phase_deg.")
      .def(
          "margins",
          [](const PmsmLoop& l, double w_min, double w_max, int points) {
            require_band(w_min, w_max);
            if (points < 2 || points > 1'000'000)
              throw InputError("points = " + std::to_string(points) + ": must be in [2, 1000000]");
            pmsm::LoopMargins a;
            {
              py::gil_scoped_release release;
              a = pmsm::loop_margins(l.L, w_min, w_max, points, l.marginal_tolerance);
            }
            py::dict d = margins_dict(a.margins);
            d["closed_loop_poles"] = to_array(a.closed_loop_poles);
            d["max_real_part"] = a.max_real_part;
            d["closed_loop_stable"] = a.closed_loop_stable;
            return d;
          },
          py::arg("w_min") = 0.1, py::arg("w_max") = 1e5, py::arg("points") = 2000,
          "Gain margin (dB) and phase margin (deg) over [w_min, w_max] (rad/s), with the closed-loop poles.")
      .def(
          "poles",
          [](const PmsmLoop& l) {
            Eigen::VectorXcd p = core::closed_loop_poles(l.L);
            std::sort(p.data(), p.data() + p.size(), core::less_by_re_im);
            return to_array(p);
          },
          "The closed-loop poles eig(A - B C) (1/s), sorted by (re, im).")
      .def(
          "open_loop_poles",
          [](const PmsmLoop& l) {
            Eigen::VectorXcd p = Eigen::EigenSolver<Eigen::MatrixXd>(l.L.A, false).eigenvalues();
            std::sort(p.data(), p.data() + p.size(), core::less_by_re_im);
            return to_array(p);
          },
          "The eigenvalues of A (1/s), sorted by (re, im).");
}

void bind_testing_pmsm(py::module_& m) {
  m.def("_pmsm_loop_stable", [](const io::Config& c, const std::string& loop, double current, int torque_sign,
                                double lo, double hi, int points, double margin) {
    const pmsm::AnalysisSetup s = pmsm_setup(c, loop, current, torque_sign);
    testing::CheckResult r;
    {
      py::gil_scoped_release release;
      r = testing::pmsm_loop_stable(s, testing::Range{lo, hi, points}, margin);
    }
    return std::make_pair(r.ok, r.message);
  });
  m.def("_pmsm_damping_at_least", [](const io::Config& c, const std::string& loop, double current,
                                     int torque_sign, double lo, double hi, int points, double zeta_min) {
    const pmsm::AnalysisSetup s = pmsm_setup(c, loop, current, torque_sign);
    testing::CheckResult r;
    {
      py::gil_scoped_release release;
      r = testing::pmsm_damping_at_least(s, testing::Range{lo, hi, points}, zeta_min);
    }
    return std::make_pair(r.ok, r.message);
  });
  m.def("_pmsm_margin_at_least", [](const io::Config& c, const std::string& kind, const std::string& loop,
                                    double current, int torque_sign, double lo, double hi, int points,
                                    double minimum, double w_min, double w_max, int w_points) {
    const pmsm::BrokenLoop where = pmsm::parse_broken_loop(loop, "loop");
    const pmsm::AnalysisSetup s =
        pmsm_setup(c, pmsm::closed_loop_of(where) == pmsm::Loop::flux ? "flux" : "resistance", current,
                   torque_sign);
    const double tol = stability_options(c).marginal_tolerance;
    const testing::FrequencyBand band{w_min, w_max, w_points};
    testing::CheckResult r;
    {
      py::gil_scoped_release release;
      r = kind == "phase" ? testing::pmsm_phase_margin_at_least(s, where, testing::Range{lo, hi, points},
                                                                minimum, band, tol)
                          : testing::pmsm_gain_margin_at_least(s, where, testing::Range{lo, hi, points},
                                                               minimum, band, tol);
    }
    return std::make_pair(r.ok, r.message);
  });
}

}  // namespace obstab::python
