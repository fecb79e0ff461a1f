#include <catch2/catch.hpp>

#include "obstab/error.hpp"

TEST_CASE("throw_if_invalid throws InputError only for a non-empty reason", "[core][error]") {
  CHECK_NOTHROW(obstab::throw_if_invalid(""));
  CHECK_THROWS_AS(obstab::throw_if_invalid("pmsm.L_d = -0.036: must be > 0 (H)"), obstab::InputError);
  CHECK_THROWS_WITH(obstab::throw_if_invalid("x = 1: must be < 0"), "x = 1: must be < 0");
}

TEST_CASE("throw_if_invalid splits a one-line reason into field, value and rule", "[core][error]") {
  try {
    obstab::throw_if_invalid("sim::ImValidationOptions::t_end = 1e+06: must be <= 20 (s; at most 2 steps)");
    FAIL("no exception");
  } catch (const obstab::FieldError& e) {
    CHECK(e.field() == "sim::ImValidationOptions::t_end");
    CHECK(e.value() == "1e+06");
    CHECK(e.rule() == "must be <= 20 (s; at most 2 steps)");
    CHECK(std::string(e.what()) ==
          "sim::ImValidationOptions::t_end = 1e+06: must be <= 20 (s; at most 2 steps)");
  }
  // A message without the "<field> = <value>: <rule>" form (a space in the first word, no rule)
  // stays a plain InputError with the same text.
  for (const char* message :
       {"speed range [1, 0] with 3 points: need min < max", "x = 1 without a rule", "a b = 1: rule"}) {
    try {
      obstab::throw_if_invalid(message);
      FAIL("no exception");
    } catch (const obstab::FieldError&) {
      FAIL("a FieldError for: " << message);
    } catch (const obstab::InputError& e) {
      CHECK(std::string(e.what()) == message);
    }
  }
}

TEST_CASE("a FieldError is an InputError with the one-line message", "[core][error]") {
  const obstab::FieldError e("io::OutputFile::path", "", "cannot write (empty file name)");
  const obstab::InputError& base = e;
  CHECK(std::string(base.what()) == "io::OutputFile::path = : cannot write (empty file name)");
  CHECK(e.value().empty());
}
