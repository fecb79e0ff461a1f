#include "obstab/sim/pmsm_config.hpp"

#include <catch2/catch.hpp>

#include "obstab/error.hpp"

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
  CHECK_THROWS_WITH(config.set("sim.pmsm.substeps=0"), "--set: sim.pmsm.substeps = 0: must be >= 1 and <= 10000");
}
