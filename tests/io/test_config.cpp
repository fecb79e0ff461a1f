// Tests of include/obstab/io/config.hpp: schema, defaults, file merge, --set, errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "obstab/io/config.hpp"
#include "obstab/io/file.hpp"
#include "obstab/sim/scenario.hpp"

#include <sys/stat.h>

using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;
using obstab::InputError;
using obstab::io::Config;
using obstab::io::Rule;
using obstab::io::Schema;
using obstab::io::Vocabulary;

namespace {

// A schema shaped like a module's: a root-level table, a sub-table and every value type.
Schema test_schema() {
  Schema s;
  s.add_double("pmsm.L_d", 0.036, "H", "> 0", "d-axis inductance");
  s.add_double("pmsm.R_s", 3.6, "Ohm", ">= 0", "stator resistance");
  s.add_int("pmsm.pole_pairs", 3, "", "> 0 and <= 100", "pole pairs");
  s.add_bool("pmsm.salient", true, "salient rotor");
  s.add_string("pmsm.name", "paper 001", "motor label");
  s.add_double("pmsm.observer.omega_delta_pu", 0.13, "p.u.", "> 0", "schedule corner");
  s.add_double("pmsm.observer.omega_psi_pu", 0.2, "p.u.", "> 0", "schedule corner");
  s.add_enum("pmsm.observer.psi_schedule", "constant", {"constant", "scheduled"}, "k_psi schedule");
  s.add_optional_double("im.L_s", "H", "> 0", "stator inductance (optional)");
  s.add_check("omega_delta < omega_psi", [](const Config& c) -> std::string {
    const double d = c.get_double("pmsm.observer.omega_delta_pu");
    const double p = c.get_double("pmsm.observer.omega_psi_pu");
    if (d < p) return "";
    return "pmsm.observer.omega_delta_pu = " + std::to_string(d) + ": must be < pmsm.observer.omega_psi_pu";
  });
  return s;
}

// A file in the test's working directory, removed at scope exit.
struct TempFile {
  std::string path;
  TempFile(const std::string& name, const std::string& content) : path(name) {
    std::ofstream(path, std::ios::binary) << content;
  }
  ~TempFile() { std::remove(path.c_str()); }
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace

TEST_CASE("defaults come from the schema and the typed getters return them", "[io][config]") {
  const Schema s = test_schema();
  const Config c(s);
  CHECK(c.get_double("pmsm.L_d") == 0.036);
  CHECK(c.get_int("pmsm.pole_pairs") == 3);
  CHECK(c.get_bool("pmsm.salient"));
  CHECK(c.get_string("pmsm.name") == "paper 001");
  CHECK(c.get_string("pmsm.observer.psi_schedule") == "constant");
  CHECK_FALSE(c.has("im.L_s"));
  CHECK_FALSE(c.find_double("im.L_s").has_value());
  CHECK(c.origin("pmsm.L_d") == "default");
  CHECK(c.source() == "embedded defaults");
  CHECK_NOTHROW(c.validate());
}

TEST_CASE("getters of the wrong type or an unknown key are programming errors", "[io][config]") {
  const Schema s = test_schema();
  const Config c(s);
  CHECK_THROWS_AS(c.get_int("pmsm.L_d"), std::logic_error);
  CHECK_THROWS_AS(c.get_double("pmsm.nope"), std::logic_error);
  CHECK_THROWS_AS(c.get_double("im.L_s"), std::logic_error);  // optional and unset
  // ... and not InputError: they must not be reported to the user as bad input.
  CHECK_THROWS_MATCHES(c.get_double("pmsm.nope"), std::logic_error,
                       Catch::Matchers::Predicate<std::logic_error>(
                           [](const std::logic_error& e) { return !dynamic_cast<const InputError*>(&e); }));
}

TEST_CASE("schema registration rejects malformed specs", "[io][config]") {
  Schema s;
  s.add_double("a.b", 1.0, "", "> 0", "");
  CHECK_THROWS_AS(s.add_double("a.b", 1.0, "", "", ""), std::logic_error);    // duplicate
  CHECK_THROWS_AS(s.add_double("a", 1.0, "", "", ""), std::logic_error);      // a is a table
  CHECK_THROWS_AS(s.add_double("a.b.c", 1.0, "", "", ""), std::logic_error);  // a.b is a key
  CHECK_THROWS_AS(s.add_double("x..y", 1.0, "", "", ""), std::logic_error);
  CHECK_THROWS_AS(s.add_double("x.y", -1.0, "", "> 0", ""), std::logic_error);  // default breaks rule
  CHECK_THROWS_AS(s.add_double("x.z", 1.0, "", "~ 0", ""), std::logic_error);   // malformed rule
  CHECK_THROWS_AS(s.add_enum("x.e", "c", {"a", "b"}, ""), std::logic_error);
  CHECK_THROWS_AS(s.add_double("x.n", std::nan(""), "", "", ""), std::logic_error);
}

TEST_CASE("rules combine comparisons with 'and' and report the rule text", "[io][config]") {
  const Rule r(">= 0 and < 1");
  CHECK(r.check(0.0).empty());
  CHECK(r.check(0.5).empty());
  CHECK(r.check(1.0) == "must be >= 0 and < 1");
  CHECK(r.check(-1e-300) == "must be >= 0 and < 1");
  CHECK(Rule("!= 0").check(0.0) == "must be != 0");
  CHECK(Rule("").check(-1e300).empty());
}

TEST_CASE("set() parses each value by the key's type", "[io][config]") {
  const Schema s = test_schema();
  Config c(s);
  c.set("pmsm.L_d=.05");
  c.set("pmsm.pole_pairs = 4");
  c.set("pmsm.salient=false");
  c.set("pmsm.name=\"my motor\"");
  c.set("pmsm.observer.psi_schedule=scheduled");
  c.set("im.L_s=0.2");
  CHECK(c.get_double("pmsm.L_d") == 0.05);
  CHECK(c.get_int("pmsm.pole_pairs") == 4);
  CHECK_FALSE(c.get_bool("pmsm.salient"));
  CHECK(c.get_string("pmsm.name") == "my motor");
  CHECK(c.get_string("pmsm.observer.psi_schedule") == "scheduled");
  CHECK(c.find_double("im.L_s") == 0.2);
  CHECK(c.origin("pmsm.L_d") == "set");
  CHECK(c.source() == "embedded defaults + 6 set");
}

TEST_CASE("set() reads decimal numbers only: hexadecimal forms are refused", "[io][config]") {
  const Schema s = test_schema();
  Config c(s);
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=0x10"); }),
             Equals("set: pmsm.L_d = 0x10: must be a number (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=0x1p-4"); }),
             Equals("set: pmsm.L_d = 0x1p-4: must be a number (H)"));
  c.set("pmsm.L_d=5e-2");  // an exponent is decimal
  CHECK(c.get_double("pmsm.L_d") == 0.05);
}

