// One contract, run over both motor families (a Catch2 template test instantiated for the PMSM of
// paper 001 and the induction motor of paper 002), each with the paper's motor and the two
// non-paper motors of its family (tests/support/motors.hpp):
//  1. the spectral abscissa a family's sweep reports at each point equals the largest real part of
//     the eigenvalues of the family's closed-loop matrix at that point, computed by a second
//     solver (Eigen's general EigenSolver on the dynamic-size matrix);
//  2. the sweep's verdict at each point equals the Routh-Hurwitz verdict of that matrix
//     (core::stability_verdict<N>, a path without eigenvalues);
//  3. the sweep's summary (PMSM: the stability-only scan; IM: the map's unstable count) counts the
//     per-point verdicts;
//  4. every derived configuration key of the family follows the motor: a non-paper motor gives
//     another value than the paper's, shown with origin "derived".
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_config.hpp"

#include "../support/motors.hpp"

using namespace obstab;

namespace {

// One point of a family's sweep: what the library reports, and the closed-loop matrix there.
template <int N>
struct SweepPoint {
  double max_real_part;  // 1/s, as the sweep reports it
  bool stable;           // as the sweep reports it
  Eigen::Matrix<double, N, N> A;
};

template <int N>
struct Sweep {
  std::vector<SweepPoint<N>> points;
  std::size_t summary_stable = 0;  // stable points by the sweep's summary
};

struct PmsmFamily {
  static constexpr int N = 5;  // (38)
  using Motor = pmsm::MotorParameters;
  static const char* prefix() { return "pmsm"; }
  static std::vector<Motor> motors() {
    return {Motor{}, test_support::small_ipmsm(), test_support::large_spmsm()};
  }
  // Configurations run for every motor: as given, and a variant (none for the PMSM: (38) with the
  // Section V tuning is unstable at low motoring speed already).
  static std::vector<std::vector<std::string>> variants() { return {{}}; }
  static void register_keys(io::Schema& s) {
    pmsm::register_config(s);
    sim::register_pmsm_drive_config(s);
  }
  // (38) against speed on [-1, 1] p.u. at rated current: the fixed-size pole locus and the
  // stability-only scan on the same 201 speeds.
  static Sweep<N> sweep(const Motor& m, const io::Config& c) {
    pmsm::AnalysisSetup s;
    s.motor = m;
    s.tuning = pmsm::read_observer_tuning(c);
    const std::vector<double> speeds = core::linspace(-1.0, 1.0, 201);
    const core::PoleLocus locus = pmsm::speed_pole_locus(s, speeds);
    const pmsm::ClosedLoopBuilder builder(s);
    Sweep<N> out;
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      const Eigen::VectorXcd row = locus.eigenvalues.row(static_cast<Eigen::Index>(i)).transpose();
      out.points.push_back({row.real().maxCoeff(), core::classify(row).verdict == core::Verdict::stable,
                            builder.flux(speeds[i])});
    }
    out.summary_stable = pmsm::speed_stability_scan(s, -1.0, 1.0, speeds.size()).stable;
    return out;
  }
};

struct ImFamily {
  static constexpr int N = 5;  // (6) + (8)
  using Motor = im::MotorParameters;
  static const char* prefix() { return "im"; }
  static std::vector<Motor> motors() { return {Motor{}, test_support::im_2k2(), test_support::im_30k()}; }
  // As given (the proposed gains: stable on the whole map), and the conventional gains, whose
  // regenerating region at low speed is unstable (paper 002, Section III).
  static std::vector<std::vector<std::string>> variants() {
    return {{}, {"im.observer.method=conventional"}};
  }
  static void register_keys(io::Schema& s) {
    im::register_config(s);
    sim::register_im_drive_config(s);
  }
  // The stability map over +-1.2 synchronous speed x +-2 rated slip with the configuration's
  // (derived) observer, speed-loop gains and rotor flux.
  static Sweep<N> sweep(const Motor& m, const io::Config& c) {
    const im::ObserverOptions observer = im::read_observer(c);
    const im::SpeedLoopOptions speed = im::read_speed_loop(c);
    const double flux = im::read_rotor_flux(c);
    im::MapOptions grid;
    grid.speed_rpm_max = 1.2 * 60.0 * m.f_N / m.pole_pairs();
    grid.speed_rpm_min = -grid.speed_rpm_max;
    grid.speed_points = 25;
    grid.slip_max = 2.0 * m.rated_slip();
    grid.slip_min = -grid.slip_max;
    grid.slip_points = 9;
    const core::StabilityMap map = im::stability_map(m, observer, speed, flux, grid);
    Sweep<N> out;
    for (std::size_t i = 0; i < map.p1.size(); ++i)
      for (std::size_t j = 0; j < map.p2.size(); ++j) {
        im::ClosedLoopModel model;
        model.motor = m;
        model.observer = observer;
        model.speed = speed;
        model.rotor_flux = flux;
        model.omega_r = m.rpm_to_electrical(map.p1[i]);
        model.omega_slip = map.p2[j];
        out.points.push_back({map.max_real_part(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)),
                              map.at(i, j) == core::Verdict::stable, im::closed_loop_matrix(model)});
      }
    out.summary_stable = map.verdict.size() - static_cast<std::size_t>(im::not_stable_points(map));
    return out;
  }
};

}  // namespace

