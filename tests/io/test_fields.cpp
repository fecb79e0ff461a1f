// Tests of the single-source field lists (src/io/fields.hpp and the lists of src/pmsm, src/im,
// src/sim): each list and the schema hold the same keys with the same unit, rule and doc; the
// validate() of each struct rejects every value its list's rule rejects, naming the key (and, for
// the structs whose field checks the list generates, quoting the schema's rule text); the readers
// set every member from the configuration; a rule changed in a list changes the schema, the reader's
// refusal and the validate() message together.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../../src/im/fields.hpp"
#include "../../src/io/fields.hpp"
#include "../../src/pmsm/fields.hpp"
#include "../../src/sim/im_drive_fields.hpp"
#include "../../src/sim/pmsm_fields.hpp"
#include "../../src/sim/sampled_fields.hpp"
#include "../support/schema.hpp"
#include "obstab/im/config.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_config.hpp"

namespace fields = obstab::io::fields;
using obstab::io::Config;
using obstab::io::KeySpec;
using obstab::io::Schema;
using obstab::io::Value;
using obstab::io::ValueType;

namespace {

const Schema& schema() { return obstab::test_support::module_schema(); }

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// The list's entry and the schema's spec agree in everything the list describes.
template <class S>
void check_against_schema(const fields::FieldList<S>& list) {
  for (const fields::Field<S>& f : list) {
    INFO(f.key);
    const KeySpec* spec = schema().find(f.key);
    REQUIRE(spec != nullptr);
    CHECK(spec->type == f.type);
    CHECK(spec->unit == f.unit);
    CHECK(spec->rule.text() == f.rule);
    CHECK(spec->doc == f.doc);
    CHECK(spec->optional == f.optional);
    CHECK(spec->derived() == f.derivation.has_value());
    if (f.type == ValueType::choice) CHECK(spec->choices == f.choices);
  }
}

// Keys of the schema whose name starts with `prefix` (and with none of `except`).
std::set<std::string> schema_keys(const std::string& prefix, const std::vector<std::string>& except = {}) {
  std::set<std::string> keys;
  for (const KeySpec& k : schema().keys()) {
    if (!starts_with(k.key, prefix)) continue;
    bool excluded = false;
    for (const std::string& e : except) excluded = excluded || starts_with(k.key, e);
    if (!excluded) keys.insert(k.key);
  }
  return keys;
}

template <class S>
std::set<std::string> list_keys(const fields::FieldList<S>& list) {
  std::set<std::string> keys;
  for (const fields::Field<S>& f : list) keys.insert(f.key);
  return keys;
}

// Values to try against a numeric rule: around the bounds the lists use.
const std::vector<double> kCandidates = {-1e9, -1.0,  0.0,    0.005,  0.5,     1.0, 2.0,
                                         3.0,  999.0, 1000.5, 1001.0, 10001.0, 1e9};

// For every checked numeric field with a member: each candidate its rule rejects (and NaN for the
// doubles) makes `validate(struct)` fail with a message that names the key. With quote_rule, the
// message (for a finite value) also quotes the schema's rule text: the check comes from the list.
// names: the name validate() uses where it is not the key (a member stored in another form, e.g.
// sim.pmsm.f_s as the sampling period); skip: values validate() is known not to check.
template <class S, class Validate>
void check_rejections(const fields::FieldList<S>& list, const S& valid, Validate validate, bool quote_rule,
                      int& rejections, const std::map<std::string, std::string>& names = {},
                      const std::set<std::pair<std::string, double>>& skip = {}) {
  REQUIRE(validate(valid).empty());
  for (const fields::Field<S>& f : list) {
    if (!f.has_member() || !f.numeric()) continue;
    std::vector<double> values = kCandidates;
    if (f.type == ValueType::real) values.push_back(std::numeric_limits<double>::quiet_NaN());
    for (double v : values) {
      if (f.type == ValueType::integer && v != std::floor(v)) continue;
      if (f.type == ValueType::real && std::isfinite(v) && schema().find(f.key)->rule.check(v).empty())
        continue;
      if (f.type == ValueType::integer && schema().find(f.key)->rule.check(v).empty()) continue;
      if (skip.count({f.key, v})) continue;
      S s = valid;
      f.set(s, f.type == ValueType::integer ? Value(static_cast<std::int64_t>(v)) : Value(v));
      const std::string why = validate(s);
      INFO(f.key << " = " << v << " -> " << why);
      // The poles of im.observer are reported as one complex number ("im.observer.pole1 = (...)").
      std::string named = f.key;
      if (!f.checked) named = named.substr(0, named.size() - 3);
      if (names.count(f.key)) named = names.at(f.key);
      CHECK(starts_with(why, named + " = "));
      if (quote_rule && f.checked && std::isfinite(v))
        CHECK_THAT(why, Catch::Contains("must be " + schema().find(f.key)->rule.text()) ||
                            Catch::Contains("must be finite and " + schema().find(f.key)->rule.text()));
      ++rejections;
    }
  }
}

}  // namespace