TEST_CASE("a TOML line of more dots than any key has is refused before parsing", "[io][config]") {
  const Schema s = test_schema();
  Config c(s);
  // 100000 parts overflowed the parser's stack (a crash); now one line naming the line.
  std::string deep = "x = 1\npmsm";
  for (int i = 0; i < 100000; ++i) deep += ".a";
  deep += " = 1\n";
  CHECK_THAT(message_of([&] { c.merge_toml(deep, "deep.toml"); }),
             StartsWith("deep.toml:2: invalid TOML: more than 256 dots outside strings on one line"));
  // 256 dots pass the guard (the key is then unknown); dots in strings and comments do not count.
  std::string at_limit = "pmsm";
  for (int i = 0; i < 256; ++i) at_limit += ".a";
  at_limit += " = 1\n";
  CHECK_THAT(message_of([&] { c.merge_toml(at_limit, "limit.toml"); }), Contains("unknown key"));
  const std::string dotted_string =
      "[pmsm]\nname = \"" + std::string(300, '.') + "\"  # " + std::string(300, '.') + "\n";
  c.merge_toml(dotted_string, "string.toml");
  CHECK(c.get_string("pmsm.name") == std::string(300, '.'));
}

TEST_CASE("bad set() values give one-line messages naming key, value and rule", "[io][config]") {
  const Schema s = test_schema();
  Config c(s);
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=-0.036"); }),
             Equals("set: pmsm.L_d = -0.036: must be > 0 (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=abc"); }), Equals("set: pmsm.L_d = abc: must be a number (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=nan"); }), Equals("set: pmsm.L_d = nan: must be finite (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d=inf"); }), Equals("set: pmsm.L_d = inf: must be finite (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d="); }), Equals("set: pmsm.L_d = \"\": must be a number (H)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.pole_pairs=2.5"); }),
             Equals("set: pmsm.pole_pairs = 2.5: must be an integer"));
  CHECK_THAT(message_of([&] { c.set("pmsm.pole_pairs=0"); }),
             Equals("set: pmsm.pole_pairs = 0: must be > 0 and <= 100"));
  CHECK_THAT(message_of([&] { c.set("pmsm.salient=yes"); }),
             Equals("set: pmsm.salient = yes: must be true or false"));
  CHECK_THAT(message_of([&] { c.set("pmsm.observer.psi_schedule=linear"); }),
             Equals(
                 "set: pmsm.observer.psi_schedule = linear: must be one of \"constant\" or \"scheduled\""));
  // An enum value close to a choice (one transposition: edit distance 2) gets a hint.
  CHECK_THAT(message_of([&] { c.set("pmsm.observer.psi_schedule=schedlued"); }),
             Equals(
                 "set: pmsm.observer.psi_schedule = schedlued: must be one of \"constant\" or \"scheduled\" "
                 "(did you mean \"scheduled\"?)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.L_d"); }), StartsWith("set pmsm.L_d: expected key=value"));
  CHECK_THAT(message_of([&] { c.set("=3"); }), StartsWith("set =3: expected key=value"));
  CHECK_THAT(message_of([&] { c.set("pmsm.Ld=1"); }),
             StartsWith("set: unknown key 'pmsm.Ld' (did you mean 'pmsm.L_d'?)"));
  CHECK_THAT(message_of([&] { c.set("pmsm.omega_psi_pu=1"); }),
             Contains("did you mean 'pmsm.observer.omega_psi_pu'?"));
  CHECK_THAT(message_of([&] { c.set("pmsm.observer=1"); }), StartsWith("set pmsm.observer: is a table"));
  // A rejected value leaves the previous one in place.
  CHECK(c.get_double("pmsm.L_d") == 0.036);
}

