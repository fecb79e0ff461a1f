// Tests of im::MapOptions::marginal_tolerance and ::threads (include/obstab/im/closed_loop.hpp):
// the options the CLI fills from analysis.marginal_tolerance and analysis.threads for `im map`.
#include <catch2/catch.hpp>

#include <cmath>

#include "obstab/im/closed_loop.hpp"

using namespace obstab::im;

namespace {
MapOptions small_grid() {
  MapOptions grid;
  grid.speed_rpm_min = -1800.0;
  grid.speed_rpm_max = 1800.0;
  grid.speed_points = 19;  // odd: speed 0 is a grid point
  grid.slip_min = -30.0;
  grid.slip_max = 30.0;
  grid.slip_points = 11;  // odd: slip 0 is a grid point
  return grid;
}
}  // namespace

TEST_CASE("im stability map: the same points with 1, 3 and hardware threads", "[im][closed_loop][map_options]") {
  const MotorParameters mo;
  ObserverOptions conv;
  conv.method = ObserverMethod::conventional;  // a map with stable and unstable points
  MapOptions grid = small_grid();
  const auto one = stability_map(mo, conv, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
  REQUIRE(one.unstable_points > 0);
  REQUIRE(one.unstable_points < one.total_points);
  for (int threads : {3, 0}) {
    grid.threads = threads;
    const auto many = stability_map(mo, conv, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
    REQUIRE(many.points.size() == one.points.size());
    CHECK(many.unstable_points == one.unstable_points);
    CHECK(many.critical_condition_agreement == one.critical_condition_agreement);
    for (std::size_t k = 0; k < one.points.size(); ++k) {
      // the same computation on another thread: bit-identical, in the same (speed-major) order
      CHECK(many.points[k].speed_rpm == one.points[k].speed_rpm);
      CHECK(many.points[k].slip == one.points[k].slip);
      CHECK(many.points[k].max_real_part == one.points[k].max_real_part);
      CHECK(many.points[k].stable == one.points[k].stable);
    }
  }
}

TEST_CASE("im stability map: a wider marginal band turns slow stable points into not stable",
          "[im][closed_loop][map_options]") {
  const MotorParameters mo;
  const ObserverOptions prop;  // proposed gains: only w_e = 0 is not stable with the default band
  MapOptions grid = small_grid();
  grid.speed_rpm_min = -300.0;  // low speeds, where the slowest poles are close to the axis
  grid.speed_rpm_max = 300.0;
  grid.speed_points = 7;
  grid.slip_points = 31;
  const auto narrow = stability_map(mo, prop, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
  grid.marginal_tolerance = 0.1;  // im map at -300..300 r/min: 9 of 217 points instead of 1
  const auto wide = stability_map(mo, prop, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
  CHECK(narrow.unstable_points == 1);  // w_e = 0
  CHECK(wide.unstable_points > narrow.unstable_points);
  for (std::size_t k = 0; k < wide.points.size(); ++k) {
    const MapPoint& p = wide.points[k];
    // the rule of closed_loop_verdict: stable iff alpha < -tol max(1, |lambda|) with |lambda| >= |alpha|,
    // so every point with alpha >= -tol is not stable, and every newly not-stable point had alpha < 0
    if (p.max_real_part >= -0.1) CHECK_FALSE(p.stable);
    if (narrow.points[k].stable && !p.stable) CHECK(p.max_real_part < 0.0);
  }
  MapOptions bad = small_grid();
  bad.marginal_tolerance = -1.0;
  CHECK_THROWS_WITH(stability_map(mo, prop, SpeedLoopOptions{}, 0.4, bad),
                    Catch::StartsWith("analysis.marginal_tolerance = -1: must be >= 0"));
  bad = small_grid();
  bad.threads = -1;
  CHECK_THROWS_WITH(stability_map(mo, prop, SpeedLoopOptions{}, 0.4, bad),
                    Catch::StartsWith("analysis.threads = -1: must be >= 0"));
}
