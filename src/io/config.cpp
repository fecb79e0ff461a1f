#include "obstab/io/config.hpp"
#include "obstab/io/file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "toml_guard.hpp"

namespace obstab::io {
namespace {

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

// Keeps a message on one line and of reasonable length (a value shown from a binary file or a
// long string must not flood the terminal).
std::string one_line(std::string s, std::size_t max_length = 80) {
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  if (s.size() > max_length) s = s.substr(0, max_length) + "...";
  return s;
}

bool valid_key_syntax(const std::string& key) {
  if (key.empty() || key.front() == '.' || key.back() == '.') return false;
  char previous = '\0';
  for (char c : key) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.';
    if (!ok || (c == '.' && previous == '.')) return false;
    previous = c;
  }
  return true;
}

std::string table_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? std::string() : key.substr(0, dot);
}

std::string leaf_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string quote_toml(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          out += fmt::format("\\u{:04X}", static_cast<unsigned>(c));
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

std::string choices_text(const std::vector<std::string>& choices) {
  std::string out;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) out += i + 1 == choices.size() ? " or " : ", ";
    out += quote_toml(choices[i]);
  }
  return out;
}

std::string type_rule(ValueType type) {
  switch (type) {
    case ValueType::real:
      return "must be a number";
    case ValueType::integer:
      return "must be an integer";
    case ValueType::boolean:
      return "must be true or false";
    case ValueType::string:
      return "must be a string";
    case ValueType::choice:
      return "must be a string";
  }
  return "has the wrong type";
}

std::string unit_suffix(const KeySpec& spec) {
  return spec.unit.empty() ? std::string() : " (" + spec.unit + ")";
}

// "<origin>: <key> = <shown>: <reason> (<unit>)"; the origin is omitted for defaults.
std::string value_error(const std::string& origin, const KeySpec& spec, const std::string& shown,
                        const std::string& reason) {
  std::string prefix = origin.empty() || origin == "default" ? std::string() : origin + ": ";
  return one_line(prefix + spec.key + " = " + one_line(shown, 60) + ": " + reason + unit_suffix(spec), 400);
}

std::string unknown_key_message(const Schema& schema, const std::string& origin, const std::string& key) {
  std::string message = origin + ": unknown key '" + one_line(key, 60) + "'";
  const std::string hint = schema.suggest(key);
  if (!hint.empty()) message += " (did you mean '" + hint + "'?)";
  const std::string& list = schema.vocabulary().list_keys;
  if (!list.empty()) message += "; " + list + " shows the known keys";
  return message;
}

std::string show_node(const toml::node& node) {
  std::ostringstream os;
  if (const auto* table = node.as_table()) {
    (void)table;
    return "{table}";
  }
  if (const auto* array = node.as_array()) {
    os << *array;
  } else if (const auto* s = node.as_string()) {
    return quote_toml(s->get());
  } else if (const auto* d = node.as_floating_point()) {
    return format_value(Value{d->get()});
  } else if (const auto* i = node.as_integer()) {
    return std::to_string(i->get());
  } else if (const auto* b = node.as_boolean()) {
    return b->get() ? "true" : "false";
  } else {
    node.visit([&os](const auto& n) { os << n; });
  }
  return os.str();
}

// "<rule> (from a, b, c)"
std::string derived_text(const KeySpec& spec) {
  if (!spec.derivation) return "";
  std::string inputs;
  for (const std::string& k : spec.derivation->inputs) inputs += (inputs.empty() ? "" : ", ") + k;
  return spec.derivation->rule + " (from " + inputs + ")";
}

}  // namespace

const char* to_string(ValueType type) {
  switch (type) {
    case ValueType::real:
      return "double";
    case ValueType::integer:
      return "integer";
    case ValueType::boolean:
      return "boolean";
    case ValueType::string:
      return "string";
    case ValueType::choice:
      return "enum";
  }
  return "?";
}

std::string format_value(const Value& value) {
  if (const auto* d = std::get_if<double>(&value)) {
    if (std::isnan(*d)) return "nan";
    if (std::isinf(*d)) return *d > 0 ? "inf" : "-inf";
    std::string s = fmt::format("{}", *d);
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  }
  if (const auto* i = std::get_if<std::int64_t>(&value)) return std::to_string(*i);
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  return quote_toml(std::get<std::string>(value));
}

// ---------------------------------------------------------------------------------------- Rule

