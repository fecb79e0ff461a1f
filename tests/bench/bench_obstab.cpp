// Google Benchmark programs: sweeps, scans and maps, tuning and simulation speed.
// Not part of ctest; run through tests/bench/run_bench.py, which also times the numpy reference
// in the same invocation and prints ratios (the machines are shared: only ratios count).
//
// Counters: "points_per_s" (operating points / s, wall clock), "freq_points_per_s",
// "sim_s_per_wall_s" (simulated seconds per wall-clock second). Every benchmark uses wall time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/routh_hurwitz.hpp"
#include "obstab/core/sweep.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/io/tables.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_drive.hpp"
#include "obstab/sim/sampled_linear.hpp"
#include "obstab/tune/pmsm_problems.hpp"

using namespace obstab;

namespace {

pmsm::AnalysisSetup setup(pmsm::Loop loop) {
  pmsm::AnalysisSetup s;  // Table I motor, Section V tuning, nominal current
  s.loop = loop;
  return s;
}
double speed_limit(pmsm::Loop loop) { return loop == pmsm::Loop::flux ? 1.0 : 0.13; }

void set_points(benchmark::State& state, double points_per_iteration, const char* name = "points_per_s") {
  state.counters[name] = benchmark::Counter(points_per_iteration * static_cast<double>(state.iterations()),
                                            benchmark::Counter::kIsRate);
}

// ---- CSV output: the streamed table writer, the columns of `pmsm poles` -------------------------
// 200000 rows of speed_pu, branch, re, im, abs, zeta, wn_rad_s with values of full precision (the
// shortest form of a computed double has 15-17 digits), written to /dev/null (a device: written in
// place, so no file system in the timing). Counter bytes_per_second: the CSV text produced.
void BM_CsvWrite(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  io::Table columns;
  columns.add_double_column("speed_pu").add_int_column("branch").add_double_column("re");
  columns.add_double_column("im").add_double_column("abs").add_double_column("zeta");
  columns.add_double_column("wn_rad_s");
  auto write = [&](const std::string& path) {
    io::TableWriter w(columns, io::Format::csv, path);
    for (int i = 0; i < rows; ++i) {
      const double x = -1.0 + 2.0 * i / (rows - 1), re = -471.23889803846896 * std::cos(1e-3 * i),
                   im = 377.00111838822 * std::sin(3e-3 * i), a = std::hypot(re, im);
      w.add_row({x, static_cast<std::int64_t>(i % 5), re, im, a, -re / a, a});
    }
    w.finish();
  };
  // the byte count, outside the timing
  const std::string probe = (std::filesystem::temp_directory_path() / "obstab_bench_csv_probe.csv").string();
  write(probe);
  std::FILE* f = std::fopen(probe.c_str(), "rb");
  std::fseek(f, 0, SEEK_END);
  const long bytes = std::ftell(f);
  std::fclose(f);
  std::remove(probe.c_str());
  for (auto _ : state) write("/dev/null");
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  set_points(state, rows, "rows_per_s");
}
BENCHMARK(BM_CsvWrite)->Arg(200000)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---- pole loci: assembly (ClosedLoopBuilder, fixed size) + eigenvalues + branch matching ----
void BM_PoleLocus(benchmark::State& state, pmsm::Loop loop) {
  const auto s = setup(loop);
  const int n = static_cast<int>(state.range(0));
  const auto grid = core::linspace(-speed_limit(loop), speed_limit(loop), n);
  for (auto _ : state) benchmark::DoNotOptimize(pmsm::speed_pole_locus(s, grid));
  set_points(state, n);
}
BENCHMARK_CAPTURE(BM_PoleLocus, flux38, pmsm::Loop::flux)
    ->Arg(2001)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PoleLocus, resistance39, pmsm::Loop::resistance)
    ->Arg(2001)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The general path (dynamic-size std::function builder, one allocation per point), for
// comparison with the fixed-size path.
void BM_PoleLocusDynamic(benchmark::State& state, pmsm::Loop loop) {
  const auto s = setup(loop);
  const int n = static_cast<int>(state.range(0));
  const auto grid = core::linspace(-speed_limit(loop), speed_limit(loop), n);
  const core::MatrixBuilder b = pmsm::speed_builder(s);
  for (auto _ : state) benchmark::DoNotOptimize(core::pole_locus(b, grid));
  set_points(state, n);
}
BENCHMARK_CAPTURE(BM_PoleLocusDynamic, flux38, pmsm::Loop::flux)
    ->Arg(2001)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Eigenvalues only of pre-assembled (38) matrices: what batched numpy.linalg.eigvals measures.
