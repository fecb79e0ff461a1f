#include "obstab/sim/profile.hpp"

#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

using obstab::sim::StepProfile;

TEST_CASE("step profile switches at the step times", "[sim][profile]") {
  const StepProfile p(1.0, {{0.5, 2.0}, {1.0, -3.0}});
  CHECK(p(0.0) == 1.0);
  CHECK(p(0.4999) == 1.0);
  CHECK(p(0.5) == 2.0);  // a step acts at its own time
  CHECK(p(0.99) == 2.0);
  CHECK(p(7.0) == -3.0);
  CHECK(p.validate("x").empty());
}

TEST_CASE("rate-limited profile ramps and the next step starts from the value reached",
          "[sim][profile]") {
  StepProfile p(0.0, {{1.0, 10.0}, {2.0, 0.0}});
  p.rate_limit = 4.0;  // 10 would take 2.5 s, the second step comes after 1 s at 4
  CHECK(p(1.0) == 0.0);
  CHECK(p(1.5) == Approx(2.0).epsilon(1e-15));
  CHECK(p(2.0) == Approx(4.0).epsilon(1e-15));
  CHECK(p(2.5) == Approx(2.0).epsilon(1e-15));
  CHECK(p(10.0) == 0.0);
}

TEST_CASE("step profile validation names the field and the rule", "[sim][profile]") {
  StepProfile p(0.0, {{1.0, 1.0}, {1.0, 2.0}});
  CHECK(p.validate("sim.load_torque") ==
        "sim.load_torque.steps[1].time = 1: must be > the previous step time 1 (s)");
  p = StepProfile(std::numeric_limits<double>::quiet_NaN());
  CHECK(p.validate("v") == "v.initial = nan: must be finite");
  p = StepProfile(0.0);
  p.rate_limit = 0;
  CHECK(p.validate("v") == "v.rate_limit = 0: must be > 0 (unit/s; inf = steps)");
}
