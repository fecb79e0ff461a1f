// Tests of src/cli/cli.hpp: the registration mechanism the modules use (a group with a data
// command, configuration keys with a cross-key check, a report section), run in-process.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.hpp"
#include "obstab/io/output.hpp"
#include "range_guard.hpp"
#include "shard.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;
using obstab::cli::Cli;
using obstab::cli::Context;
using obstab::cli::Output;

namespace {

struct Result {
  int code;
  std::string out, err;
};

// Runs `obstab <args>` in-process, capturing std::cout and std::cerr.
Result run(Cli& cli, std::vector<std::string> args) {
  args.insert(args.begin(), "obstab");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  auto* old_out = std::cout.rdbuf(out.rdbuf());
  auto* old_err = std::cerr.rdbuf(err.rdbuf());
  const int code = cli.run(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  return {code, out.str(), err.str()};
}

// A module the way src/cli/<module>_commands.cpp would write it.
struct Demo {
  double x_min = 0, x_max = 1;
  long points = 3;
  bool make_nan = false;
  int runs = 0;
};

std::shared_ptr<Demo> register_demo(Cli& cli) {
  auto& schema = cli.schema();
  schema.add_double("demo.gain", 2.0, "1/s", "> 0", "demo gain");
  schema.add_double("demo.lo", 0.1, "", ">= 0", "lower corner");
  schema.add_double("demo.hi", 0.2, "", ">= 0", "upper corner");
  schema.add_check("demo.lo < demo.hi", [](const obstab::io::Config& c) -> std::string {
    return c.get_double("demo.lo") < c.get_double("demo.hi") ? "" : "demo.lo: must be < demo.hi";
  });
  auto o = std::make_shared<Demo>();
  CLI::App& group = cli.add_group("demo", "a demonstration model");
  CLI::App& line = cli.add_command(group, "line", "y = gain * x on a grid", Output::data, [o](Context& ctx) {
    obstab::cli::require_grid("--x-min", o->x_min, "--x-max", o->x_max, "--points", o->points);
    ++o->runs;
    ctx.progress() << "computing\n";
    const double gain = ctx.config().get_double("demo.gain");
    obstab::io::Table t;
    t.add_double_column("x").add_double_column("y").add_int_column("i");
    for (long i = 0; i < o->points; ++i) {
      const double x =
          o->x_min + (o->x_max - o->x_min) * static_cast<double>(i) / static_cast<double>(o->points - 1);
      t.add_row({x, o->make_nan && i == 1 ? std::nan("") : gain * x, i});
    }
    ctx.write(t);
  });
  line.add_option("--x-min", o->x_min, "lowest x")->check(obstab::cli::finite_number());
  line.add_option("--x-max", o->x_max, "highest x")->check(obstab::cli::finite_number());
  line.add_option("--points", o->points, "grid points");
  line.add_flag("--nan", o->make_nan, "produce a NaN (test of the non-finite policy)");
  cli.add_command(group, "summary", "a JSON document", Output::json, [](Context& ctx) {
    obstab::cli::Json j;
    j["gain"] = ctx.config().get_double("demo.gain");
    j["zeta"] = 0.5;
    ctx.write(j);
  });
  cli.add_report_section("Demo", [](Context& ctx, std::ostream& out) {
    out << "gain " << ctx.config().get_double("demo.gain") << "\n";
  });
  return o;
}

}  // namespace

TEST_CASE("a registered data command runs with the loaded configuration", "[cli]") {
  Cli cli;
  auto demo = register_demo(cli);
  const Result r = run(cli, {"--set", "demo.gain=3", "demo", "line", "--x-max", "2"});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Equals("x,y,i\n0,0,0\n1,3,1\n2,6,2\n"));
  CHECK_THAT(r.err, Equals("computing\n"));
  CHECK(demo->runs == 1);
}

TEST_CASE("data commands honour --format json and --quiet", "[cli]") {
  Cli cli;
  register_demo(cli);
  const Result r = run(cli, {"demo", "line", "--format", "json", "--quiet"});
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Equals("{\"x\":[0.0,0.5,1.0],\"y\":[0.0,1.0,2.0],\"i\":[0,1,2]}\n"));
  CHECK(r.err.empty());
}

TEST_CASE("JSON-only commands keep field order and refuse csv", "[cli]") {
  Cli cli;
  register_demo(cli);
  CHECK_THAT(run(cli, {"demo", "summary"}).out, Equals("{\"gain\":2.0,\"zeta\":0.5}\n"));
  Cli cli2;
  register_demo(cli2);
  const Result r = run(cli2, {"demo", "summary", "--format", "csv"});
  CHECK(r.code == 2);
  CHECK_THAT(r.err, StartsWith("error: --format: 'csv' is not one of json"));
}

