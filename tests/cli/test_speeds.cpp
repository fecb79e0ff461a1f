// Tests of src/cli/speeds.hpp: the r/min <-> p.u. conversion of each motor, the speed options and
// ranges (forms, defaults, conflicts) and the damping of a pole (MATLAB's damp).
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "obstab/im/motor.hpp"
#include "obstab/pmsm/motor.hpp"
#include "speeds.hpp"

#include "../support/motors.hpp"

using Catch::Matchers::Contains;
using obstab::cli::Damping;
using obstab::cli::pole_damping;
using obstab::cli::SpeedConversion;
using obstab::cli::SpeedOption;
using obstab::cli::SpeedRange;
using obstab::cli::SpeedUnit;

namespace {

void parse(CLI::App& app, std::vector<std::string> args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses a reversed vector
  app.parse(reversed);
}

}  // namespace

TEST_CASE("speeds: r/min per p.u. is 60 f_N / pole pairs of the configured motor", "[cli][speeds]") {
  // paper 001 PMSM: 60 * 75 Hz / 3 = 1500 r/min
  CHECK(SpeedConversion::of(obstab::pmsm::MotorParameters{}).rpm_per_pu() == 1500.0);
  // paper 002 (Table I) IM: 60 * 60 Hz / (4 / 2) = 1800 r/min, so 1800 r/min = 1 p.u. exactly
  const SpeedConversion table1 = SpeedConversion::of(obstab::im::MotorParameters{});
  CHECK(table1.rpm_per_pu() == 1800.0);
  CHECK(table1.convert(1.0, SpeedUnit::pu, SpeedUnit::rpm) == 1800.0);
  CHECK(table1.convert(1800.0, SpeedUnit::rpm, SpeedUnit::pu) == 1.0);

  // small IPMSM, 100 Hz, 4 pole pairs: 60 * 100 / 4 = 1500 r/min; 750 r/min = 0.5 p.u.
  const obstab::pmsm::MotorParameters ipmsm = obstab::test_support::small_ipmsm();
  CHECK(SpeedConversion::of(ipmsm).convert(750.0, SpeedUnit::rpm, SpeedUnit::pu) == 0.5);
  // large surface PMSM, 50 Hz, 5 pole pairs: 60 * 50 / 5 = 600 r/min; 0.25 p.u. = 150 r/min
  const obstab::pmsm::MotorParameters spmsm = obstab::test_support::large_spmsm();
  CHECK(SpeedConversion::of(spmsm).rpm_per_pu() == 600.0);
  CHECK(SpeedConversion::of(spmsm).convert(0.25, SpeedUnit::pu, SpeedUnit::rpm) == 150.0);
  // 2.2 kW and 30 kW IMs, 50 Hz, 4 poles: 60 * 50 / 2 = 1500 r/min; 1430 r/min = 1430/1500 p.u.,
  // 1475 r/min = 1475/1500 p.u.
  const obstab::im::MotorParameters im22 = obstab::test_support::im_2k2();
  CHECK(SpeedConversion::of(im22).convert(im22.rated_rpm, SpeedUnit::rpm, SpeedUnit::pu) ==
        Approx(0.953333333333333));
  CHECK(SpeedConversion::of(obstab::test_support::im_30k()).rpm_per_pu() == 1500.0);
  CHECK(SpeedConversion::of(obstab::test_support::im_30k()).convert(1475.0, SpeedUnit::rpm, SpeedUnit::pu) ==
        Approx(0.983333333333333));
  // the same p.u. speed is the same electrical angular speed 2 pi f_N p.u. on the motor's own scale
  CHECK(im22.rpm_to_electrical(SpeedConversion::of(im22).convert(0.5, SpeedUnit::pu, SpeedUnit::rpm)) ==
        Approx(0.5 * 2 * obstab::pi<double> * 50.0));
  // 6-pole IM, 60 Hz: 60 * 60 / 3 = 1200 r/min
  obstab::im::MotorParameters im6;
  im6.poles = 6;
  CHECK(SpeedConversion::of(im6).rpm_per_pu() == 1200.0);
}

