// Scenarios of the IM drive. See include/obstab/sim/im_scenarios.hpp.
#include "obstab/sim/im_scenarios.hpp"

#include <cmath>

#include "im_common.hpp"
#include "obstab/error.hpp"
#include "obstab/sim/im_validation.hpp"

namespace obstab::sim {

using namespace im_detail;

// ---- profiles and scenarios ---------------------------------------------------------------------

std::string ImScenario::validate() const {
  std::string why = speed_ref_rpm.validate("speed_ref_rpm");
  if (!why.empty()) return why;
  why = load_torque.validate("load_torque");
  if (!why.empty()) return why;
  if (!finite_positive(t_end)) return rule_message("t_end", t_end, "must be > 0 (s)");
  if (!finite_positive(initial_flux_estimate_scale))
    return rule_message("initial_flux_estimate_scale", initial_flux_estimate_scale, "must be > 0");
  return "";
}

std::vector<std::string> im_scenario_names() { return embedded_scenario_names("im"); }

ImScenario im_scenario(const Scenario& scenario, const ImDriveOptions& options) {
  if (scenario.drive != "im")
    throw InputError("scenario " + scenario.name + ": drive = \"" + scenario.drive +
                     "\": must be \"im\" for the IM drive");
  const double T_N = options.plant.rated_torque();
  // 1 p.u. = electrical 2 pi f_N: the synchronous speed 60 f_N / p (r/min).
  const double rpm_base = 60.0 * options.plant.f_N / options.plant.pole_pairs();
  ImScenario s;
  s.name = scenario.name;
  s.description = scenario.description;
  s.speed_ref_rpm = scenario_profile(scenario, ScenarioSignal::speed, rpm_base);
  s.load_torque = scenario_profile(scenario, ScenarioSignal::load, T_N);
  s.t_end = scenario.t_end;
  s.initial_flux_estimate_scale = scenario.flux_est_factor;
  if (scenario.operating_point == "most-unstable-regenerating") {
    // Table I drive: 200 r/min, -175 % load, w_e = w_r + w_slip ~ 41.9 - 21.4 = 20.5 rad/s, where
    // the linear closed loop of the conventional gains (k = 1.3) has a pole at +10.2 1/s.
    const ImMapChoice point = im_unstable_regen_point(options);
    s.description += ": " + describe_number(point.speed_rpm) + " r/min, " +
                     describe_number(100.0 * point.load_pu) + " % load";
    s.speed_ref_rpm.initial = point.speed_rpm;
    s.load_torque.initial = point.load_pu * T_N;
  }
  return s;
}

ImScenario im_scenario(const std::string& name, const ImDriveOptions& options) {
  return im_scenario(embedded_scenario("im", name), options);
}

}  // namespace obstab::sim
