#pragma once
// Configuration: a schema of known keys contributed by the modules, and the effective
// configuration = embedded defaults (built from the schema) + an optional TOML file + one-key
// overrides (Config::set; the CLI's --set) (docs/architecture.md, "CLI and output").
//
// A module contributes its keys with one function, e.g. in include/obstab/pmsm/config.hpp:
//
//   void obstab::pmsm::register_config(obstab::io::Schema& schema) {
//     schema.add_double("pmsm.L_d", 0.036, "H", "> 0", "d-axis inductance (Table I)");
//     schema.add_int("pmsm.pole_pairs", 3, "", "> 0", "number of pole pairs");
//     schema.add_enum("pmsm.observer.psi_schedule", "constant", {"constant", "scheduled"},
//                     "k_psi constant as in Fig. 5, or scheduled by (35)");
//     schema.add_check("pmsm.observer.omega_delta_pu < pmsm.observer.omega_psi_pu",
//                      [](const obstab::io::Config& c) -> std::string { ... return ""; });
//   }
//
// and reads its parameter structs back with the typed getters:
//   motor.L_d = config.get_double("pmsm.L_d");
//
// Keys are dotted paths; every component but the last names a TOML table ([pmsm.observer]).
// SI units unless the key ends in _pu, _rpm, _deg, _hz, _db (include/obstab/notation.hpp).
//
// Derived keys: a double key may carry a rule that computes its default from the effective
// configuration (after the file and the overrides), e.g. im.rotor_flux from the motor keys:
//
//   schema.add_derived_double("im.rotor_flux", 0.43338, "Vs", "> 0", "rotor-flux magnitude",
//       {"rated voltage at rated speed and slip", {"im.R_s", "im.R_r", ...},
//        [](const Config& c) { return rated_rotor_flux(read_motor(c)); }});
//
// Unless the user sets the key, Config::get_double returns the rule's value and origin() is
// "derived". Rules may read other derived keys (declared as inputs): they are evaluated in
// dependency order; an input that is not a key, or a cycle, is a schema error (std::logic_error
// when a Config is built). The derived value must satisfy the key's rule (checked by validate()).
// to_toml writes a derived value as a comment line "# key = value  # ...; derived from ...", so that
// a file written by to_toml and edited in its motor keys derives the value again; a value
// given by the user (file or set()) is written as a value.
//
// Errors in user input throw obstab::InputError with one line naming the source (file:line or
// the override), the key, the value and the rule:  "cfg.toml:3: pmsm.L_d = -0.036: must be > 0 (H)".
// Errors in the schema itself (a duplicate key, a malformed rule, a getter of the wrong type)
// are programming errors and throw std::logic_error.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "obstab/error.hpp"

namespace obstab::io {

enum class ValueType { real, integer, boolean, string, choice };

// "double", "integer", "boolean", "string", "enum".
const char* to_string(ValueType type);

// A stored value. Enum values are stored as std::string.
using Value = std::variant<double, std::int64_t, bool, std::string>;

// A numeric rule: comparisons joined by "and", e.g. "> 0", ">= 0 and < 1", "!= 0".
// An empty rule accepts every finite value. Non-finite doubles are always rejected, and so are
// integers outside the range of int (the modules store integer keys as int).
class Rule {
 public:
  Rule() = default;
  // Parses the text; throws std::logic_error when malformed (a schema bug, not user input).
  explicit Rule(const std::string& text);
  // "" when value satisfies the rule, otherwise "must be <text>".
  std::string check(double value) const;
  const std::string& text() const { return text_; }
  bool empty() const { return terms_.empty(); }

