#pragma once
// Scenarios of the IM drive (sim/im_drive.hpp): the experiments of paper 002 Section IV and
// scenario files (sim/scenario.hpp) for the drive's motor.
#include <string>
#include <vector>

#include "obstab/sim/im_options.hpp"
#include "obstab/sim/profile.hpp"
#include "obstab/sim/scenario.hpp"

namespace obstab::sim {

struct ImScenario {
  std::string name;
  std::string description;
  StepProfile speed_ref_rpm;  // mechanical r/min
  StepProfile load_torque;    // T_L (N m), positive = braking at positive speed (a rate limit
                              // makes a ramp; step times on sampling instants)
  double t_end = 1.0;         // s, > 0
  // Initial observer error: the observer starts with its rotor-flux estimate this many times
  // the actual flux (1 = exact start), > 0. The steady-state scenarios use it to show how fast
  // each gain design removes an estimation error at the operating frequency.
  double initial_flux_estimate_scale = 1.0;
  std::string validate() const;
};

// Scenarios of Section IV (t_end defaults shortened to what shows the property), the embedded
// scenario files scenarios/im/NAME.toml:
//   steady-100, steady-1800 (Figs. 8, 9), motoring-30 (Fig. 10), regenerating-110 (Fig. 11),
//   motoring-1800 (Fig. 12), regenerating-1800 (Fig. 13), ramp-110 (Fig. 14), unstable-regen.
// Names sorted.
std::vector<std::string> im_scenario_names();
// The embedded scenario NAME for the drive (see below). Throws InputError for an unknown name.
// unstable-regen: the point im_unstable_regen_point(options) chosen from the stability map
// (Table I drive: 200 r/min, -175 % load, w_e ~ 20.5 rad/s), constant speed reference and load.
ImScenario im_scenario(const std::string& name, const ImDriveOptions& options);
// A scenario (drive = "im") for the drive's motor: speed reference speed_pu x 60 f_N / p
// (mechanical r/min; p.u. of the electrical base 2 pi f_N, so that 1 p.u. is the synchronous
// speed at f_N: 1800 r/min for Table I), load load_pu x the rated torque, flux_est_factor as
// initial_flux_estimate_scale; operating_point = "most-unstable-regenerating" takes the initial
// speed and load from im_unstable_regen_point(options). Throws InputError when the scenario is
// not an IM one.
ImScenario im_scenario(const Scenario& scenario, const ImDriveOptions& options);

}  // namespace obstab::sim
