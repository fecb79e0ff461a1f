// Tests of the derived configuration keys of the modules (src/im/config.cpp, src/pmsm/config.cpp,
// src/sim/im_drive_config.cpp, src/sim/pmsm_config.cpp): the papers' motors give exactly the
// values the embedded defaults had before the keys were derived, and four motors that are not the
// papers' give hand-computed values (arithmetic in the comments).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "obstab/im/config.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_config.hpp"

#include "../support/motors.hpp"
#include "../support/schema.hpp"

using Catch::Matchers::Contains;
using obstab::InputError;
using obstab::io::Config;
using obstab::io::Schema;

namespace {

const Schema& schema() { return obstab::test_support::module_schema(); }

Config with(const std::vector<std::string>& sets) { return Config::load(schema(), "", sets); }

// The four motors of the common test rules, as configuration lines.
const std::vector<std::string> im_2k2 = obstab::test_support::sets_of(obstab::test_support::im_2k2());
const std::vector<std::string> im_30k = obstab::test_support::sets_of(obstab::test_support::im_30k());
const std::vector<std::string> ipmsm_small =
    obstab::test_support::sets_of(obstab::test_support::small_ipmsm());
const std::vector<std::string> spmsm_large =
    obstab::test_support::sets_of(obstab::test_support::large_spmsm());

}  // namespace

TEST_CASE("derived keys: the papers' motors give exactly the former embedded defaults",
          "[io][config][derived]") {
  const Config c(schema());
  // Bit for bit (==): the values the keys had as fixed defaults.
  CHECK(c.get_double("im.rotor_flux") == obstab::im::rated_rotor_flux(obstab::im::MotorParameters{}));
  CHECK(c.get_double("im.speed.K_P") == 5.0);
  CHECK(c.get_double("im.speed.K_I") == 6000.0);
  CHECK(c.get_double("im.observer.wn_min") == 2.0 * 3.14159265358979323846 * 10.0);
  CHECK(c.get_double("sim.im.U_dc") == 311.0);
  CHECK(c.get_double("sim.im.current_max") == 40.0);
  CHECK(c.get_double("sim.im.divergence_speed_error") == 100.0);
  CHECK(c.get_double("sim.pmsm.U_dc") == 540.0);
  CHECK(c.get_double("sim.pmsm.torque_limit") == 22.0);
  CHECK(c.get_double("pmsm.observer.u_c") == 40.0);
  // The value each derived key shows as its default (--list, keys) is the rule's value.
  int derived = 0;
  for (const auto& spec : schema().keys()) {
    if (!spec.derived()) continue;
    ++derived;
    CHECK(c.origin(spec.key) == "derived");
    CHECK(std::get<double>(*spec.default_value) == c.get_double(spec.key));
  }
  CHECK(derived == 10);
  // The papers' motors written out explicitly are still the papers' motors.
  CHECK(c.advisories().empty());
  CHECK(with({"im.R_s=0.384", "pmsm.L_d=0.036"}).advisories().empty());
}