Rule::Rule(const std::string& text) : text_(trim(text)) {
  if (text_.empty()) return;
  std::size_t start = 0;
  while (start <= text_.size()) {
    std::size_t end = text_.find(" and ", start);
    const std::string term =
        trim(text_.substr(start, end == std::string::npos ? std::string::npos : end - start));
    Op op{};
    std::size_t op_length = 1;
    if (term.rfind(">=", 0) == 0) {
      op = Op::greater_equal, op_length = 2;
    } else if (term.rfind("<=", 0) == 0) {
      op = Op::less_equal, op_length = 2;
    } else if (term.rfind("!=", 0) == 0) {
      op = Op::not_equal, op_length = 2;
    } else if (term.rfind('>', 0) == 0) {
      op = Op::greater;
    } else if (term.rfind('<', 0) == 0) {
      op = Op::less;
    } else {
      throw std::logic_error("obstab::io::Rule: malformed rule '" + text_ + "'");
    }
    const std::string number = trim(term.substr(op_length));
    char* parse_end = nullptr;
    const double bound = std::strtod(number.c_str(), &parse_end);
    if (number.empty() || parse_end != number.c_str() + number.size() || !std::isfinite(bound)) {
      throw std::logic_error("obstab::io::Rule: malformed bound in rule '" + text_ + "'");
    }
    terms_.push_back({op, bound});
    if (end == std::string::npos) break;
    start = end + 5;
  }
}

std::string Rule::check(double value) const {
  for (const Term& t : terms_) {
    bool ok = true;
    switch (t.op) {
      case Op::less:
        ok = value < t.bound;
        break;
      case Op::less_equal:
        ok = value <= t.bound;
        break;
      case Op::greater:
        ok = value > t.bound;
        break;
      case Op::greater_equal:
        ok = value >= t.bound;
        break;
      case Op::not_equal:
        ok = value != t.bound;
        break;
    }
    if (!ok) return "must be " + text_;
  }
  return "";
}

// -------------------------------------------------------------------------------------- Schema

void Schema::add(KeySpec spec) {
  const auto fail = [&spec](const std::string& why) {
    throw std::logic_error("obstab::io::Schema: key '" + spec.key + "': " + why);
  };
  if (!valid_key_syntax(spec.key)) fail("not a dotted path of [A-Za-z0-9_] names");
  if (index_.count(spec.key)) fail("registered twice");
  if (is_table(spec.key)) fail("already a table of other keys");
  for (std::string t = table_of(spec.key); !t.empty(); t = table_of(t)) {
    if (index_.count(t)) fail("its table '" + t + "' is already a key");
  }
  if (spec.type == ValueType::choice && spec.choices.empty()) fail("enum without choices");
  if (spec.derivation) {
    if (spec.type != ValueType::real) fail("a derivation on a non-double key");
    if (spec.optional) fail("an optional key cannot be derived");
    if (!spec.derivation->compute) fail("a derivation without a computation");
    if (trim(spec.derivation->rule).empty()) fail("a derivation without a rule text");
    if (spec.derivation->rule.find('\n') != std::string::npos) fail("a rule text of more than one line");
    for (const std::string& input : spec.derivation->inputs) {
      if (input == spec.key) fail("derived from itself");
    }
  }
  if (!spec.rule.empty() && spec.type != ValueType::real && spec.type != ValueType::integer) {
    fail("a numeric rule on a non-numeric key");
  }
  if (spec.optional) {
    if (spec.default_value) fail("optional keys have no default");
  } else {
    if (!spec.default_value) fail("no default value");
    const Value& v = *spec.default_value;
    bool type_ok = false;
    switch (spec.type) {
      case ValueType::real:
        type_ok = std::holds_alternative<double>(v);
        if (type_ok && !std::isfinite(std::get<double>(v))) fail("non-finite default");
        if (type_ok && !spec.rule.check(std::get<double>(v)).empty()) fail("default breaks its rule");
        break;
      case ValueType::integer:
        type_ok = std::holds_alternative<std::int64_t>(v);
        if (type_ok && !spec.rule.check(static_cast<double>(std::get<std::int64_t>(v))).empty()) {
          fail("default breaks its rule");
        }
        break;
      case ValueType::boolean:
        type_ok = std::holds_alternative<bool>(v);
        break;
      case ValueType::string:
        type_ok = std::holds_alternative<std::string>(v);
        break;
      case ValueType::choice:
        type_ok = std::holds_alternative<std::string>(v);
        if (type_ok && std::find(spec.choices.begin(), spec.choices.end(), std::get<std::string>(v)) ==
                           spec.choices.end()) {
          fail("default is not one of its choices");
        }
        break;
    }
    if (!type_ok) fail("default value of the wrong type");
  }
  index_[spec.key] = keys_.size();
  keys_.push_back(std::move(spec));
}

void Schema::add_double(const std::string& key, double default_value, const std::string& unit,
                        const std::string& rule, const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::real, s.default_value = Value{default_value};
  s.unit = unit, s.rule = Rule(rule), s.doc = doc;
  add(std::move(s));
}

