// Tests of src/cli/reproduce.hpp: the verdicts and which statements Reproduction grades.
#include <catch2/catch.hpp>
#include <string>

#include "reproduce.hpp"

#include "../support/motors.hpp"

using namespace obstab;
using namespace obstab::cli;

TEST_CASE("reproduce verdicts: names and holds_in", "[cli][reproduce]") {
  CHECK(to_string(Verdict::pass) == "PASS");
  CHECK(to_string(Verdict::partial) == "PARTIAL");
  CHECK(to_string(Verdict::fail) == "FAIL");
  CHECK(to_string(Verdict::not_graded) == "n/a");
  CHECK(holds(true) == Verdict::pass);
  CHECK(holds(false) == Verdict::fail);
  CHECK(holds_in(4, 4) == Verdict::pass);     // every case
  CHECK(holds_in(2, 4) == Verdict::partial);  // some
  CHECK(holds_in(0, 4) == Verdict::fail);     // none
  CHECK(holds_in(0, 0) == Verdict::fail);     // nothing checked is no PASS
}

TEST_CASE("reproduce grades a paper's statement only for that paper's motor, per family",
          "[cli][reproduce]") {
  Cli cli;
  register_all_commands(cli);
  const io::Config defaults(cli.schema());
  Reproduction paper("out", "out/config.toml", defaults, true);
  CHECK(paper.paper_motor("001"));
  CHECK(paper.paper_motor("002"));
  CHECK(paper.motor_identity("001") == "paper 001, Table I");
  CHECK(paper.figure_source("001", "Fig. 5(a)") == "Paper 001 Fig. 5(a)");
  paper.claim({"001", "statement", "value", Verdict::fail, "", true});
  paper.claim({"002", "statement", "value", Verdict::partial, "", true});
  REQUIRE(paper.claims().size() == 2);
  CHECK(paper.claims()[0].verdict == Verdict::fail);
  CHECK(paper.claims()[1].verdict == Verdict::partial);

  // the small IPMSM with the paper's induction motor
  const io::Config ipm =
      io::Config::load(cli.schema(), "", test_support::sets_of(test_support::small_ipmsm()));
  Reproduction own("out", "out/config.toml", ipm, true);
  CHECK_FALSE(own.paper_motor("001"));
  CHECK(own.paper_motor("002"));
  CHECK(own.motor_identity("001").rfind("your motor (R_s = 1.2 Ohm, L_d = 20 mH", 0) == 0);
  CHECK(own.figure_source("001", "Fig. 5(a)") == "Your motor (as paper 001 Fig. 5(a))");
  CHECK(own.figure_source("002", "Fig. 3") == "Paper 002 Fig. 3");
  own.claim({"001", "statement", "value", Verdict::pass, "", true});  // the paper's, other motor
  own.claim({"001", "check", "value", Verdict::fail, "", false});     // obstab's own check
  own.claim({"002", "statement", "value", Verdict::pass, "", true});  // the paper's motor
  REQUIRE(own.claims().size() == 3);
  CHECK(own.claims()[0].verdict == Verdict::not_graded);
  CHECK(own.claims()[1].verdict == Verdict::fail);
  CHECK(own.claims()[2].verdict == Verdict::pass);
  CHECK(own.claims()[0].measured == "value");  // the motor's own value stays
}