TEST_CASE("a TOML file merges over the defaults, table by table", "[io][config]") {
  const Schema s = test_schema();
  const TempFile
      f("test_config_merge.toml",
        "[pmsm]\nL_d = 0.05\npole_pairs = 2\n\n[pmsm.observer]\nomega_psi_pu = 1  # int for a double\n");
  Config c = Config::load(s, f.path, {"pmsm.R_s=1.5"});
  CHECK(c.get_double("pmsm.L_d") == 0.05);
  CHECK(c.get_int("pmsm.pole_pairs") == 2);
  CHECK(c.get_double("pmsm.observer.omega_psi_pu") == 1.0);
  CHECK(c.get_double("pmsm.R_s") == 1.5);
  CHECK(c.get_double("pmsm.observer.omega_delta_pu") == 0.13);  // untouched default
  CHECK(c.origin("pmsm.L_d") == f.path + ":2");
  CHECK(c.source() == "embedded defaults + " + f.path + " + 1 set");
  // Dotted keys and inline tables are the same keys.
  Config d(s);
  d.merge_toml("pmsm.L_d = 0.07\npmsm.observer = { psi_schedule = \"scheduled\" }\n", "inline");
  CHECK(d.get_double("pmsm.L_d") == 0.07);
  CHECK(d.get_string("pmsm.observer.psi_schedule") == "scheduled");
}

TEST_CASE("bad files give one-line messages naming the file and line", "[io][config]") {
  const Schema s = test_schema();
  const auto merge = [&s](const std::string& text) {
    return message_of([&] {
      Config c(s);
      c.merge_toml(text, "cfg.toml");
    });
  };
  CHECK_THAT(merge("[pmsm]\nL_d = -0.036\n"), Equals("cfg.toml:2: pmsm.L_d = -0.036: must be > 0 (H)"));
  CHECK_THAT(merge("[pmsm]\nL_d = \"big\"\n"),
             Equals("cfg.toml:2: pmsm.L_d = \"big\": must be a number (H)"));
  CHECK_THAT(merge("[pmsm]\nL_d = nan\n"), Equals("cfg.toml:2: pmsm.L_d = nan: must be finite (H)"));
  CHECK_THAT(merge("[pmsm]\nL_d = -inf\n"), Equals("cfg.toml:2: pmsm.L_d = -inf: must be finite (H)"));
  CHECK_THAT(merge("[pmsm]\npole_pairs = 3.0\n"),
             Equals("cfg.toml:2: pmsm.pole_pairs = 3.0: must be an integer"));
  CHECK_THAT(merge("[pmsm]\nL_d = [1, 2]\n"),
             StartsWith("cfg.toml:2: pmsm.L_d = [ 1, 2 ]: must be a number"));
  CHECK_THAT(merge("[pmsm]\nLd = 1\n"),
             StartsWith("cfg.toml:2: unknown key 'pmsm.Ld' (did you mean 'pmsm.L_d'?)"));
  CHECK_THAT(merge("[pmsmm]\nL_d = 1\n"), StartsWith("cfg.toml:1: unknown key 'pmsmm'"));
  CHECK_THAT(merge("pmsm = 3\n"), Equals("cfg.toml:1: pmsm = 3: must be a table ([pmsm])"));
  CHECK_THAT(merge("[pmsm.L_d]\nx = 1\n"), StartsWith("cfg.toml:1: pmsm.L_d = {table}: must be a number"));
  CHECK_THAT(merge("[pmsm]\nL_d = \n"), StartsWith("cfg.toml:2: invalid TOML:"));
  CHECK_THAT(merge("[pmsm\nL_d = 1\n"), StartsWith("cfg.toml:1: invalid TOML:"));
  CHECK_THAT(merge("[pmsm]\nL_d = 1\nL_d = 2\n"), StartsWith("cfg.toml:3: invalid TOML:"));  // duplicate
  CHECK_THAT(merge(""), StartsWith("cfg.toml: empty configuration file"));
  CHECK_THAT(merge(" \n\t\n"), StartsWith("cfg.toml: empty configuration file"));
  CHECK_THAT(merge(std::string("\x7f"
                               "ELF\x02\x01\x01\0\0\0",
                               10)),
             StartsWith("cfg.toml: not a TOML file"));
  CHECK_THAT(merge("[pmsm]\nname = \"\xff\xfe\"\n"), StartsWith("cfg.toml:2: invalid TOML:"));
  // Every message is one line.
  for (const char* text : {"[pmsm]\nL_d = \n", "[pmsm\n", "a = \"\"\"\n\n\n"}) {
    CHECK(merge(text).find('\n') == std::string::npos);
  }
}

