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
#include "obstab/io/output.hpp"
#include "obstab/io/tables.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using obstab::io::Format;
using obstab::io::NonFiniteError;
using obstab::io::Table;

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
  CHECK_THAT(obstab::io::to_csv(t), Equals("speed_pu,branch,kind\n0.1,0,motor\n-2,3,\"a,b \"\"q\"\"\"\n"));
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
  const std::string text = obstab::io::format_table(t, Format::json);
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

TEST_CASE("parse_format accepts csv, json, npy and mat only", "[io][tables]") {
  CHECK(obstab::io::parse_format("csv") == Format::csv);
  CHECK(obstab::io::parse_format("json") == Format::json);
  CHECK_THROWS_AS(obstab::io::parse_format("xml"), obstab::InputError);
  CHECK_THROWS_WITH(obstab::io::parse_format("CSV"),
                    "io::parse_format::text = CSV: must be csv, json, npy or mat");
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

  // A missing directory and a directory as target: InputError naming the path, and no file.
  const std::string missing = (dir / "no_such_dir" / "x.csv").string();
  CHECK_THROWS_WITH(obstab::io::write_file_atomic(missing, "x"),
                    "io::OutputFile::path = " + missing + ": cannot write (No such file or directory)");
  CHECK_THROWS_WITH(obstab::io::write_file_atomic(dir.string(), "x"),
                    "io::OutputFile::path = " + dir.string() + ": cannot write (is a directory)");
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
  fs::remove_all(dir);
}

TEST_CASE("npy: a one-column table is one .npy array, header and bytes as the format defines them",
          "[io][tables][npy]") {
  // NPY format 1.0: "\x93NUMPY", version 1 0, a 2-byte little-endian header length, the header
  // dict padded with spaces and ended by '\n' so that the data starts at a multiple of 64; then
  // the array as little-endian doubles. Here the dict is 57 characters: 10 + 57 + 1 = 68 is padded
  // to 128, so the header length field is 118 = 0x76 (numpy.save writes this very header).
  Table t;
  t.add_column("x", std::vector<double>{1.5, -2.0});
  const auto path = std::filesystem::temp_directory_path() / "obstab_test_npy_one.npy";
  {
    obstab::io::OutputFile out(path.string());
    obstab::io::write_table(t, Format::npy, out);
    out.commit();
  }
  const std::string bytes = slurp(path.string());
  std::filesystem::remove(path);
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }";
  std::string expected = std::string("\x93NUMPY\x01\x00", 8) + std::string("\x76\x00", 2) + dict +
                         std::string(128 - 10 - dict.size() - 1, ' ') + "\n";
  REQUIRE(expected.size() == 128);
  // 1.5 = 0x3FF8000000000000, -2.0 = 0xC000000000000000, little-endian
  expected +=
      std::string("\x00\x00\x00\x00\x00\x00\xf8\x3f", 8) + std::string("\x00\x00\x00\x00\x00\x00\x00\xc0", 8);
  CHECK(bytes == expected);
}

TEST_CASE("npy and mat: strict columns refuse non-finite values before the first byte", "[io][tables][npy]") {
  Table bad;
  bad.add_column("v", std::vector<double>{1.0, std::nan("")}).add_column("w", std::vector<double>{1.0, 2.0});
  for (const Format f : {Format::npy, Format::mat}) {
    const auto path = std::filesystem::temp_directory_path() / "obstab_test_npy_bad";
    {
      obstab::io::OutputFile out(path.string());
      CHECK_THROWS_WITH(obstab::io::write_table(bad, f, out), Contains("column 'v', row 1"));
    }
    CHECK_FALSE(std::filesystem::exists(path));
  }
  CHECK(obstab::io::parse_format("npy") == Format::npy);
  CHECK(obstab::io::parse_format("mat") == Format::mat);
  CHECK_THROWS_WITH(obstab::io::parse_format("xml"),
                    Equals("io::parse_format::text = xml: must be csv, json, npy or mat"));
}
