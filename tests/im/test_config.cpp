// Tests of include/obstab/im/config.hpp: is_paper_motor, motor_summary, motor_identity.
#include <catch2/catch.hpp>

#include "obstab/im/config.hpp"

#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::im;

TEST_CASE("im is_paper_motor: the motor keys equal Table I of paper 002", "[im][config]") {
  io::Schema schema;
  register_config(schema);
  CHECK(is_paper_motor(io::Config(schema)));
  // Table I as printed (typed from the paper)
  CHECK(is_paper_motor(
      io::Config::load(schema, "",
                       {"im.R_s=0.384", "im.R_r=0.336", "im.L_m=0.066547", "im.L_sigma=0.0059", "im.poles=4",
                        "im.f_N=60", "im.U_N=220", "im.I_N=14.1", "im.rated_rpm=1745", "im.P_N=3700"})));
  // L_s = L_r given explicitly as the equal split of Table I:
  // L = (L_sigma + sqrt(L_sigma^2 + 4 L_m^2)) / 2 = (5.9 + sqrt(34.81 + 17714.0129)) / 2 mH = 69.562354026862
  // mH
  CHECK(
      is_paper_motor(io::Config::load(schema, "", {"im.L_s=0.069562354026862", "im.L_r=0.069562354026862"})));
  // ... but another split of the same L_sigma is another motor
  CHECK_FALSE(is_paper_motor(io::Config::load(schema, "", {"im.L_s=0.0700", "im.L_r=0.0691"})));
  // operating and observer keys do not enter
  CHECK(is_paper_motor(
      io::Config::load(schema, "", {"im.rotor_flux=0.5", "im.observer.k=1.3", "im.speed.K_P=10"})));
  for (const char* other : {"im.R_s=0.4", "im.R_r=0.3", "im.L_m=0.07", "im.L_sigma=0.006", "im.poles=2",
                            "im.f_N=61", "im.U_N=230", "im.I_N=14", "im.rated_rpm=1740", "im.P_N=4000"}) {
    INFO(other);
    CHECK_FALSE(is_paper_motor(io::Config::load(schema, "", {other})));
  }
  // the 2.2 kW and the 30 kW motors of the test motors
  std::vector<std::string> small_sets = test_support::sets_of(test_support::im_2k2());
  small_sets.push_back("im.rotor_flux=0.94");
  const io::Config small = io::Config::load(schema, "", small_sets);
  CHECK_FALSE(is_paper_motor(small));
  CHECK(motor_identity(small) ==
        "your motor (R_s = 3 Ohm, R_r = 2.2 Ohm, L_m = 400 mH, L_s = 412 mH, L_r = 412 mH, 4 poles, U_N = "
        "400 V, "
        "f_N = 50 Hz, I_N = 4.8 A, 1430 r/min, P_N = 2200 W)");
  CHECK_FALSE(is_paper_motor(io::Config::load(schema, "", test_support::sets_of(test_support::im_30k()))));
  CHECK(motor_identity(io::Config(schema)) == "paper 002, Table I");
}
