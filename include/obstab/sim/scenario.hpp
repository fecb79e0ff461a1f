#pragma once
// Simulation scenarios as data: speed and load references and parameter steps of a drive
// simulation, in per unit of the motor's rated values, read from a TOML file. The papers'
// scenarios are such files too (scenarios/pmsm/*.toml, scenarios/im/*.toml, embedded in the
// library at build time), so that one scenario fits every motor.
//
// File format (every key is checked: unknown keys, wrong types, non-finite values and unsorted
// step times are errors "FILE:LINE: key = value as typed: rule"):
//
//   drive = "pmsm"              # required: "pmsm" or "im"
//   name = "my-step"            # required: shown in progress messages
//   description = "..."         # optional
//   t_end = 2.0                 # required: end time (s), > 0
//   speed_pu = 0.0              # speed reference at t = 0 (p.u., electrical: omega / (2 pi f_N))
//   load_pu = 0.0               # load torque at t = 0 (p.u. of the rated torque; > 0 brakes)
//   # drive = "pmsm" only:
//   R_s_factor = 1.0            # actual stator resistance / pmsm.R_s at t = 0
//   R_s_est_factor = 1.0        # observer's initial R_s estimate / pmsm.R_s
//   psi_pm_est_factor = 1.0     # observer's initial PM-flux estimate / pmsm.psi_pm
//   # drive = "im" only:
//   flux_est_factor = 1.0       # observer's initial rotor-flux estimate / actual rotor flux
//   operating_point = "most-unstable-regenerating"   # optional: speed and load at t = 0 from
//                               # the stability map (excludes speed_pu and load_pu)
//
//   [[steps]]                   # changes, times strictly increasing, 0 <= t < t_end
//   t = 0.5                     # required (s)
//   speed_pu = 1.0              # any of speed_pu, load_pu, R_s_factor (pmsm); at least one
//   ramp = 0.2                  # optional (s), >= 0: each signal of the step goes linearly from
//                               # its previous value to the new one in `ramp` seconds (0 = step);
//                               # a later step starts from the value reached by then
//
// Values are p.u. in [-10, 10] and factors in (0, 10].
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "obstab/sim/profile.hpp"

namespace obstab::sim {

struct ScenarioStep {
  double t = 0;                      // s
  std::optional<double> speed_pu;    // electrical p.u. of 2 pi f_N
  std::optional<double> load_pu;     // p.u. of the rated torque
  std::optional<double> R_s_factor;  // PMSM: actual R_s / R_s of the motor
  double ramp = 0;                   // s, >= 0 (0 = an ideal step)
};

struct Scenario {
  std::string drive;  // "pmsm" or "im"
  std::string name;
  std::string description;
  double t_end = 1.0;   // s
  double speed_pu = 0;  // at t = 0
  double load_pu = 0;   // at t = 0
  // PMSM
  double R_s_factor = 1.0;
  double R_s_est_factor = 1.0;
  double psi_pm_est_factor = 1.0;
  // IM
  double flux_est_factor = 1.0;
  std::string operating_point;  // "" or "most-unstable-regenerating"
  std::vector<ScenarioStep> steps;
};

// Parses and checks a scenario file's text. source names it in messages (a path, or
// "embedded NAME"); drive, when not empty, is the drive the file must be for ("pmsm" or "im").
// Throws InputError "<source>:<line>: <key> = <value as typed>: <rule>".
Scenario parse_scenario(const std::string& text, const std::string& source, const std::string& drive = "");
// Reads and parses the file at path; an unreadable file is a FieldError on
// "sim::read_scenario_file::path" naming the path.
Scenario read_scenario_file(const std::string& path, const std::string& drive = "");

// The embedded scenario files of a drive ("pmsm" or "im"): file name (NAME.toml) -> text.
const std::map<std::string, std::string>& embedded_scenario_files(const std::string& drive);
// Their names (file names without .toml), sorted.
std::vector<std::string> embedded_scenario_names(const std::string& drive);
// The text of an embedded scenario; throws InputError "scenario = NAME: unknown (...)".
const std::string& embedded_scenario_text(const std::string& drive, const std::string& name);
// The parsed embedded scenario.
Scenario embedded_scenario(const std::string& drive, const std::string& name);

// A signal of the scenario as a StepProfile in the drive's unit: value = (p.u. value + offset) x
// scale (R_s_added = (R_s_factor - 1) x R_s: scale R_s, offset -1). Steps that do not set the
// signal are left out; a ramp of duration d from the previous value a to the new value b has the
// slope |b - a| / d (an ideal step when d = 0 or a = b).
enum class ScenarioSignal { speed, load, R_s_factor };
StepProfile scenario_profile(const Scenario& scenario, ScenarioSignal signal, double scale,
                             double offset = 0.0);

}  // namespace obstab::sim