void Schema::add_int(const std::string& key, std::int64_t default_value, const std::string& unit,
                     const std::string& rule, const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::integer, s.default_value = Value{default_value};
  s.unit = unit, s.rule = Rule(rule), s.doc = doc;
  add(std::move(s));
}

void Schema::add_bool(const std::string& key, bool default_value, const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::boolean, s.default_value = Value{default_value}, s.doc = doc;
  add(std::move(s));
}

void Schema::add_string(const std::string& key, const std::string& default_value, const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::string, s.default_value = Value{default_value}, s.doc = doc;
  add(std::move(s));
}

void Schema::add_enum(const std::string& key, const std::string& default_value,
                      const std::vector<std::string>& choices, const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::choice, s.default_value = Value{default_value};
  s.choices = choices, s.doc = doc;
  add(std::move(s));
}

void Schema::add_optional_double(const std::string& key, const std::string& unit, const std::string& rule,
                                 const std::string& doc) {
  KeySpec s;
  s.key = key, s.type = ValueType::real, s.optional = true;
  s.unit = unit, s.rule = Rule(rule), s.doc = doc;
  add(std::move(s));
}

void Schema::add_derived_double(const std::string& key, double default_value, const std::string& unit,
                                const std::string& rule, const std::string& doc, Derivation derivation) {
  KeySpec s;
  s.key = key, s.type = ValueType::real, s.default_value = Value{default_value};
  s.unit = unit, s.rule = Rule(rule), s.doc = doc, s.derivation = std::move(derivation);
  add(std::move(s));
}

void Schema::add_exclusion(const std::string& key, const std::vector<std::string>& alternatives,
                           const std::string& why) {
  if (!find(key)) throw std::logic_error("obstab::io::Schema: exclusion of unknown key '" + key + "'");
  for (const std::string& a : alternatives) {
    if (!find(a)) throw std::logic_error("obstab::io::Schema: exclusion with unknown key '" + a + "'");
  }
  exclusions_.push_back({key, alternatives, why});
}

void Schema::set_default_source(const std::string& prefix, const std::string& source) {
  for (auto& [p, s] : default_sources_) {
    if (p == prefix) {
      s = source;
      return;
    }
  }
  default_sources_.emplace_back(prefix, source);
}

std::string Schema::default_source(const std::string& key) const {
  std::string best, source;
  for (const auto& [prefix, text] : default_sources_) {
    const bool matches = key == prefix || (key.rfind(prefix, 0) == 0 && !prefix.empty() &&
                                           (prefix.back() == '.' || key[prefix.size()] == '.'));
    if (matches && prefix.size() >= best.size()) best = prefix, source = text;
  }
  return source;
}

void Schema::add_motor_family(const std::string& family, const std::string& paper,
                              const std::vector<std::string>& motor_keys) {
  if (families_.count(family)) {
    throw std::logic_error("obstab::io::Schema: motor family '" + family + "' registered twice");
  }
  for (const std::string& k : motor_keys) {
    if (!find(k))
      throw std::logic_error("obstab::io::Schema: motor family '" + family + "': unknown key '" + k + "'");
  }
  families_[family] = Family{paper, motor_keys, {}};
  add_advisory("paper values of " + family, [family](const Config& c) -> std::vector<std::string> {
    const Family& f = c.schema().families_.at(family);
    std::vector<std::string> changed;
    for (const std::string& k : f.motor_keys) {
      const KeySpec& spec = *c.schema().find(k);
      const bool differs =
          spec.optional ? c.has(k) : c.has(k) && c.values_.at(k).value != *spec.default_value;
      if (differs) changed.push_back(k);
    }
    if (changed.empty()) return {};
    std::string kept;
    for (const PaperValue& p : f.paper_values) {
      if (!c.schema().find(p.key) || c.origin(p.key) != "default") continue;
      if (p.used && !p.used(c)) continue;
      if (c.in_use_ && !c.in_use_(p.key)) continue;
      kept += (kept.empty() ? "" : ", ") + p.key + " = " + format_value(c.values_.at(p.key).value);
    }
    if (kept.empty()) return {};
    std::string motor;
    for (std::size_t i = 0; i < changed.size() && i < 3; ++i) motor += (i ? ", " : "") + changed[i];
    if (changed.size() > 3) motor += fmt::format(" and {} more", changed.size() - 3);
    const std::string& explain = c.schema().vocabulary().explain_key;
    return {"the " + family + " motor is not " + f.paper + "'s (" + motor + ") but these values are " +
            f.paper + "'s tuning or assumptions, not derived from the motor: " + kept +
            "; set them for this drive" + (explain.empty() ? std::string() : " (" + explain + ")")};
  });
}