TEST_CASE("missing and unreadable files are named in the message", "[io][config]") {
  const Schema s = test_schema();
  CHECK_THAT(message_of([&] { Config::load(s, "no_such_file.toml", {}); }),
             Equals("io::Config::merge_file::path = no_such_file.toml: cannot read the file (No such file or "
                    "directory)"));
  CHECK_THAT(message_of([&] { Config::load(s, ".", {}); }),
             Equals("io::Config::merge_file::path = .: is a directory, expected a TOML file"));
}

TEST_CASE("non-regular files are refused without being opened", "[io][config]") {
  const Schema s = test_schema();
  // A FIFO nobody writes: opening it for reading would block forever.
  const std::string fifo = "test_config_fifo.toml";
  std::remove(fifo.c_str());
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THAT(message_of([&] { Config::load(s, fifo, {}); }),
             Equals("io::Config::merge_file::path = test_config_fifo.toml: not a regular file (a device, "
                    "FIFO or socket); expected a TOML "
                    "file"));
  std::remove(fifo.c_str());
  // A character device that reads without end (only its type is looked at).
  CHECK_THAT(message_of([&] { Config::load(s, "/dev/zero", {}); }),
             Equals("io::Config::merge_file::path = /dev/zero: not a regular file (a device, FIFO or "
                    "socket); expected a TOML file"));
}

TEST_CASE("read_capped_regular_file: the cap, the label and the kind of file in every message",
          "[io][config]") {
  using obstab::io::read_capped_regular_file;
  const TempFile ten("test_read_capped_10.txt", "0123456789");
  CHECK(read_capped_regular_file(ten.path, 10, "in::path", "list") == "0123456789");  // exactly the cap
  CHECK(read_capped_regular_file(ten.path, 64, "in::path", "list") == "0123456789");
  // one byte over a cap that is not whole MiB: the size in bytes only
  CHECK_THAT(
      message_of([&] { read_capped_regular_file(ten.path, 9, "in::path", "list"); }),
      Equals("in::path = test_read_capped_10.txt: the file is larger than 9 bytes, the limit for a list"));
  CHECK_THAT(message_of([&] { read_capped_regular_file(".", 9, "in::path", "list"); }),
             Equals("in::path = .: is a directory, expected a TOML file"));
  CHECK_THAT(
      message_of([&] { read_capped_regular_file("/dev/null", 9, "in::path", "list"); }),
      Equals("in::path = /dev/null: not a regular file (a device, FIFO or socket); expected a TOML file"));
  CHECK_THAT(message_of([&] { read_capped_regular_file("no_such_file.txt", 9, "in::path", "list"); }),
             Equals("in::path = no_such_file.txt: cannot read the file (No such file or directory)"));
  // The scenario reader goes through it, naming its own field.
  CHECK_THAT(message_of([&] { obstab::sim::read_scenario_file(".", "pmsm"); }),
             Equals("sim::read_scenario_file::path = .: is a directory, expected a TOML file"));
  CHECK_THAT(message_of([&] { obstab::sim::read_scenario_file("/dev/zero", "pmsm"); }),
             Equals(
                 "sim::read_scenario_file::path = /dev/zero: not a regular file (a device, FIFO or socket); "
                 "expected a TOML file"));
}

TEST_CASE("configuration files are read up to 16 MiB", "[io][config]") {
  const Schema s = test_schema();
  const std::size_t limit = 16u * 1024u * 1024u;     // 16 MiB = 16777216 bytes
  const std::string head = "[pmsm]\nL_d = 0.05\n#";  // the rest of the file is one comment line
  std::string text = head + std::string(limit - head.size(), 'x');
  REQUIRE(text.size() == limit);
  {
    const TempFile at_limit("test_config_at_limit.toml", text);
    CHECK(Config::load(s, at_limit.path, {}).get_double("pmsm.L_d") == 0.05);
  }
  text += 'x';  // one byte over
  const TempFile over("test_config_over_limit.toml", text);
  CHECK_THAT(message_of([&] { Config::load(s, over.path, {}); }),
             Equals("io::Config::merge_file::path = test_config_over_limit.toml: the file is larger than "
                    "16777216 bytes (16 MiB), the "
                    "limit for a configuration file"));
}

TEST_CASE("cross-key checks run after all sources are merged", "[io][config]") {
  const Schema s = test_schema();
  // Raising omega_delta above omega_psi in one --set and fixing it in the next is fine ...
  CHECK_NOTHROW(Config::load(s, "", {"pmsm.observer.omega_delta_pu=0.5", "pmsm.observer.omega_psi_pu=0.6"}));
  // ... but the final configuration must satisfy the check.
  CHECK_THAT(message_of([&] { Config::load(s, "", {"pmsm.observer.omega_delta_pu=0.5"}); }),
             StartsWith("pmsm.observer.omega_delta_pu = 0.5"));
}