TEST_CASE("derived keys: 2.2 kW induction motor", "[io][config][derived][im]") {
  const Config c = with(im_2k2);
  // sigma = 1 - 0.40^2 / 0.412^2 = 1 - 0.16/0.169744 = 0.0574041; tau_r = 0.412/2.2 = 0.187273 s;
  // w_e = 2 pi 50 = 314.159, w_r = 1430 x 2 pi/60 x 2 = 299.4985, slip 14.6608 rad/s;
  // u_s/|lambda_r| = (R_s + j w_e sigma L_s)(1 + j slip tau_r)/L_m + j w_e L_m/L_r
  //               = (3 + j 7.4297)(1 + j 2.74558)/0.4 + j 305.0090 = -43.4989 + j 344.1758, |.| = 346.9137;
  // |lambda_r| = sqrt(2/3) 400 / 346.9137 = 326.5986 / 346.9137 = 0.941441 Vs.
  CHECK(c.get_double("im.rotor_flux") == Approx(0.9414406008635514).epsilon(1e-12));
  // c = sigma L_s L_r / L_m = (0.169744 - 0.16)/0.4 = 0.02436 H;
  // K_P = 5 (50/60) (0.02436 / 0.0061673387) (0.4333816669 / 0.9414406009)^2 = 5 x 0.83333 x 3.94982 x
  // 0.211911 = 3.48757.
  CHECK(c.get_double("im.speed.K_P") == Approx(3.487574275874942).epsilon(1e-12));
  // K_I = 1200 K_P (50/60) = 1000 K_P.
  CHECK(c.get_double("im.speed.K_I") == Approx(3487.5742758749416).epsilon(1e-12));
  // The loop crossover w_sp = K_P |lambda_r|^2 / c = 3.48757 x 0.886310 / 0.02436 = 126.891 rad/s
  // = 0.404 x 2 pi 50 (Table I: 152.27 rad/s = 0.404 x 2 pi 60).
  const double w_sp = c.get_double("im.speed.K_P") * std::pow(c.get_double("im.rotor_flux"), 2) / 0.02436;
  CHECK(w_sp / (2 * M_PI * 50) == Approx(152.2696240767992 / (2 * M_PI * 60)).epsilon(1e-9));
  CHECK(c.get_double("im.observer.wn_min") == Approx(2 * M_PI * 10 * 50.0 / 60.0));     // 52.3599 rad/s
  CHECK(c.get_double("sim.im.U_dc") == Approx(311.0 * 400.0 / 220.0));                  // 565.4545 V
  CHECK(c.get_double("sim.im.current_max") == Approx(40.0 * 4.8 / 14.1));               // 13.6170 A
  CHECK(c.get_double("sim.im.divergence_speed_error") == Approx(100.0 * 50.0 / 60.0));  // 83.333 rad/s
  for (const char* k : {"im.rotor_flux", "im.speed.K_P", "im.speed.K_I", "sim.im.U_dc"})
    CHECK(c.origin(k) == "derived");

  // Every CLI path reads the drive options through the configuration: the derived values arrive.
  const obstab::sim::ImDriveOptions o = obstab::sim::read_im_drive_options(c);
  CHECK(o.control.rotor_flux_ref == c.get_double("im.rotor_flux"));
  CHECK(o.control.U_dc == c.get_double("sim.im.U_dc"));
  CHECK(o.control.current_max == c.get_double("sim.im.current_max"));
  CHECK(o.speed.K_P == c.get_double("im.speed.K_P"));
  CHECK(o.divergence_speed_error == c.get_double("sim.im.divergence_speed_error"));

  // A set rotor flux is the user's, and K_P follows it: K_P ~ 1/|lambda_r|^2, so halving the flux
  // from 0.9414406 to 0.4707203 quadruples K_P (and K_I with it).
  std::vector<std::string> half = im_2k2;
  half.push_back("im.rotor_flux=0.4707203004317757");
  const Config h = with(half);
  CHECK(h.origin("im.rotor_flux") == "set");
  CHECK(h.get_double("im.speed.K_P") == Approx(4.0 * 3.487574275874942).epsilon(1e-12));
  CHECK(h.get_double("im.speed.K_I") == Approx(4000.0 * 3.487574275874942).epsilon(1e-12));
  // A set K_P: K_I keeps the PI zero K_I / K_P = 1000 rad/s of this 50 Hz motor.
  std::vector<std::string> kp = im_2k2;
  kp.push_back("im.speed.K_P=2");
  CHECK(with(kp).get_double("im.speed.K_I") == Approx(2000.0));
}

TEST_CASE("derived keys: 30 kW induction motor", "[io][config][derived][im]") {
  const Config c = with(im_30k);
  // sigma = 1 - 0.03^2/0.0312^2 = 0.0754438; tau_r = 0.0312/0.07 = 0.445714 s; w_r = 1475 x 2 pi/60 x 2
  // = 308.9233, slip = 314.1593 - 308.9233 = 5.23599 rad/s;
  // u_s/|lambda_r| = (0.1 + j 0.739484)(1 + j 2.33376)/0.03 + j 302.0762 = -54.1924 + j 334.5048, |.| =
  // 338.8662; |lambda_r| = 326.5986 / 338.8662 = 0.963798 Vs.
  CHECK(c.get_double("im.rotor_flux") == Approx(0.9637982652126355).epsilon(1e-12));
  // c = (0.0312^2 - 0.03^2)/0.03 = 0.002448 H; K_P = 5
  // (5/6)(0.002448/0.0061673387)(0.4333816669/0.9637982652)^2
  //   = 4.16667 x 0.396929 x 0.202195 = 0.334404.
  CHECK(c.get_double("im.speed.K_P") == Approx(0.33440376808972005).epsilon(1e-12));
  CHECK(c.get_double("im.speed.K_I") == Approx(334.40376808972).epsilon(1e-12));
  CHECK(c.get_double("sim.im.U_dc") == Approx(565.4545454545455));
  CHECK(c.get_double("sim.im.current_max") == Approx(40.0 * 55.0 / 14.1));  // 156.028 A
}