void Schema::mark_paper_value(const std::string& family, const std::string& key,
                              std::function<bool(const Config&)> used) {
  const auto it = families_.find(family);
  if (it == families_.end())
    throw std::logic_error("obstab::io::Schema: unknown motor family '" + family + "'");
  const KeySpec* spec = find(key);
  if (!spec) throw std::logic_error("obstab::io::Schema: paper value of unknown key '" + key + "'");
  if (spec->derived())
    throw std::logic_error("obstab::io::Schema: key '" + key + "' is derived, not a paper value");
  it->second.paper_values.push_back({key, std::move(used)});
}

const std::vector<std::string>& Schema::motor_keys(const std::string& family) const {
  static const std::vector<std::string> none;
  const auto it = families_.find(family);
  return it == families_.end() ? none : it->second.motor_keys;
}

std::vector<const KeySpec*> Schema::derivation_order() const {
  std::vector<const KeySpec*> order;
  std::map<std::string, int> state;  // 1 = on the current path, 2 = done
  std::vector<std::string> path;
  const std::function<void(const KeySpec&)> visit = [&](const KeySpec& spec) {
    int& st = state[spec.key];
    if (st == 2) return;
    if (st == 1) {
      std::string cycle;
      for (auto it = std::find(path.begin(), path.end(), spec.key); it != path.end(); ++it)
        cycle += *it + " -> ";
      throw std::logic_error("obstab::io::Schema: derived keys form a cycle: " + cycle + spec.key);
    }
    st = 1;
    path.push_back(spec.key);
    for (const std::string& input : spec.derivation->inputs) {
      const KeySpec* in = find(input);
      if (!in) {
        throw std::logic_error("obstab::io::Schema: derived key '" + spec.key + "': unknown input '" + input +
                               "'");
      }
      if (in->derived()) visit(*in);
    }
    path.pop_back();
    state[spec.key] = 2;
    order.push_back(&spec);
  };
  for (const KeySpec& s : keys_) {
    if (s.derived()) visit(s);
  }
  return order;
}

void Schema::add_check(const std::string& name, ConfigCheck check) {
  if (!check) throw std::logic_error("obstab::io::Schema: empty check '" + name + "'");
  checks_.emplace_back(name, std::move(check));
}

void Schema::add_advisory(const std::string& name, ConfigAdvisory advisory) {
  if (!advisory) throw std::logic_error("obstab::io::Schema: empty advisory '" + name + "'");
  advisories_.emplace_back(name, std::move(advisory));
}

const KeySpec* Schema::find(const std::string& key) const {
  const auto it = index_.find(key);
  return it == index_.end() ? nullptr : &keys_[it->second];
}

bool Schema::is_table(const std::string& key) const {
  const std::string prefix = key + ".";
  return std::any_of(keys_.begin(), keys_.end(),
                     [&prefix](const KeySpec& s) { return s.key.rfind(prefix, 0) == 0; });
}

std::string Schema::suggest(const std::string& key) const {
  std::vector<std::string> keys;
  keys.reserve(keys_.size());
  for (const KeySpec& s : keys_) keys.push_back(s.key);
  return closest_match(key, keys);
}

std::string closest_match(const std::string& text, const std::vector<std::string>& choices) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, text.size() / 4) + 1;
  for (const std::string& choice : choices) {
    std::size_t d = edit_distance(text, choice);
    // The right name in the wrong table ("pmsm.alpha_fo_pu" for "pmsm.observer.alpha_fo_pu").
    if (leaf_of(choice) == leaf_of(text) && d > 1) d = 1;
    // An abbreviation ("analysis.boundary_tol" for "analysis.boundary_tolerance").
    if (text.size() >= 4 && choice.rfind(text, 0) == 0 && d > 2) d = 2;
    if (d < best_distance) best_distance = d, best = choice;
  }
  return best;
}

std::string Schema::defaults_toml() const { return Config(*this).to_toml(); }

std::string Schema::markdown() const {
  std::string out = "| key | type | default | unit | rule | description |\n|---|---|---|---|---|---|\n";
  for (const KeySpec& s : keys_) {
    std::string type = to_string(s.type);
    std::string rule = s.rule.text();
    if (s.type == ValueType::choice) rule = "one of " + choices_text(s.choices);
    const std::string def = s.default_value ? format_value(*s.default_value) : "(unset)";
    const auto cell = [](std::string text) {  // a '|' would end the Markdown cell
      for (std::size_t p = text.find('|'); p != std::string::npos; p = text.find('|', p + 2)) {
        text.replace(p, 1, "\\|");
      }
      return text;
    };
    std::string doc = s.doc;
    if (s.derived()) doc += "; derived unless set: " + derived_text(s);
    const std::string source = default_source(s.key);
    if (!s.derived() && !source.empty()) doc += "; default: " + source;
    out += fmt::format("| `{}` | {} | `{}` | {} | {} | {} |\n", s.key, type, def, cell(s.unit), cell(rule),
                       cell(doc));
  }
  return out;
}

// -------------------------------------------------------------------------------------- Config