TEST_CASE("to_toml reads back to the same configuration", "[io][config]") {
  const Schema s = test_schema();
  std::mt19937 rng{42};
  std::uniform_real_distribution<double> exponent(-12.0, 12.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double L_d = std::pow(10.0, exponent(rng));
    const double R_s = trial == 0 ? 0.0 : std::pow(10.0, exponent(rng));
    Config exact(s);
    exact.merge_toml("[pmsm]\nL_d = " + obstab::io::format_value(L_d) + "\nR_s = " +
                         obstab::io::format_value(R_s) + "\nname = \"a \\\"quoted\\\" \\\\ name\"\n",
                     "generated");
    exact.set("pmsm.pole_pairs=" + std::to_string(1 + trial % 100));
    exact.set("pmsm.observer.psi_schedule=scheduled");
    exact.set("im.L_s", "0.125");
    Config back(s);
    back.merge_toml(exact.to_toml(), "to_toml");
    for (const auto& spec : s.keys()) {
      INFO(spec.key);
      REQUIRE(back.has(spec.key) == exact.has(spec.key));
    }
    CHECK(back.get_double("pmsm.L_d") == L_d);  // exact: shortest round-trip formatting
    CHECK(back.get_double("pmsm.R_s") == R_s);
    CHECK(back.get_int("pmsm.pole_pairs") == exact.get_int("pmsm.pole_pairs"));
    CHECK(back.get_string("pmsm.name") == "a \"quoted\" \\ name");
    CHECK(back.get_string("pmsm.observer.psi_schedule") == "scheduled");
    CHECK(back.find_double("im.L_s") == 0.125);
  }
  // The embedded defaults are valid TOML that reproduces the defaults.
  Config d(s);
  d.merge_toml(s.defaults_toml(), "defaults");
  CHECK(d.get_double("pmsm.L_d") == 0.036);
  CHECK_THAT(s.defaults_toml(),
             Contains("[pmsm.observer]") && Contains("L_d = 0.036  # H; > 0; d-axis inductance"));
  CHECK_THAT(s.markdown(), Contains("| `pmsm.L_d` | double | `0.036` | H | > 0 | d-axis inductance |"));
}

TEST_CASE("config: advisories warn without rejecting, in registration order", "[io][config]") {
  Schema s = test_schema();
  s.add_advisory("large inductance", [](const Config& c) -> std::vector<std::string> {
    if (c.get_double("pmsm.L_d") > 1.0) return {"pmsm.L_d looks like mH\ntyped as H"};
    return {};
  });
  s.add_advisory("two", [](const Config& c) -> std::vector<std::string> {
    if (c.get_int("pmsm.pole_pairs") > 50) return {"", "many pole pairs"};
    return {};
  });
  CHECK(Config(s).advisories().empty());
  const Config c = Config::load(s, "", {"pmsm.L_d=10", "pmsm.pole_pairs=60"});
  const auto w = c.advisories();
  REQUIRE(w.size() == 2);                              // the empty message is dropped
  CHECK(w[0] == "pmsm.L_d looks like mH typed as H");  // kept on one line
  CHECK(w[1] == "many pole pairs");
  CHECK_THROWS_AS(s.add_advisory("empty", obstab::io::ConfigAdvisory{}), std::logic_error);
}

namespace {

// A motor with a derived flux and a gain derived from the flux (a derived key reading another):
// flux = U / (2 pi f), gain = 10 / flux^2. The gain is registered BEFORE the flux it reads, so the
// evaluation order cannot be the registration order.
Schema derived_schema() {
  Schema s;
  s.add_double("m.U", 100.0, "V", "> 0", "voltage");
  s.add_double("m.f", 50.0, "Hz", "> 0", "frequency");
  s.add_derived_double("c.gain", 10.0 / std::pow(100.0 / (2 * M_PI * 50.0), 2), "", "> 0 and < 1000", "gain",
                       {"10 / flux^2", {"m.flux"}, [](const Config& c) {
                          const double flux = c.get_double("m.flux");
                          return 10.0 / (flux * flux);
                        }});
  s.add_derived_double("m.flux", 100.0 / (2 * M_PI * 50.0), "Vs", "> 0", "flux",
                       {"U / (2 pi f)", {"m.U", "m.f"}, [](const Config& c) {
                          if (c.get_double("m.f") > 1000.0)
                            throw InputError("m.f = too high for the flux rule");
                          return c.get_double("m.U") / (2 * M_PI * c.get_double("m.f"));
                        }});
  s.add_double("m.J", 0.01, "kg m^2", "> 0", "inertia");
  s.add_double("m.B", 0.0, "", ">= 0", "friction");
  s.set_default_source("m", "the test paper");
  s.set_default_source("m.J", "assumed");
  return s;
}

}  // namespace

