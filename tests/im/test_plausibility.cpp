// Tests of include/obstab/im/plausibility.hpp: real motors are silent, unit slips warn with
// hand-computed derived values, impossible data are errors, and the configuration names only keys
// the user set.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "obstab/error.hpp"
#include "obstab/im/config.hpp"
#include "obstab/im/plausibility.hpp"

#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::im;
using namespace obstab::test_support;

namespace {

io::Config load(const std::vector<std::string>& sets) {
  return test_support::load_config<register_config>(sets);
}

// Second computational path for the rated-point current: the T-equivalent circuit per phase
// (stator R_s + j w (L_s - L_m), magnetizing j w L_m, rotor R_r / s + j w (L_r - L_m)) fed with
// the peak phase voltage sqrt(2/3) U_N; returns |i_s| / (sqrt(2) I_N).
double t_circuit_current_pu(const MotorParameters& m) {
  const std::complex<double> j(0.0, 1.0);
  const double w = 2.0 * 3.141592653589793 * m.f_N;
  const double s = 1.0 - m.rated_rpm * (m.poles / 2) / (60.0 * m.f_N);
  const std::complex<double> z_m = j * w * m.L_m, z_r = m.R_r / s + j * w * (m.L_r - m.L_m);
  const std::complex<double> z = m.R_s + j * w * (m.L_s - m.L_m) + z_m * z_r / (z_m + z_r);
  return std::abs(std::sqrt(2.0 / 3.0) * m.U_N / z) / (std::sqrt(2.0) * m.I_N);
}

// Air-gap torque of the same circuit: 3/2 |i_r|^2 (R_r / s) over the mechanical synchronous speed
// omega_e / p (peak-value phasors, three phases).
double t_circuit_torque(const MotorParameters& m) {
  const std::complex<double> j(0.0, 1.0);
  const double w = 2.0 * 3.141592653589793 * m.f_N, p = m.poles / 2;
  const double s = 1.0 - m.rated_rpm * p / (60.0 * m.f_N);
  const std::complex<double> z_m = j * w * m.L_m, z_r = m.R_r / s + j * w * (m.L_r - m.L_m);
  const std::complex<double> z = m.R_s + j * w * (m.L_s - m.L_m) + z_m * z_r / (z_m + z_r);
  const std::complex<double> i_s = std::sqrt(2.0 / 3.0) * m.U_N / z, i_r = -i_s * z_m / (z_m + z_r);
  return 1.5 * std::norm(i_r) * (m.R_r / s) / (w / p);
}

}  // namespace

TEST_CASE("im plausibility: the paper's motor and the test motors are silent", "[im][plausibility]") {
  const double default_flux = rated_rotor_flux(MotorParameters{});  // im.rotor_flux default 0.4333 Vs
  for (const MotorParameters& m : {MotorParameters{}, im_2k2(), im_30k()}) {
    CAPTURE(m.P_N);
    CHECK(plausibility(m).empty());  // every key counts as set
    CHECK(plausibility(m, {}, rated_rotor_flux(m)).empty());
    CHECK(plausibility(m, {}, default_flux).empty());  // 0.46 and 0.45 of the rated flux of the test motors
    CHECK(impossibility(m).key.empty());
  }
  CHECK(load({}).advisories().empty());
  CHECK(load(sets_of(im_2k2())).advisories().empty());
  CHECK(load(sets_of(im_30k())).advisories().empty());
  // Table I typed in again, leakage as L_sigma.
  CHECK(load({"im.R_s=0.384", "im.R_r=0.336", "im.L_m=0.066547", "im.L_sigma=0.0059", "im.rated_rpm=1745"})
            .advisories()
            .empty());
}

TEST_CASE("im plausibility: the rated speed in rad/s warns with the slip", "[im][plausibility]") {
  // 2.2 kW motor, 1430 r/min = 149.75 rad/s typed as r/min: s = 1 - 149.75 / 1500 = 0.90017.
  std::vector<std::string> sets = sets_of(im_2k2());
  sets.push_back("im.rated_rpm=149.75");
  const auto a = load(sets).advisories();
  REQUIRE(a.size() == 1);  // the rated current (5.3 I_B) and torque that follow are explained by it
  CHECK(a[0] ==
        "im.rated_rpm = 149.75: rated slip = 0.9, usually 0.003 to 0.12; is it in r/min (not rad/s)?");
  MotorParameters m = im_2k2();
  m.rated_rpm = 149.75;
  const auto w = plausibility(m, only({"im.rated_rpm"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].value == Approx(0.90017).epsilon(1e-5));
}

TEST_CASE("im plausibility: L_m and L_sigma in mH typed as H warn with their per-unit values",
          "[im][plausibility]") {
  // Table I: U_B = sqrt(2/3) 220 = 179.629 V, I_B = sqrt(2) 14.1 = 19.9404 A, Z_B = 9.00830 Ohm,
  // omega_B = 2 pi 60 = 376.991 rad/s, L_B = 0.0238953 H.
  // L_m = 66.547: 66.547 / 0.0238953 = 2784.9.
  auto a = load({"im.L_m=66.547"}).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0] == "im.L_m = 66.547: L_m / L_B = 2.78e+03, usually 0.5 to 10; is it in mH?");
  // L_sigma = 5.9 (equal split keeps sigma L_s = L_sigma): 5.9 / 0.0238953 = 246.91.
  a = load({"im.L_sigma=5.9"}).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0] == "im.L_sigma = 5.9: L_sigma / L_B = 247, usually 0.02 to 1; is it in mH?");
  MotorParameters m;
  m.L_m = 66.547;
  m.L_s = m.L_r = split_leakage(66.547, 5.9e-3, LeakageSplit::equal).L_s;
  const auto w = plausibility(m, only({"im.L_m"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].value == Approx(2784.9).epsilon(1e-4));
}

