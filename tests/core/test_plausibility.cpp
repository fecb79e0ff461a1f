// Tests of include/obstab/core/plausibility.hpp: the naming rule, one warning per problem, the
// message forms.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "obstab/core/plausibility.hpp"

using namespace obstab::core;

namespace {

ChangedKeys only(std::vector<std::string> keys) {
  return [keys](const std::string& k) {
    for (const auto& key : keys)
      if (key == k) return true;
    return false;
  };
}

const std::vector<PlausibilityCandidate> kCandidates = {{"m.T", 14.0, "T high", "T low", true},
                                                        {"m.a", 1.0, "a high", "a low"},
                                                        {"m.b", 2.0, "b high", "b low"},
                                                        {"m.r", 3.0, "r high", "r low", false, true}};

}  // namespace

TEST_CASE("plausibility: the naming rule", "[core][plausibility]") {
  CHECK(pick_candidate(kCandidates, {})->key == "m.T");             // library call: the first
  CHECK(pick_candidate(kCandidates, only({})) == nullptr);          // nothing set: silent
  CHECK(pick_candidate(kCandidates, only({"m.b"}))->key == "m.b");  // one set: that one
  CHECK(pick_candidate(kCandidates, only({"m.T"}))->key == "m.T");
  CHECK(pick_candidate(kCandidates, only({"m.a", "m.b"}))->key == "m.a");  // two set: the first set
  CHECK(pick_candidate(kCandidates, only({"m.a", "m.r"}))->key == "m.T");  // a rating set, informative not
  CHECK(pick_candidate(kCandidates, only({"m.T", "m.b", "m.a"}))->key == "m.T");  // all set: the first set
  const std::vector<PlausibilityCandidate> plain(kCandidates.begin() + 1, kCandidates.end());
  CHECK(pick_candidate(plain, only({"m.a", "m.b"}))->key == "m.a");
  CHECK(pick_candidate({}, {}) == nullptr);
}

TEST_CASE("plausibility: ranges, one warning per problem, messages", "[core][plausibility]") {
  PlausibilityChecker c(only({"m.a"}));
  c.range("q1", 0.5, 0.1, 1.0, kCandidates);                       // inside: nothing
  c.range("q2", 1.0, 0.1, 1.0, kCandidates);                       // bound inclusive
  c.range("q3", 0.05, 0.1, 1.0, {kCandidates[2]});                 // m.b not set: silent
  c.range("q4", 12.5, 0.1, 1.0, kCandidates);                      // names m.a, high hint
  c.range("q5", 0.0, 0.1, 1.0, {kCandidates[1], kCandidates[2]});  // involves m.a: explained
  c.range("q6", std::nan(""), 0.1, 1.0, {kCandidates[1]});         // also explained
  REQUIRE(c.warnings().size() == 1);
  const PlausibilityFinding& w = c.warnings()[0];
  CHECK(w.key == "m.a");
  CHECK(w.keys == std::vector<std::string>{"m.T", "m.a", "m.b", "m.r"});
  CHECK(w.message() == "m.a = 1: q4 = 12.5, usually 0.1 to 1; a high");

  PlausibilityChecker d({});  // library call: every key set
  d.range("low", 0.001234, 0.1, 1.0, {kCandidates[2]});
  d.range("nan", std::nan(""), 0.1, 1.0, {kCandidates[1]});
  REQUIRE(d.warnings().size() == 2);
  CHECK(d.warnings()[0].message() == "m.b = 2: low = 0.00123, usually 0.1 to 1; b low");
  CHECK(d.warnings()[1].message() == "m.a = 1: nan = nan, usually 0.1 to 1; a high");
}

TEST_CASE("plausibility: limit errors are never silent", "[core][plausibility]") {
  CHECK(limit_error("r", 1.0, 1.0, "why", kCandidates, only({})).key.empty());
  const PlausibilityFinding e = limit_error("r", 1.5, 1.0, "why", kCandidates, only({}));
  CHECK(e.key == "m.T");  // nothing set: still the first candidate
  CHECK(e.message() == "m.T = 14: r = 1.5, must be <= 1 (why); T high");
  CHECK(
      limit_error("r", std::numeric_limits<double>::infinity(), 1.0, "why", kCandidates, only({"m.b"})).key ==
      "m.b");
}

TEST_CASE("plausibility: take_config_value shows the key's value as the caller has it",
          "[core][plausibility]") {
  PlausibilityFinding e = limit_error("r", 1.5, 1.0, "why", kCandidates, only({"m.b"}));
  REQUIRE(e.key == "m.b");
  CHECK(e.key_value == 2.0);  // the candidate's value
  // no value for the key (unknown, absent or not numeric): unchanged
  take_config_value(e, [](const std::string&) { return std::optional<double>(); });
  CHECK(e.key_value == 2.0);
  // a value for another key only: unchanged
  take_config_value(e, [](const std::string& k) {
    return k == "m.a" ? std::optional<double>(7.0) : std::nullopt;
  });
  CHECK(e.key_value == 2.0);
  // the key's value as the caller has it (e.g. as typed in the configuration)
  take_config_value(e, [](const std::string& k) {
    return k == "m.b" ? std::optional<double>(0.0025) : std::nullopt;
  });
  CHECK(e.key_value == 0.0025);
  CHECK(e.message() == "m.b = 0.0025: r = 1.5, must be <= 1 (why); b high");
}
