// Tests of include/obstab/io/tables.hpp: CSV / JSON formatting, non-finite policy, atomic output.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "obstab/error.hpp"
#include "obstab/io/tables.hpp"

using obstab::io::Format;
using obstab::io::NonFiniteError;
using obstab::io::Table;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("CSV has a header row and doubles in the shortest form that reads back", "[io][tables]") {
  Table t;
  t.add_double_column("speed_pu").add_int_column("branch").add_string_column("kind");
  t.add_row({0.1, 0, "motor"});
  t.add_row({-2, 3, "a,b \"q\""});
  CHECK(t.rows() == 2);
  CHECK_THAT(obstab::io::to_csv(t),
             Equals("speed_pu,branch,kind\n0.1,0,motor\n-2,3,\"a,b \"\"q\"\"\"\n"));
}

TEST_CASE("CSV and JSON doubles read back exactly", "[io][tables]") {
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0), exponent(-300.0, 300.0);
  std::vector<double> values(200);
  for (double& v : values) v = mantissa(rng) * std::pow(10.0, exponent(rng));
  values[0] = 0.0, values[1] = -0.0, values[2] = std::numeric_limits<double>::denorm_min();
  values[3] = std::numeric_limits<double>::max();
  Table t;
  t.add_column("x", values);
  std::istringstream csv(obstab::io::to_csv(t));
  std::string line;
  std::getline(csv, line);
  CHECK(line == "x");
  const auto json = nlohmann::json::parse(obstab::io::to_json(t));
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::getline(csv, line);
    CHECK(std::strtod(line.c_str(), nullptr) == values[i]);
    CHECK(json["x"][i].get<double>() == values[i]);
  }
}

TEST_CASE("JSON is one object of column arrays in column order", "[io][tables]") {
  Table t;
  t.add_column("w_rad_s", std::vector<double>{1.0, 10.0});
  t.add_column("branch", std::vector<std::int64_t>{0, 1});
  t.add_column("kind", std::vector<std::string>{"motor", "observer"});
  const std::string text = obstab::io::format_table(t, Format::Json);
  const auto j = nlohmann::json::parse(text);  // (sorted keys; the order is checked on the text)
  CHECK(j["w_rad_s"] == nlohmann::json({1.0, 10.0}));
  CHECK(j["branch"] == nlohmann::json({0, 1}));
  CHECK(j["kind"] == nlohmann::json({"motor", "observer"}));
  CHECK(text.find("w_rad_s") < text.find("branch"));
  CHECK(text.find("branch") < text.find("kind"));
}

TEST_CASE("non-finite values are refused in strict columns and null in nullable ones", "[io][tables]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Table strict;
  strict.add_column("re", std::vector<double>{1.0, nan});
  CHECK_THROWS_AS(obstab::io::to_csv(strict), NonFiniteError);
  CHECK_THROWS_WITH(obstab::io::to_json(strict), Contains("column 're', row 1") && Contains("NaN"));
  Table inf_table;
  inf_table.add_column("gm_db", std::vector<double>{-inf});
  CHECK_THROWS_WITH(obstab::io::to_csv(inf_table), Contains("-Inf"));

  Table nullable;
  nullable.add_column("gain_margin_db", std::vector<double>{6.0, inf, nan}, /*nullable=*/true);
  CHECK_THAT(obstab::io::to_csv(nullable), Equals("gain_margin_db\n6\n\n\n"));
  CHECK(nlohmann::json::parse(obstab::io::to_json(nullable))["gain_margin_db"] ==
        nlohmann::json::parse("[6.0, null, null]"));
}

TEST_CASE("inconsistent tables and rows are programming errors", "[io][tables]") {
  Table t;
  t.add_double_column("a").add_int_column("b");
  CHECK_THROWS_AS(t.add_row({1.0}), std::logic_error);
  CHECK_THROWS_AS(t.add_row({1.0, 2.5}), std::logic_error);  // double into an int column
  CHECK_THROWS_AS(t.add_row({"x", 2}), std::logic_error);
  CHECK(t.rows() == 0);  // rejected rows leave the table unchanged
  CHECK_THROWS_AS(t.add_double_column("a"), std::logic_error);
  Table ragged;
  ragged.add_column("a", std::vector<double>{1.0, 2.0}).add_column("b", std::vector<double>{1.0});
  CHECK_FALSE(ragged.validate().empty());
  CHECK_THROWS_AS(obstab::io::to_csv(ragged), std::logic_error);
}

TEST_CASE("parse_format accepts csv and json only", "[io][tables]") {
  CHECK(obstab::io::parse_format("csv") == Format::Csv);
  CHECK(obstab::io::parse_format("json") == Format::Json);
  CHECK_THROWS_AS(obstab::io::parse_format("xml"), obstab::InputError);
  CHECK_THROWS_WITH(obstab::io::parse_format("CSV"), "--format = CSV: must be csv or json");
}

TEST_CASE("atomic writes replace the target and leave no temporary behind", "[io][tables]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "obstab_test_tables_atomic";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string target = (dir / "out.csv").string();
  obstab::io::write_file_atomic(target, "old\n");
  obstab::io::write_file_atomic(target, "new\n");
  CHECK(slurp(target) == "new\n");
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);

  // A missing directory and a directory as target: InputError naming --out, and no file.
  const std::string missing = (dir / "no_such_dir" / "x.csv").string();
  CHECK_THROWS_WITH(obstab::io::write_file_atomic(missing, "x"),
                    "--out " + missing + ": cannot write (No such file or directory)");
  CHECK_THROWS_WITH(obstab::io::write_file_atomic(dir.string(), "x"),
                    "--out " + dir.string() + ": cannot write (is a directory)");
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
  fs::remove_all(dir);
}