TEST_CASE("config: a derived key follows its inputs in dependency order unless set",
          "[io][config][derived]") {
  const Schema s = derived_schema();
  const Config d(s);
  // Defaults: flux = 100 / (2 pi 50) = 0.318310 Vs, gain = 10 / 0.318310^2 = 98.6960.
  CHECK(d.get_double("m.flux") == Approx(0.3183098861837907));
  CHECK(d.get_double("c.gain") == Approx(98.69604401089359));
  CHECK(d.origin("m.flux") == "derived");
  CHECK_FALSE(d.user_set("m.flux"));
  // U = 200 V doubles the flux (0.636620 Vs) and quarters the gain (24.6740): the chain follows.
  const Config u = Config::load(s, "", {"m.U=200"});
  CHECK(u.get_double("m.flux") == Approx(0.6366197723675814));
  CHECK(u.get_double("c.gain") == Approx(24.674011002723397));
  // A set flux is the user's; the gain derived from it: 10 / 0.5^2 = 40.
  const Config f = Config::load(s, "", {"m.flux=0.5", "m.U=300"});
  CHECK(f.origin("m.flux") == "set");
  CHECK(f.get_double("m.flux") == 0.5);
  CHECK(f.get_double("c.gain") == Approx(40.0));
  // From a file: origin file:line, and a later --set of an input does not override it.
  Config file(s);
  file.merge_toml("[m]\nflux = 0.25\n", "cfg.toml");
  file.set("m.U=1");
  CHECK(file.origin("m.flux") == "cfg.toml:2");
  CHECK(file.get_double("c.gain") == Approx(160.0));  // 10 / 0.25^2
}

TEST_CASE("config: derived values must pass their key's rule; invalid inputs are reported",
          "[io][config][derived]") {
  const Schema s = derived_schema();
  // U = 10 V: flux = 0.0318310 Vs, gain = 10 / 0.0318310^2 = 9869.6 > 1000.
  CHECK_THROWS_WITH(Config::load(s, "", {"m.U=10"}),
                    StartsWith("c.gain = 9869.6") &&
                        Contains(
                            ": must be > 0 and < 1000; derived by \"10 / flux^2\" from m.flux = 0.0318") &&
                        Contains("; set c.gain or correct those keys"));
  // Setting the gain itself is the way out.
  CHECK_NOTHROW(Config::load(s, "", {"m.U=10", "c.gain=5"}));
  // A rule that rejects its inputs (throws InputError): reported by validate(), and by get_double.
  CHECK_THROWS_WITH(Config::load(s, "", {"m.f=2000"}),
                    "m.flux: cannot be derived: m.f = too high for the flux rule");
  Config bad(s);
  bad.set("m.f=2000");
  CHECK_THROWS_AS(bad.get_double("c.gain"), InputError);
  // An intermediate state (after the file, before --set) is not checked: only the final one.
  CHECK_NOTHROW(Config::load(s, "", {"m.f=2000", "m.f=60"}));
}

TEST_CASE("config: derivation schema errors (unknown input, cycle, wrong type)", "[io][config][derived]") {
  const auto rule = [](const Config&) { return 1.0; };
  {
    Schema s;
    s.add_derived_double("a", 1.0, "", "", "a", {"from b", {"b"}, rule});
    CHECK_THROWS_WITH(Config(s), Contains("derived key 'a': unknown input 'b'"));
  }
  {
    Schema s;
    s.add_derived_double("a", 1.0, "", "", "a", {"from b", {"b"}, rule});
    s.add_derived_double("b", 1.0, "", "", "b", {"from c", {"c"}, rule});
    s.add_derived_double("c", 1.0, "", "", "c", {"from a", {"a"}, rule});
    CHECK_THROWS_WITH(Config(s), Contains("derived keys form a cycle: a -> b -> c -> a"));
  }
  Schema s;
  CHECK_THROWS_AS(s.add_derived_double("a", 1.0, "", "", "a", {"", {}, rule}),
                  std::logic_error);  // no rule text
  CHECK_THROWS_AS(s.add_derived_double("a", 1.0, "", "", "a", {"self", {"a"}, rule}), std::logic_error);
  CHECK_THROWS_AS(s.add_derived_double("a", 1.0, "", "", "a", {"x", {}, {}}), std::logic_error);
  obstab::io::KeySpec k;
  k.key = "n", k.type = obstab::io::ValueType::integer, k.default_value = obstab::io::Value{std::int64_t{1}};
  k.derivation = obstab::io::Derivation{"x", {}, rule};
  CHECK_THROWS_AS(s.add(k), std::logic_error);
}

TEST_CASE("config: to_toml comments derived values out so that edits of their inputs re-derive them",
          "[io][config][derived]") {
  const Schema s = derived_schema();
  const Config c = Config::load(s, "", {"m.U=200", "m.J=0.02"});
  const std::string toml = c.to_toml();
  CHECK_THAT(toml,
             Contains(
                 "# flux = 0.6366197723675814  # Vs; > 0; flux; derived from U / (2 pi f) (from m.U, m.f)"));
  CHECK_THAT(toml, Contains("U = 200.0  # V; > 0; voltage; from set"));
  CHECK_THAT(toml, Contains("f = 50.0  # Hz; > 0; frequency; embedded default (the test paper)"));
  CHECK_THAT(toml, Contains("J = 0.02  # kg m^2; > 0; inertia; from set"));
  CHECK_THAT(toml, Contains("B = 0.0  # >= 0; friction; embedded default (the test paper)"));
  // Edit the written file's voltage: flux and gain follow (U = 400: flux 1.27324, gain 6.16850).
  std::string edited = toml;
  edited.replace(edited.find("U = 200.0"), 9, "U = 400.0");
  Config back(s);
  back.merge_toml(edited, "edited.toml");
  CHECK(back.get_double("m.flux") == Approx(1.2732395447351628));
  CHECK(back.get_double("c.gain") == Approx(6.168502750680849));
  CHECK(back.origin("m.flux") == "derived");
  // A set derived key is written as a value (and stays the user's).
  const Config set = Config::load(s, "", {"m.flux=0.5"});
  CHECK_THAT(set.to_toml(), Contains("\nflux = 0.5  # Vs; > 0; flux; from set"));
  CHECK_THAT(s.markdown(), Contains("| `m.flux` | double | `0.3183098861837907` | Vs | > 0 | flux; derived "
                                    "unless set: U / (2 pi f) (from m.U, m.f) |"));
  CHECK_THAT(s.markdown(), Contains("inertia; default: assumed |"));
}