TEST_CASE("derived keys: small IPMSM and large surface PMSM", "[io][config][derived][pmsm]") {
  const Config small = with(ipmsm_small);
  // u_c = 40 V x 400/370 = 43.2432 V (= 0.1324 U_B, U_B = sqrt(2/3) 400 = 326.60 V: 0.1324 x 326.60 = 43.24).
  CHECK(small.get_double("pmsm.observer.u_c") == Approx(40.0 * 400.0 / 370.0));
  CHECK(small.get_double("pmsm.observer.u_c") / (std::sqrt(2.0 / 3.0) * 400.0) ==
        Approx(40.0 / (std::sqrt(2.0 / 3.0) * 370.0)));
  CHECK(small.get_double("sim.pmsm.U_dc") == Approx(583.7837837837837));           // 540 x 400/370
  CHECK(small.get_double("sim.pmsm.torque_limit") == Approx(25.142857142857142));  // 22 x 16/14
  const Config large = with(spmsm_large);
  CHECK(large.get_double("pmsm.observer.u_c") == Approx(43.24324324324324));
  CHECK(large.get_double("sim.pmsm.U_dc") == Approx(583.7837837837837));
  CHECK(large.get_double("sim.pmsm.torque_limit") == Approx(471.42857142857144));  // 22 x 300/14
  // The simulation reads them (a non-salient motor: without HF injection).
  std::vector<std::string> no_injection = spmsm_large;
  no_injection.push_back("sim.pmsm.injection=false");
  const auto sim = obstab::sim::read_pmsm_simulation(with(no_injection),
                                                     obstab::sim::PmsmScenario::flux_adaptation, true, 1.0);
  CHECK(sim.controller.control.torque_limit == large.get_double("sim.pmsm.torque_limit"));
  CHECK(sim.controller.control.U_dc == large.get_double("sim.pmsm.U_dc"));
  CHECK(sim.controller.tuning.u_c == large.get_double("pmsm.observer.u_c"));
  // J given with the motor: no PMSM paper-value warning.
  CHECK(small.advisories().empty());
}

TEST_CASE("paper-value warning: one line per motor family, naming the values still the paper's",
          "[io][config][derived]") {
  std::vector<std::string> sets = im_2k2;
  const auto w = with(sets).advisories();
  REQUIRE(w.size() == 1);
  CHECK_THAT(w[0], Contains("im motor is not paper 002's (im.R_s, im.R_r, im.L_m and 7 more)"));
  CHECK_THAT(w[0],
             Contains(
                 "sim.im.J = 0.05, sim.im.speed_bandwidth_hz = 5.0, sim.im.current_bandwidth_hz = 250.0"));
  CHECK_THAT(w[0], !Contains("im.observer.pole1_re"));  // used by method "poles" only
  CHECK_THAT(w[0], !Contains("rotor_flux"));            // derived, not a paper value
  sets.push_back("im.observer.method=poles");
  CHECK_THAT(with(sets).advisories().at(0), Contains("im.observer.pole1_re = -200.0"));
  sets.push_back("sim.im.J=0.012");
  CHECK_THAT(with(sets).advisories().at(0), !Contains("sim.im.J"));
  // PMSM: the inertia is the only absolute paper value; a motor without its own J gets the warning.
  const auto p = with({"pmsm.U_N=400", "pmsm.T_N=16"}).advisories();
  REQUIRE(p.size() == 1);
  CHECK_THAT(p[0], Contains("pmsm motor is not paper 001's (pmsm.U_N, pmsm.T_N)"));
  CHECK_THAT(p[0], Contains("pmsm.J = 0.015"));
  // Both families changed: two lines.
  std::vector<std::string> both = im_2k2;
  both.push_back("pmsm.R_s=1.2");
  CHECK(with(both).advisories().size() == 2);
}