Config::Config(const Schema& schema) : schema_(&schema) {
  for (const KeySpec& s : schema.keys()) {
    if (s.default_value) values_[s.key] = Entry{*s.default_value, s.derived() ? "derived" : "default"};
  }
  derive();
}

void Config::derive() {
  derive_errors_.clear();
  for (const KeySpec* spec : schema_->derivation_order()) {
    Entry& entry = values_.at(spec->key);
    if (entry.origin != "derived") continue;  // the user's value
    try {
      entry.value = Value{spec->derivation->compute(*this)};
    } catch (const InputError& e) {
      entry.value = Value{std::nan("")};
      derive_errors_[spec->key] = e.what();
    }
  }
}

std::string Config::inputs_text(const KeySpec& spec) const {
  std::string out;
  for (const std::string& k : spec.derivation->inputs) {
    const auto it = values_.find(k);
    std::string shown = it == values_.end() ? std::string("(unset)") : format_value(it->second.value);
    out += (out.empty() ? "" : ", ") + k + " = " + shown;
  }
  return out;
}

Config Config::load(const Schema& schema, const std::string& config_file,
                    const std::vector<std::string>& sets) {
  Config config(schema);
  if (!config_file.empty()) config.merge_file(config_file);
  for (const std::string& s : sets) config.set(s);
  config.validate();
  return config;
}

namespace {
// Largest configuration file read (bytes): far above any real configuration, and a bound on the
// memory a mistaken configuration file (a log file, a disk image) can take.
constexpr std::size_t kMaxConfigFileBytes = 16u * 1024u * 1024u;
}  // namespace

void Config::merge_file(const std::string& path) {
  const std::string text = read_capped_regular_file(path, kMaxConfigFileBytes, "io::Config::merge_file::path",
                                                    "configuration file");
  merge_toml(text, path);
  files_.push_back(path);
}

void Config::merge_toml(const std::string& text, const std::string& source_name) {
  const std::string source = source_name.empty() ? std::string("<string>") : source_name;
  if (text.find('\0') != std::string::npos) {
    throw InputError(source + ": not a TOML file (contains NUL bytes; binary file?)");
  }
  if (trim(text).empty()) {
    throw InputError(source + ": empty configuration file (expected TOML such as [pmsm] L_d = 0.036)");
  }
  detail::require_shallow_toml(text, source);
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(one_line(fmt::format("{}:{}: invalid TOML: {}", source, e.source().begin.line,
                                          std::string(e.description())),
                              400));
  }

  const std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& table,
                                                                               const std::string& prefix) {
    for (const auto& [k, node] : table) {
      const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      const std::string where = fmt::format("{}:{}", source, node.source().begin.line);
      const KeySpec* spec = schema_->find(key);
      if (const auto* sub = node.as_table()) {
        if (spec) {
          throw InputError(value_error(where, *spec, "{table}", type_rule(spec->type)));
        }
        if (!schema_->is_table(key)) throw InputError(unknown_key_message(*schema_, where, key));
        walk(*sub, key);
        continue;
      }
      if (!spec) {
        if (schema_->is_table(key)) {
          throw InputError(where + ": " + key + " = " + one_line(show_node(node), 60) +
                           ": must be a table ([" + key + "])");
        }
        throw InputError(unknown_key_message(*schema_, where, key));
      }
      const std::string shown = show_node(node);
      std::optional<Value> value;
      switch (spec->type) {
        case ValueType::real:
          if (const auto* d = node.as_floating_point()) value = Value{d->get()};
          if (const auto* i = node.as_integer()) value = Value{static_cast<double>(i->get())};
          break;
        case ValueType::integer:
          if (const auto* i = node.as_integer()) value = Value{static_cast<std::int64_t>(i->get())};
          break;
        case ValueType::boolean:
          if (const auto* b = node.as_boolean()) value = Value{b->get()};
          break;
        case ValueType::string:
        case ValueType::choice:
          if (const auto* s = node.as_string()) value = Value{s->get()};
          break;
      }
      if (!value) throw InputError(value_error(where, *spec, shown, type_rule(spec->type)));
      assign(*spec, std::move(*value), where, shown);
    }
  };
  walk(root, "");
  derive();
}

void Config::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || trim(assignment.substr(0, eq)).empty()) {
    const std::string& label = schema_->vocabulary().set;
    throw InputError(label + " " + one_line(assignment, 60) + ": expected key=value, e.g. " + label +
                     " pmsm.L_d=0.036");
  }
  set(trim(assignment.substr(0, eq)), trim(assignment.substr(eq + 1)));
}