TEMPLATE_TEST_CASE(
    "contract: sweeps agree with a second eigen solver and with Routh-Hurwitz, for both families",
    "[property][contract]", PmsmFamily, ImFamily) {
  constexpr int N = TestType::N;
  const std::vector<typename TestType::Motor> motors = TestType::motors();
  std::size_t unstable_paper = 0;
  for (std::size_t k = 0; k < motors.size(); ++k)
    for (const std::vector<std::string>& variant : TestType::variants()) {
      const typename TestType::Motor& m = motors[k];
      std::vector<std::string> sets = test_support::sets_of(m);
      sets.insert(sets.end(), variant.begin(), variant.end());
      const io::Config c = test_support::load_config<TestType::register_keys>(sets);
      const Sweep<N> sweep = TestType::sweep(m, c);
      REQUIRE(sweep.points.size() > 100);
      std::size_t stable = 0, unstable = 0;
      for (const SweepPoint<N>& p : sweep.points) {
        // 1. a second eigenvalue path on the same matrix (1e-9 of the spectrum's size: the double
        //    zero eigenvalue of (38) at zero speed is accurate to ~sqrt(eps ||A||) only)
        const Eigen::VectorXcd lambda =
            Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(p.A), false).eigenvalues();
        CHECK(p.max_real_part ==
              Approx(lambda.real().maxCoeff()).margin(1e-9 * (1.0 + lambda.cwiseAbs().maxCoeff())));
        // 2. the verdict without eigenvalues
        const core::FastVerdict rh = core::stability_verdict<N>(p.A);
        CHECK(p.stable == (rh.verdict == core::Verdict::stable));
        stable += p.stable;
        unstable += rh.verdict == core::Verdict::unstable;
      }
      // 3. the summary counts the points
      CHECK(sweep.summary_stable == stable);
      INFO(TestType::prefix() << " motor " << k << (variant.empty() ? "" : " with " + variant.front()) << ": "
                              << stable << " stable, " << unstable << " unstable points");
      CHECK(stable > 0);
      if (k == 0) unstable_paper += unstable;
    }
  // the sweeps cross the stability boundary: unstable points occur for the paper's motor
  CHECK(unstable_paper > 0);
}

TEMPLATE_TEST_CASE("contract: the derived configuration keys follow the motor, for both families",
                   "[property][contract][derived]", PmsmFamily, ImFamily) {
  const io::Config paper = test_support::load_config<TestType::register_keys>({});
  const std::vector<typename TestType::Motor> motors = TestType::motors();
  int derived = 0;
  for (std::size_t k = 1; k < motors.size(); ++k) {
    const io::Config c = test_support::load_config<TestType::register_keys>(test_support::sets_of(motors[k]));
    for (const io::KeySpec& spec : paper.schema().keys()) {
      if (!spec.derived()) continue;
      ++derived;
      INFO(spec.key << " for non-paper motor " << k);
      CHECK(c.origin(spec.key) == "derived");
      CHECK(c.get_double(spec.key) != paper.get_double(spec.key));
    }
  }
  CHECK(derived > 0);
}
