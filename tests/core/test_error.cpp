#include <catch2/catch.hpp>

#include "obstab/error.hpp"

TEST_CASE("throw_if_invalid throws InputError only for a non-empty reason", "[core][error]") {
  CHECK_NOTHROW(obstab::throw_if_invalid(""));
  CHECK_THROWS_AS(obstab::throw_if_invalid("pmsm.L_d = -0.036: must be > 0 (H)"), obstab::InputError);
  CHECK_THROWS_WITH(obstab::throw_if_invalid("x = 1: must be < 0"), "x = 1: must be < 0");
}