void Config::set(const std::string& key, const std::string& value_text) {
  const std::string& origin = schema_->vocabulary().set;
  const KeySpec* spec = schema_->find(key);
  if (!spec) {
    if (schema_->is_table(key)) {
      throw InputError(origin + " " + key + ": is a table, not a key; set one of its keys, e.g. " + key +
                       ".<name>=<value>");
    }
    throw InputError(unknown_key_message(*schema_, origin, key));
  }
  const std::string text = value_text;
  const std::string shown = text.empty() ? "\"\"" : text;
  std::optional<Value> value;
  switch (spec->type) {
    case ValueType::real: {
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(text.c_str(), &end);
      // Decimal only, as in a TOML file: strtod's hexadecimal forms (0x10, 0x1p3) are refused.
      const bool hexadecimal = text.find_first_of("xXpP") != std::string::npos;
      if (!text.empty() && !hexadecimal && end == text.c_str() + text.size()) value = Value{d};
      break;
    }
    case ValueType::integer: {
      char* end = nullptr;
      errno = 0;
      const long long i = std::strtoll(text.c_str(), &end, 10);
      if (!text.empty() && end == text.c_str() + text.size()) {
        if (errno == ERANGE) {
          throw InputError(value_error(origin, *spec, shown, "must be a 64-bit integer"));
        }
        value = Value{static_cast<std::int64_t>(i)};
      }
      break;
    }
    case ValueType::boolean:
      if (text == "true") value = Value{true};
      if (text == "false") value = Value{false};
      break;
    case ValueType::string:
    case ValueType::choice: {
      std::string s = text;
      if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) {
        s = s.substr(1, s.size() - 2);
      }
      value = Value{s};
      break;
    }
  }
  if (!value) throw InputError(value_error(origin, *spec, shown, type_rule(spec->type)));
  assign(*spec, std::move(*value), origin, shown);
  ++set_count_;
  derive();
}

void Config::assign(const KeySpec& spec, Value value, const std::string& origin,
                    const std::string& shown_value) {
  std::string reason;
  if (const auto* d = std::get_if<double>(&value)) {
    reason = std::isfinite(*d) ? spec.rule.check(*d) : "must be finite";
  } else if (const auto* i = std::get_if<std::int64_t>(&value)) {
    // Integer keys fit an int: the modules store them as int (pole counts, grid sizes).
    if (*i > std::numeric_limits<int>::max() || *i < std::numeric_limits<int>::min()) {
      reason = fmt::format("must be between {} and {}", std::numeric_limits<int>::min(),
                           std::numeric_limits<int>::max());
    } else {
      reason = spec.rule.check(static_cast<double>(*i));
    }
  } else if (spec.type == ValueType::choice) {
    const auto& s = std::get<std::string>(value);
    if (std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
      reason = "must be one of " + choices_text(spec.choices);
      const std::string hint = closest_match(s, spec.choices);
      if (!hint.empty()) reason += " (did you mean \"" + hint + "\"?)";
    }
  }
  if (!reason.empty()) throw InputError(value_error(origin, spec, shown_value, reason));
  values_[spec.key] = Entry{std::move(value), origin};
}

void Config::validate() const {
  for (const Schema::Exclusion& x : schema_->exclusions_) {
    if (!user_set(x.key)) continue;
    for (const std::string& a : x.alternatives) {
      if (!user_set(a)) continue;
      throw InputError(one_line(origin(x.key) + ": " + x.key + " = " + format_value(values_.at(x.key).value) +
                                    ": " + x.why + ", not both (" + a + " is given by " + origin(a) + ")",
                                400));
    }
  }
  // Derived values break their key's rule: name the rule and its inputs. (A derivation whose
  // inputs are invalid is left to the checks, which name the input.)
  for (const KeySpec* spec : schema_->derivation_order()) {
    const Entry& entry = values_.at(spec->key);
    if (entry.origin != "derived" || derive_errors_.count(spec->key)) continue;
    const double v = std::get<double>(entry.value);
    const std::string reason = std::isfinite(v) ? spec->rule.check(v) : "must be finite";
    if (reason.empty()) continue;
    // The keys the user set that reach this one only through other derived keys (im.U_N through
    // im.rotor_flux): named first, as the inputs listed below do not show them.
    std::string indirect;
    std::vector<const KeySpec*> todo;
    std::set<std::string> seen(spec->derivation->inputs.begin(), spec->derivation->inputs.end());
    for (const std::string& in : spec->derivation->inputs) {
      const KeySpec* s = schema_->find(in);
      if (s != nullptr && s->derived() && origin(in) == "derived") todo.push_back(s);
    }
    while (!todo.empty()) {
      const KeySpec* s = todo.back();
      todo.pop_back();
      for (const std::string& in : s->derivation->inputs) {
        if (!seen.insert(in).second) continue;
        const KeySpec* t = schema_->find(in);
        if (t == nullptr) continue;
        if (user_set(in))
          indirect += (indirect.empty() ? "" : ", ") + in + " = " + format_value(values_.at(in).value);
        else if (t->derived() && origin(in) == "derived")
          todo.push_back(t);
      }
    }
    if (!indirect.empty()) indirect = " (from " + indirect + ")";
    throw InputError(one_line(spec->key + " = " + format_value(entry.value) + indirect + ": " + reason +
                                  unit_suffix(*spec) + "; derived by \"" + spec->derivation->rule +
                                  "\" from " + inputs_text(*spec) + "; set " + spec->key +
                                  " or correct those keys",
                              600));
  }
  for (const auto& [name, check] : schema_->checks()) {
    const std::string message = check(*this);
    if (!message.empty()) throw InputError(one_line(message, 400));
  }
  for (const KeySpec* spec : schema_->derivation_order()) {  // the first in order is the cause
    const auto failed = derive_errors_.find(spec->key);
    if (failed != derive_errors_.end()) {
      throw InputError(one_line(spec->key + ": cannot be derived: " + failed->second, 400));
    }
  }
}

