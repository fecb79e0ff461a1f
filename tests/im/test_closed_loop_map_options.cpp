// Tests of im::MapOptions::marginal_tolerance and ::threads (include/obstab/im/closed_loop.hpp):
// the options the CLI fills from analysis.marginal_tolerance and analysis.threads for `im map`.
#include <catch2/catch.hpp>

#include <cmath>

#include "../support/motors.hpp"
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

TEST_CASE("im stability map: the same points with 1, 3 and hardware threads",
          "[im][closed_loop][map_options]") {
  const MotorParameters mo;
  ObserverOptions conv;
  conv.method = ObserverMethod::conventional;  // a map with stable and unstable points
  MapOptions grid = small_grid();
  const auto one = stability_map(mo, conv, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
  REQUIRE(not_stable_points(one) > 0);
  REQUIRE(not_stable_points(one) < static_cast<int>(one.verdict.size()));
  for (int threads : {3, 0}) {
    grid.threads = threads;
    const auto many = stability_map(mo, conv, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
    REQUIRE(many.verdict.size() == one.verdict.size());
    CHECK(many.p1 == one.p1);
    CHECK(many.p2 == one.p2);
    CHECK(not_stable_points(many) == not_stable_points(one));
    CHECK(critical_condition_map(mo, conv, many).agreement ==
          critical_condition_map(mo, conv, one).agreement);
    // the same computation on another thread: bit-identical, in the same (speed-major) order
    CHECK(many.verdict == one.verdict);
    for (Eigen::Index i = 0; i < one.max_real_part.rows(); ++i)
      for (Eigen::Index j = 0; j < one.max_real_part.cols(); ++j)
        CHECK(many.max_real_part(i, j) == one.max_real_part(i, j));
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
  CHECK(not_stable_points(narrow) == 1);  // w_e = 0
  CHECK(not_stable_points(wide) > not_stable_points(narrow));
  for (std::size_t k = 0; k < wide.verdict.size(); ++k) {
    const double alpha = wide.max_real_part(static_cast<Eigen::Index>(k / wide.p2.size()),
                                            static_cast<Eigen::Index>(k % wide.p2.size()));
    const bool stable = wide.verdict[k] == obstab::core::Verdict::stable;
    // the rule of closed_loop_verdict: stable iff alpha < -tol max(1, |lambda|) with |lambda| >= |alpha|,
    // so every point with alpha >= -tol is not stable, and every newly not-stable point had alpha < 0
    if (alpha >= -0.1) CHECK_FALSE(stable);
    if (narrow.verdict[k] == obstab::core::Verdict::stable && !stable) CHECK(alpha < 0.0);
  }
  MapOptions bad = small_grid();
  bad.marginal_tolerance = -1.0;
  CHECK_THROWS_WITH(stability_map(mo, prop, SpeedLoopOptions{}, 0.4, bad),
                    Catch::StartsWith("im::MapOptions::marginal_tolerance = -1: must be >= 0"));
  bad = small_grid();
  bad.threads = -1;
  CHECK_THROWS_WITH(stability_map(mo, prop, SpeedLoopOptions{}, 0.4, bad),
                    Catch::StartsWith("im::MapOptions::threads = -1: must be >= 0"));
}

// Two motors that are not the papers' (tests/support/motors.hpp): 2.2 kW and 30 kW, 400 V, 50 Hz, 4 poles.
using obstab::test_support::im_2k2;
using obstab::test_support::im_30k;

TEST_CASE("im stability map of other motors: condition (13) from the closed form of w_c, counts by hand",
          "[im][closed_loop][map_options]") {
  for (const MotorParameters& mo : {im_2k2(), im_30k()}) {
    REQUIRE(mo.validate().empty());
    ObserverOptions conv;
    conv.method = ObserverMethod::conventional;
    conv.k = 1.3;
    MapOptions grid;
    grid.speed_rpm_min = -150.0;  // 50 r/min steps
    grid.speed_rpm_max = 150.0;
    grid.speed_points = 7;
    grid.slip_min = -20.0;  // 5 rad/s steps
    grid.slip_max = 20.0;
    grid.slip_points = 9;
    const auto map = stability_map(mo, conv, SpeedLoopOptions{}, rated_rotor_flux(mo), grid);
    REQUIRE(map.p1.size() == 7);
    REQUIRE(map.p2.size() == 9);
    CHECK(map.p1[3] == 0.0);  // -150 + 300 * 3/6
    CHECK(map.p2[5] == 5.0);  // -20 + 40 * 5/8
    const CriticalConditionMap cc = critical_condition_map(mo, conv, map);
    REQUIRE(cc.holds.size() == 63);
    int not_stable = 0, agree = 0;
    for (std::size_t i = 0; i < 7; ++i)
      for (std::size_t j = 0; j < 9; ++j) {
        const std::size_t k = i * 9 + j;
        // conventional gains (12): w_c = k w_r R_s L_r / (R_s L_r + R_r L_s) (transfer.hpp), w_r electrical
        const double w_r = map.p1[i] * 2.0 * 3.14159265358979323846 / 60.0 * 2.0;
        const double w_c = 1.3 * w_r * mo.R_s * mo.L_r / (mo.R_s * mo.L_r + mo.R_r * mo.L_s);
        const double w_e = w_r + map.p2[j];
        CHECK(cc.holds[k] == (w_e * (w_e - w_c) > 0.0));
        const bool stable = map.verdict[k] == obstab::core::Verdict::stable;
        not_stable += stable ? 0 : 1;
        agree += stable == cc.holds[k] ? 1 : 0;
      }
    CHECK(not_stable_points(map) == not_stable);
    CHECK(cc.agreement == double(agree) / 63.0);
    // besides w_e = 0 (speed 0, slip 0): at 100 r/min (w_r = 20.9 rad/s) (13) fails for slips in
    // (-w_r, w_c - w_r) = (-20.9, -5.2) (2.2 kW: w_c = 1.3 x 0.577 w_r) or (-20.9, -4.9) (30 kW:
    // w_c = 1.3 x 0.588 w_r), i.e. at least at the grid slips -20, -15, -10: a regenerating band
    CHECK(not_stable > 1);
  }
}

TEST_CASE("im::AnalysisSetup and ClosedLoopModel name the first bad field", "[im][closed_loop]") {
  AnalysisSetup s;
  s.motor = im_30k();
  s.rotor_flux = rated_rotor_flux(s.motor);
  CHECK(s.validate().empty());
  AnalysisSetup bad = s;
  bad.rotor_flux = -0.5;
  CHECK(bad.validate() == "im.rotor_flux = -0.5: must be finite and > 0 (Vs)");
  bad.speed.K_P = -1.0;  // the speed adaptation is checked before the flux
  CHECK_THAT(bad.validate(), Catch::StartsWith("im.speed.K_P = -1"));
  ClosedLoopModel m;
  static_cast<AnalysisSetup&>(m) = s;
  m.omega_r = 100.0;
  m.omega_slip = -3.0;
  CHECK(m.validate().empty());
  CHECK(m.op().omega_e() == 97.0);
  CHECK(m.op().rotor_flux == s.rotor_flux);
  m.omega_slip = std::nan("");
  CHECK_THAT(m.validate(), Catch::StartsWith("omega_slip = "));
}