TEST_CASE("config: explain prints value, origin, rule and the inputs with their origins",
          "[io][config][derived]") {
  const Schema s = derived_schema();
  Config c(s);
  c.merge_toml("[m]\n\nU = 200\n", "cfg.toml");
  c.validate();
  const std::string e = c.explain("m.flux");
  CHECK_THAT(e, StartsWith("m.flux = 0.6366197723675814 Vs\n"));
  CHECK_THAT(e, Contains("  origin: derived from U / (2 pi f) (from m.U, m.f)\n"));
  CHECK_THAT(e, Contains("  rule: U / (2 pi f)\n"));
  CHECK_THAT(e, Contains("    m.U = 200.0  (cfg.toml:3)\n"));
  CHECK_THAT(e, Contains("    m.f = 50.0  (embedded default (the test paper))\n"));
  CHECK_THAT(e, Contains("  used by the derived keys: c.gain\n"));
  CHECK_THAT(c.explain("m.J"), Contains("origin: embedded default (assumed)"));
  // A set derived key shows what the rule would give.
  const Config set = Config::load(s, "", {"m.flux=0.5"});
  CHECK_THAT(set.explain("m.flux"), Contains("origin: set") && Contains("(not applied: the value is set)") &&
                                        Contains("derived value: 0.3183098861837907 Vs"));
  CHECK_THROWS_WITH(c.explain("m.flx"), "explain: unknown key 'm.flx' (did you mean 'm.flux'?)");
  CHECK_THROWS_AS(c.explain("m"), InputError);
}

TEST_CASE("config: exclusive keys and the paper-value advisory of a motor family", "[io][config][derived]") {
  Schema s = derived_schema();
  s.add_optional_double("m.L1", "H", "> 0", "first inductance");
  s.add_double("m.Lt", 0.01, "H", "> 0", "total inductance");
  s.add_exclusion("m.Lt", {"m.L1"}, "give either m.Lt or m.L1");
  CHECK_THROWS_AS(s.add_exclusion("m.nope", {"m.L1"}, "x"), std::logic_error);
  CHECK_THROWS_WITH(Config::load(s, "", {"m.Lt=0.02", "m.L1=0.01"}),
                    "set: m.Lt = 0.02: give either m.Lt or m.L1, not both (m.L1 is given by set)");
  CHECK_NOTHROW(Config::load(s, "", {"m.L1=0.01"}));
  CHECK_THAT(Config::load(s, "", {"m.L1=0.01"}).to_toml(),
             Contains("# Lt = 0.01  #") && Contains("not used"));

  s.add_motor_family("m", "the test paper", {"m.U", "m.f", "m.L1"});
  s.mark_paper_value("m", "m.J");
  s.mark_paper_value("m", "m.B", [](const Config& c) { return c.get_double("m.U") > 1000; });
  CHECK_THROWS_AS(s.mark_paper_value("m", "m.flux"), std::logic_error);  // derived keys are not paper values
  CHECK_THROWS_AS(s.mark_paper_value("x", "m.J"), std::logic_error);
  CHECK_THAT(Config(s).explain("m.J"),
             Contains("  not derived: the test paper's value; while it keeps its embedded "
                      "default and the m motor is not the test paper's, a warning lists it\n"));
  CHECK_THAT(Config(s).explain("m.U"), !Contains("not derived"));
  CHECK(Config(s).advisories().empty());                                    // the paper's motor
  CHECK(Config::load(s, "", {"m.U=100.0"}).advisories().empty());           // written out: the same motor
  CHECK(Config::load(s, "", {"m.J=0.1", "m.U=150"}).advisories().empty());  // nothing left of the paper's
  const auto w = Config::load(s, "", {"m.U=150"}).advisories();
  REQUIRE(w.size() == 1);
  CHECK(w[0] ==
        "the m motor is not the test paper's (m.U) but these values are the test paper's tuning or "
        "assumptions, not derived from the motor: m.J = 0.01; set them for this drive");
  CHECK_THAT(Config::load(s, "", {"m.U=1500", "m.L1=0.1"}).advisories().at(0),
             Contains("(m.U, m.L1)") && Contains("m.J = 0.01, m.B = 0.0;"));
}