std::vector<std::string> Config::advisories() const {
  std::vector<std::string> out;
  for (const auto& [name, advisory] : schema_->advisories()) {
    for (std::string& message : advisory(*this)) {
      if (!message.empty()) out.push_back(one_line(std::move(message), 400));
    }
  }
  return out;
}

const KeySpec& Config::spec_or_throw(const std::string& key) const {
  const KeySpec* spec = schema_->find(key);
  if (!spec) throw std::logic_error("obstab::io::Config: unknown key '" + key + "'");
  return *spec;
}

const Config::Entry& Config::entry_or_throw(const std::string& key, ValueType expected) const {
  const KeySpec& spec = spec_or_throw(key);
  const bool compatible =
      spec.type == expected || (expected == ValueType::string && spec.type == ValueType::choice);
  if (!compatible) {
    throw std::logic_error("obstab::io::Config: key '" + key + "' is a " + to_string(spec.type) +
                           ", read as a " + to_string(expected));
  }
  const auto it = values_.find(key);
  if (it == values_.end()) {
    throw std::logic_error("obstab::io::Config: optional key '" + key + "' is unset (check has() first)");
  }
  const auto failed = derive_errors_.find(key);
  if (failed != derive_errors_.end()) throw InputError(failed->second);
  return it->second;
}

bool Config::has(const std::string& key) const { return values_.count(key) > 0; }

double Config::get_double(const std::string& key) const {
  return std::get<double>(entry_or_throw(key, ValueType::real).value);
}

std::int64_t Config::get_int(const std::string& key) const {
  return std::get<std::int64_t>(entry_or_throw(key, ValueType::integer).value);
}

bool Config::get_bool(const std::string& key) const {
  return std::get<bool>(entry_or_throw(key, ValueType::boolean).value);
}

const std::string& Config::get_string(const std::string& key) const {
  return std::get<std::string>(entry_or_throw(key, ValueType::string).value);
}

std::optional<double> Config::find_double(const std::string& key) const {
  const KeySpec& spec = spec_or_throw(key);
  if (spec.type != ValueType::real) {
    throw std::logic_error("obstab::io::Config: key '" + key + "' is not a double");
  }
  if (!has(key)) return std::nullopt;
  return get_double(key);
}

std::string Config::origin(const std::string& key) const {
  spec_or_throw(key);
  const auto it = values_.find(key);
  return it == values_.end() ? std::string("unset") : it->second.origin;
}

bool Config::user_set(const std::string& key) const {
  const std::string o = origin(key);
  return o != "default" && o != "derived" && o != "unset";
}

std::string Config::provenance(const std::string& key) const {
  const KeySpec& spec = spec_or_throw(key);
  const std::string o = origin(key);
  if (o == "derived") return "derived from " + derived_text(spec);
  if (o == "default") {
    const std::string source = schema_->default_source(key);
    return source.empty() ? "embedded default" : "embedded default (" + source + ")";
  }
  if (o == "unset") return "unset (optional)";
  return o;
}

