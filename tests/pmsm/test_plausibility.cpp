// Tests of include/obstab/pmsm/plausibility.hpp: real motors are silent, unit slips warn with
// hand-computed derived values, impossible data are errors, and the configuration names only keys
// the user set.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "obstab/error.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/pmsm/plausibility.hpp"

#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::pmsm;
using namespace obstab::test_support;

namespace {

io::Config load(const std::vector<std::string>& sets) {
  return test_support::load_config<register_config>(sets);
}

// The plausibility warnings among a configuration's advisories (the paper-value advisory of the
// pmsm module, which lists values such as pmsm.J left at the paper's, is tested elsewhere).
std::vector<std::string> plausibility_warnings(const io::Config& c) {
  std::vector<std::string> out;
  for (const auto& w : c.advisories()) {
    if (w.rfind("the pmsm motor is not", 0) != 0) out.push_back(w);
  }
  return out;
}

}  // namespace

TEST_CASE("pmsm plausibility: the paper's motor and the test motors are silent", "[pmsm][plausibility]") {
  for (const MotorParameters& m : {MotorParameters{}, small_ipmsm(), large_spmsm()}) {
    CAPTURE(m.R_s);
    CHECK(plausibility(m).empty());  // every key counts as set
    CHECK(impossibility(m).key.empty());
    CHECK(load(sets_of(m)).advisories().empty());
  }
  // The embedded defaults, and the defaults typed in again.
  CHECK(load({}).advisories().empty());
  CHECK(load(sets_of(MotorParameters{})).advisories().empty());
}

TEST_CASE("pmsm plausibility: L_d in mH typed as H warns with L_d / L_B", "[pmsm][plausibility]") {
  // Table I: U_B = sqrt(2/3) 370 = 302.104 V, I_B = sqrt(2) 4.3 = 6.08112 A, Z_B = 49.6790 Ohm,
  // omega_B = 2 pi 75 = 471.239 rad/s, L_B = Z_B / omega_B = 0.105422 H; 10 / 0.105422 = 94.857.
  MotorParameters m;
  m.L_d = 10;
  const auto w = plausibility(m, only({"pmsm.L_d"}));
  REQUIRE(w.size() == 1);  // L_q / L_d, omega_B L_d / R_s, L_d I_B / psi_pm, ... are explained by it
  CHECK(w[0].key == "pmsm.L_d");
  CHECK(w[0].value == Approx(94.857).epsilon(1e-4));
  CHECK(w[0].message() == "pmsm.L_d = 10: L_d / L_B = 94.9, usually 0.02 to 4; is it in mH?");
  CHECK(plausibility_warnings(load({"pmsm.L_d=10"})) ==
        std::vector<std::string>{"pmsm.L_d = 10: L_d / L_B = 94.9, usually 0.02 to 4; is it in mH?"});
}

