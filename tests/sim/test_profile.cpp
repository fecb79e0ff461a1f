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

TEST_CASE("rate-limited profile ramps and the next step starts from the value reached", "[sim][profile]") {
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

TEST_CASE("per-step rates: ramps and ideal steps in one profile", "[sim][profile]") {
  // step 1 at 1 s to 10 with slope 5 /s (2 s to get there), step 2 at 4 s to 0 ideal,
  // step 3 at 5 s to 1 with slope 0.5 /s
  StepProfile p(0.0, {{1.0, 10.0}, {4.0, 0.0}, {5.0, 1.0}});
  p.step_rates = {5.0, std::numeric_limits<double>::infinity(), 0.5};
  CHECK(p.validate("v").empty());
  CHECK(p(1.0) == 0.0);
  CHECK(p(2.0) == Approx(5.0));  // 5 /s x 1 s
  CHECK(p(3.5) == 10.0);         // reached at 3 s
  CHECK(p(4.0) == 0.0);          // ideal step
  CHECK(p(4.5) == 0.0);
  CHECK(p(6.0) == Approx(0.5));  // 0.5 /s x 1 s
  CHECK(p(9.0) == 1.0);
  // the profile-wide limit caps the per-step rates: 5 /s -> 2 /s gives 2 at 2 s
  p.rate_limit = 2.0;
  CHECK(p(2.0) == Approx(2.0));
  CHECK(p(4.0) == Approx(6.0));  // 2 /s x 3 s
  CHECK(p(4.5) == Approx(5.0));  // the ideal step 2 now ramps at 2 /s from 6: 6 - 2 x 0.5
  p.rate_limit = std::numeric_limits<double>::infinity();
  p.step_rates = {1.0};
  CHECK(p.validate("v") == "v.step_rates: 1 rates for 3 steps: must be empty or one per step");
  p.step_rates = {1.0, 0.0, 1.0};
  CHECK(p.validate("v") == "v.step_rates[1] = 0: must be > 0 (unit/s; inf = a step)");
}