TEST_CASE("module keys appear in obstab config and the report shows module sections", "[cli]") {
  Cli cli;
  register_demo(cli);
  const Result config = run(cli, {"config"});
  CHECK(config.code == 0);
  CHECK_THAT(config.out, Contains("[demo]\ngain = 2.0  # 1/s; > 0; demo gain; embedded default\n"));
  Cli cli2;
  register_demo(cli2);
  const Result report = run(cli2, {"report", "--set", "demo.gain=4"});
  CHECK(report.code == 0);
  CHECK_THAT(report.out, Contains("configuration: embedded defaults + 1 --set\n\n== Demo ==\ngain 4\n"));
}

TEST_CASE("bad input gives exit code 2, one error line and no output", "[cli]") {
  // A fresh Cli per run, as in the obstab program (Cli::run parses once).
  const auto check = [](std::vector<std::string> args, const std::string& message) {
    Cli cli;
    auto demo = register_demo(cli);
    const Result r = run(cli, std::move(args));
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Equals("error: " + message + "\n"));
    CHECK(demo->runs == 0);  // the handler never ran to completion with bad input
  };
  check({"--set", "demo.gain=-1", "demo", "line"}, "--set: demo.gain = -1: must be > 0 (1/s)");
  check({"--set", "demo.lo=0.5", "demo", "line"}, "demo.lo: must be < demo.hi");
  check({"demo", "line", "--points", "1"}, "--points = 1: must be >= 2");
  check({"demo", "line", "--points", "100000000"},
        "--points = 100000000: must be <= 2000000 (grid size limit)");
  check({"demo", "line", "--x-min", "2"}, "--x-min = 2: must be < --x-max = 1");
  check({"demo"}, "A subcommand is required (run 'obstab demo --help')");
  check({"demo", "nope"}, "unknown command 'nope' (run 'obstab demo --help' for the list)");
  Cli cli;
  register_demo(cli);
  const Result nan = run(cli, {"demo", "line", "--x-min", "nan"});
  CHECK(nan.code == 2);
  CHECK_THAT(nan.err, Contains("must be finite"));
}

TEST_CASE("a non-finite result fails with exit code 1 and leaves no output file", "[cli]") {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / "obstab_test_cli_nan.csv";
  fs::remove(out);
  Cli cli;
  register_demo(cli);
  const Result r = run(cli, {"demo", "line", "--nan", "--quiet", "--out", out.string()});
  CHECK(r.code == 1);
  CHECK_THAT(
      r.err,
      Equals("error: refusing to write a non-finite value (NaN) in column 'y', row 1 (rows count from 0)\n"));
  CHECK_FALSE(fs::exists(out));
  // Without --nan the same command writes the file.
  Cli cli2;
  register_demo(cli2);
  CHECK(run(cli2, {"demo", "line", "--out", out.string()}).code == 0);
  CHECK(fs::file_size(out) > 0);
  fs::remove(out);
}

TEST_CASE("help works on every level", "[cli]") {
  for (const auto& args : std::vector<std::vector<std::string>>{{"--help"},
                                                                {"demo", "--help"},
                                                                {"demo", "line", "--help"},
                                                                {"config", "--help"}}) {
    Cli cli;
    register_demo(cli);
    const Result r = run(cli, args);
    CHECK(r.code == 0);
    CHECK_THAT(r.out, Contains("Usage: obstab"));
  }
  Cli cli;
  register_demo(cli);
  CHECK_THAT(run(cli, {"demo", "line", "--help"}).out, Contains("--format") && Contains("--x-min"));
}

TEST_CASE("library field names become the options the user typed", "[cli]") {
  using obstab::cli::message_in_cli_terms;
  // A field of the table: "<option> = <value>: <rule>", fields in the rule translated too.
  CHECK(message_in_cli_terms(
            obstab::FieldError("sim::ImValidationOptions::t_end", "1e+06", "must be <= 20 (s)")) ==
        "--t-end = 1e+06: must be <= 20 (s)");
  CHECK(message_in_cli_terms(obstab::FieldError("im::MapOptions::slip_max", "1",
                                                "must be > im::MapOptions::slip_min = 5 (equal only with "
                                                "im::MapOptions::slip_points = 1) (rad/s)")) ==
        "--slip-max = 1: must be > --slip-min = 5 (equal only with --slip-points = 1) (rad/s)");
  // Paths are written after the option with a space, as typed.
  CHECK(message_in_cli_terms(
            obstab::FieldError("io::OutputFile::path", "a/b.csv", "cannot write (No such file)")) ==
        "--out a/b.csv: cannot write (No such file)");
  CHECK(message_in_cli_terms(obstab::FieldError("io::Config::merge_file::path", ".", "is a directory")) ==
        "--config .: is a directory");
  CHECK(message_in_cli_terms(obstab::io::OutputError("full.csv", "write failed (No space left on device)")) ==
        "--out full.csv: write failed (No space left on device)");
  // Configuration keys are already the user's names; other messages keep their text, with the
  // table's fields replaced only as whole names.
  CHECK(message_in_cli_terms(obstab::FieldError("pmsm.L_d", "-1", "must be > 0 (H)")) ==
        "pmsm.L_d = -1: must be > 0 (H)");
  CHECK(message_in_cli_terms(std::runtime_error("a shorter sim::PmsmValidationOptions::t_end runs faster")) ==
        "a shorter --t-end runs faster");
  CHECK(message_in_cli_terms(std::runtime_error("x::sim::PmsmValidationOptions::t_end_y")) ==
        "x::sim::PmsmValidationOptions::t_end_y");
}