 private:
  enum class Op { less, less_equal, greater, greater_equal, not_equal };
  struct Term {
    Op op;
    double bound;
  };
  std::string text_;
  std::vector<Term> terms_;
};

class Config;

// How a derived key computes its value: a one-line rule text (shown in the key list, the Markdown
// table, to_toml and explain()), the keys it reads, and the computation. compute may throw
// obstab::InputError when its inputs are invalid (the message then names the offending input).
struct Derivation {
  std::string rule;                 // e.g. "rated voltage at rated speed and slip: sqrt(2/3) U_N / ..."
  std::vector<std::string> inputs;  // the keys compute reads (derived keys among them come first)
  std::function<double(const Config&)> compute;
};

// One known configuration key.
struct KeySpec {
  std::string key;  // dotted path, e.g. "pmsm.observer.alpha_fo_pu"
  ValueType type = ValueType::real;
  std::optional<Value> default_value;    // empty only for optional keys
  bool optional = false;                 // may be absent (no default); query with Config::has
  std::string unit;                      // e.g. "H", "rad/s", "p.u."; "" when dimensionless
  Rule rule;                             // numeric types only
  std::vector<std::string> choices;      // Enum only
  std::string doc;                       // one line, shown in the key list and in to_toml
  std::optional<Derivation> derivation;  // Double only: the default is computed (default_value
                                         // then holds the embedded defaults' value, for the key list)
  bool derived() const { return derivation.has_value(); }
};

// A cross-key check: returns "" when the configuration is consistent, otherwise the one-line
// reason, e.g. "pmsm.observer.omega_delta_pu = 0.3: must be < pmsm.observer.omega_psi_pu = 0.2".
using ConfigCheck = std::function<std::string(const Config&)>;

// An advisory: returns the one-line warnings (without the "warning: " prefix) about values that
// are accepted but probably not what the user meant (a unit slip, a paper's tuning used on another
// motor). Empty when there is nothing to say. Advisories never reject a configuration.
using ConfigAdvisory = std::function<std::vector<std::string>(const Config&)>;

// How a front end names the configuration's operations in the texts of Schema and Config. The
// defaults are the library's own words; the CLI gives its options ("--set", "--explain",
// "`obstab config --list`", "`obstab config --explain KEY`").
struct Vocabulary {
  // The origin of Config::set values: in origin(), provenance(), source(), to_toml's header and
  // the messages of set(), e.g. "set: pmsm.L_d = -1: must be > 0 (H)".
  std::string set = "set";
  // The subject of Config::explain's errors, e.g. "explain: unknown key 'pmsm.Ld' ...".
  std::string explain = "explain";
  // How the user lists the keys; appended as a hint to unknown-key and table messages when not empty.
  std::string list_keys;
  // How the user explains one key; named by the paper-value advisory when not empty.
  std::string explain_key;
};

class Schema {
 public:
  // The words of the messages and texts (see Vocabulary); set it before building a Config.
  void set_vocabulary(Vocabulary vocabulary) { vocabulary_ = std::move(vocabulary); }
  const Vocabulary& vocabulary() const { return vocabulary_; }