TEST_CASE("field lists: every list entry is a schema key with the list's unit, rule and doc",
          "[io][fields]") {
  check_against_schema(obstab::pmsm::detail::motor_fields());
  check_against_schema(obstab::pmsm::detail::observer_tuning_fields());
  check_against_schema(obstab::im::detail::motor_fields());
  check_against_schema(obstab::im::detail::observer_fields());
  check_against_schema(obstab::im::detail::speed_loop_fields());
  check_against_schema(obstab::sim::detail::pmsm_drive_fields());
  check_against_schema(obstab::sim::detail::sampled_drive_fields());
  check_against_schema(obstab::sim::detail::im_drive_fields());
}

TEST_CASE("field lists: every schema key of a struct's prefix is in its list", "[io][fields]") {
  using namespace obstab;
  const auto pmsm_motor = list_keys(pmsm::detail::motor_fields());
  const auto tuning = list_keys(pmsm::detail::observer_tuning_fields());
  CHECK(schema_keys("pmsm.", {"pmsm.observer."}) == pmsm_motor);
  CHECK(schema_keys("pmsm.observer.") == tuning);
  CHECK(schema_keys("im.", {"im.observer.", "im.speed."}) == list_keys(im::detail::motor_fields()));
  CHECK(schema_keys("im.observer.") == list_keys(im::detail::observer_fields()));
  CHECK(schema_keys("im.speed.") == list_keys(im::detail::speed_loop_fields()));
  CHECK(schema_keys("sim.pmsm.") == list_keys(sim::detail::pmsm_drive_fields()));
  CHECK(schema_keys("sim.im.") == list_keys(sim::detail::im_drive_fields()));
  // The PmsmControlOptions list is the part of the drive's list that the controller's validate() checks.
  for (const std::string& k : list_keys(sim::detail::pmsm_control_fields()))
    CHECK(list_keys(sim::detail::pmsm_drive_fields()).count(k) == 1);
  // So is the SampledDriveOptions list: the drive's sampling keys.
  const std::set<std::string> sampling = {"sim.pmsm.f_s", "sim.pmsm.substeps",
                                          "sim.pmsm.computational_delay"};
  CHECK(list_keys(sim::detail::sampled_drive_fields()) == sampling);
  for (const std::string& k : sampling) CHECK(list_keys(sim::detail::pmsm_drive_fields()).count(k) == 1);
  // The schema order is the lists' order (what `obstab config --list` shows).
  std::vector<std::string> order;
  for (const auto& f : pmsm::detail::motor_fields()) order.push_back(f.key);
  for (const auto& f : pmsm::detail::observer_tuning_fields()) order.push_back(f.key);
  std::vector<std::string> in_schema;
  for (const KeySpec& k : schema().keys())
    if (starts_with(k.key, "pmsm.")) in_schema.push_back(k.key);
  CHECK(in_schema == order);
}