TEST_CASE("im.L_sigma together with im.L_s / im.L_r is a contradiction", "[io][config][derived][im]") {
  CHECK_THROWS_WITH(with({"im.L_sigma=0.006", "im.L_s=0.08", "im.L_r=0.075"}),
                    "set: im.L_sigma = 0.006: give either im.L_sigma or im.L_s and im.L_r, not both "
                    "(im.L_s is given by set)");
  // The default L_sigma is not "given": L_s and L_r alone are fine, and to_toml comments L_sigma out
  // so that the written file loads again.
  const Config c = with({"im.L_s=0.08", "im.L_r=0.075"});
  const std::string toml = c.to_toml();
  CHECK_THAT(toml, Contains("# L_sigma = 0.0059  #"));
  Config back(schema());
  back.merge_toml(toml, "written.toml");
  CHECK_NOTHROW(back.validate());
  CHECK(back.get_double("im.L_s") == 0.08);
  CHECK(back.origin("im.L_sigma") == "default");
}

TEST_CASE("a derived value that breaks its rule names the key, the value and its inputs",
          "[io][config][derived]") {
  // U_N large enough that 540 V x U_N/370 V overflows: 540 x 4.05e305 = 2.19e308 > 1.80e308.
  CHECK_THROWS_WITH(with({"pmsm.U_N=1.5e308"}),
                    Contains("sim.pmsm.U_dc = inf: must be finite (V); derived by") &&
                        Contains("from pmsm.U_N = 1.5e+308"));
  // An invalid motor: the motor check names the input, not the derived rotor flux.
  CHECK_THROWS_WITH(with({"im.L_s=0.08", "im.L_r=0.08", "im.L_m=0.09"}), Contains("im.L_m = 0.09"));
}

TEST_CASE("im motor: each positive field is one description: its key, the reader and validate() agree",
          "[io][config][im]") {
  // Distinct values for every described field reach the field of the same name.
  const Config c = with({"im.R_s=1.5", "im.R_r=2.5", "im.L_m=0.3", "im.L_s=0.31", "im.L_r=0.32", "im.f_N=55",
                         "im.U_N=380", "im.I_N=7.5", "im.rated_rpm=1600", "im.P_N=3000"});
  const obstab::im::MotorParameters m = obstab::im::read_motor(c);
  CHECK(m.R_s == 1.5);
  CHECK(m.R_r == 2.5);
  CHECK(m.L_m == 0.3);
  CHECK(m.L_s == 0.31);
  CHECK(m.L_r == 0.32);
  CHECK(m.f_N == 55.0);
  CHECK(m.U_N == 380.0);
  CHECK(m.I_N == 7.5);
  CHECK(m.rated_rpm == 1600.0);
  CHECK(m.P_N == 3000.0);
  // validate() names the key and unit of each field.
  obstab::im::MotorParameters bad;
  bad.P_N = -1.0;
  CHECK_THAT(bad.validate(),
             Catch::Matchers::StartsWith("im.P_N = -1") && Contains(": must be finite and > 0 (W)"));
  bad = {};
  bad.R_r = 0.0;
  CHECK_THAT(bad.validate(),
             Catch::Matchers::StartsWith("im.R_r = 0") && Contains(": must be finite and > 0 (Ohm)"));
  bad = {};
  bad.L_r = -0.1;
  CHECK_THAT(bad.validate(),
             Catch::Matchers::StartsWith("im.L_r = -0.1") && Contains(": must be finite and > 0 (H)"));
  // The keys keep the order of Table I.
  std::vector<std::string> keys;
  for (const auto& spec : schema().keys()) {
    if (spec.key.rfind("im.", 0) == 0 && spec.key.find('.', 3) == std::string::npos) keys.push_back(spec.key);
  }
  CHECK(keys == std::vector<std::string>{"im.R_s", "im.R_r", "im.L_m", "im.L_sigma", "im.L_s", "im.L_r",
                                         "im.leakage_split", "im.poles", "im.f_N", "im.U_N", "im.I_N",
                                         "im.rated_rpm", "im.P_N", "im.rotor_flux"});
}
