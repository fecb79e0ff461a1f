// CLI-level checks of `obstab tune pmsm` and `obstab tune im`, run in-process with every
// command registered: the objective a tune command reports equals what the analysis commands
// (`pmsm poles`, `im bode --loop`, `im map`) compute for the returned parameters, and the
// `--format toml` output read back with `--config` reproduces the tuned gains bit for bit.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "obstab/io/config.hpp"

namespace obstab::cli {
void register_all_commands(Cli& cli);  // commands.cpp
}  // namespace obstab::cli

namespace {

namespace fs = std::filesystem;
namespace io = obstab::io;
using nlohmann::json;

struct Result {
  int code;
  std::string out, err;
};

// `obstab <args>` in-process with a fresh Cli, capturing std::cout and std::cerr.
Result run_obstab(std::vector<std::string> args) {
  obstab::cli::Cli cli;
  obstab::cli::register_all_commands(cli);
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

json run_json(const std::vector<std::string>& args) {
  const Result r = run_obstab(args);
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  return json::parse(r.out);
}

// Named columns of a CSV text (all numeric here).
std::map<std::string, std::vector<double>> csv_columns(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) header.push_back(f);
  }
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f;
    for (std::size_t i = 0; i < header.size() && std::getline(ss, f, ','); ++i)
      cols[header[i]].push_back(f.empty() ? std::nan("") : std::stod(f));
  }
  return cols;
}

std::vector<std::string> sets(const json& result, const std::string& prefix) {
  std::vector<std::string> s;
  for (const auto& [name, value] : result["params"].items()) {
    s.push_back("--set");
    s.push_back(fmt::format("{}{}={:.17g}", prefix, name, value.get<double>()));
  }
  return s;
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Worst spectral abscissa over |w| >= w_Delta from the pole loci of `obstab pmsm poles`.
double pmsm_poles_worst(const std::vector<std::string>& set_args, int points, double omega_delta) {
  const Result r =
      run_obstab(concat(set_args, {"pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1",
                                   "--points", std::to_string(points), "--format", "csv"}));
  REQUIRE(r.code == 0);
  const auto c = csv_columns(r.out);
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < c.at("speed_pu").size(); ++i)
    if (std::abs(c.at("speed_pu")[i]) >= omega_delta - 1e-12) worst = std::max(worst, c.at("re")[i]);
  return worst;
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / fmt::format("obstab_tune_cli_{}", static_cast<const void*>(this));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

}  // namespace

TEST_CASE("tune pmsm reports the worst abscissa that pmsm poles computes for the returned gains",
          "[cli][tune]") {
  const json t =
      run_json({"--quiet", "tune", "pmsm", "--loop", "flux", "--points", "101", "--format", "json"});
  const double omega_delta = t["grid"]["omega_delta_pu"].get<double>();
  const double tuned = pmsm_poles_worst(sets(t, "pmsm.observer."), 101, omega_delta);
  const double paper = pmsm_poles_worst({}, 101, omega_delta);
  // `pmsm poles` uses the dynamic-size analysis matrix, tune the fixed-size builder: round-off only,
  // 1e-9 relative.
  CHECK(t["objective"].get<double>() == Approx(tuned).epsilon(1e-9));
  CHECK(t["baseline_objective"].get<double>() == Approx(paper).epsilon(1e-9));
  CHECK(t["objective"].get<double>() <= t["baseline_objective"].get<double>());
  CHECK(t["feasible"].get<bool>());
}

TEST_CASE("tune pmsm --loop resistance reports the worst abscissa of pmsm poles at the tuned gains",
          "[cli][tune]") {
  // One current (1 p.u.) so that `pmsm poles --current 1` sweeps the same operating points: the
  // speeds of linspace(-1, 1, 101) with |w| < w_Delta = 0.13 are -0.12, -0.10, ..., 0.12.
  const json t =
      run_json({"--quiet", "tune", "pmsm", "--loop", "resistance", "--points", "101", "--current-min", "1",
                "--current-max", "1", "--current-points", "1", "--format", "json"});
  REQUIRE(t["grid"]["speeds"].get<int>() == 13);
  auto worst = [](const std::vector<std::string>& set_args) {
    const Result r = run_obstab(
        concat(set_args, {"pmsm", "poles", "--loop", "resistance", "--speed-min", "-0.12", "--speed-max",
                          "0.12", "--points", "13", "--current", "1", "--format", "csv"}));
    REQUIRE(r.code == 0);
    const auto c = csv_columns(r.out);
    double w = -std::numeric_limits<double>::infinity();
    for (const double re : c.at("re")) w = std::max(w, re);
    return w;
  };
  // The two grids' speeds agree to round-off (linspace endpoints vs interior points, ~1e-17 p.u.),
  // and the abscissa is smooth in speed there: 1e-9 relative.
  CHECK(t["objective"].get<double>() == Approx(worst(sets(t, "pmsm.observer."))).epsilon(1e-9));
  CHECK(t["baseline_objective"].get<double>() == Approx(worst({})).epsilon(1e-9));
  CHECK(t["objective"].get<double>() <= t["baseline_objective"].get<double>());
}