  // Each add_* validates the spec (key syntax, no duplicate, default of the right type that
  // satisfies its own rule) and throws std::logic_error otherwise.
  void add(KeySpec spec);
  void add_double(const std::string& key, double default_value, const std::string& unit,
                  const std::string& rule, const std::string& doc);
  void add_int(const std::string& key, std::int64_t default_value, const std::string& unit,
               const std::string& rule, const std::string& doc);
  void add_bool(const std::string& key, bool default_value, const std::string& doc);
  void add_string(const std::string& key, const std::string& default_value, const std::string& doc);
  void add_enum(const std::string& key, const std::string& default_value,
                const std::vector<std::string>& choices, const std::string& doc);
  // A double key with no default: absent unless the file or set() gives it.
  void add_optional_double(const std::string& key, const std::string& unit, const std::string& rule,
                           const std::string& doc);
  // A derived double key (see the file comment). default_value is the value the rule gives for the
  // embedded defaults (shown in the key list; tests compare it with the rule's value).
  void add_derived_double(const std::string& key, double default_value, const std::string& unit,
                          const std::string& rule, const std::string& doc, Derivation derivation);
  // Keys that exclude each other: `key` must not be given (file or set()) together with any of
  // `alternatives`; validate() rejects it and to_toml writes `key` as a comment when an alternative
  // is set. why: the rule in words, e.g. "give either im.L_sigma or im.L_s and im.L_r".
  void add_exclusion(const std::string& key, const std::vector<std::string>& alternatives,
                     const std::string& why);
  // Where the embedded default of the keys under `prefix` comes from ("paper 002 Table I",
  // "assumed: not in paper 002"); the longest matching prefix (or the key itself) wins.
  void set_default_source(const std::string& prefix, const std::string& source);
  std::string default_source(const std::string& key) const;  // "" when none was set
  // A motor family for the paper-value advisory: when any of motor_keys differs from its embedded
  // default (the paper's motor), one warning lists the keys marked with mark_paper_value for this
  // family that still have their embedded default (a paper's tuning in absolute units, an assumed
  // value) and are in use (Config::set_keys_in_use). paper: e.g. "paper 002".
  void add_motor_family(const std::string& family, const std::string& paper,
                        const std::vector<std::string>& motor_keys);
  // `used` (optional): the value matters only when it returns true (e.g. an observer method).
  void mark_paper_value(const std::string& family, const std::string& key,
                        std::function<bool(const Config&)> used = {});
  const std::vector<std::string>& motor_keys(const std::string& family) const;  // {} if unknown

  // Cross-key checks run by Config::validate() (and so by Config::load) in registration order.
  void add_check(const std::string& name, ConfigCheck check);
  // Advisories run by Config::advisories() in registration order (after validate() passed).
  void add_advisory(const std::string& name, ConfigAdvisory advisory);

  const KeySpec* find(const std::string& key) const;  // nullptr when unknown
  // The derived keys in evaluation order (inputs before the keys that read them). Throws
  // std::logic_error for an input that is not a key or a cycle among derived keys.
  std::vector<const KeySpec*> derivation_order() const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  const std::vector<std::pair<std::string, ConfigCheck>>& checks() const { return checks_; }
  const std::vector<std::pair<std::string, ConfigAdvisory>>& advisories() const { return advisories_; }
  // True when key names a table of the schema ("pmsm", "pmsm.observer").
  bool is_table(const std::string& key) const;
  // The known key closest to `key` (edit distance), for "did you mean" hints; "" if none close.
  std::string suggest(const std::string& key) const;

  // The embedded defaults as TOML (every non-optional key with its default, commented).
  std::string defaults_toml() const;
  // A Markdown table of all keys: key | type | default | unit | rule | description.
  std::string markdown() const;

 private:
  std::vector<KeySpec> keys_;
  std::map<std::string, std::size_t> index_;
  std::vector<std::pair<std::string, ConfigCheck>> checks_;
  std::vector<std::pair<std::string, ConfigAdvisory>> advisories_;
  struct Exclusion {
    std::string key;
    std::vector<std::string> alternatives;
    std::string why;
  };
  std::vector<Exclusion> exclusions_;
  std::vector<std::pair<std::string, std::string>> default_sources_;
  struct PaperValue {
    std::string key;
    std::function<bool(const Config&)> used;
  };
  struct Family {
    std::string paper;
    std::vector<std::string> motor_keys;
    std::vector<PaperValue> paper_values;
  };
  std::map<std::string, Family> families_;
  Vocabulary vocabulary_;
  friend class Config;
};

class Config {
 public:
  // The embedded defaults of `schema`. The schema must outlive the Config.
  explicit Config(const Schema& schema);

  // The usual sequence: defaults, then config_file (skipped when empty), then each "key=value"
  // of sets in order, then validate(). Throws InputError.
  static Config load(const Schema& schema, const std::string& config_file,
                     const std::vector<std::string>& sets);

