// See sim_common.hpp.
#include "sim_common.hpp"

#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace obstab::cli {

namespace {
// `obstab <name>`: one group for both machines, created by whichever module registers first.
CLI::App& shared_group(Cli& cli, const std::string& name, const std::string& description) {
  const auto found = cli.app().get_subcommands([&name](CLI::App* sub) { return sub->get_name() == name; });
  return found.empty() ? cli.add_group(name, description) : *found.front();
}
}  // namespace

CLI::App& add_simulate_command(Cli& cli, const std::string& machine, const std::string& description,
                               Handler handler) {
  CLI::App& group = shared_group(cli, "simulate", "time-domain drive simulations");
  return cli.add_command(group, machine, description, Output::data, std::move(handler));
}

CLI::App& add_validate_command(Cli& cli, const std::string& machine, const std::string& description,
                               Handler handler) {
  CLI::App& group = shared_group(cli, "validate", "small-signal validation against the nonlinear dynamics");
  return cli.add_command(group, machine, description, Output::json, std::move(handler));
}

void add_scenario_options(CLI::App& command, const std::string& drive, ScenarioOptions& o) {
  std::string help = "embedded scenario (p.u. of the motor's rated values; --print-scenario shows one):";
  const std::vector<std::string> names = sim::embedded_scenario_names(drive);
  for (const auto& n : names) help += "\n  " + n + ": " + sim::embedded_scenario(drive, n).description;
  o.name_option = command.add_option("--scenario", o.name, help)->check(one_of(names))->capture_default_str();
  command.add_option("--scenario-file", o.file,
                     "your scenario: a TOML file (drive = \"" + drive +
                         "\", name, t_end, [[steps]] t = ... speed_pu = ... load_pu = ... ramp = ...; see "
                         "docs/cli.md and --print-scenario); not with --scenario");
  command.add_flag("--print-scenario", o.print,
                   "write the TOML file of --scenario (to --out or stdout) instead of simulating");
}

sim::Scenario selected_scenario(const std::string& drive, const ScenarioOptions& o) {
  if (!o.file.empty()) {
    if (o.name_option != nullptr && o.name_option->count() > 0)
      throw InputError("--scenario-file = " + o.file + ": cannot be combined with --scenario = " + o.name +
                       " (give one of them)");
    return sim::read_scenario_file(o.file, drive);
  }
  return sim::embedded_scenario(drive, o.name);
}

bool print_scenario(Context& ctx, const std::string& drive, const ScenarioOptions& o) {
  if (!o.print) return false;
  if (!o.file.empty())
    throw InputError(
        "--print-scenario: writes an embedded scenario (--scenario NAME), not --scenario-file = " + o.file);
  ctx.write_text(sim::embedded_scenario_text(drive, o.name));
  return true;
}

namespace {

// "" when t_end is within both limits, else "must be <= L (s; <why>)".
std::string t_end_limit_rule(double t_end, const SimulationWork& w, const std::string& own_t_end_hint) {
  const double recorded_interval = w.sampling_period * static_cast<double>(w.record_every);
  const double rows_limit = static_cast<double>(kMaxGridPoints) * recorded_interval;
  const double steps_limit = kMaxSimulationSteps * w.sampling_period / static_cast<double>(w.substeps);
  if (t_end > rows_limit && rows_limit <= steps_limit)
    return fmt::format(
        "must be <= {:g} (s; at most {} recorded samples, {:g} s apart with {}, {} = {}; raise {} "
        "to record fewer{})",
        rows_limit, kMaxGridPoints, recorded_interval, w.sampling_input, w.decimation_option, w.record_every,
        w.decimation_option, own_t_end_hint);
  if (t_end > steps_limit)
    return fmt::format(
        "must be <= {:g} (s; at most {:g} plant RK4 steps, {:g} s apart with {}, {} = {}; the step "
        "limit is fixed{})",
        steps_limit, kMaxSimulationSteps, w.sampling_period / static_cast<double>(w.substeps),
        w.sampling_input, w.substeps_key, w.substeps, own_t_end_hint);
  return "";
}

}  // namespace

void require_t_end(double t_end, const SimulationWork& work) {
  if (!std::isfinite(t_end) || t_end < 0.0)
    throw InputError(fmt::format("--t-end = {}: must be finite and >= 0 (s; 0 = the scenario's)", t_end));
  const std::string rule = t_end_limit_rule(t_end, work, "");
  if (!rule.empty()) throw InputError(fmt::format("--t-end = {}: {}", t_end, rule));
  if (t_end > 0.0 && t_end < work.sampling_period)
    throw InputError(fmt::format("--t-end = {}: must be >= the sampling period {} s ({}; 0 = the scenario's)",
                                 t_end, format_value(work.sampling_period), work.sampling_input));
}

void require_scenario_t_end(double t_end, const SimulationWork& work, const ScenarioOptions& o) {
  // A sampling period beyond the simulated time gives no sample (and overflows the drive's
  // derived periods, e.g. the synchronized HF carrier's).
  if (!(work.sampling_period <= t_end))
    throw InputError(fmt::format("{}: the sampling period {} s must be <= the simulated time t_end = {} s",
                                 work.sampling_input, format_value(work.sampling_period),
                                 format_value(t_end)));
  const std::string rule = t_end_limit_rule(t_end, work, ", or give --t-end");
  if (!rule.empty())
    throw InputError(fmt::format("{}: t_end = {}: {}",
                                 o.file.empty() ? "--scenario " + o.name : "--scenario-file " + o.file,
                                 format_value(t_end), rule));
}

io::Table to_table(const sim::TimeSeries& series) {
  io::Table t;
  for (std::size_t c = 0; c < series.columns(); ++c) t.add_column(series.column_names()[c], series.column(c));
  return t;
}

void add_validation_summary(Json& doc, const ValidationSummary& s) {
  Json re = Json::array(), im = Json::array();
  for (const auto& e : s.eigenvalues) {
    re.push_back(e.real());
    im.push_back(e.imag());
  }
  doc["eigenvalues_re"] = re;
  doc["eigenvalues_im"] = im;
  doc["spectral_abscissa"] = s.spectral_abscissa;
  doc["linear_unstable"] = s.linear_unstable;
  doc["min_error_order"] = s.min_error_order;
  doc["max_error_order"] = s.max_error_order;
  doc["max_relative_error"] = s.max_relative_error;
}

Json error_order_json(double order) { return std::isfinite(order) ? Json(order) : Json(nullptr); }

}  // namespace obstab::cli
