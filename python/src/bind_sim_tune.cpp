// obstab._obstab.sim and .tune: `obstab simulate pmsm|im` and `obstab tune pmsm` of the obstab
// program on the library functions those commands call.
#include <pybind11/stl.h>

#include <cmath>

#include <fmt/format.h>

#include "bindings.hpp"
#include "cli.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/im_scenarios.hpp"
#include "obstab/sim/pmsm_config.hpp"
#include "obstab/sim/pmsm_drive.hpp"
#include "obstab/tune/pmsm_problems.hpp"
#include "sim_common.hpp"

namespace obstab::python {
namespace {

// Every column of the series as a numpy array, in order (a dict keeps the order).
py::dict columns(sim::TimeSeries&& ts) {
  py::dict d;
  for (std::size_t k = 0; k < ts.columns(); ++k)
    d[py::str(ts.column_names()[k])] = to_array(std::vector<double>(ts.column(k)));
  return d;
}

cli::ScenarioOptions scenario_options(const std::string& default_name, const std::optional<std::string>& name,
                                      const std::optional<std::string>& file) {
  cli::ScenarioOptions o(default_name);
  if (name && file) throw InputError("scenario = " + *name + ": not with scenario_file");
  if (name) o.name = *name;
  if (file) o.file = *file;
  return o;
}

}  // namespace

void bind_sim(py::module_& m) {
  m.def(
      "_pmsm",
      [](const io::Config& c, std::optional<std::string> scenario, std::optional<std::string> scenario_file,
         bool adaptation, double t_end, int record_every) {
        validated(c);
        const cli::ScenarioOptions so = scenario_options("resistance-adaptation", scenario, scenario_file);
        if (record_every < 1) throw InputError(fmt::format("record_every = {}: must be >= 1", record_every));
        const sim::Scenario sc = cli::selected_scenario("pmsm", so);
        sim::PmsmSimulation setup = sim::read_pmsm_simulation(c, sc, adaptation);
        const cli::SimulationWork work{setup.sampling.sampling_period,
                                       "sim.pmsm.f_s = " + format_value(c.get_double("sim.pmsm.f_s")),
                                       record_every,
                                       "record_every",
                                       setup.sampling.substeps,
                                       "sim.pmsm.substeps"};
        cli::require_t_end(t_end, work);
        if (t_end > 0) setup.t_end = t_end;
        cli::require_scenario_t_end(setup.t_end, work, so);
        setup.sampling.record_every = record_every;
        sim::TimeSeries ts;
        {
          py::gil_scoped_release release;
          ts = sim::simulate_pmsm(setup);
        }
        for (const char* name : {"omega_m", "theta_m_err", "R_s_est", "psi_pm_est"})
          for (double v : ts.column(name))
            if (!std::isfinite(v))
              throw std::runtime_error(
                  fmt::format("simulate pmsm: the simulation diverged ({} not finite)", name));
        return columns(std::move(ts));
      },
      py::arg("config"), py::arg("scenario"), py::arg("scenario_file"), py::arg("adaptation"),
      py::arg("t_end"), py::arg("record_every"));

  m.def(
      "_im",
      [](const io::Config& c, std::optional<std::string> scenario, std::optional<std::string> scenario_file,
         double t_end) {
        validated(c);
        const cli::ScenarioOptions so = scenario_options("steady-1800", scenario, scenario_file);
        const sim::Scenario selected = cli::selected_scenario("im", so);
        const sim::ImDriveOptions o = sim::read_im_drive_options(c);
        const cli::SimulationWork work{o.T_s,
                                       "sim.im.T_s = " + format_value(o.T_s),
                                       o.record_every,
                                       "sim.im.record_every",
                                       o.plant_substeps,
                                       "sim.im.plant_substeps"};
        cli::require_t_end(t_end, work);
        sim::ImScenario sc = sim::im_scenario(selected, o);
        if (t_end > 0) sc.t_end = t_end;
        cli::require_scenario_t_end(sc.t_end, work, so);
        sim::ImSimulationResult r;
        {
          py::gil_scoped_release release;
          r = sim::simulate_im_drive(o, sc);
        }
        return std::make_tuple(columns(std::move(r.series)), r.diverged, r.message);
      },
      py::arg("config"), py::arg("scenario"), py::arg("scenario_file"), py::arg("t_end"));
}

void bind_tune(py::module_& m) {
  m.def(
      "_pmsm",
      [](const io::Config& c, const std::string& loop, std::vector<std::string> params,
         std::map<std::string, std::pair<double, double>> bounds, double speed_min, double speed_max,
         int points, std::optional<double> current_min, std::optional<double> current_max,
         std::optional<int> current_points, int torque_sign, std::optional<double> zeta_min,
         const std::string& algorithm, bool global, int max_evals, long long seed, double xtol_rel,
         double ftol_rel) {
        const io::Config& cfg = validated(c);
        const pmsm::MotorParameters motor = pmsm::read_motor(cfg);
        const pmsm::ObserverTuning base = pmsm::read_observer_tuning(cfg);
        if (loop != "flux" && loop != "resistance")
          throw InputError("loop = " + loop + ": must be flux or resistance");
        tune::PmsmTuningOptions p;
        p.loop = pmsm::parse_loop(loop);
        p.params = std::move(params);
        p.bounds = std::move(bounds);
        if (points < 1 || points > cli::kMaxGridPoints)
          throw InputError(fmt::format("points = {}: must be >= 1 and <= {} (grid size limit)", points,
                                       cli::kMaxGridPoints));
        if (points > 1 && !(speed_min < speed_max))
          throw InputError(fmt::format("speed_min = {}: must be < speed_max = {}", format_value(speed_min),
                                       format_value(speed_max)));
        p.speed_min_pu = speed_min;
        p.speed_max_pu = speed_max;
        p.speed_points = points;
        if (current_min || current_max || current_points) {
          p.current_min_pu = current_min.value_or(current_max.value_or(1.0));
          p.current_max_pu = current_max.value_or(p.current_min_pu);
          p.current_points = current_points.value_or(p.current_max_pu > p.current_min_pu ? 15 : 1);
          if (current_min) cli::require_current_in_range("current_min", *current_min);
          if (current_max) cli::require_current_in_range("current_max", *current_max);
          if (!(p.current_min_pu >= 0))
            throw InputError(fmt::format("{} = {}: must be >= 0 (p.u. of I_B)",
                                         current_min ? "current_min" : "current_max",
                                         format_value(p.current_min_pu)));
        }
        p.torque_sign = torque_sign;
        p.zeta_min = zeta_min.value_or(NAN);
        if (zeta_min && !(*zeta_min >= -1.0 && *zeta_min <= 1.0))
          throw InputError(
              fmt::format("zeta_min = {}: must be a number in [-1, 1] or None", format_value(*zeta_min)));
        if (max_evals < 2) throw InputError(fmt::format("max_evals = {}: must be >= 2", max_evals));
        if (seed < 0) throw InputError(fmt::format("seed = {}: must be >= 0", seed));
        tune::TunerOptions t;
        t.algorithm = algorithm;
        t.global_search = global;
        t.max_evaluations = max_evals;
        t.seed = static_cast<unsigned long>(seed);
        t.xtol_rel = xtol_rel;
        t.ftol_rel = ftol_rel;
        t.quiet = true;
        throw_if_invalid(t.validate());
        throw_if_invalid(p.validate());
        tune::PmsmTuningResult r;
        {
          py::gil_scoped_release release;
          r = tune::tune_pmsm(motor, base, p, t);
        }
        py::dict d;
        d["params"] = r.summary.params;
        d["objective"] = r.summary.objective;
        d["feasible"] = r.summary.feasible;
        d["usable"] = r.summary.usable();
        d["algorithm"] = r.summary.algorithm;
        d["nlopt_result"] = r.summary.nlopt_result;
        d["message"] = r.summary.message;
        d["evaluations"] = r.summary.evaluations;
        d["baseline"] = r.baseline;
        d["baseline_objective"] = r.baseline_objective;
        d["baseline_feasible"] = r.baseline_feasible;
        d["worst_speed_pu"] = r.tuned_spectrum.p1_at_max_real;
        d["worst_current_pu"] = r.tuned_spectrum.p2_at_max_real;
        d["min_damping"] = r.tuned_spectrum.min_damping;
        // the tuned configuration: the configuration with the tuned values set
        io::Config tuned = cfg;
        for (const auto& [name, value] : r.summary.params)
          tuned.set("pmsm.observer." + name, fmt::format("{:.17g}", value));
        tuned.validate();
        d["config"] = tuned;
        return d;
      },
      py::arg("config"), py::arg("loop"), py::arg("params"), py::arg("bounds"), py::arg("speed_min"),
      py::arg("speed_max"), py::arg("points"), py::arg("current_min"), py::arg("current_max"),
      py::arg("current_points"), py::arg("torque_sign"), py::arg("zeta_min"), py::arg("algorithm"),
      py::arg("global_search"), py::arg("max_evals"), py::arg("seed"), py::arg("xtol_rel"),
      py::arg("ftol_rel"));
}

}  // namespace obstab::python