TEST_CASE("speeds: one speed in one of its forms", "[cli][speeds]") {
  const SpeedConversion c(1500.0);
  auto make = [](CLI::App& app, SpeedOption& s) {
    s.add_options(app, "speed", "", "--speed", SpeedUnit::pu);
  };
  SECTION("the default when none is given, named by the older option") {
    CLI::App app;
    SpeedOption s;
    make(app, s);
    parse(app, {});
    const auto g = s.resolve(0.25, SpeedUnit::pu);
    CHECK(g.option == "--speed");
    CHECK(g.in(SpeedUnit::rpm, c) == 375.0);  // 0.25 * 1500
    CHECK_THROWS_WITH(s.required(), "--speed: required (or --speed-pu or --speed-rpm)");
  }
  SECTION("--speed-rpm converts, --speed-pu and --speed agree") {
    for (const auto& args : std::vector<std::vector<std::string>>{{"--speed-rpm", "750"},
                                                                  {"--speed-pu", "0.5"},
                                                                  {"--speed", "0.5"}}) {
      CLI::App app;
      SpeedOption s;
      make(app, s);
      parse(app, args);
      CHECK(s.required().option == args[0]);
      CHECK(s.required().in(SpeedUnit::pu, c) == 0.5);  // 750 / 1500
    }
  }
  SECTION("two forms of one speed are an error naming both") {
    CLI::App app;
    SpeedOption s;
    make(app, s);
    parse(app, {"--speed-rpm", "750", "--speed-pu", "0.5"});
    CHECK_THROWS_WITH(s.required(), Contains("--speed-rpm = 750: conflicts with --speed-pu = 0.5"));
  }
}

TEST_CASE("speeds: a range keeps the unit the user gave", "[cli][speeds]") {
  const SpeedConversion c(1800.0);
  auto make = [](CLI::App& app, SpeedRange& r) { r.add_options(app, "lowest", "highest", "", ""); };
  SECTION("defaults in r/min, a p.u. end: the other end converted into p.u.") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-pu-max", "0.5"});
    const auto v = r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm);
    CHECK(v.unit() == SpeedUnit::pu);
    CHECK(v.min.value == -1.0);  // -1800 / 1800
    CHECK(v.min.option == "--speed-pu-min");
    CHECK(v.max.option == "--speed-pu-max");
    // grid: linspace(-1, 0.5, 4) = -1, -0.5, 0, 0.5 p.u. = -1800, -900, 0, 900 r/min
    CHECK(v.grid(4, SpeedUnit::pu, c) == std::vector<double>{-1.0, -0.5, 0.0, 0.5});
    CHECK(v.grid(4, SpeedUnit::rpm, c) == std::vector<double>{-1800.0, -900.0, 0.0, 900.0});
  }
  SECTION("nothing given: the defaults, under the default unit's names") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {});
    const auto v = r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm);
    CHECK(v.min.option == "--speed-rpm-min");
    CHECK(v.max.value == 1800.0);
  }
  SECTION("ends in different units are an error") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-rpm-min", "0", "--speed-pu-max", "1"});
    CHECK_THROWS_WITH(
        r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm),
        "--speed-pu-max = 1: in p.u., but --speed-rpm-min = 0 is in r/min (give both ends of the "
        "range in one unit)");
  }
  SECTION("two forms of one end are an error") {
    CLI::App app;
    SpeedRange r;
    make(app, r);
    parse(app, {"--speed-rpm-min", "0", "--speed-pu-min", "0"});
    CHECK_THROWS_WITH(r.resolve(c, -1800.0, 1800.0, SpeedUnit::rpm), Contains("conflicts with"));
  }
}

TEST_CASE("speeds: damping and natural frequency as MATLAB's damp", "[cli][speeds]") {
  // p = -3 + 4j: |p| = sqrt(9 + 16) = 5, zeta = 3 / 5 = 0.6
  Damping d = pole_damping({-3.0, 4.0});
  CHECK(d.wn == Approx(5.0));
  CHECK(d.zeta == Approx(0.6));
  // the conjugate has the same damping
  CHECK(pole_damping({-3.0, -4.0}).zeta == Approx(0.6));
  // p = 2 (unstable, real): wn = 2, zeta = -1 (MATLAB's example: pole 1 has damping -1)
  d = pole_damping({2.0, 0.0});
  CHECK(d.wn == Approx(2.0));
  CHECK(d.zeta == Approx(-1.0));
  // p = -7: zeta = 1; p = 10j: zeta = 0
  CHECK(pole_damping({-7.0, 0.0}).zeta == Approx(1.0));
  CHECK(pole_damping({0.0, 10.0}).zeta == Approx(0.0).margin(1e-15));
  CHECK(pole_damping({0.0, 10.0}).wn == Approx(10.0));
  // p = 1 + 1j: wn = sqrt 2, zeta = -1 / sqrt 2 = -0.70710678
  CHECK(pole_damping({1.0, 1.0}).zeta == Approx(-0.7071067811865476));
  // the origin: wn = 0 and zeta = -1 (MATLAB: -cos(angle(0)) = -cos(0)), also for -0
  CHECK(pole_damping({0.0, 0.0}).zeta == -1.0);
  CHECK(pole_damping({0.0, 0.0}).wn == 0.0);
  CHECK(pole_damping({-0.0, 0.0}).zeta == -1.0);
}
