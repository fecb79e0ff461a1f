// Tests of include/obstab/pmsm/config.hpp: the pmsm.* keys and their readers.
#include <catch2/catch.hpp>

#include "obstab/error.hpp"
#include "obstab/pmsm/config.hpp"

#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::pmsm;

TEST_CASE("pmsm defaults read back as Table I and the Section V tuning", "[pmsm][config]") {
  io::Schema schema;
  register_config(schema);
  const io::Config config(schema);
  const MotorParameters m = read_motor(config), d;
  CHECK(m.R_s == d.R_s);
  CHECK(m.L_d == d.L_d);
  CHECK(m.L_q == d.L_q);
  CHECK(m.psi_pm == d.psi_pm);
  CHECK(m.pole_pairs == d.pole_pairs);
  CHECK(m.J == d.J);
  CHECK(m.U_N == d.U_N);
  CHECK(m.I_N == d.I_N);
  CHECK(m.f_N == d.f_N);
  CHECK(m.T_N == d.T_N);
  const ObserverTuning t = read_observer_tuning(config), e;
  CHECK(t.alpha_fo_pu == e.alpha_fo_pu);
  CHECK(t.k_psi_pu == e.k_psi_pu);
  CHECK(t.psi_schedule == PsiSchedule::constant);
  CHECK(t.alpha_R_pu == e.alpha_R_pu);
  CHECK(t.alpha_i_pu == e.alpha_i_pu);
  CHECK(t.omega_delta_pu == e.omega_delta_pu);
  CHECK(t.omega_psi_pu == e.omega_psi_pu);
  CHECK(t.u_c == e.u_c);
  CHECK(t.f_c == e.f_c);
}

TEST_CASE("pmsm keys are overridden by --set and TOML", "[pmsm][config]") {
  io::Schema schema;
  register_config(schema);
  const io::Config config =
      io::Config::load(schema, "",
                       {"pmsm.L_q=0.06", "pmsm.observer.psi_schedule=scheduled", "pmsm.pole_pairs=2"});
  CHECK(read_motor(config).L_q == 0.06);
  CHECK(read_motor(config).pole_pairs == 2);
  CHECK(read_observer_tuning(config).psi_schedule == PsiSchedule::scheduled);
  io::Config c2(schema);
  c2.merge_toml("[pmsm.observer]\nomega_psi_pu = 0.3\n", "t.toml");
  CHECK(read_observer_tuning(c2).omega_psi_pu == 0.3);
}

TEST_CASE("bad pmsm keys are rejected with key, value and rule", "[pmsm][config]") {
  io::Schema schema;
  register_config(schema);
  for (const char* bad : {"pmsm.R_s=0", "pmsm.L_d=-0.036", "pmsm.L_q=0", "pmsm.psi_pm=-1", "pmsm.J=0",
                          "pmsm.f_N=0", "pmsm.I_N=-4.3", "pmsm.U_N=0", "pmsm.psi_pm=nan", "pmsm.pole_pairs=0",
                          "pmsm.observer.alpha_fo_pu=0", "pmsm.observer.u_c=inf"}) {
    INFO(bad);
    CHECK_THROWS_AS(io::Config::load(schema, "", {bad}), InputError);
  }
  CHECK_THROWS_WITH(io::Config::load(schema, "", {"pmsm.L_d=-0.036"}),
                    Catch::Contains("pmsm.L_d = -0.036: must be > 0"));
  CHECK_THROWS_WITH(io::Config::load(schema, "", {"pmsm.observer.omega_delta_pu=0.25"}),
                    Catch::Contains(
                        "pmsm.observer.omega_delta_pu = 0.25: must be < pmsm.observer.omega_psi_pu = 0.2"));
}

TEST_CASE("is_paper_motor: the motor keys equal Table I of paper 001", "[pmsm][config]") {
  io::Schema schema;
  register_config(schema);
  CHECK(is_paper_motor(io::Config(schema)));
  // Table I as printed (values typed from the paper, not read from the defaults)
  CHECK(is_paper_motor(io::Config::load(schema, "",
                                        {"pmsm.R_s=3.59", "pmsm.L_d=0.036", "pmsm.L_q=0.051",
                                         "pmsm.psi_pm=0.545", "pmsm.pole_pairs=3", "pmsm.J=0.015",
                                         "pmsm.U_N=370", "pmsm.I_N=4.3", "pmsm.f_N=75", "pmsm.T_N=14"})));
  // observer keys are not motor keys
  CHECK(is_paper_motor(
      io::Config::load(schema, "", {"pmsm.observer.k_psi_pu=0.3", "pmsm.observer.alpha_fo_pu=0.2"})));
  // any one motor key changed
  for (const char* other :
       {"pmsm.R_s=3.6", "pmsm.L_d=0.0361", "pmsm.L_q=0.05", "pmsm.psi_pm=0.5", "pmsm.pole_pairs=2",
        "pmsm.J=0.02", "pmsm.U_N=400", "pmsm.I_N=5", "pmsm.f_N=50", "pmsm.T_N=15"}) {
    INFO(other);
    CHECK_FALSE(is_paper_motor(io::Config::load(schema, "", {other})));
  }
  // the small IPMSM and the large surface PMSM of the test motors
  const io::Config small = io::Config::load(schema, "", test_support::sets_of(test_support::small_ipmsm()));
  CHECK_FALSE(is_paper_motor(small));
  CHECK(motor_identity(small) ==
        "your motor (R_s = 1.2 Ohm, L_d = 20 mH, L_q = 45 mH, psi_pm = 0.38 Vs, p = 4, J = 0.005 kg m^2, U_N "
        "= 400 V, "
        "I_N = 5 A, f_N = 100 Hz, T_N = 16 N m)");
  CHECK_FALSE(
      is_paper_motor(io::Config::load(schema, "", test_support::sets_of(test_support::large_spmsm()))));
  CHECK(motor_identity(io::Config(schema)) == "paper 001, Table I");
}
