#include "obstab/sim/pmsm_config.hpp"

#include <catch2/catch.hpp>

#include "obstab/error.hpp"
#include "obstab/pmsm/config.hpp"

using namespace obstab::sim;

TEST_CASE("drive configuration defaults reproduce the Section V scenario set-up", "[sim][pmsm_config]") {
  obstab::io::Schema schema;
  register_pmsm_drive_config(schema);
  const obstab::io::Config config(schema);
  const PmsmSimulation a = read_pmsm_simulation(config, PmsmScenario::resistance_adaptation, true);
  const PmsmSimulation b = pmsm_scenario(PmsmScenario::resistance_adaptation);
  CHECK(a.sampling.sampling_period == b.sampling.sampling_period);
  CHECK(a.sampling.substeps == b.sampling.substeps);
  CHECK(a.sampling.computational_delay == b.sampling.computational_delay);
  CHECK(a.controller.control.U_dc == b.controller.control.U_dc);
  CHECK(a.controller.control.torque_limit == b.controller.control.torque_limit);
  CHECK(a.controller.control.speed_bandwidth_pu == b.controller.control.speed_bandwidth_pu);
  CHECK(a.controller.control.current_bandwidth_pu == b.controller.control.current_bandwidth_pu);
  CHECK(a.controller.control.bpf_quality == b.controller.control.bpf_quality);
  CHECK(a.controller.motor.R_s == b.controller.motor.R_s);
  CHECK(a.t_end == b.t_end);
}

TEST_CASE("drive configuration keys override the set-up and are checked", "[sim][pmsm_config]") {
  obstab::io::Schema schema;
  register_pmsm_drive_config(schema);
  obstab::io::Config config(schema);
  config.set("sim.pmsm.f_s=10000");
  config.set("sim.pmsm.computational_delay=false");
  config.set("sim.pmsm.U_dc=600");
  const PmsmSimulation s = read_pmsm_simulation(config, PmsmScenario::flux_adaptation, false);
  CHECK(s.sampling.sampling_period == Approx(1e-4).epsilon(1e-15));
  CHECK(s.controller.sampling_period == s.sampling.sampling_period);
  CHECK_FALSE(s.controller.computational_delay);
  CHECK(s.controller.control.U_dc == 600.0);
  CHECK_FALSE(s.controller.control.flux_adaptation);
  CHECK_THROWS_WITH(config.set("sim.pmsm.substeps=0"),
                    "set: sim.pmsm.substeps = 0: must be >= 1 and <= 10000");
}

TEST_CASE("pmsm.* motor and observer keys reach the drive simulation", "[sim][pmsm_config]") {
  // The drive reads the motor and the observer tuning with the pmsm module's readers: a --set of a
  // pmsm.* key changes the plant, the controller's model and the recorded time series.
  obstab::io::Schema schema;
  register_pmsm_drive_config(schema);  // registers the pmsm.* keys too (no pmsm module here)
  REQUIRE(schema.find("pmsm.R_s") != nullptr);
  obstab::io::Config config(schema);
  config.set("pmsm.R_s=4.2");
  config.set("pmsm.psi_pm=0.5");
  config.set("pmsm.observer.alpha_R_pu=0.05");
  config.set("pmsm.observer.u_c=30");
  PmsmSimulation s = read_pmsm_simulation(config, PmsmScenario::resistance_adaptation, true);
  CHECK(s.plant.motor.R_s == 4.2);
  CHECK(s.plant.motor.psi_pm == 0.5);
  CHECK(s.controller.motor.R_s == 0.85 * 4.2);  // the scenario's initial estimate: 15 % low
  CHECK(s.controller.tuning.alpha_R_pu == 0.05);
  CHECK(s.controller.tuning.u_c == 30.0);
  CHECK(s.controller.tuning.psi_schedule == obstab::pmsm::PsiSchedule::scheduled);  // sim.pmsm.psi_schedule
  // ... and in the output: R_s (plant) and R_s_est (observer) columns at t = 0
  s.t_end = 0.002;
  const TimeSeries ts = simulate_pmsm(s);
  CHECK(ts.at(0, "R_s") == 4.2);
  CHECK(ts.at(0, "R_s_est") == Approx(0.85 * 4.2).epsilon(1e-12));  // before any adaptation step
  CHECK(ts.at(0, "psi_pm") == 0.5);
  // the drive's own k_psi key
  config.set("sim.pmsm.psi_schedule=constant");
  CHECK(read_pmsm_simulation(config, PmsmScenario::flux_adaptation, true).controller.tuning.psi_schedule ==
        obstab::pmsm::PsiSchedule::constant);
}

TEST_CASE("bad pmsm.* values are reported by the pmsm module's rules", "[sim][pmsm_config]") {
  obstab::io::Schema schema;
  register_pmsm_drive_config(schema);
  obstab::io::Config config(schema);
  CHECK_THROWS_WITH(config.set("pmsm.R_s=-1"), Catch::Contains("pmsm.R_s = -1: must be > 0"));
  // a schema that has the pmsm module's keys already (the obstab CLI) is not registered twice
  obstab::io::Schema cli_schema;
  obstab::pmsm::register_config(cli_schema);
  CHECK_NOTHROW(register_pmsm_drive_config(cli_schema));
}

TEST_CASE("a PMSM carrier frequency the drive cannot apply is an error, not a silent override",
          "[sim][pmsm_config]") {
  // The drive's carrier is synchronized to the sampling: f_c = f_s / carrier_samples.
  obstab::io::Schema schema;
  register_pmsm_drive_config(schema);
  obstab::io::Config config(schema);
  config.set("pmsm.observer.f_c=1000");
  CHECK_THROWS_WITH(
      read_pmsm_simulation(config, PmsmScenario::flux_adaptation, true),
      "pmsm.observer.f_c = 1000: the drive's carrier is f_c = sim.pmsm.f_s / "
      "sim.pmsm.carrier_samples = 833.3333333333334 (Hz); set those keys to change it");  // 5000 / 6
  config.set("sim.pmsm.carrier_samples=5");  // 5000 / 5 = 1000 Hz: consistent
  CHECK_NOTHROW(read_pmsm_simulation(config, PmsmScenario::flux_adaptation, true));
  obstab::io::Config same(schema);
  same.set("pmsm.observer.f_c=833");  // the Section V value, within 1 % of 5000 / 6
  CHECK_NOTHROW(read_pmsm_simulation(same, PmsmScenario::flux_adaptation, true));
}