std::string Config::explain(const std::string& key) const {
  const KeySpec* spec = schema_->find(key);
  if (!spec) {
    if (schema_->is_table(key)) {
      const std::string& list = schema_->vocabulary().list_keys;
      throw InputError(schema_->vocabulary().explain + " " + key + ": is a table, not a key" +
                       (list.empty() ? std::string() : " (" + list + " shows its keys)"));
    }
    throw InputError(unknown_key_message(*schema_, schema_->vocabulary().explain, key));
  }
  const auto it = values_.find(key);
  const std::string unit = spec->unit.empty() ? std::string() : " " + spec->unit;
  std::string out =
      key + " = " +
      (it == values_.end() ? std::string("(unset, optional)") : format_value(it->second.value) + unit) + "\n";
  out += "  description: " + spec->doc + "\n";
  out += "  type: " + std::string(to_string(spec->type));
  if (!spec->unit.empty()) out += ", unit: " + spec->unit;
  if (spec->type == ValueType::choice) out += ", one of " + choices_text(spec->choices);
  if (!spec->rule.empty()) out += ", must be " + spec->rule.text();
  out += "\n";
  out += "  origin: " + provenance(key) + "\n";
  if (spec->derived()) {
    out += "  rule: " + spec->derivation->rule +
           (origin(key) == "derived" ? "" : " (not applied: the value is set)") + "\n";
    out += "  inputs:\n";
    for (const std::string& k : spec->derivation->inputs) {
      const auto in = values_.find(k);
      out += "    " + k + " = " +
             (in == values_.end() ? std::string("(unset)") : format_value(in->second.value)) + "  (" +
             provenance(k) + ")\n";
    }
    if (origin(key) != "derived") {
      out += "  derived value: " + format_value(Value{spec->derivation->compute(*this)}) + unit + "\n";
    }
  }
  // Keys derived from this one.
  std::string readers;
  for (const KeySpec& s : schema_->keys()) {
    if (!s.derived()) continue;
    const auto& in = s.derivation->inputs;
    if (std::find(in.begin(), in.end(), key) != in.end()) readers += (readers.empty() ? "" : ", ") + s.key;
  }
  if (!readers.empty()) out += "  used by the derived keys: " + readers + "\n";
  for (const auto& [family, f] : schema_->families_) {
    for (const Schema::PaperValue& p : f.paper_values) {
      if (p.key != key) continue;
      out += "  not derived: " + f.paper + "'s value; while it keeps its embedded default and the " + family +
             " motor is not " + f.paper + "'s, a warning lists it\n";
    }
  }
  const auto failed = derive_errors_.find(key);
  if (failed != derive_errors_.end()) out += "  cannot be derived: " + failed->second + "\n";
  return out;
}

std::string Config::source() const {
  std::string out = "embedded defaults";
  for (const std::string& f : files_) out += " + " + f;
  if (set_count_ > 0) out += fmt::format(" + {} {}", set_count_, schema_->vocabulary().set);
  return out;
}

std::string Config::to_toml() const {
  // Tables in order of first appearance in the schema; root keys first (TOML requires keys of the
  // root table before any [table] header).
  std::vector<std::string> tables;
  std::map<std::string, std::vector<const KeySpec*>> by_table;
  for (const KeySpec& s : schema_->keys()) {
    const std::string t = table_of(s.key);
    if (!by_table.count(t)) tables.push_back(t);
    by_table[t].push_back(&s);
  }
  std::stable_partition(tables.begin(), tables.end(), [](const std::string& t) { return t.empty(); });

  std::string out = "# obstab configuration: " + source() + "\n";
  out +=
      "# Each comment names the value's origin: an embedded default (and its source), the file and line,\n"
      "# " +
      schema_->vocabulary().set +
      ", or 'derived'. Derived values are written as comments (# key = value): they follow edits of\n"
      "# the keys they are derived from; remove the leading '# ' to fix a value instead.\n";
  const auto excluded = [this](const std::string& key) {
    if (user_set(key)) return false;
    for (const Schema::Exclusion& x : schema_->exclusions_) {
      if (x.key != key) continue;
      for (const std::string& a : x.alternatives) {
        if (has(a)) return true;
      }
    }
    return false;
  };
  for (const std::string& t : tables) {
    out += "\n";
    if (!t.empty()) out += "[" + t + "]\n";
    for (const KeySpec* s : by_table[t]) {
      std::string comment;
      const auto add = [&comment](const std::string& part) {
        if (part.empty()) return;
        comment += comment.empty() ? part : "; " + part;
      };
      add(s->unit);
      add(s->type == ValueType::choice ? "one of " + choices_text(s->choices) : s->rule.text());
      add(s->doc);
      const auto it = values_.find(s->key);
      std::string line = it == values_.end() ? "# " + leaf_of(s->key) + " = (unset, optional)"
                                             : leaf_of(s->key) + " = " + format_value(it->second.value);
      if (it != values_.end()) {
        if (it->second.origin == "derived" && derive_errors_.count(s->key)) {
          line = "# " + leaf_of(s->key) + " = (cannot be derived)";
        } else if (it->second.origin == "derived" || excluded(s->key)) {
          line = "# " + line;
        }
        const std::string o = it->second.origin;
        if (excluded(s->key)) {
          add("not used: an alternative key is given");
        } else if (o == "default" || o == "derived") {
          add(provenance(s->key));
        } else {
          add("from " + o);
        }
      }
      if (!comment.empty()) line += "  # " + one_line(comment, 1000);
      out += line + "\n";
    }
  }
  return out;
}

}  // namespace obstab::io