TEST_CASE("pmsm plausibility: R_s in mOhm typed as Ohm warns with R_s / Z_B", "[pmsm][plausibility]") {
  // Large SPMSM: U_B = sqrt(2/3) 400 = 326.599 V, I_B = sqrt(2) 90 = 127.279 A, Z_B = 2.56600 Ohm;
  // R_s = 50 (meant 50 mOhm): 50 / 2.56600 = 19.486.
  MotorParameters m = large_spmsm();
  m.R_s = 50;
  const auto w = plausibility(m, only({"pmsm.R_s"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.R_s");
  CHECK(w[0].value == Approx(19.486).epsilon(1e-4));
  CHECK(w[0].hint == "is it in mOhm?");
  // Through the configuration the whole motor is set: still the one warning naming R_s.
  std::vector<std::string> sets = sets_of(large_spmsm());
  sets.push_back("pmsm.R_s=50");
  const auto a = load(sets).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0] == "pmsm.R_s = 50: R_s / Z_B = 19.5, usually 0.002 to 0.3; is it in mOhm?");
}

TEST_CASE("pmsm plausibility: psi_pm in mVs typed as Vs warns with the back-emf", "[pmsm][plausibility]") {
  // Table I: psi_pm omega_B / U_B = 545 * 471.239 / 302.104 = 850.12.
  MotorParameters m;
  m.psi_pm = 545;
  const auto w = plausibility(m, only({"pmsm.psi_pm"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.psi_pm");
  CHECK(w[0].quantity == "psi_pm omega_B / U_B");
  CHECK(w[0].value == Approx(850.12).epsilon(1e-4));
  CHECK(w[0].hint == "is it in mVs?");
}

TEST_CASE("pmsm plausibility: J in kg cm^2 typed as kg m^2 warns with the starting time",
          "[pmsm][plausibility]") {
  // Small IPMSM, J = 0.005 kg m^2 = 50 kg cm^2: J omega_B / (p T_N) = 50 * 2 pi 100 / (4 * 16) = 490.87 s.
  MotorParameters m = small_ipmsm();
  m.J = 50;
  const auto w = plausibility(m, only({"pmsm.J"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.J");
  CHECK(w[0].value == Approx(490.87).epsilon(1e-4));
  CHECK(w[0].hint == "is it in kg m^2 (not kg cm^2)?");
}

TEST_CASE("pmsm plausibility: swapped L_d and L_q warn with the saliency", "[pmsm][plausibility]") {
  // Table I with L_d = 51 mH, L_q = 36 mH: L_q / L_d = 36 / 51 = 0.70588 (< 0.75).
  MotorParameters m;
  m.L_d = 51e-3;
  m.L_q = 36e-3;
  const auto w = plausibility(m, only({"pmsm.L_d", "pmsm.L_q"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.L_d");  // two keys set: the first candidate
  CHECK(w[0].value == Approx(36.0 / 51.0).epsilon(1e-12));
  CHECK(w[0].hint == "are L_d and L_q swapped?");
}

TEST_CASE("pmsm plausibility: T_N left at the paper's value is named when the motor changed",
          "[pmsm][plausibility]") {
  // Large SPMSM (L_d = L_q: MTPA has i_d = 0), T_N = 14 (default): T_MTPA(I_B) = 1.5 p psi_pm I_B =
  // 1.5 * 5 * 0.9 * 127.279 = 859.13 N m; 14 / 859.13 = 0.016295.
  const auto a = load(sets_of(large_spmsm(), false)).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0] ==
        "pmsm.T_N = 14: T_N / T_MTPA(I_B) = 0.0163, usually 0.25 to 1.3; "
        "set pmsm.T_N to the motor's rated torque (N m)");
  MotorParameters m = large_spmsm();
  m.T_N = 14;
  const auto w = plausibility(m);
  REQUIRE(w.size() == 1);
  CHECK(w[0].value == Approx(0.016295).epsilon(1e-4));
}

TEST_CASE("pmsm plausibility: f_N in rad/s warns with the back-emf", "[pmsm][plausibility]") {
  // Table I with f_N = 471.24 (2 pi 75 typed as Hz): psi_pm omega_B / U_B = 0.545 * 2 pi 471.24 /
  // 302.104 = 0.545 * 2960.87 / 302.104 = 5.3415.
  MotorParameters m;
  m.f_N = 471.24;
  const auto w = plausibility(m, only({"pmsm.f_N"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.f_N");
  CHECK(w[0].value == Approx(5.3415).epsilon(1e-4));
  CHECK(w[0].hint == "is it in Hz (not rad/s or r/min)?");
  // The rated power 14 * 2 pi 471.24 / 3 = 13817.5 W exceeds sqrt(3) 370 * 4.3 = 2755.69 VA, but
  // T_N was not given: no error (the warning names the slip).
  CHECK(impossibility(m, only({"pmsm.f_N"})).key.empty());
}

TEST_CASE("pmsm plausibility: a rated torque above the apparent power is an error", "[pmsm][plausibility]") {
  // Table I with T_N = 30 N m: 30 * 2 pi 75 / 3 = 4712.39 W against sqrt(3) 370 * 4.3 = 2755.69 VA:
  // 1.71005 > 1.
  MotorParameters m;
  m.T_N = 30;
  const auto f = impossibility(m, only({"pmsm.T_N"}));
  CHECK(f.key == "pmsm.T_N");
  CHECK(f.value == Approx(1.71005).epsilon(1e-4));
  const std::string text =
      "pmsm.T_N = 30: T_N omega_B / (p sqrt(3) U_N I_N) = 1.71, must be <= 1 (the rated power cannot "
      "exceed the apparent power: efficiency x power factor <= 1); is T_N in N m and f_N in Hz?";
  CHECK(f.message() == text);
  CHECK_THROWS_WITH(load({"pmsm.T_N=30"}), "set: " + text);
}

TEST_CASE("pmsm plausibility: the phase voltage as U_N warns with the power ratio", "[pmsm][plausibility]") {
  // Table I with U_N = 370 / sqrt(3) = 213.62 V: rated power 14 * 2 pi 75 / 3 = 2199.11 W against
  // sqrt(3) 213.62 * 4.3 = 1591.0 VA: 1.3822 (T_N not given: a warning).
  MotorParameters m;
  m.U_N = 213.62;
  const auto w = plausibility(m, only({"pmsm.U_N"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "pmsm.U_N");
  CHECK(w[0].quantity == "T_N omega_B / (p sqrt(3) U_N I_N)");
  CHECK(w[0].value == Approx(1.3822).epsilon(1e-4));
  CHECK(w[0].hint == "U_N is the line-to-line rms voltage in V");
  CHECK(impossibility(m, only({"pmsm.U_N"})).key.empty());
  // With T_N given as well it is an error.
  CHECK(impossibility(m, only({"pmsm.U_N", "pmsm.T_N"})).value == Approx(1.3822).epsilon(1e-4));
}

TEST_CASE("pmsm plausibility: two pole pairs for Table I warn with the torque", "[pmsm][plausibility]") {
  // p = 2 instead of 3: T_MTPA(I_B) scales with p, so T_N / T_MTPA = 0.9262 * 3 / 2 = 1.389 (> 1.3);
  // the power ratio 0.798 * 3 / 2 = 1.20 is explained by the same key.
  const auto a = plausibility_warnings(load({"pmsm.pole_pairs=2"}));
  REQUIRE(a.size() == 1);
  CHECK(a[0] ==
        "pmsm.pole_pairs = 2: T_N / T_MTPA(I_B) = 1.39, usually 0.25 to 1.3; "
        "is it the number of pole pairs (not poles)?");
}

TEST_CASE("pmsm plausibility: a rated point needing 10^4 U_B is impossible", "[pmsm][plausibility]") {
  // Large SPMSM with L_d = L_q = 2000 H (2 mH typed in uH): i_s = [0, I_B] on MTPA;
  // u_d = -omega_B L_q I_B = -314.159 * 2000 * 127.279 = -7.99719e7 V, u_q = R_s I_B + omega_B psi_pm
  // = 6.364 + 282.743 = 289.107 V; |u_s| / U_B = 7.99719e7 / 326.599 = 2.44863e5.
  MotorParameters m = large_spmsm();
  m.L_d = m.L_q = 2000;
  const auto f = impossibility(m, only({"pmsm.L_d", "pmsm.L_q"}));
  CHECK(f.key == "pmsm.L_q");
  CHECK(f.value == Approx(2.44863e5).epsilon(1e-5));
  CHECK(f.message() ==
        "pmsm.L_q = 2000: |u_s| / U_B at rated speed and current on MTPA = 2.45e+05, must be <= 1e+04 (no "
        "motor "
        "needs 10^4 times its rated voltage at its rated point); is it in mH?");
  // 1000 times too large (a unit slip) is a warning, not an error.
  m.L_d = m.L_q = 2.0;
  CHECK(impossibility(m, only({"pmsm.L_d", "pmsm.L_q"})).key.empty());
  CHECK_FALSE(plausibility(m, only({"pmsm.L_d", "pmsm.L_q"})).empty());
}

TEST_CASE("pmsm plausibility: a single edited value is the one named", "[pmsm][plausibility]") {
  // A single edited value of the paper's motor: the message names it even when another key's
  // hint would fit too (I_N in mA: R_s / Z_B = 3.59 / (302.104 / (sqrt(2) 4300)) = 72.27).
  const auto a = plausibility_warnings(load({"pmsm.I_N=4300"}));
  REQUIRE(a.size() == 1);
  CHECK(a[0] == "pmsm.I_N = 4300: R_s / Z_B = 72.3, usually 0.002 to 0.3; I_N is the rms phase current in A");
}

TEST_CASE("pmsm plausibility: L_q in mH, and combinations the single-key checks pass",
          "[pmsm][plausibility]") {
  // Table I, L_q = 51 (mH typed as H): 51 / 0.105422 = 483.77.
  MotorParameters m;
  m.L_q = 51;
  auto w = plausibility(m, only({"pmsm.L_q"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "L_q / L_B");
  CHECK(w[0].value == Approx(483.77).epsilon(1e-4));
  CHECK(w[0].hint == "is it in mH?");
  // R_s = 0.124 Ohm (0.0025 p.u.) with L_d = 0.3 H (2.85 p.u.), L_q = 0.4 H: each in range, but
  // omega_B L_d / R_s = 471.239 * 0.3 / 0.124 = 1140.1 (> 500); the hint is the low-R_s one.
  m = MotorParameters{};
  m.R_s = 0.124;
  m.L_d = 0.3;
  m.L_q = 0.4;
  w = plausibility(m, only({"pmsm.R_s", "pmsm.L_d", "pmsm.L_q"}));
  REQUIRE(!w.empty());
  CHECK(w[0].quantity == "omega_B L_d / R_s");
  CHECK(w[0].key == "pmsm.R_s");
  CHECK(w[0].value == Approx(1140.1).epsilon(1e-4));
  CHECK(w[0].hint == "is it in Ohm?");
  // L_d = L_q = 0.3 H: L_d I_B / psi_pm = 0.3 * 6.08112 / 0.545 = 3.3474 (> 3).
  m = MotorParameters{};
  m.L_d = m.L_q = 0.3;
  w = plausibility(m, only({"pmsm.L_d", "pmsm.L_q"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "L_d I_B / psi_pm");
  CHECK(w[0].key == "pmsm.L_d");
  CHECK(w[0].value == Approx(3.3474).epsilon(1e-4));
  // Large SPMSM with psi_pm = 1.4 Vs, L_d = L_q = 6 mH, T_N = 600 N m: back-emf 1.347, 0.735 p.u.
  // inductance, but the rated point needs u_d = -314.159 * 0.006 * 127.279 = -239.916 V,
  // u_q = 0.05 * 127.279 + 314.159 * 1.4 = 446.187 V: |u_s| = 506.60 V = 1.5511 U_B (> 1.5).
  m = large_spmsm();
  m.psi_pm = 1.4;
  m.L_d = m.L_q = 6e-3;
  m.T_N = 600;
  w = plausibility(m, only({"pmsm.psi_pm", "pmsm.L_d", "pmsm.L_q", "pmsm.T_N"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "|u_s| / U_B at rated speed and current on MTPA");
  CHECK(w[0].key == "pmsm.psi_pm");
  CHECK(w[0].value == Approx(1.5511).epsilon(1e-4));
}
