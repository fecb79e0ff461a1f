// Tests of the IM drive's configuration reader (register_im_drive_config, read_im_drive_options in
// include/obstab/sim/im_drive.hpp): the im.* keys of the im module reach the simulation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "obstab/error.hpp"
#include "obstab/im/config.hpp"
#include "obstab/sim/im_drive.hpp"

using namespace obstab::sim;
using obstab::im::ObserverMethod;

TEST_CASE("IM drive configuration defaults are the Table I drive", "[sim][im][im_config]") {
  obstab::io::Schema schema;
  register_im_drive_config(schema);  // registers the im.* keys too (no im module here)
  REQUIRE(schema.find("im.R_s") != nullptr);
  const obstab::io::Config config(schema);
  const ImDriveOptions o = read_im_drive_options(config);
  const ImDriveOptions d;
  CHECK(o.plant.R_s == d.plant.R_s);
  CHECK(o.plant.L_s == d.plant.L_s);
  CHECK(o.plant.L_r == d.plant.L_r);
  CHECK(o.observer_model.L_m == d.observer_model.L_m);
  CHECK(o.observer.method == d.observer.method);
  CHECK(o.observer.k == d.observer.k);
  CHECK(o.speed.K_P == d.speed.K_P);
  CHECK(o.speed.K_I == d.speed.K_I);
  CHECK(o.control.rotor_flux_ref == d.control.rotor_flux_ref);
  CHECK(o.T_s == d.T_s);
  CHECK(o.mechanics.J == d.mechanics.J);
}

TEST_CASE("im.* motor, gain, adaptation and flux keys reach the IM drive simulation",
          "[sim][im][im_config]") {
  // Each key below must reach the drive (a reader that used Table I regardless would fail).
  obstab::io::Schema schema;
  register_im_drive_config(schema);
  obstab::io::Config config(schema);
  config.set("im.R_s=0.5");
  config.set("im.R_r=0.3");
  config.set("im.P_N=3000");
  config.set("im.rotor_flux=0.4");
  config.set("im.observer.method=conventional");
  config.set("im.observer.k=1.5");
  config.set("im.speed.K_P=7");
  config.set("im.speed.K_I=5000");
  config.set("sim.im.J=0.1");
  const ImDriveOptions o = read_im_drive_options(config);
  CHECK(o.plant.R_s == 0.5);
  CHECK(o.plant.R_r == 0.3);
  CHECK(o.observer_model.R_s == 0.5);  // the observer's copy: same parameters, separate object
  CHECK(o.plant.P_N == 3000.0);
  CHECK(o.observer.method == ObserverMethod::conventional);
  CHECK(o.observer.k == 1.5);
  CHECK(o.speed.K_P == 7.0);
  CHECK(o.speed.K_I == 5000.0);
  CHECK(o.control.rotor_flux_ref == 0.4);
  CHECK(o.mechanics.J == 0.1);

  // In the simulation: the plant starts at the configured flux and stays there (no load).
  ImScenario s = im_scenario("steady-100", o);
  s.initial_flux_estimate_scale = 1.0;
  s.t_end = 0.05;
  const ImSimulationResult r = simulate_im_drive(o, s);
  REQUIRE_FALSE(r.diverged);
  const auto& flux = r.series.column("rotor_flux");
  CHECK(flux.front() == Approx(0.4).epsilon(1e-12));
  double worst = 0;
  for (double v : flux) worst = std::max(worst, std::abs(v - 0.4));
  CHECK(worst < 1e-3);  // Vs: the flux PI holds it (measured in the test run; integration differences)
  // The loads scale with the configured motor's rated torque (P_N / rated speed).
  const ImScenario m = im_scenario("motoring-30", o);
  CHECK(m.load_torque(0.3) == Approx(1.25 * o.plant.rated_torque()).epsilon(1e-12));
  CHECK(o.plant.rated_torque() == Approx(3000.0 / (1745.0 * 2 * M_PI / 60)).epsilon(1e-12));
}

TEST_CASE("IM drive configuration: bad im.* values are rejected by the im module's rules",
          "[sim][im][im_config]") {
  obstab::io::Schema schema;
  register_im_drive_config(schema);
  obstab::io::Config config(schema);
  CHECK_THROWS_AS(config.set("im.R_s=-0.1"), obstab::InputError);
  CHECK_THROWS_WITH(config.set("im.observer.method=luenberger"), Catch::Contains("im.observer.method"));
  // the obstab CLI's schema already has the im module's keys: not registered twice
  obstab::io::Schema cli_schema;
  obstab::im::register_config(cli_schema);
  CHECK_NOTHROW(register_im_drive_config(cli_schema));
}
