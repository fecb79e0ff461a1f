#pragma once
// Plumbing shared by the time-domain commands of both machines (src/cli/sim_pmsm_commands.cpp,
// src/cli/sim_im_commands.cpp): the `obstab simulate` / `obstab validate` groups, the time series
// as a table, and the part of the `validate` JSON document that both machines write.
#include <complex>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "obstab/sim/scenario.hpp"
#include "obstab/sim/time_series.hpp"

namespace obstab::cli {

// `obstab simulate <machine>`: a Data command (--format csv|json, --out) in the shared group.
CLI::App& add_simulate_command(Cli& cli, const std::string& machine, const std::string& description,
                               Handler handler);
// `obstab validate <machine>`: a Json command in the shared group.
CLI::App& add_validate_command(Cli& cli, const std::string& machine, const std::string& description,
                               Handler handler);

// The scenario options of `simulate <drive>` (drive "pmsm" or "im"): --scenario NAME (an embedded
// scenario, listed with its description in --help; default default_name), --scenario-file FILE
// (a user's scenario file; exclusive with --scenario) and --print-scenario (write the scenario
// file of --scenario instead of simulating, to copy and edit).
struct ScenarioOptions {
  explicit ScenarioOptions(std::string default_name) : name(std::move(default_name)) {}
  std::string name;
  std::string file;
  bool print = false;
  CLI::Option* name_option = nullptr;
};
void add_scenario_options(CLI::App& command, const std::string& drive, ScenarioOptions& options);
// The selected scenario. Throws InputError when both --scenario and --scenario-file are given,
// and for a bad file ("FILE:LINE: key = value: rule").
sim::Scenario selected_scenario(const std::string& drive, const ScenarioOptions& options);
// --print-scenario: writes the embedded file of --scenario and returns true (the caller stops);
// false without --print-scenario. InputError with --scenario-file.
bool print_scenario(Context& ctx, const std::string& drive, const ScenarioOptions& options);

// Most plant RK4 steps one `simulate` run may take (t_end / T_s x substeps): about a minute or
// two of CPU on a current core. Not configurable.
constexpr double kMaxSimulationSteps = 1e8;

// The inputs that decide how much work a simulated second is, with the keys or options that set
// them (for the messages).
struct SimulationWork {
  double sampling_period = 0;     // T_s (s)
  std::string sampling_input;     // e.g. "sim.pmsm.f_s = 5000" or "sim.im.T_s = 0.0001"
  long record_every = 1;          // every n-th sample is recorded
  std::string decimation_option;  // "--record-every" or "sim.im.record_every"
  long substeps = 1;              // plant RK4 steps per sampling period
  std::string substeps_key;       // "sim.pmsm.substeps" or "sim.im.plant_substeps"
};

// --t-end of `simulate`: finite and >= 0 (0 = the scenario's end time), short enough that the
// recorded series has at most kMaxGridPoints rows (one per record_every x T_s seconds) and that
// the plant takes at most kMaxSimulationSteps RK4 steps. Throws InputError "--t-end = <value>:
// must be <= ... (s; ...)" naming the inputs that set the limit and the one that raises it.
void require_t_end(double t_end, const SimulationWork& work);

// The scenario's own t_end (used when --t-end is 0) within the same limits: InputError
// "--scenario-file FILE: t_end = <value>: must be <= ..." otherwise.
void require_scenario_t_end(double t_end, const SimulationWork& work, const ScenarioOptions& options);

// Every column of the series, in order, under its name.
io::Table to_table(const sim::TimeSeries& series);

// The keys common to `validate pmsm` and `validate im`, in this order: eigenvalues_re,
// eigenvalues_im (of the linear model A), spectral_abscissa (1/s), linear_unstable,
// min_error_order, max_error_order, max_relative_error.
struct ValidationSummary {
  std::vector<std::complex<double>> eigenvalues;
  double spectral_abscissa = 0;
  bool linear_unstable = false;
  double min_error_order = 0, max_error_order = 0, max_relative_error = 0;
};
void add_validation_summary(Json& doc, const ValidationSummary& summary);
// An error order as JSON: the number, or null when it is not finite (the trajectory error is at
// the integration floor: the trajectories agree to roundoff).
Json error_order_json(double order);
/// The fields every `validate` case has, from a case struct of sim::validate_im_small_signal or
/// sim::validate_pmsm_small_signal: state, size, error, relative_error, error_order (null at the
/// integration floor), growth_linear, growth_nonlinear. Callers add their own fields.
template <class Case>
Json validation_case_json(const Case& c) {
  Json j;
  j["state"] = c.state;
  j["size"] = c.size;
  j["error"] = c.error;
  j["relative_error"] = c.relative_error;
  j["error_order"] = error_order_json(c.error_order);
  j["growth_linear"] = c.growth_linear;
  j["growth_nonlinear"] = c.growth_nonlinear;
  return j;
}

}  // namespace obstab::cli