TEST_CASE("im plausibility: R_r in mOhm typed as Ohm warns with R_r / Z_B", "[im][plausibility]") {
  // 30 kW motor: Z_B = 326.599 / (sqrt(2) 55) = 4.19891 Ohm; R_r = 70 (meant 70 mOhm): 16.671.
  std::vector<std::string> sets = sets_of(im_30k());
  sets.push_back("im.R_r=70");
  const auto a = load(sets).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0] == "im.R_r = 70: R_r / Z_B = 16.7, usually 0.002 to 0.3; is it in mOhm?");
  MotorParameters m = im_30k();
  m.R_r = 70;
  const auto w = plausibility(m, only({"im.R_r"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].value == Approx(16.671).epsilon(1e-4));
}

TEST_CASE("im plausibility: P_N in kW and rotor flux in mVs warn", "[im][plausibility]") {
  // 2.2 kW motor with P_N = 2.2: 2.2 / (sqrt(3) 400 * 4.8) = 2.2 / 3325.54 = 6.6155e-4.
  MotorParameters m = im_2k2();
  m.P_N = 2.2;
  auto w = plausibility(m, only({"im.P_N"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "im.P_N");
  CHECK(w[0].value == Approx(6.6155e-4).epsilon(1e-4));
  CHECK(w[0].message() ==
        "im.P_N = 2.2: P_N / (sqrt(3) U_N I_N) = 0.000662, usually 0.3 to 0.95; is it in W (not kW)?");
  // Table I flux 0.43329 Vs typed in mVs: 433.29 / 0.43329 = 1000.
  const auto a = load({"im.rotor_flux=433.29"}).advisories();
  REQUIRE(a.size() == 1);
  CHECK(a[0].rfind("im.rotor_flux = 433.29: rotor_flux / rated flux = 1e+03, usually 0.2 to 1.3; is it in Vs",
                   0) == 0);
}

TEST_CASE("im plausibility: P_N above the apparent power", "[im][plausibility]") {
  // The 2.2 kW motor with P_N left at Table I's 3700 W: 3700 / (sqrt(3) 400 * 4.8) = 1.1126 > 1.
  // P_N not given: a warning naming it.
  CHECK(load(sets_of(im_2k2(), false)).advisories() ==
        std::vector<std::string>{"im.P_N = 3700: P_N / (sqrt(3) U_N I_N) = 1.11, usually 0.3 to 0.95; "
                                 "set im.P_N to the motor's rated power (W)"});
  // P_N given: an error.
  std::vector<std::string> sets = sets_of(im_2k2(), false);
  sets.push_back("im.P_N=3700");
  CHECK_THROWS_WITH(load(sets),
                    "set: im.P_N = 3700: P_N / (sqrt(3) U_N I_N) = 1.11, must be <= 1 (the rated "
                    "power cannot exceed the apparent power: efficiency x power factor <= 1); is P_N "
                    "the rated output power in W?");
  MotorParameters m = im_2k2();
  m.P_N = 3700;
  const auto f = impossibility(m);
  CHECK(f.key == "im.P_N");
  CHECK(f.value == Approx(1.1126).epsilon(1e-4));
  CHECK(impossibility(m, only({"im.U_N", "im.I_N"})).key.empty());
  // The phase voltage typed as U_N (230 V for 400 V): 2200 / (sqrt(3) 230 * 4.8) = 1.1505.
  m = im_2k2();
  m.U_N = 230;
  const auto w = plausibility(m, only({"im.U_N"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].key == "im.U_N");
  CHECK(w[0].value == Approx(1.1505).epsilon(1e-4));
  CHECK(w[0].hint == "U_N is the line-to-line rms voltage in V");
}

TEST_CASE("im plausibility: a rated point drawing more than 20 I_N is an error", "[im][plausibility]") {
  // Table I with R_s, R_r in mOhm typed as kOhm-scaled values and L_sigma in uH: the impedance at
  // the rated slip is ~1/777 of Z_B. The T-equivalent circuit gives the current independently.
  MotorParameters m = MotorParameters::from_transient_inductance(0.384e-3, 0.336e-3, 66.547e-3, 5.9e-6);
  const double expected = t_circuit_current_pu(m);
  CHECK(expected == Approx(776.87).epsilon(1e-4));
  const auto f = impossibility(m, only({"im.R_s", "im.R_r", "im.L_sigma"}));
  CHECK(f.key == "im.L_sigma");
  CHECK(f.value == Approx(expected).epsilon(1e-9));
  CHECK_THROWS_WITH(load({"im.R_s=0.000384", "im.R_r=0.000336", "im.L_sigma=5.9e-6"}),
                    Catch::Matchers::StartsWith(
                        "set: im.L_sigma = 5.9e-06: |i_s| / I_B at the rated point = 777, "
                        "must be <= 20"));
  // The test motors' rated-point current by the same second path: 1.0131 and 1.0487 of I_B (silent).
  CHECK(t_circuit_current_pu(im_2k2()) == Approx(1.0131).epsilon(1e-4));
  CHECK(t_circuit_current_pu(im_30k()) == Approx(1.0487).epsilon(1e-4));
}

TEST_CASE("im plausibility: R_s in mOhm, and combinations the single-key checks pass", "[im][plausibility]") {
  // Table I, R_s = 384 (mOhm typed as Ohm): 384 / 9.00830 = 42.627.
  MotorParameters m;
  m.R_s = 384;
  auto w = plausibility(m, only({"im.R_s"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "R_s / Z_B");
  CHECK(w[0].value == Approx(42.627).epsilon(1e-4));
  CHECK(w[0].hint == "is it in mOhm?");
  // 2.2 kW motor with L_s = L_r = 0.4018 H: sigma = 1 - 0.4^2 / 0.4018^2 = 0.0089396 (< 0.01) while
  // sigma L_s = 0.003592 H is still 0.0235 p.u.
  m = im_2k2();
  m.L_s = m.L_r = 0.4018;
  w = plausibility(m, only({"im.L_s", "im.L_r"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "sigma");
  CHECK(w[0].key == "im.L_s");
  CHECK(w[0].value == Approx(0.0089396).epsilon(1e-4));
  // 2.2 kW motor with R_r = 14 Ohm (0.291 p.u.): omega_B tau_r = 314.159 * 0.412 / 14 = 9.2453 (< 10).
  m = im_2k2();
  m.R_r = 14;
  w = plausibility(m, only({"im.R_r"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "omega_B tau_r");
  CHECK(w[0].value == Approx(9.2453).epsilon(1e-4));
  CHECK(w[0].hint == "is it in mOhm?");  // tau_r falls as R_r rises
  // Table I with R_s = 0.0205 Ohm, L_sigma = 0.02 H: omega_B sigma L_s / R_s = 376.991 * 0.02 /
  // 0.0205 = 367.80 (> 300).
  m = MotorParameters::from_transient_inductance(0.0205, 0.336, 66.547e-3, 0.02);
  w = plausibility(m, only({"im.R_s", "im.L_sigma"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "omega_B sigma L_s / R_s");
  CHECK(w[0].key == "im.R_s");
  CHECK(w[0].value == Approx(367.80).epsilon(1e-4));
  CHECK(w[0].hint == "is it in Ohm?");
}

TEST_CASE("im plausibility: rated current and torque against the equivalent circuit", "[im][plausibility]") {
  // 30 kW motor with I_N = 30 A and P_N = 15 kW (P_N / (sqrt(3) 400 * 30) = 0.72): the rated voltage
  // drives 1.0487 * 55 A of the motor, i.e. 1.0487 * 55 / 30 = 1.9226 of the new I_B (> 1.6).
  MotorParameters m = im_30k();
  m.I_N = 30;
  m.P_N = 15000;
  auto w = plausibility(m, only({"im.I_N", "im.P_N"}));
  REQUIRE(!w.empty());
  CHECK(w[0].quantity == "|i_s| / I_B at the rated point");
  CHECK(w[0].key == "im.I_N");
  CHECK(w[0].value == Approx(t_circuit_current_pu(m)).epsilon(1e-9));
  CHECK(w[0].value == Approx(1.0487 * 55.0 / 30.0).epsilon(1e-4));
  // 2.2 kW motor with R_r = 5 Ohm: T_N = 2200 / (1430 * 2 pi / 60) = 14.691 N m against the
  // circuit's air-gap torque at the rated slip (8.46 N m): 1.736 (> 1.6).
  m = im_2k2();
  m.R_r = 5;
  w = plausibility(m, only({"im.R_r"}));
  REQUIRE(w.size() == 1);
  CHECK(w[0].quantity == "T_N / T_e at the rated point");
  CHECK(w[0].value == Approx(14.691 / t_circuit_torque(m)).epsilon(1e-4));
  CHECK(w[0].value == Approx(1.736).epsilon(1e-3));
  // The second path agrees with the silent motors' ratios: 2.2 kW 0.8291, 30 kW 0.9318.
  CHECK(im_2k2().rated_torque() / t_circuit_torque(im_2k2()) == Approx(0.8291).epsilon(1e-3));
  CHECK(im_30k().rated_torque() / t_circuit_torque(im_30k()) == Approx(0.9318).epsilon(1e-3));
}