TEST_CASE("tune im reports the phase margins of im bode --loop and a map im map finds stable",
          "[cli][tune]") {
  const std::vector<std::string> grid = {"--speed-rpm-min", "-1800", "--speed-rpm-max", "1800",
                                         "--speed-points",  "13",    "--slip-min",      "-30",
                                         "--slip-max",      "30",    "--slip-points",   "7"};
  const json t =
      run_json(concat({"--quiet", "tune", "im", "--method", "proposed", "--format", "json"}, grid));
  const auto tuned_sets = concat({"--set", "im.observer.method=proposed"}, sets(t, "im.observer."));
  auto worst_pm = [&](const std::vector<std::string>& set_args) {
    double worst = std::numeric_limits<double>::infinity();
    for (int rpm = -1800; rpm <= 1800; rpm += 300) {
      if (rpm == 0) continue;  // w_e = 0 at slip 0, left out by tune im
      const json b = run_json(
          concat(set_args, {"im", "bode", "--loop", "--method", "proposed", "--speed-rpm",
                            std::to_string(rpm), "--slip", "0", "--points", "2", "--format", "json"}));
      worst = std::min(worst, b["margins"]["phase_margin_deg"].get<double>());
    }
    return worst;
  };
  // Same loop function and margin search (0.1..1e4 rad/s, 2000 points) on both sides: 1e-12.
  CHECK(t["objective"].get<double>() == Approx(worst_pm(tuned_sets)).epsilon(1e-12));
  CHECK(t["baseline_objective"].get<double>() == Approx(worst_pm({})).epsilon(1e-12));
  CHECK(t["objective"].get<double>() >= t["baseline_objective"].get<double>());
  const Result m =
      run_obstab(concat(concat(tuned_sets, {"--quiet", "im", "map", "--method", "proposed"}), grid));
  REQUIRE(m.code == 0);
  const auto c = csv_columns(m.out);
  int unstable = 0;
  double max_re = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < c.at("stable").size(); ++i) {
    if (std::abs(c.at("omega_e")[i]) <= 1e-9) continue;
    unstable += c.at("stable")[i] < 0.5 ? 1 : 0;
    max_re = std::max(max_re, c.at("max_real_part")[i]);
  }
  CHECK(unstable == 0);
  CHECK(t["map_max_real_part"].get<double>() == Approx(max_re).epsilon(1e-12));
  CHECK(t["constraints"]["map_stability"].get<double>() <= 0.0);
}

TEST_CASE("tune --format toml read back by --config gives the tuned gains bit for bit", "[cli][tune]") {
  TempDir dir;
  SECTION("pmsm") {
    const std::vector<std::string> args = {"--quiet", "tune", "pmsm", "--loop", "flux", "--points", "51"};
    const json first = run_json(concat(args, {"--format", "json"}));
    REQUIRE(run_obstab(concat(args, {"--format", "toml", "--out", dir.file("t.toml")})).code == 0);
    const json again = run_json(concat({"--config", dir.file("t.toml")}, concat(args, {"--format", "json"})));
    CHECK(again["baseline"] == first["params"]);  // exact: {:.17g} round-trips doubles
    CHECK(again["baseline_objective"].get<double>() == first["objective"].get<double>());
  }
  SECTION("im") {
    const std::vector<std::string> args = {"--quiet", "tune",          "im", "--speed-points",
                                           "7",       "--slip-points", "5"};
    const json first = run_json(concat(args, {"--format", "json"}));
    REQUIRE(run_obstab(concat(args, {"--format", "toml", "--out", dir.file("t.toml")})).code == 0);
    const json again = run_json(concat({"--config", dir.file("t.toml")}, concat(args, {"--format", "json"})));
    CHECK(again["baseline"] == first["params"]);
    CHECK(again["baseline_objective"].get<double>() == first["objective"].get<double>());
    // and the analysis commands see the tuned gains: `config` prints them
    const Result cfg = run_obstab({"--config", dir.file("t.toml"), "config"});
    REQUIRE(cfg.code == 0);
    CHECK_THAT(cfg.out, Catch::Matchers::Contains(
                            fmt::format("wn_factor = {}",
                                        io::format_value(first["params"]["wn_factor"].get<double>()))));
  }
}

TEST_CASE("tune im with a stochastic algorithm is reproducible for a given --seed", "[cli][tune]") {
  const std::vector<std::string> args = {"--quiet",  "tune",          "im", "--algorithm",
                                         "GN_ISRES", "--max-evals",   "40", "--speed-points",
                                         "7",        "--slip-points", "3",  "--format",
                                         "json"};
  const json a = run_json(concat(args, {"--seed", "7"}));
  const json b = run_json(concat(args, {"--seed", "7"}));
  const json c = run_json(concat(args, {"--seed", "8"}));
  CHECK(a["params"] == b["params"]);
  CHECK(a["objective"] == b["objective"]);
  CHECK(a["params"] != c["params"]);  // ISRES draws its population from the seed
  CHECK(a["evaluations"].get<int>() <= 40);
}