TEST_CASE("field lists: validate() rejects what the list's rule rejects, naming the key", "[io][fields]") {
  using namespace obstab;
  int n = 0;
  // Generated field checks: the message quotes the schema's rule text.
  check_rejections(
      pmsm::detail::motor_fields(), pmsm::MotorParameters{},
      [](const pmsm::MotorParameters& m) { return m.validate(); }, true, n);
  check_rejections(
      pmsm::detail::observer_tuning_fields(), pmsm::ObserverTuning{},
      [](const pmsm::ObserverTuning& t) { return t.validate(); }, true, n);
  check_rejections(
      im::detail::motor_fields(), im::MotorParameters{},
      [](const im::MotorParameters& m) { return m.validate(); }, true, n);
  check_rejections(
      im::detail::observer_fields(), im::ObserverOptions{},
      [](const im::ObserverOptions& o) { return o.validate(); }, true, n);
  check_rejections(
      im::detail::speed_loop_fields(), im::SpeedLoopOptions{},
      [](const im::SpeedLoopOptions& s) { return s.validate(); }, true, n);
  check_rejections(
      sim::detail::pmsm_control_fields(), sim::PmsmControlOptions{},
      [](const sim::PmsmControlOptions& o) { return o.validate(); }, true, n);
  // SampledDriveOptions: f_s is stored as the period, so the message quotes f_s = 1 / T_s.
  check_rejections(
      sim::detail::sampled_drive_fields(), sim::SampledDriveOptions{},
      [](const sim::SampledDriveOptions& o) { return o.validate(); }, true, n);
  // The drives' whole set-ups: every key of the lists is refused by the set-up's validate().
  // (f_s is stored as the sampling period, which the controller checks first under that name.)
  check_rejections(sim::detail::pmsm_drive_fields(), sim::pmsm_scenario(sim::PmsmScenario::flux_adaptation),
                   [](const sim::PmsmSimulation& s) { return s.validate(); }, false, n,
                   {{"sim.pmsm.f_s", "sim.pmsm.sampling_period"}});
  // ImDriveOptions::validate() takes its field checks from the list (the fourth argument: the
  // message quotes the list's rule), so plant_substeps > 10000 is refused there too.
  check_rejections(
      sim::detail::im_drive_fields(), sim::ImDriveOptions{},
      [](const sim::ImDriveOptions& o) { return o.validate(); }, true, n);
  CHECK(n > 150);  // the candidates reached every field
}

TEST_CASE("field lists: the IM drive's parts check their fields from the drive's list", "[io][fields]") {
  using namespace obstab;
  sim::ImMechanics m;
  CHECK(m.validate().empty());
  m.J = 0.0;
  CHECK(m.validate() == "sim.im.J = 0: must be finite and > 0 (kg m^2)");
  m = sim::ImMechanics{};
  m.B = -1.0;
  CHECK(m.validate() == "sim.im.B = -1: must be finite and >= 0 (N m s)");
  sim::ImControlOptions c;
  CHECK(c.validate().empty());
  c.U_dc = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(c.validate(), Catch::StartsWith("sim.im.U_dc = nan: must be finite and > 0 (V)"));
  c = sim::ImControlOptions{};
  c.rotor_flux_ref = 0.0;  // not a key: checked by hand
  CHECK(c.validate() == "sim.im.rotor_flux_ref = 0: must be > 0 (Vs)");
  sim::ImDriveOptions o;
  o.dead_time = o.switching_period;  // the cross-field rule
  CHECK(o.validate() == "sim.im.dead_time = 2e-04: must be in [0, switching_period) (s)");
}

TEST_CASE("field lists: the rules that used to disagree are one rule", "[io][fields]") {
  using namespace obstab;
  // pmsm.pole_pairs <= 1000: the schema refuses 1001 on --set, validate() with the same words.
  Config c(schema());
  CHECK_THROWS_WITH(c.set("pmsm.pole_pairs", "1001"),
                    "set: pmsm.pole_pairs = 1001: must be >= 1 and <= 1000");
  pmsm::MotorParameters m;
  m.pole_pairs = 1001;
  CHECK(m.validate() == "pmsm.pole_pairs = 1001: must be >= 1 and <= 1000 (integer)");
  m.pole_pairs = 1000;
  CHECK(m.validate().empty());
  // im.poles >= 2 on set(); an odd count is refused by the code next to the list.
  CHECK_THROWS_WITH(c.set("im.poles", "1"), "set: im.poles = 1: must be >= 2");
  im::MotorParameters im;
  im.poles = 0;
  CHECK(im.validate() == "im.poles = 0: must be >= 2");
  im.poles = 3;
  CHECK(im.validate() == "im.poles = 3: must be an even integer >= 2");
  // carrier_samples: the controller's validate() words the schema's rule.
  sim::PmsmControlOptions o;
  o.carrier_samples = 3;
  CHECK(o.validate() ==
        "sim.pmsm.carrier_samples = 3: must be >= 4 and <= 1000 (samples per carrier period)");
}