  // Merges a TOML file over the current values. Throws InputError naming the file for a missing,
  // unreadable, empty or binary file, a TOML syntax error (file:line), an unknown key, a wrong
  // type or a value that breaks its rule.
  void merge_file(const std::string& path);
  // Same for TOML text; source_name is used in messages ("<string>" if empty).
  void merge_toml(const std::string& text, const std::string& source_name);
  // Applies one "key.path=value" override (origin: the schema's Vocabulary::set). The value is parsed
  // according to the key's type: doubles as C numbers (1e-3, .5), integers in decimal, booleans as
  // true/false, strings and enums as the raw text (optionally quoted). Throws InputError.
  void set(const std::string& assignment);
  void set(const std::string& key, const std::string& value_text);
  // Runs the schema's cross-key checks; throws InputError with the first failure.
  void validate() const;
  // The warnings of the schema's advisories, in registration order (each one line).
  std::vector<std::string> advisories() const;
  // The keys the caller's computation uses: the paper-value advisory (add_motor_family) lists only
  // the paper values for which in_use(key) is true (all of them until this is called), so that a
  // command that does not use a value is not warned about it.
  void set_keys_in_use(std::function<bool(const std::string& key)> in_use) { in_use_ = std::move(in_use); }

  bool has(const std::string& key) const;  // false for unknown keys and absent optional keys
  // Typed getters; std::logic_error for an unknown key, a type mismatch or an absent optional key.
  double get_double(const std::string& key) const;
  std::int64_t get_int(const std::string& key) const;
  bool get_bool(const std::string& key) const;
  const std::string& get_string(const std::string& key) const;      // String and Enum keys
  std::optional<double> find_double(const std::string& key) const;  // for optional keys

  // Where the key's value came from: "default", "derived", "cfg.toml:3" or Vocabulary::set ("set").
  std::string origin(const std::string& key) const;
  // True when the file or set() gave the key (origin neither "default", "derived" nor "unset").
  bool user_set(const std::string& key) const;
  // Provenance in words: "embedded default (paper 002 Table I)", "derived from im.R_s, ...: <rule>",
  // "cfg.toml:3", "set".
  std::string provenance(const std::string& key) const;
  // Key, value, unit, origin, rule and the inputs with their values
  // and origins (several lines). Throws InputError for an unknown key ("did you mean").
  std::string explain(const std::string& key) const;
  // A one-line description of the sources: "embedded defaults + cfg.toml + 2 set".
  std::string source() const;
  // The effective configuration as TOML; merging it over the defaults gives this Config back.
  std::string to_toml() const;

  const Schema& schema() const { return *schema_; }

 private:
  struct Entry {
    Value value;
    std::string origin;
  };
  void assign(const KeySpec& spec, Value value, const std::string& origin, const std::string& shown_value);
  // Recomputes the derived keys the user did not set, in dependency order.
  void derive();
  std::string inputs_text(const KeySpec& spec) const;
  const KeySpec& spec_or_throw(const std::string& key) const;
  const Entry& entry_or_throw(const std::string& key, ValueType expected) const;

  friend class Schema;  // the paper-value advisory compares values with the defaults
  const Schema* schema_;
  std::map<std::string, Entry> values_;
  std::map<std::string, std::string> derive_errors_;  // derived keys whose inputs were invalid
  std::vector<std::string> files_;
  int set_count_ = 0;
  std::function<bool(const std::string&)> in_use_;  // empty: every key is in use
};

// Formats a value the way to_toml and the error messages do: doubles in the shortest form that
// reads back exactly (always with a '.' or exponent), strings quoted.
std::string format_value(const Value& value);

// The choice closest to `text`, for "did you mean" hints; "" when none is close. Close: an edit
// distance (insertions, deletions, substitutions) of at most max(2, text.size() / 4), counting the
// right name in another table ("pmsm.alpha_fo_pu" for "pmsm.observer.alpha_fo_pu") as 1 and an
// abbreviation of at least 4 characters ("analysis.boundary_tol") as 2; the first of equally close
// choices wins. Used for configuration keys, enum values and the CLI's choice options.
std::string closest_match(const std::string& text, const std::vector<std::string>& choices);

}  // namespace obstab::io
