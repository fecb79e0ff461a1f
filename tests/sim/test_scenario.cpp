#include "obstab/sim/scenario.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "obstab/error.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_drive.hpp"

#include "../support/motors.hpp"

using namespace obstab::sim;

namespace {

// Every evaluation of two profiles on a grid of times (and at each step time) is bit-identical.
void check_same_signal(const StepProfile& a, const StepProfile& b, double t_end) {
  std::vector<double> times;
  for (int k = 0; k <= 4000; ++k) times.push_back(t_end * k / 4000.0);
  for (const auto& s : a.steps) times.push_back(s.first);
  for (const auto& s : b.steps) times.push_back(s.first);
  for (double t : times) {
    INFO("t = " << t);
    CHECK(a(t) == b(t));
  }
}

void check_same_profile(const StepProfile& a, const StepProfile& b) {
  CHECK(a.initial == b.initial);
  REQUIRE(a.steps.size() == b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    CHECK(a.steps[i].first == b.steps[i].first);
    CHECK(a.steps[i].second == b.steps[i].second);
  }
}

// Reference for the embedded files: the Section V set-ups of paper 001 written out in C++ with
// absolute values for the Table I motor.
PmsmSimulation reference_pmsm(PmsmScenario scenario) {
  const obstab::pmsm::MotorParameters motor;
  const obstab::pmsm::BaseValues b = obstab::pmsm::base_values(motor);
  PmsmSimulation sim;
  sim.plant.motor = motor;
  sim.controller.motor = motor;
  switch (scenario) {
    case PmsmScenario::flux_adaptation:
      sim.controller.motor.psi_pm = 1.15 * motor.psi_pm;
      sim.controller.speed_ref = StepProfile(0.0, {{0.5, 0.5 * b.omega_B}});
      sim.plant.load_torque = StepProfile(0.0, {{1.0, motor.T_N}});
      sim.t_end = 1.5;
      break;
    case PmsmScenario::resistance_adaptation:
      sim.controller.motor.R_s = 0.85 * motor.R_s;
      sim.plant.load_torque = StepProfile(0.0, {{1.0, motor.T_N}});
      sim.plant.R_s_added = StepProfile(0.0, {{2.0, 1.0}});
      sim.t_end = 3.0;
      break;
    case PmsmScenario::resistance_error:
      sim.controller.motor.R_s = 1.15 * motor.R_s;
      sim.plant.load_torque = StepProfile(0.0, {{1.0, motor.T_N}});
      sim.controller.speed_ref = StepProfile(0.0, {{2.0, 0.15 * b.omega_B}});
      sim.t_end = 3.0;
      break;
  }
  return sim;
}

// Reference for the embedded files: the Section IV scenarios of paper 002 written out in C++ with
// absolute values for the Table I drive (r/min, N m), except unstable-regen.
ImScenario reference_im(const std::string& name, double T_N) {
  ImScenario s;
  s.name = name;
  const auto steps = [&](double rpm, double sign) {
    s.speed_ref_rpm = StepProfile(rpm);
    const double a = sign * 1.25 * T_N, b = sign * 1.5 * T_N;
    s.load_torque = StepProfile(0.0, {{0.25, a}, {1.25, 0.0}, {1.75, b}, {2.75, 0.0}});
    s.t_end = 3.25;
  };
  if (name == "steady-100" || name == "steady-1800") {
    s.speed_ref_rpm = StepProfile(name == "steady-100" ? 100.0 : 1800.0);
    s.load_torque = StepProfile(0.0);
    s.t_end = 0.5;
    s.initial_flux_estimate_scale = 0.9;
  } else if (name == "motoring-30") {
    steps(30.0, 1.0);
  } else if (name == "regenerating-110") {
    steps(110.0, -1.0);
  } else if (name == "motoring-1800") {
    steps(1800.0, 1.0);
  } else if (name == "regenerating-1800") {
    steps(1800.0, -1.0);
  } else if (name == "ramp-110") {
    s.speed_ref_rpm = StepProfile(110.0);
    s.load_torque = StepProfile(0.0, {{0.5, -1.5 * T_N}});
    s.load_torque.rate_limit = 1.5 * T_N / 15.0;
    s.t_end = 16.5;
  }
  return s;
}

std::string error_of(const std::string& text, const std::string& drive = "") {
  try {
    parse_scenario(text, "my.toml", drive);
  } catch (const obstab::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string pmsm_head = "drive = \"pmsm\"\nname = \"x\"\nt_end = 2.0\n";  // lines 1-3
const std::string im_head = "drive = \"im\"\nname = \"x\"\nt_end = 2.0\n";

}  // namespace

TEST_CASE("the embedded PMSM scenarios are the Section V set-ups exactly", "[sim][scenario]") {
  for (auto which :
       {PmsmScenario::flux_adaptation, PmsmScenario::resistance_adaptation, PmsmScenario::resistance_error}) {
    INFO(to_string(which));
    const PmsmSimulation file = pmsm_scenario(which);
    const PmsmSimulation ref = reference_pmsm(which);
    CHECK(file.t_end == ref.t_end);
    CHECK(file.controller.motor.R_s == ref.controller.motor.R_s);
    CHECK(file.controller.motor.psi_pm == ref.controller.motor.psi_pm);
    check_same_profile(file.controller.speed_ref, ref.controller.speed_ref);
    check_same_profile(file.plant.load_torque, ref.plant.load_torque);
    check_same_profile(file.plant.R_s_added, ref.plant.R_s_added);
    CHECK(file.controller.speed_ref.step_rates.empty());
    CHECK(file.plant.load_torque.step_rates.empty());
  }
  // The +1 Ohm of Fig. 10 as a factor of the Table I R_s = 3.59 Ohm: the file's double gives it
  // exactly, (1.2785515320334262 - 1) x 3.59 = 1.0.
  CHECK((1.2785515320334262 - 1.0) * 3.59 == 1.0);
  // The resistance-error factor still replaces the file's 1.15.
  CHECK(pmsm_scenario(PmsmScenario::resistance_error, {}, {}, true, 1.28).controller.motor.R_s ==
        1.28 * 3.59);
}

TEST_CASE("the embedded IM scenarios are the Section IV scenarios exactly", "[sim][scenario]") {
  const ImDriveOptions o;
  const double T_N = o.plant.rated_torque();
  // 1 p.u. = 60 f_N / p = 60 x 60 / 2 = 1800 r/min for Table I; the files' speeds 1/18, 1/60 and
  // 11/180 p.u. are written as the doubles that give 100, 30 and 110 r/min exactly.
  CHECK(0.05555555555555555 * 1800.0 == 100.0);
  CHECK(0.016666666666666666 * 1800.0 == 30.0);
  CHECK(0.06111111111111111 * 1800.0 == 110.0);
  for (const char* name : {"steady-100", "steady-1800", "motoring-30", "regenerating-110", "motoring-1800",
                           "regenerating-1800", "ramp-110"}) {
    INFO(name);
    const ImScenario file = im_scenario(name, o);
    const ImScenario ref = reference_im(name, T_N);
    CHECK(file.name == ref.name);
    CHECK(file.t_end == ref.t_end);
    CHECK(file.initial_flux_estimate_scale == ref.initial_flux_estimate_scale);
    check_same_profile(file.speed_ref_rpm, ref.speed_ref_rpm);
    check_same_profile(file.load_torque, ref.load_torque);
    // ramp-110: the reference's profile-wide rate limit 1.5 T_N / 15 and the file's per-step ramp of
    // 15 s give the same load at every time (two computational paths of StepProfile).
    check_same_signal(file.load_torque, ref.load_torque, file.t_end);
    check_same_signal(file.speed_ref_rpm, ref.speed_ref_rpm, file.t_end);
  }
  // unstable-regen: constant speed and load at the stability map's point, 2 s, 1 % flux kick.
  const ImMapChoice point = im_unstable_regen_point(o);
  const ImScenario unstable = im_scenario("unstable-regen", o);
  CHECK(unstable.speed_ref_rpm.initial == point.speed_rpm);
  CHECK(unstable.speed_ref_rpm.steps.empty());
  CHECK(unstable.load_torque.initial == point.load_pu * T_N);
  CHECK(unstable.load_torque.steps.empty());
  CHECK(unstable.t_end == 2.0);
  CHECK(unstable.initial_flux_estimate_scale == 0.99);
  CHECK(unstable.description ==
        "regenerating point of the conventional gains' unstable region chosen from the stability map: "
        "200 r/min, -175 % load");
  const ImScenario ramp = im_scenario("ramp-110", o);
  REQUIRE(ramp.load_torque.step_rates.size() == 1);
  CHECK(ramp.load_torque.step_rates[0] == 1.5 * T_N / 15.0);
}

TEST_CASE("embedded scenario files: names match the files, every one parses", "[sim][scenario]") {
  CHECK(embedded_scenario_names("pmsm") ==
        std::vector<std::string>{"flux-adaptation", "resistance-adaptation", "resistance-error"});
  CHECK(embedded_scenario_names("im").size() == 8);
  for (const char* drive : {"pmsm", "im"})
    for (const auto& name : embedded_scenario_names(drive)) {
      const Scenario s = embedded_scenario(drive, name);
      CHECK(s.name == name);
      CHECK(s.drive == drive);
      CHECK_FALSE(s.description.empty());
    }
  CHECK_THROWS_WITH(embedded_scenario("pmsm", "fig7"),
                    "scenario = fig7: unknown (flux-adaptation, resistance-adaptation, resistance-error)");
  CHECK_THROWS_WITH(im_scenario("no-such", ImDriveOptions{}),
                    Catch::StartsWith("scenario = no-such: unknown ("));
}

TEST_CASE("a scenario file parses into p.u. values and steps", "[sim][scenario]") {
  const Scenario s = parse_scenario(
      "# comment\n"
      "drive = \"pmsm\"\nname = \"step\"\ndescription = \"d\"\nt_end = 2\nspeed_pu = -0.1\nload_pu = 0.25\n"
      "R_s_factor = 1.1\nR_s_est_factor = 0.9\npsi_pm_est_factor = 1.05\n"
      "[[steps]]\nt = 0\nspeed_pu = 0.5\nramp = 0.2\n"
      "[[steps]]\nt = 1.5\nload_pu = 1\nR_s_factor = 1.5\n",
      "f.toml");
  CHECK(s.drive == "pmsm");
  CHECK(s.name == "step");
  CHECK(s.description == "d");
  CHECK(s.t_end == 2.0);  // an integer is a number
  CHECK(s.speed_pu == -0.1);
  CHECK(s.load_pu == 0.25);
  CHECK(s.R_s_factor == 1.1);
  CHECK(s.R_s_est_factor == 0.9);
  CHECK(s.psi_pm_est_factor == 1.05);
  REQUIRE(s.steps.size() == 2);
  CHECK(s.steps[0].t == 0.0);
  CHECK(s.steps[0].speed_pu == 0.5);
  CHECK_FALSE(s.steps[0].load_pu);
  CHECK(s.steps[0].ramp == 0.2);
  CHECK(s.steps[1].t == 1.5);
  CHECK(s.steps[1].load_pu == 1.0);
  CHECK(s.steps[1].R_s_factor == 1.5);
  CHECK(s.steps[1].ramp == 0.0);
}

TEST_CASE("scenario file errors name FILE:LINE, the key, the value as typed and the rule",
          "[sim][scenario]") {
  CHECK(error_of(pmsm_head + "sped_pu = 1\n") ==
        "my.toml:4: unknown key 'sped_pu' (drive = \"pmsm\" scenarios know: drive, name, description, t_end, "
        "speed_pu, load_pu, steps, R_s_factor, R_s_est_factor, psi_pm_est_factor)");
  CHECK(error_of("drive = \"pmsm\"\nname = \"x\"\nt_end = \"1\"\n") ==
        "my.toml:3: t_end = \"1\": must be a number (s)");
  // the value as typed, not as parsed
  CHECK(error_of(pmsm_head + "speed_pu = 15.0e0\n") ==
        "my.toml:4: speed_pu = 15.0e0: must be in [-10, 10] (p.u.; 1 = rated)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 1.0\nspeed_pu = 0.5\n[[steps]]\nt = 0.5\nload_pu = 1\n") ==
        "my.toml:8: steps[1].t = 0.5: must be > the previous step's t = 1 (s; steps in time order)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 1.0\nspeed_pu = 0.5\n[[steps]]\nt = 1.0\nload_pu = 1\n") ==
        "my.toml:8: steps[1].t = 1.0: must be > the previous step's t = 1 (s; steps in time order)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 1.0\nspeed_pu = nan\n") ==
        "my.toml:6: steps[0].speed_pu = nan: must be finite (p.u.)");
  CHECK(error_of(pmsm_head + "load_pu = -inf\n") == "my.toml:4: load_pu = -inf: must be finite (p.u.)");
  CHECK(error_of("drive = \"pmsm\"\nname = \"x\"\nt_end = 0\n") == "my.toml:3: t_end = 0: must be > 0 (s)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 2.5\nspeed_pu = 0.5\n") ==
        "my.toml:5: steps[0].t = 2.5: must be < t_end = 2 (s)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = -0.1\nspeed_pu = 0.5\n") ==
        "my.toml:5: steps[0].t = -0.1: must be >= 0 (s)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 0.1\nspeed_pu = 0.5\nramp = -1\n") ==
        "my.toml:7: steps[0].ramp = -1: must be >= 0 (s; 0 = a step)");
  CHECK(error_of(pmsm_head + "[[steps]]\nspeed_pu = 0.5\n") ==
        "my.toml:4: steps[0].t: missing (every [[steps]] needs its time t, s)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 0.5\n") ==
        "my.toml:4: steps[0]: sets nothing (give speed_pu, load_pu or R_s_factor)");
  CHECK(error_of(pmsm_head + "[[steps]]\nt = 0.5\nspeed = 1\n") ==
        "my.toml:6: unknown key 'speed' in [[steps]] (drive = \"pmsm\" steps know: t, speed_pu, load_pu, "
        "ramp, R_s_factor)");
  CHECK(error_of(im_head + "[[steps]]\nt = 0.5\nR_s_factor = 2\n") ==
        "my.toml:6: unknown key 'R_s_factor' in [[steps]] (drive = \"im\" steps know: t, speed_pu, load_pu, "
        "ramp)");
  CHECK(error_of(im_head + "R_s_est_factor = 0.9\n") ==
        "my.toml:4: unknown key 'R_s_est_factor' (drive = \"im\" scenarios know: drive, name, description, "
        "t_end, "
        "speed_pu, load_pu, steps, flux_est_factor, operating_point)");
  CHECK(error_of(pmsm_head + "steps = 3\n") ==
        "my.toml:4: steps = 3: must be an array of tables ([[steps]] with t = ... and the values)");
  CHECK(error_of(pmsm_head + "R_s_est_factor = 0\n") ==
        "my.toml:4: R_s_est_factor = 0: must be > 0 and <= 10 (factor; 1 = the motor's value)");
  CHECK(error_of(pmsm_head + "[limits]\na = 1\n") ==
        "my.toml:4: unknown key 'limits' (drive = \"pmsm\" scenarios know: drive, name, description, t_end, "
        "speed_pu, load_pu, steps, R_s_factor, R_s_est_factor, psi_pm_est_factor)");
  CHECK(error_of("drive = \"dc\"\n") == "my.toml:1: drive = \"dc\": must be \"pmsm\" or \"im\"");
  CHECK(error_of("drive = 1\n") == "my.toml:1: drive = 1: must be a string");
  CHECK(error_of(im_head, "pmsm") ==
        "my.toml:1: drive = \"im\": must be \"pmsm\": the scenario is run on the pmsm drive");
  CHECK(error_of("name = \"x\"\n") ==
        "my.toml: drive: missing (required: drive = \"pmsm\" or drive = \"im\")");
  CHECK(error_of("drive = \"im\"\nt_end = 1\n") == "my.toml: name: missing (required: name = \"...\")");
  CHECK(error_of("drive = \"im\"\nname = \"x\"\n") ==
        "my.toml: t_end: missing (required: the end time in s, > 0)");
  CHECK(error_of(im_head + "operating_point = \"lowest\"\n") ==
        "my.toml:4: operating_point = \"lowest\": must be \"most-unstable-regenerating\" (or leave it out)");
  CHECK(
      error_of(im_head + "operating_point = \"most-unstable-regenerating\"\nspeed_pu = 0.1\n") ==
      "my.toml:4: operating_point = \"most-unstable-regenerating\": sets the speed and load at t = 0: leave "
      "out speed_pu and load_pu");
  CHECK_THAT(error_of("drive = [\n"), Catch::StartsWith("my.toml:1: invalid TOML: "));
  CHECK(error_of(std::string("drive\0", 6)) == "my.toml: not a TOML file (contains NUL bytes; binary file?)");
  CHECK_THAT(
      [] {
        try {
          read_scenario_file("/nonexistent/s.toml", "pmsm");
        } catch (const obstab::InputError& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      Catch::StartsWith("sim::read_scenario_file::path = /nonexistent/s.toml: cannot read the file ("));
}

TEST_CASE("scenario profiles: p.u. scaled, ramps as slopes over the previous value", "[sim][scenario]") {
  const Scenario s = parse_scenario(pmsm_head +
                                        "speed_pu = 0.2\n"
                                        "[[steps]]\nt = 0.5\nspeed_pu = 1.0\nramp = 0.4\n"
                                        "[[steps]]\nt = 1.0\nload_pu = 0.5\n"
                                        "[[steps]]\nt = 1.5\nspeed_pu = 0.0\nR_s_factor = 1.5\nramp = 0.1\n",
                                    "f.toml");
  // speed: scale 100 -> initial 20; at 0.5 s a ramp to 100 over 0.4 s: slope (100 - 20) / 0.4 = 200
  // per s, so 20 + 200 x 0.2 = 60 at t = 0.7 s, 100 from 0.9 s; at 1.5 s a ramp to 0 in 0.1 s:
  // slope 1000, 100 - 1000 x 0.05 = 50 at 1.55 s.
  const StepProfile speed = scenario_profile(s, ScenarioSignal::speed, 100.0);
  CHECK(speed.initial == Approx(20.0));
  REQUIRE(speed.steps.size() == 2);
  REQUIRE(speed.step_rates.size() == 2);
  CHECK(speed.step_rates[0] == Approx(200.0));
  CHECK(speed.step_rates[1] == Approx(1000.0));
  CHECK(speed(0.49) == Approx(20.0));
  CHECK(speed(0.7) == Approx(60.0));
  CHECK(speed(0.95) == Approx(100.0));
  CHECK(speed(1.55) == Approx(50.0));
  CHECK(speed(1.9) == Approx(0.0).margin(1e-12));
  // load: scale 16 N m, one ideal step 0 -> 8 N m at 1 s (no rates)
  const StepProfile load = scenario_profile(s, ScenarioSignal::load, 16.0);
  CHECK(load.initial == 0.0);
  REQUIRE(load.steps.size() == 1);
  CHECK(load.steps[0].second == 8.0);
  CHECK(load.step_rates.empty());
  CHECK(load(0.99) == 0.0);
  CHECK(load(1.0) == 8.0);
  // R_s_added = (factor - 1) x R_s with R_s = 1.2 Ohm: 0 -> 0.6 Ohm at 1.5 s, ramped over 0.1 s:
  // 0.3 Ohm at 1.55 s.
  const StepProfile added = scenario_profile(s, ScenarioSignal::R_s_factor, 1.2, -1.0);
  CHECK(added.initial == 0.0);
  REQUIRE(added.steps.size() == 1);
  CHECK(added.steps[0].second == Approx(0.6));
  CHECK(added(1.55) == Approx(0.3));
}

TEST_CASE("user scenarios on non-paper motors: p.u. of each motor's rated values", "[sim][scenario]") {
  const Scenario s = parse_scenario(
      "drive = \"pmsm\"\nname = \"u\"\nt_end = 1\n[[steps]]\nt = 0.1\nspeed_pu = 0.5\nload_pu = 0.5\n"
      "R_s_factor = 1.5\n",
      "u.toml");
  SECTION("small IPMSM") {
    const obstab::pmsm::MotorParameters m = obstab::test_support::small_ipmsm();
    const PmsmSimulation sim = pmsm_simulation(s, m);
    // 0.5 p.u. = 0.5 x 2 pi x 100 = 314.159 rad/s electrical; 0.5 x 16 = 8 N m; 0.5 x 1.2 = 0.6 Ohm
    CHECK(sim.controller.speed_ref(0.5) == Approx(314.159265));
    CHECK(sim.plant.load_torque(0.5) == Approx(8.0));
    CHECK(sim.plant.R_s_added(0.5) == Approx(0.6));
    CHECK(sim.t_end == 1.0);
  }
  SECTION("large surface PMSM") {
    const obstab::pmsm::MotorParameters m = obstab::test_support::large_spmsm();
    const PmsmSimulation sim = pmsm_simulation(s, m);
    // 0.5 x 2 pi x 50 = 157.080 rad/s electrical; 0.5 x 300 = 150 N m; 0.5 x 0.05 = 0.025 Ohm
    CHECK(sim.controller.speed_ref(0.5) == Approx(157.079633));
    CHECK(sim.plant.load_torque(0.5) == Approx(150.0));
    CHECK(sim.plant.R_s_added(0.5) == Approx(0.025));
  }
  const Scenario si = parse_scenario(
      "drive = \"im\"\nname = \"u\"\nt_end = 1\nspeed_pu = 0.1\nflux_est_factor = 0.95\n"
      "[[steps]]\nt = 0.1\nspeed_pu = 0.5\nload_pu = -0.5\n",
      "u.toml");
  SECTION("2.2 kW induction motor") {
    ImDriveOptions o;
    o.plant = obstab::test_support::im_2k2();
    const ImScenario sc = im_scenario(si, o);
    // 1 p.u. = 60 x 50 / 2 = 1500 r/min: 150 r/min, then 750 r/min;
    // T_N = 2200 / (2 pi 1430 / 60) = 2200 / 149.7492 = 14.69123 N m: -0.5 p.u. = -7.345613 N m
    CHECK(sc.speed_ref_rpm(0.0) == Approx(150.0));
    CHECK(sc.speed_ref_rpm(0.5) == Approx(750.0));
    CHECK(sc.load_torque(0.5) == Approx(-7.345613).epsilon(1e-6));
    CHECK(sc.initial_flux_estimate_scale == 0.95);
  }
  SECTION("30 kW induction motor") {
    ImDriveOptions o;
    o.plant = obstab::test_support::im_30k();
    const ImScenario sc = im_scenario(si, o);
    // 1500 r/min base; T_N = 30000 / (2 pi 1475 / 60) = 194.22 N m: -0.5 p.u. = -97.11 N m
    CHECK(sc.speed_ref_rpm(0.5) == Approx(750.0));
    CHECK(sc.load_torque(0.5) == Approx(-97.1117).epsilon(1e-5));
  }
  CHECK_THROWS_WITH(pmsm_simulation(si), "scenario u: drive = \"im\": must be \"pmsm\" for the PMSM drive");
  CHECK_THROWS_WITH(im_scenario(s, ImDriveOptions{}),
                    "scenario u: drive = \"pmsm\": must be \"im\" for the IM drive");
}

TEST_CASE("a user scenario on the small IPMSM reaches the commanded p.u. speed", "[sim][scenario]") {
  const obstab::pmsm::MotorParameters m = obstab::test_support::small_ipmsm();
  const Scenario s = parse_scenario(
      "drive = \"pmsm\"\nname = \"u\"\nt_end = 1.2\n[[steps]]\nt = 0.1\nspeed_pu = 0.5\nramp = 0.2\n"
      "[[steps]]\nt = 0.6\nload_pu = 0.5\n",
      "u.toml");
  PmsmSimulation sim = pmsm_simulation(s, m);
  sim.controller.control.U_dc = 564.0;         // 1.41 U_N
  sim.controller.control.torque_limit = 24.0;  // 1.5 T_N
  sim.sampling.record_every = 50;
  const TimeSeries ts = simulate_pmsm(sim);
  const auto& omega = ts.column("omega_m");
  const auto& ref = ts.column("omega_m_ref");
  // 0.5 p.u. = 0.5 x 2 pi x 100 Hz = 314.159 rad/s electrical (785.4 r/min mechanical with p = 4)
  CHECK(ref.back() == Approx(314.159265));
  CHECK(omega.back() == Approx(314.159265).epsilon(1e-3));
  // halfway up the ramp (t = 0.2 s): 157.08 rad/s reference
  const auto& t = ts.column("t");
  for (std::size_t k = 0; k < t.size(); ++k)
    if (std::abs(t[k] - 0.2) < 1e-9) CHECK(ref[k] == Approx(157.079633));
}

TEST_CASE("a user scenario on the 2.2 kW IM reaches the commanded p.u. speed", "[sim][scenario]") {
  ImDriveOptions o;
  o.plant = obstab::test_support::im_2k2();
  o.observer_model = o.plant;
  o.control.rotor_flux_ref = 0.9;
  o.control.U_dc = 564.0;        // 1.41 U_N
  o.control.current_max = 13.6;  // 2 sqrt2 I_N
  const Scenario s = parse_scenario(
      "drive = \"im\"\nname = \"u\"\nt_end = 2\nspeed_pu = 0.1\n[[steps]]\nt = 0.1\nspeed_pu = 0.5\nramp = "
      "0.4\n"
      "[[steps]]\nt = 1.0\nload_pu = 0.5\n",
      "u.toml");
  const ImSimulationResult r = simulate_im_drive(o, im_scenario(s, o));
  REQUIRE_FALSE(r.diverged);
  // 0.5 p.u. of 60 x 50 / 2 = 1500 r/min: 750 r/min; rated torque 2200 / 149.7492 rad/s = 14.69123 N m, half
  // of it 7.345613 N m
  CHECK(r.series.column("speed_rpm_ref").back() == Approx(750.0));
  CHECK(r.series.column("speed_rpm").back() == Approx(750.0).epsilon(1e-3));
  CHECK(r.series.column("T_L").back() == Approx(7.345613).epsilon(1e-6));
}