TEST_CASE("field lists: a rule changed in a list changes schema, reader and validate() together",
          "[io][fields]") {
  using namespace obstab;
  // A copy of the PMSM motor list with R_s limited to < 5 Ohm (and the rest unchanged).
  fields::FieldList<pmsm::MotorParameters> list = pmsm::detail::motor_fields();
  REQUIRE(list.front().key == "pmsm.R_s");
  list.front() = list.front().with_rule("> 0 and < 5");
  Schema s;
  fields::add_fields(s, list);
  // 1. the schema entry (and so config --list, keys, docs/configuration.md)
  CHECK(s.find("pmsm.R_s")->rule.text() == "> 0 and < 5");
  // 2. the configuration refuses 7.5 by that rule; 1.2 Ohm (the small IPMSM) is read
  Config c(s);
  CHECK_THROWS_WITH(c.set("pmsm.R_s", "7.5"), "set: pmsm.R_s = 7.5: must be > 0 and < 5 (Ohm)");
  c.set("pmsm.R_s", "1.2");
  pmsm::MotorParameters m;
  fields::read_fields(c, list, m);
  CHECK(m.R_s == 1.2);
  // 3. the validate() checks of the changed list
  m.R_s = 7.5;
  CHECK(fields::check_fields(list, m, pmsm::detail::kFieldStyle) ==
        "pmsm.R_s = 7.5: must be > 0 and < 5 (Ohm)");
  CHECK(pmsm::MotorParameters{}.validate().empty());  // the real list is unchanged
}

TEST_CASE("field lists: the readers set every member from the configuration (four non-paper motors)",
          "[io][fields]") {
  using namespace obstab;
  // Small IPMSM and large surface PMSM: each key's value reaches its member.
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"pmsm.R_s=1.2", "pmsm.L_d=0.020", "pmsm.L_q=0.045", "pmsm.psi_pm=0.38",
                                 "pmsm.pole_pairs=4", "pmsm.U_N=400", "pmsm.I_N=5", "pmsm.f_N=100",
                                 "pmsm.T_N=16", "pmsm.J=0.005"},
        std::vector<std::string>{"pmsm.R_s=0.05", "pmsm.L_d=0.002", "pmsm.L_q=0.002", "pmsm.psi_pm=0.9",
                                 "pmsm.pole_pairs=5", "pmsm.U_N=400", "pmsm.I_N=90", "pmsm.f_N=50",
                                 "pmsm.T_N=300", "pmsm.J=0.5"}}) {
    const Config c = Config::load(schema(), "", sets);
    const pmsm::MotorParameters m = pmsm::read_motor(c);
    for (const auto& f : pmsm::detail::motor_fields()) {
      INFO(f.key);
      if (f.type == ValueType::integer)
        CHECK(std::get<std::int64_t>(f.get(m)) == c.get_int(f.key));
      else
        CHECK(std::get<double>(f.get(m)) == c.get_double(f.key));
    }
    CHECK(m.pole_pairs == (m.R_s == 1.2 ? 4 : 5));
    CHECK(m.L_q == (m.R_s == 1.2 ? 0.045 : 0.002));
  }
  // 2.2 kW and 30 kW induction motors (L_s, L_r given): every member, the inductances included.
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"im.U_N=400", "im.f_N=50", "im.rated_rpm=1430", "im.R_s=3.0", "im.R_r=2.2",
                                 "im.L_m=0.40", "im.L_s=0.412", "im.L_r=0.412", "im.poles=4", "im.I_N=4.8",
                                 "im.P_N=2200"},
        std::vector<std::string>{"im.U_N=400", "im.f_N=50", "im.rated_rpm=1475", "im.R_s=0.10", "im.R_r=0.07",
                                 "im.L_m=0.030", "im.L_s=0.0312", "im.L_r=0.0312", "im.poles=4", "im.I_N=55",
                                 "im.P_N=30000", "sim.im.T_s=5e-5", "sim.im.record_every=20",
                                 "sim.im.J=0.3"}}) {
    const Config c = Config::load(schema(), "", sets);
    const im::MotorParameters m = im::read_motor(c);
    for (const auto& f : im::detail::motor_fields()) {
      if (!f.has_member()) continue;
      INFO(f.key);
      if (f.type == ValueType::integer)
        CHECK(std::get<std::int64_t>(f.get(m)) == c.get_int(f.key));
      else
        CHECK(std::get<double>(f.get(m)) == c.get_double(f.key));
    }
    CHECK(m.L_s == (m.R_s == 3.0 ? 0.412 : 0.0312));
    const sim::ImDriveOptions o = sim::read_im_drive_options(c);
    for (const auto& f : sim::detail::im_drive_fields()) {
      INFO(f.key);
      const Value v = f.get(o);
      if (f.type == ValueType::integer) CHECK(std::get<std::int64_t>(v) == c.get_int(f.key));
      if (f.type == ValueType::real) CHECK(std::get<double>(v) == c.get_double(f.key));
      if (f.type == ValueType::boolean) CHECK(std::get<bool>(v) == c.get_bool(f.key));
    }
    // The derived drive values follow the motor: current_max = 40 A x I_N / 14.1 A
    // (4.8 A: 13.617 A; 55 A: 156.03 A).
    CHECK(o.control.current_max == Approx(40.0 * c.get_double("im.I_N") / 14.1).epsilon(1e-15));
  }
  // The PMSM drive: f_s = 1 / T_s reaches both the drive and the controller.
  const Config c =
      Config::load(schema(), "", {"sim.pmsm.f_s=8000", "sim.pmsm.carrier_samples=8", "sim.pmsm.substeps=3"});
  const sim::PmsmSimulation sim = sim::read_pmsm_simulation(c, sim::PmsmScenario::flux_adaptation, true, 1.0);
  CHECK(sim.sampling.sampling_period == 1.0 / 8000.0);
  CHECK(sim.controller.sampling_period == 1.0 / 8000.0);
  CHECK(sim.sampling.substeps == 3);
  CHECK(sim.controller.control.carrier_samples == 8);
  CHECK(sim.controller.tuning.psi_schedule == pmsm::PsiSchedule::scheduled);
}

