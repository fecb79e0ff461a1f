// A drive team's stability requirements, checked in its own CI with obstab/testing.hpp.
// The motor data and observer gains live in TOML files next to the tests (data/*.toml); they are
// read with obstab's configuration API (obstab::io::Schema / Config), with the key names of the
// obstab command (pmsm.R_s, pmsm.observer.alpha_fo_pu, ...), so the same files also work with
// `obstab check --config data/drive.toml --require "..."`.
#define CATCH_CONFIG_MAIN
#define CATCH_CONFIG_CONSOLE_WIDTH 1000  // keep the diagnosis on one line for the ctest regex
#include <catch2/catch.hpp>

#include <string>

#include <obstab/io/config.hpp>
#include <obstab/testing.hpp>  // after Catch2: brings the matchers of obstab/testing_catch2.hpp

namespace {

// The keys this project keeps in its files, with obstab's defaults (Table I, Section V tuning).
const obstab::io::Schema& drive_schema() {
  static const obstab::io::Schema schema = [] {
    obstab::io::Schema s;
    const obstab::pmsm::MotorParameters m;
    s.add_double("pmsm.R_s", m.R_s, "Ohm", "> 0", "stator resistance");
    s.add_double("pmsm.L_d", m.L_d, "H", "> 0", "d-axis inductance");
    s.add_double("pmsm.L_q", m.L_q, "H", "> 0", "q-axis inductance");
    s.add_double("pmsm.psi_pm", m.psi_pm, "Vs", "> 0", "permanent-magnet flux");
    const obstab::pmsm::ObserverTuning t;
    s.add_double("pmsm.observer.alpha_fo_pu", t.alpha_fo_pu, "p.u.", "> 0", "speed-adaptation bandwidth (9)");
    s.add_double("pmsm.observer.k_psi_pu", t.k_psi_pu, "p.u.", ">= 0", "PM-flux adaptation gain (35)");
    s.add_enum("pmsm.observer.psi_schedule", "constant", {"constant", "scheduled"}, "k_psi schedule");
    s.add_double("drive.current_pu", 1.0, "p.u.", ">= 0", "load current of the check");
    return s;
  }();
  return schema;
}

obstab::pmsm::AnalysisSetup load_drive(const std::string& file) {
  const auto c = obstab::io::Config::load(drive_schema(), std::string(DRIVE_DATA_DIR) + "/" + file, {});
  obstab::pmsm::AnalysisSetup s;
  s.motor.R_s = c.get_double("pmsm.R_s");
  s.motor.L_d = c.get_double("pmsm.L_d");
  s.motor.L_q = c.get_double("pmsm.L_q");
  s.motor.psi_pm = c.get_double("pmsm.psi_pm");
  s.tuning.alpha_fo_pu = c.get_double("pmsm.observer.alpha_fo_pu");
  s.tuning.k_psi_pu = c.get_double("pmsm.observer.k_psi_pu");
  s.tuning.psi_schedule = obstab::pmsm::parse_psi_schedule(c.get_string("pmsm.observer.psi_schedule"));
  s.current_pu = c.get_double("drive.current_pu");
  s.loop = obstab::pmsm::Loop::flux;
  return s;
}

}  // namespace

using namespace obstab::testing;

TEST_CASE("the flux loop (38) keeps 1 rad/s of margin from 0.1 to 1 p.u. speed", "[drive]") {
  const auto drive = load_drive("drive.toml");
  REQUIRE_THAT(drive, IsStableOver(0.1, 1.0).with_margin(1.0));
}

TEST_CASE("the flux loop (38) is also stable in braking", "[drive]") {
  auto drive = load_drive("drive.toml");
  drive.torque_sign = -1;
  REQUIRE_THAT(drive, IsStableOver(0.1, 1.0).with_margin(1.0));
}

TEST_CASE("the plain predicate reports the margin to spare", "[drive]") {
  const auto result = flux_loop_stable(load_drive("drive.toml"), {0.1, 1.0, 51}, 1.0);
  REQUIRE(result);
  CHECK_THAT(result.message, Catch::Matchers::Contains("beyond the margin"));
}

TEST_CASE("the IM drive's speed loop has no critical frequency with the proposed gains", "[drive][im]") {
  ImSetup im_drive;  // Table I motor of paper 002, proposed gains (21)-(22)
  REQUIRE_THAT(im_drive, HasZeroCriticalFrequency(-1800, 1800));
}

// Deliberately bad gains (data/bad_gains.toml): must fail, naming the unstable speed interval.
// Hidden from the default run; ctest runs it alone and checks the failure message.
TEST_CASE("a bad gain set is caught with the unstable interval named", "[.][bad]") {
  const auto drive = load_drive("bad_gains.toml");
  REQUIRE_THAT(drive, IsStableOver(0.1, 1.0).with_margin(1.0));
}