TEST_CASE("config: a front end's vocabulary names the overrides and the hints in its words", "[io][config]") {
  // The library's own words: "set", "explain", no hints. A front end (the CLI) gives its options;
  // every text that names an override or a hint follows, nothing else changes.
  Schema s = derived_schema();
  s.add_motor_family("m", "the test paper", {"m.U", "m.f"});
  s.mark_paper_value("m", "m.J");
  const std::vector<std::string> sets = {"m.U=150", "m.f=60"};
  const Config plain = Config::load(s, "", sets);
  CHECK(plain.origin("m.U") == "set");
  CHECK(plain.source() == "embedded defaults + 2 set");
  CHECK_THAT(plain.to_toml(), Contains("\n# set, or 'derived'. Derived values") &&
                                  Contains("U = 150.0  # V; > 0; voltage; from set\n"));
  CHECK_THAT(plain.advisories().at(0), EndsWith("m.J = 0.01; set them for this drive"));
  Schema cli = s;  // the vocabulary is set before a Config is built on the schema
  cli.set_vocabulary(
      Vocabulary{"--set", "--explain", "`obstab config --list`", "`obstab config --explain KEY`"});
  Config c = Config::load(cli, "", sets);
  CHECK(c.origin("m.U") == "--set");
  CHECK(c.provenance("m.U") == "--set");
  CHECK(c.source() == "embedded defaults + 2 --set");
  CHECK_THAT(c.to_toml(), Contains("\n# --set, or 'derived'. Derived values") &&
                              Contains("U = 150.0  # V; > 0; voltage; from --set\n"));
  CHECK_THAT(c.advisories().at(0),
             EndsWith("m.J = 0.01; set them for this drive (`obstab config --explain KEY`)"));
  // Nothing but the label differs: with every "--set" written "set", the text is the plain one.
  std::string toml = c.to_toml();
  int labels = 0;
  for (std::size_t at = toml.find("--set"); at != std::string::npos; at = toml.find("--set", at), ++labels)
    toml.replace(at, 5, "set");
  CHECK(labels == 4);  // the source line, the header and the origins of m.U and m.f
  CHECK(toml == plain.to_toml());
  CHECK_THROWS_WITH(c.set("m.U=-1"), "--set: m.U = -1: must be > 0 (V)");
  CHECK_THROWS_WITH(c.set("m.U"), "--set m.U: expected key=value, e.g. --set pmsm.L_d=0.036");
  CHECK_THROWS_WITH(c.set("m=1"),
                    "--set m: is a table, not a key; set one of its keys, e.g. m.<name>=<value>");
  CHECK_THROWS_WITH(
      c.set("m.flx=1"),
      "--set: unknown key 'm.flx' (did you mean 'm.flux'?); `obstab config --list` shows the known keys");
  CHECK_THROWS_WITH(
      c.explain("m.flx"),
      "--explain: unknown key 'm.flx' (did you mean 'm.flux'?); `obstab config --list` shows the "
      "known keys");
  CHECK_THROWS_WITH(c.explain("m"),
                    "--explain m: is a table, not a key (`obstab config --list` shows its keys)");
  CHECK_THROWS_WITH(plain.explain("m"), "explain m: is a table, not a key");
}

TEST_CASE("config: integer keys outside the range of int are refused, not narrowed", "[io][config]") {
  const Schema s = test_schema();
  Config c(s);
  CHECK_THROWS_WITH(c.set("pmsm.pole_pairs=4294967300"),
                    "set: pmsm.pole_pairs = 4294967300: must be between -2147483648 and 2147483647");
  CHECK_THROWS_WITH(c.merge_toml("[pmsm]\npole_pairs = 2147483648\n", "f.toml"),
                    StartsWith("f.toml:2: pmsm.pole_pairs = 2147483648: must be between"));
  c.set("pmsm.pole_pairs=42");
  CHECK(c.get_int("pmsm.pole_pairs") == 42);
}

TEST_CASE("closest_match: the hint of keys, enum values and choice options", "[io][config]") {
  using obstab::io::closest_match;
  const std::vector<std::string> methods = {"conventional", "proposed", "poles"};
  CHECK(closest_match("propsed", methods) == "proposed");  // one deletion
  CHECK(closest_match("Poles", methods) == "poles");       // one substitution
  // Too far: "convntnl" is 4 insertions from "conventional" > max(2, 8 / 4) = 2; "" is 5 from
  // "poles"; "zzzzzzzzzz" is at least 8 from every choice.
  CHECK(closest_match("convntnl", methods).empty());
  CHECK(closest_match("", methods).empty());
  CHECK(closest_match("zzzzzzzzzz", methods).empty());
  const std::vector<std::string> keys = {"pmsm.L_d", "pmsm.observer.alpha_fo_pu",
                                         "analysis.boundary_tolerance"};
  CHECK(closest_match("pmsm.Ld", keys) == "pmsm.L_d");
  CHECK(closest_match("pmsm.alpha_fo_pu", keys) == "pmsm.observer.alpha_fo_pu");  // leaf in another table
  CHECK(closest_match("analysis.boundary_tol", keys) == "analysis.boundary_tolerance");  // abbreviation
  CHECK(closest_match("im.L_m", keys).empty());
}