TEST_CASE("field lists: the sampling options' list gives the PMSM drive's keys, reader and checks",
          "[io][fields]") {
  using namespace obstab;
  // The reader: the small IPMSM at f_s = 10 kHz, 2 substeps, no delay; the period and the delay
  // reach both the drive and its controller (T_s = 1 / 10000 Hz = 100 us).
  std::vector<std::string> sets = {"pmsm.R_s=1.2",
                                   "pmsm.L_d=0.020",
                                   "pmsm.L_q=0.045",
                                   "pmsm.psi_pm=0.38",
                                   "pmsm.pole_pairs=4",
                                   "pmsm.U_N=400",
                                   "pmsm.I_N=5",
                                   "pmsm.f_N=100",
                                   "pmsm.T_N=16",
                                   "pmsm.J=0.005",
                                   "sim.pmsm.f_s=10000",
                                   "sim.pmsm.substeps=2",
                                   "sim.pmsm.computational_delay=false"};
  const Config c = Config::load(schema(), "", sets);
  const sim::PmsmSimulation sim = sim::read_pmsm_simulation(c, sim::PmsmScenario::flux_adaptation, true, 1.0);
  CHECK(sim.sampling.sampling_period == 1e-4);
  CHECK(sim.controller.sampling_period == 1e-4);
  CHECK(sim.sampling.substeps == 2);
  CHECK_FALSE(sim.sampling.computational_delay);
  CHECK_FALSE(sim.controller.computational_delay);
  // The schema refuses by the list's rules, with the words validate() uses.
  Config d(schema());
  CHECK_THROWS_WITH(d.set("sim.pmsm.substeps", "10001"),
                    "set: sim.pmsm.substeps = 10001: must be >= 1 and <= 10000");
  CHECK_THROWS_WITH(d.set("sim.pmsm.f_s", "-5000"),
                    Catch::StartsWith("set: sim.pmsm.f_s = -5000: must be > 0"));
  sim::SampledDriveOptions o;
  o.substeps = 10001;
  CHECK(o.validate() == "sim.pmsm.substeps = 10001: must be >= 1 and <= 10000");
  // A rule changed in a copy of the list changes the schema entry and the check together.
  fields::FieldList<sim::SampledDriveOptions> list = sim::detail::sampled_drive_fields();
  REQUIRE(list[1].key == "sim.pmsm.substeps");
  list[1] = list[1].with_rule(">= 1 and <= 100");
  Schema s;
  fields::add_fields(s, list);
  CHECK(s.find("sim.pmsm.substeps")->rule.text() == ">= 1 and <= 100");
  CHECK(s.find("sim.pmsm.f_s")->default_value == Value(5000.0));
  CHECK(s.find("sim.pmsm.substeps")->default_value == Value(std::int64_t{1}));
  o.substeps = 101;
  CHECK(fields::check_fields(list, o, sim::detail::kSampledFieldStyle) ==
        "sim.pmsm.substeps = 101: must be >= 1 and <= 100");
  o.substeps = 100;
  CHECK(fields::check_fields(list, o, sim::detail::kSampledFieldStyle).empty());
}
