#include "obstab/sim/sampled_drive.hpp"

#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "obstab/error.hpp"

using obstab::sim::SampledDrive;
using obstab::sim::SampledDriveOptions;

namespace {
// Plant: x = [position, time]; position' = u, time' = 1. Measuring "time" checks that the
// controller sees the plant at exactly t_k; integrating u checks the zero-order hold.
struct IntegratorPlant {
  using State = Eigen::Vector2d;
  using Input = double;
  using Measurement = Eigen::Vector2d;
  State derivative(double, const State&, const Input& u) const { return State(u, 1.0); }
  Measurement measure(double, const State& x) const { return x; }
};
// Controller: outputs the sample index k as the reference (u_ref_k = k), and logs what it saw.
struct CountingController {
  std::vector<double> t_seen, plant_time_seen;
  double update(double t_k, const Eigen::Vector2d& y) {
    t_seen.push_back(t_k);
    plant_time_seen.push_back(y(1));
    return static_cast<double>(t_seen.size() - 1);
  }
};
}  // namespace

TEST_CASE("zero-order hold without delay applies u_ref_k from t_k to t_k+1", "[sim][sampled_drive]") {
  IntegratorPlant plant;
  CountingController controller;
  SampledDriveOptions o;
  o.sampling_period = 1e-3;
  o.substeps = 3;
  o.computational_delay = false;
  SampledDrive<IntegratorPlant, CountingController> drive(plant, controller, Eigen::Vector2d::Zero(), -7.0,
                                                          o);
  std::vector<double> u_recorded;
  drive.run_until(10e-3, [&](double, const Eigen::Vector2d&, const double& u) { u_recorded.push_back(u); });
  REQUIRE(drive.sample_index() == 10);
  REQUIRE(controller.t_seen.size() == 10);
  for (int k = 0; k < 10; ++k) {
    CHECK(controller.t_seen[k] == k * 1e-3);
    // The plant's own clock (integrated by RK4, exact for a constant derivative) equals t_k.
    CHECK(controller.plant_time_seen[k] == Approx(k * 1e-3).margin(1e-15));
    CHECK(u_recorded[k] == k);
  }
  // position(t_10) = T_s * sum_{k=0}^{9} k = 45 T_s
  CHECK(drive.state()(0) == Approx(45e-3).epsilon(1e-13));
  CHECK(drive.time() == Approx(10e-3).epsilon(1e-15));
}

TEST_CASE("computational delay applies u_ref_k from t_k+1 to t_k+2 and the initial input first",
          "[sim][sampled_drive]") {
  IntegratorPlant plant;
  CountingController controller;
  SampledDriveOptions o;
  o.sampling_period = 1e-3;
  o.substeps = 1;
  o.computational_delay = true;
  SampledDrive<IntegratorPlant, CountingController> drive(plant, controller, Eigen::Vector2d::Zero(), -7.0,
                                                          o);
  std::vector<double> u_recorded;
  drive.run_until(10e-3, [&](double, const Eigen::Vector2d&, const double& u) { u_recorded.push_back(u); });
  REQUIRE(u_recorded.size() == 10);
  CHECK(u_recorded[0] == -7.0);  // the initial input on [t_0, t_1)
  for (int k = 1; k < 10; ++k) CHECK(u_recorded[k] == k - 1);
  // position(t_10) = T_s * (-7 + sum_{k=0}^{8} k) = T_s * (-7 + 36)
  CHECK(drive.state()(0) == Approx(29e-3).epsilon(1e-13));
}

TEST_CASE("record_every decimates the recorder calls but not the controller", "[sim][sampled_drive]") {
  IntegratorPlant plant;
  CountingController controller;
  SampledDriveOptions o;
  o.sampling_period = 1e-4;
  o.record_every = 4;
  SampledDrive<IntegratorPlant, CountingController> drive(plant, controller, Eigen::Vector2d::Zero(), 0.0, o);
  std::vector<double> t_recorded;
  drive.run_until(1e-2, [&](double t, const Eigen::Vector2d&, const double&) { t_recorded.push_back(t); });
  CHECK(controller.t_seen.size() == 100);  // 1e-2 / 1e-4 samples, no off-by-one from rounding
  REQUIRE(t_recorded.size() == 25);
  CHECK(t_recorded[1] == Approx(4e-4).epsilon(1e-15));
  // Continuing to a later time carries on from the same sample counter.
  drive.run_until(2e-2);
  CHECK(drive.sample_index() == 200);
}

namespace {
// Plant with a load step at t = 5 ms: x' = -load(t). With begin_interval the step is sampled at
// t_k and held, so x(t_k) is exactly -T_s * (number of intervals after the step).
struct SteppedLoadPlant {
  using State = double;
  using Input = double;
  using Measurement = double;
  double held = 0;
  std::vector<double> interval_starts;
  static double load(double t) { return t >= 5e-3 ? 1.0 : 0.0; }
  void begin_interval(double t_k) {
    interval_starts.push_back(t_k);
    held = load(t_k);
  }
  State derivative(double, const State&, const Input&) const { return -held; }
  Measurement measure(double, const State& x) const { return x; }
};
struct NullController {
  double update(double, const double&) { return 0.0; }
};
}  // namespace

TEST_CASE("begin_interval is called at every t_k and holds exogenous steps over the interval",
          "[sim][sampled_drive]") {
  SteppedLoadPlant plant;
  NullController controller;
  SampledDriveOptions o;
  o.sampling_period = 1e-3;
  o.substeps = 4;
  SampledDrive<SteppedLoadPlant, NullController> drive(plant, controller, 0.0, 0.0, o);
  drive.run_until(5e-3);
  // Without holding, the last RK4 stage of the interval ending at 5 ms would see the step.
  CHECK(drive.state() == 0.0);
  drive.run_until(8e-3);
  CHECK(drive.state() == Approx(-3e-3).epsilon(1e-13));
  REQUIRE(plant.interval_starts.size() == 8);
  for (int k = 0; k < 8; ++k) CHECK(plant.interval_starts[k] == k * 1e-3);
}

TEST_CASE("sampled drive rejects invalid options with the field named", "[sim][sampled_drive]") {
  IntegratorPlant plant;
  CountingController controller;
  SampledDriveOptions o;
  // The rules are those of the configuration keys (src/sim/sampled_fields.hpp): f_s = 1 / T_s.
  o.sampling_period = 0;  // f_s = 1 / 0 = inf
  CHECK(o.validate() == "sim.pmsm.f_s = inf: must be > 0 and finite (Hz)");
  using Drive = SampledDrive<IntegratorPlant, CountingController>;
  CHECK_THROWS_AS(Drive(plant, controller, Eigen::Vector2d::Zero(), 0.0, o), obstab::InputError);
  o.sampling_period = -1e-3;  // f_s = -1000 Hz
  CHECK(o.validate() == "sim.pmsm.f_s = -1000: must be > 0 and finite (Hz)");
  o.sampling_period = 1e-3;
  CHECK(o.validate().empty());
  o.substeps = 0;
  CHECK(o.validate() == "sim.pmsm.substeps = 0: must be >= 1 and <= 10000");
  o.substeps = 10001;
  CHECK(o.validate() == "sim.pmsm.substeps = 10001: must be >= 1 and <= 10000");
  o.substeps = 10000;
  CHECK(o.validate().empty());
  o.record_every = 0;
  CHECK(o.validate() == "record_every = 0: must be >= 1 (1)");
}