// The range guard's first-order perturbation rule, on matrices whose eigenvectors are known:
// A = [[1, M], [0, 0]] has the eigenvalues 1 and 0 with V = [[1, -M/r], [0, 1/r]], r = sqrt(1 + M^2),
// and W = V^-1 = [[1, M], [0, r]]: kappa_1 = ||w_1|| ||v_1|| = r, ||A||_F = r, so the unstable
// eigenvalue 1 keeps its sign under any ||E|| <= ||A||_F / 1e12 when r^2 = 1 + M^2 <= 1e12.
TEST_CASE("range guard: first-order eigenvalue perturbation settles a verdict beside a zero eigenvalue") {
  using obstab::cli::eigenvalues_resolve_verdict;
  using obstab::cli::RangeGuard;
  const auto accuracy = [](const Eigen::MatrixXd& A) { return obstab::core::verdict_accuracy(A); };
  Eigen::MatrixXd A(2, 2);
  A << 1, 0, 0, 0;  // unstable 1 beside an exact 0: sigma_min(A - 0 j I) = 0 leaves it open
  CHECK_FALSE(accuracy(A).determined());
  CHECK(eigenvalues_resolve_verdict(A, accuracy(A)));
  RangeGuard g;
  CHECK(g.resolved(A));
  CHECK(g.undetermined == 0);
  A << 1, 1e5, 0, 0;  // r^2 = 1 + 1e10 <= 1e12: resolved
  CHECK(eigenvalues_resolve_verdict(A, accuracy(A)));
  A << 1, 1e7, 0, 0;  // r^2 = 1 + 1e14 > 1e12: a relative change of 1e-12 can move it by ~ 1e2
  CHECK_FALSE(eigenvalues_resolve_verdict(A, accuracy(A)));
  CHECK_FALSE(g.resolved(A));
  CHECK(g.undetermined == 1);
  CHECK(g.checked == 2);
  CHECK_THAT(g.warning("1 of 2 points", "--set x=1"), StartsWith("1 of 2 points undetermined: "));
  A << -1, 0, 0, 0;  // a zero eigenvalue cannot be resolved as stable: its real part is 0
  CHECK_FALSE(eigenvalues_resolve_verdict(A, accuracy(A)));
  A << -1, 0, 0, -1e-13;  // ||A||_F kappa = 1 > 1e12 * 1e-13: too close to the axis to call stable
  CHECK_FALSE(eigenvalues_resolve_verdict(A, accuracy(A)));
  A << -1, 0, 0, -1e-11;  // 1 <= 1e12 * 1e-11 = 10: stable, resolved
  CHECK(eigenvalues_resolve_verdict(A, accuracy(A)));
}

TEST_CASE("shards: the point ranges of K/N and the FNV-1a hash", "[cli][shard]") {
  using obstab::cli::shard_range;
  // 33 points in 7 shards: floor(k * 33 / 7) for k = 0..7 is 0, 4, 9, 14, 18, 23, 28, 33
  const std::size_t ends[] = {0, 4, 9, 14, 18, 23, 28, 33};
  for (long k = 1; k <= 7; ++k) CHECK(shard_range(k, 7, 33) == std::make_pair(ends[k - 1], ends[k]));
  // every N from 1 to M covers 0..M-1 once: each shard begins where the previous one ended
  for (long n = 1; n <= 40; ++n) {
    std::size_t next = 0;
    for (long k = 1; k <= n; ++k) {
      const auto [b, e] = shard_range(k, n, 40);
      CHECK(b == next);
      CHECK(e > b);  // N <= M: no empty shard
      next = e;
    }
    CHECK(next == 40);
  }
  // the largest grids: 1e8 points in 1e8 shards, shard 99999999 = [99999998, 99999999)
  CHECK(shard_range(99'999'999, 100'000'000, 100'000'000) ==
        std::make_pair<std::size_t, std::size_t>(99'999'998, 99'999'999));
  // FNV-1a 64 test vectors (offset basis 0xcbf29ce484222325, prime 0x100000001b3)
  CHECK(obstab::cli::fnv1a64_hex("") == "cbf29ce484222325");
  CHECK(obstab::cli::fnv1a64_hex("a") == "af63dc4c8601ec8c");
  CHECK(obstab::cli::fnv1a64_hex("foobar") == "85944171f73967e8");
  // --shard values
  CHECK(obstab::cli::parse_shard("3/8").k == 3);
  CHECK(obstab::cli::parse_shard("3/8").n == 8);
  CHECK_THROWS_WITH(obstab::cli::parse_shard("-1/8"), Contains("--shard = -1/8: must be K/N"));
  CHECK_THROWS_WITH(obstab::cli::parse_shard("9/8"), Equals("--shard = 9/8: K must be <= N"));
  CHECK_THROWS_WITH(obstab::cli::parse_shard("99999999999999/2"), Contains("must be K/N"));
}