void BM_EigenvaluesOnly38(benchmark::State& state) {
  const pmsm::ClosedLoopBuilder b(setup(pmsm::Loop::flux));
  const int n = static_cast<int>(state.range(0));
  const auto grid = core::linspace(-1.0, 1.0, n);
  std::vector<pmsm::FluxLoopMatrix> As;
  for (double w : grid) As.push_back(b.flux(w));
  for (auto _ : state)
    for (const auto& A : As) benchmark::DoNotOptimize(core::eigenvalues<5>(A));
  set_points(state, n);
}
BENCHMARK(BM_EigenvaluesOnly38)->Arg(2001)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---- stability only ----
// Routh-Hurwitz verdicts streamed over the grid, with boundary refinement (bisection).
void BM_StabilityScan(benchmark::State& state, pmsm::Loop loop) {
  const auto s = setup(loop);
  const auto n = static_cast<std::size_t>(state.range(0));
  core::ScanOptions o;
  o.threads = static_cast<int>(state.range(1));
  std::size_t rh = 0, evals = 0;
  for (auto _ : state) {
    const core::ScanSummary r = pmsm::speed_stability_scan(s, -speed_limit(loop), speed_limit(loop), n, o);
    rh = r.routh_hurwitz;
    evals = r.evaluations;
    benchmark::DoNotOptimize(r);
  }
  set_points(state, static_cast<double>(n));
  state.counters["routh_hurwitz_share"] = static_cast<double>(rh) / static_cast<double>(evals);
}
BENCHMARK_CAPTURE(BM_StabilityScan, flux38, pmsm::Loop::flux)
    ->Args({2001, 1})
    ->Args({200001, 1})
    ->Args({200001, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StabilityScan, resistance39, pmsm::Loop::resistance)
    ->Args({2001, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Eigenvalue-based boundaries (unstable_speed_intervals: alpha at every point + bisection).
void BM_UnstableIntervals(benchmark::State& state, pmsm::Loop loop) {
  const auto s = setup(loop);
  const int n = static_cast<int>(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(pmsm::unstable_speed_intervals(s, -speed_limit(loop), speed_limit(loop), n));
  set_points(state, n);
}
BENCHMARK_CAPTURE(BM_UnstableIntervals, flux38, pmsm::Loop::flux)
    ->Arg(2001)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UnstableIntervals, resistance39, pmsm::Loop::resistance)
    ->Arg(2001)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---- speed x load maps (spectral abscissa at every point), threads over speed rows ----
void BM_SpeedCurrentMap(benchmark::State& state) {
  const auto s = setup(pmsm::Loop::flux);
  const auto speeds = core::linspace(-1.0, 1.0, 401), currents = core::linspace(0.0, 1.5, 16);
  core::StabilityMapOptions o;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(pmsm::speed_current_map(s, speeds, currents, o));
  set_points(state, static_cast<double>(speeds.size() * currents.size()));
}
BENCHMARK(BM_SpeedCurrentMap)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---- sampled-data locus points against (38) points, side by side (points_per_s of each) ----
// A sweep of the paper's PMSM drive at 5 kHz over 0.2 .. 1 p.u. (21 points, rated current):
// Arg 1: warm start from the neighbouring point (as the sampled commands sweep), Arg 0: every point
// settled from standstill (0.5 s) first. Compare with BM_PoleLocus/flux38 (the (38) locus).
void BM_SampledLocus(benchmark::State& state) {
  const bool warm = state.range(0) != 0;
  const auto grid = core::linspace(0.2, 1.0, 21);
  std::vector<sim::PmsmSimulation> points;
  for (double w : grid) points.push_back(sim::pmsm_sampled_setup({}, {}, w));
  for (auto _ : state) {
    sim::SampledLinearization previous;
    for (std::size_t i = 0; i < points.size(); ++i) {
      previous = sim::linearize_pmsm_sampled(points[i], {}, warm && i > 0 ? &previous : nullptr);
      benchmark::DoNotOptimize(previous.spectral_radius);
    }
  }
  set_points(state, static_cast<double>(grid.size()));
}
BENCHMARK(BM_SampledLocus)->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---- G'22 frequency response (closed form (9)), frequency points / s ----
void BM_G22Response(benchmark::State& state) {
  const im::MotorParameters motor;
  const im::ObserverOptions observer;
  im::OperatingPoint op;
  op.omega_r = 2 * 3.141592653589793 * 50;
  op.omega_slip = 5;
  const auto w = core::logspace(0.1, 1e4, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(im::bode_G22(motor, observer, op, w));
  set_points(state, static_cast<double>(w.size()), "freq_points_per_s");
}
BENCHMARK(BM_G22Response)->Arg(10000)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---- a complete flux-loop tuning on a 201-point speed grid (target < 5 s) ----
void BM_FluxTuning201(benchmark::State& state) {
  const pmsm::MotorParameters motor;
  const pmsm::ObserverTuning paper;
  tune::PmsmTuningOptions o;  // flux loop, -1..1 p.u., 201 points, zeta >= 0.2
  o.speed_points = 201;
  tune::TunerOptions t;
  t.quiet = true;
  int evaluations = 0;
  for (auto _ : state) {
    const auto r = tune::tune_pmsm(motor, paper, o, t);
    evaluations = r.summary.evaluations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_FluxTuning201)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);

// ---- simulation speed, simulated s per wall s (single thread, target >= 200) ----
void BM_PmsmResistanceAdaptation(benchmark::State& state) {
  sim::PmsmSimulation s = sim::pmsm_scenario(sim::PmsmScenario::resistance_adaptation);
  s.sampling.record_every = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sim::simulate_pmsm(s));
  set_points(state, s.t_end, "sim_s_per_wall_s");
}
BENCHMARK(BM_PmsmResistanceAdaptation)
    ->Arg(1)
    ->Arg(10)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

void BM_ImScenario(benchmark::State& state) {
  const sim::ImDriveOptions o;
  const sim::ImScenario sc = sim::im_scenario("motoring-1800", o);
  for (auto _ : state) benchmark::DoNotOptimize(sim::simulate_im_drive(o, sc));
  set_points(state, sc.t_end, "sim_s_per_wall_s");
}
BENCHMARK(BM_ImScenario)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
