#pragma once
// A parameter struct described once (private to the library): one Field per configuration key
// with the struct member it sets, the unit, the default (the struct's default, an explicit value or
// a derivation rule), the rule and the one-line doc, in the spirit of Drake's Serialize + DRAKE_NVP.
// From one list:
//   add_fields(schema, list, defaults)  the schema entries (and so the key list of the CLI,
//                                       `obstab keys`, docs/configuration.md),
//   read_fields(config, list, s)        the reader,
//   check_fields(list, s, style)        the field checks of validate(): the first field whose value
//                                       breaks its rule, as "key = value: must be <rule> (unit)".
// Cross-field rules (min < max, keys that exclude each other) stay as code next to the list.
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "obstab/error.hpp"
#include "obstab/io/config.hpp"

namespace obstab::io::fields {

// How check_fields words a failure (each struct keeps the wording its messages always had):
//   separate: "must be finite (U)" for a non-finite value, else "must be <rule> (U)";
//   joined:   "must be finite and <rule> (U)" for both;
//   trailing: "must be <rule> and finite (U)" for both.
// Integers never get "finite". "(U)" is left out when the message unit is empty.
enum class Style { separate, joined, trailing };

template <class S>
struct Field {
  std::string key;                   // configuration key, e.g. "pmsm.L_d"
  ValueType type = ValueType::real;  // Double, Int, Bool or Enum
  std::string unit;                  // as shown in the key list
  std::string rule;  // numeric rule ("> 0", ">= 1 and <= 1000"); "" accepts every finite value
  Rule parsed_rule;  // rule, parsed once
  std::string doc;   // one line
  std::vector<std::string> choices;  // Enum
  std::optional<Value>
      default_value;  // the key's default when it is not the struct's (or there is no member)
  std::function<Value()> default_from;   // the same, computed when the key is registered
  std::optional<Derivation> derivation;  // Double: the default is computed from other keys
  bool optional = false;                 // Double without a default (absent unless given)
  std::string message_unit;              // the unit in check_fields' messages ("" none)
  bool checked = true;                   // false: the value is checked by code next to the list
  // The member: get reads it from the struct, set stores a configuration value. Both empty for a
  // key that is registered only (the reader's code uses it, e.g. im.L_sigma).
  std::function<Value(const S&)> get;
  std::function<void(S&, const Value&)> set;

  bool has_member() const { return static_cast<bool>(get); }
  bool numeric() const { return type == ValueType::real || type == ValueType::integer; }

  // Modifiers for the list's initializer: number(...).derived({...}).
  Field derived(Derivation d) const {
    Field f = *this;
    f.derivation = std::move(d);
    return f;
  }
  Field with_default(Value v) const {
    Field f = *this;
    f.default_value = std::move(v);
    return f;
  }
  Field with_default_from(std::function<Value()> compute) const {
    Field f = *this;
    f.default_from = std::move(compute);
    return f;
  }
  Field with_message_unit(std::string u) const {
    Field f = *this;
    f.message_unit = std::move(u);
    return f;
  }
  Field optional_key() const {
    Field f = *this;
    f.optional = true;
    return f;
  }
  Field checked_by_code() const {
    Field f = *this;
    f.checked = false;
    return f;
  }
  Field with_rule(std::string text) const {
    Field f = *this;
    f.rule = std::move(text);
    f.parsed_rule = Rule(f.rule);
    return f;
  }
  // The message of check_fields for `value` ("" when it satisfies the rule), e.g.
  // "pmsm.L_d = -0.036: must be > 0 (H)".
  std::string check(double value, Style style) const {
    const bool finite = type == ValueType::integer || std::isfinite(value);
    if (finite && parsed_rule.check(value).empty()) return "";  // the common case: no string built
    const std::string unit_text = message_unit.empty() ? "" : " (" + message_unit + ")";
    if (type == ValueType::integer)
      return rule_message(key, static_cast<int>(value), parsed_rule.check(value) + unit_text);
    if (rule.empty() || (style == Style::separate && !finite))
      return rule_message(key, value, "must be finite" + unit_text);
    if (style == Style::separate) return rule_message(key, value, parsed_rule.check(value) + unit_text);
    if (style == Style::trailing)
      return rule_message(key, value, "must be " + rule + " and finite" + unit_text);
    return rule_message(key, value, "must be finite and " + rule + unit_text);
  }
  // The member as a double for check_fields (plain members without the std::function call).
  double numeric_value(const S& s) const {
    if (double_member) return s.*double_member;
    if (int_member) return static_cast<double>(s.*int_member);
    const Value v = get(s);
    return type == ValueType::integer ? static_cast<double>(std::get<std::int64_t>(v)) : std::get<double>(v);
  }
  double S::*double_member = nullptr;  // set by number()
  int S::*int_member = nullptr;        // set by integer()
};

template <class S>
using FieldList = std::vector<Field<S>>;

// ---- builders ----------------------------------------------------------------------------------

// The part every numeric builder shares: key, type, unit (also the messages' unit), rule and doc.
template <class S>
Field<S> make_field(std::string key, ValueType type, std::string unit, std::string rule, std::string doc) {
  Field<S> f;
  f.key = std::move(key);
  f.type = type;
  f.message_unit = unit;
  f.unit = std::move(unit);
  f.rule = std::move(rule);
  f.parsed_rule = Rule(f.rule);
  f.doc = std::move(doc);
  return f;
}

// A double member.
template <class S>
Field<S> number(std::string key, double S::*member, std::string unit, std::string rule, std::string doc) {
  Field<S> f =
      make_field<S>(std::move(key), ValueType::real, std::move(unit), std::move(rule), std::move(doc));
  f.get = [member](const S& s) -> Value { return s.*member; };
  f.set = [member](S& s, const Value& v) { s.*member = std::get<double>(v); };
  f.double_member = member;
  return f;
}

// An int member (configuration integers are std::int64_t; the schema refuses values outside int).
template <class S>
Field<S> integer(std::string key, int S::*member, std::string unit, std::string rule, std::string doc) {
  Field<S> f =
      make_field<S>(std::move(key), ValueType::integer, std::move(unit), std::move(rule), std::move(doc));
  f.get = [member](const S& s) -> Value { return static_cast<std::int64_t>(s.*member); };
  f.set = [member](S& s, const Value& v) { s.*member = static_cast<int>(std::get<std::int64_t>(v)); };
  f.int_member = member;
  return f;
}

// A bool member.
template <class S>
Field<S> flag(std::string key, bool S::*member, std::string doc) {
  Field<S> f;
  f.key = std::move(key);
  f.type = ValueType::boolean;
  f.doc = std::move(doc);
  f.get = [member](const S& s) -> Value { return s.*member; };
  f.set = [member](S& s, const Value& v) { s.*member = std::get<bool>(v); };
  return f;
}

// An enum member E with its text form and parser (parse may throw InputError).
template <class S, class E>
Field<S> choice(std::string key, E S::*member, std::vector<std::string> choices,
                std::function<std::string(E)> to_text, std::function<E(const std::string&)> parse,
                std::string doc) {
  Field<S> f;
  f.key = std::move(key);
  f.type = ValueType::choice;
  f.choices = std::move(choices);
  f.doc = std::move(doc);
  f.get = [member, to_text](const S& s) -> Value { return to_text(s.*member); };
  f.set = [member, parse](S& s, const Value& v) { s.*member = parse(std::get<std::string>(v)); };
  return f;
}

// A key with accessors written out (a member of a member, a part of a complex number, a value
// stored in another form such as f_s = 1 / T_s).
template <class S>
Field<S> accessor(std::string key, ValueType type, std::string unit, std::string rule, std::string doc,
                  std::function<Value(const S&)> get, std::function<void(S&, const Value&)> set) {
  Field<S> f = make_field<S>(std::move(key), type, std::move(unit), std::move(rule), std::move(doc));
  f.get = std::move(get);
  f.set = std::move(set);
  return f;
}

// A key without a member: registered only; the reader's code uses it.
template <class S>
Field<S> key_only(std::string key, ValueType type, std::string unit, std::string rule, std::string doc,
                  std::optional<Value> default_value) {
  Field<S> f = make_field<S>(std::move(key), type, std::move(unit), std::move(rule), std::move(doc));
  f.default_value = std::move(default_value);
  f.checked = false;
  return f;
}

// The field of an inner struct as a field of the outer one: path(outer) is the inner struct (a
// member pointer such as &ImDriveOptions::control, or a function returning Inner&).
template <class Outer, class Inner, class Path>
Field<Outer> lift(const Field<Inner>& in, Path path) {
  Field<Outer> f;
  f.key = in.key;
  f.type = in.type;
  f.unit = in.unit;
  f.rule = in.rule;
  f.parsed_rule = in.parsed_rule;
  f.doc = in.doc;
  f.choices = in.choices;
  f.default_value = in.default_value;
  f.default_from = in.default_from;
  f.derivation = in.derivation;
  f.optional = in.optional;
  f.message_unit = in.message_unit;
  f.checked = in.checked;
  if (in.get) {
    const auto get = in.get;
    f.get = [get, path](const Outer& o) -> Value { return get(std::invoke(path, const_cast<Outer&>(o))); };
  }
  if (in.set) {
    const auto set = in.set;
    f.set = [set, path](Outer& o, const Value& v) { set(std::invoke(path, o), v); };
  }
  return f;
}

// ---- what a list generates ---------------------------------------------------------------------

// Adds the keys of `list` to the schema in list order; the defaults come from `defaults` (the
// struct's member) unless the field gives its own.
template <class S>
void add_field(Schema& schema, const Field<S>& f, const S& defaults) {
  const auto value = [&]() -> Value {
    if (f.default_from) return f.default_from();
    return f.default_value ? *f.default_value : f.get(defaults);
  };
  switch (f.type) {
    case ValueType::real:
      if (f.optional)
        schema.add_optional_double(f.key, f.unit, f.rule, f.doc);
      else if (f.derivation)
        schema.add_derived_double(f.key, std::get<double>(value()), f.unit, f.rule, f.doc, *f.derivation);
      else
        schema.add_double(f.key, std::get<double>(value()), f.unit, f.rule, f.doc);
      return;
    case ValueType::integer:
      schema.add_int(f.key, std::get<std::int64_t>(value()), f.unit, f.rule, f.doc);
      return;
    case ValueType::boolean:
      schema.add_bool(f.key, std::get<bool>(value()), f.doc);
      return;
    case ValueType::choice:
      schema.add_enum(f.key, std::get<std::string>(value()), f.choices, f.doc);
      return;
    case ValueType::string:
      schema.add_string(f.key, std::get<std::string>(value()), f.doc);
      return;
  }
}

template <class S>
void add_fields(Schema& schema, const FieldList<S>& list, const S& defaults = S{}) {
  for (const Field<S>& f : list) add_field(schema, f, defaults);
}

// The configuration's value of one key, as the field stores it.
inline Value config_value(const Config& c, const std::string& key, ValueType type) {
  switch (type) {
    case ValueType::real:
      return c.get_double(key);
    case ValueType::integer:
      return c.get_int(key);
    case ValueType::boolean:
      return c.get_bool(key);
    case ValueType::choice:
    case ValueType::string:
      return c.get_string(key);
  }
  return c.get_double(key);
}

// Sets every member of `list` from the configuration (optional keys and keys without a member are
// left to the reader's code).
template <class S>
void read_fields(const Config& c, const FieldList<S>& list, S& s) {
  for (const Field<S>& f : list) {
    if (!f.has_member() || f.optional) continue;
    f.set(s, config_value(c, f.key, f.type));
  }
}

// The first failure of a checked numeric field with a member, in list order; "" when all pass.
template <class S>
std::string check_fields(const FieldList<S>& list, const S& s, Style style) {
  for (const Field<S>& f : list) {
    if (!f.checked || !f.has_member() || !f.numeric()) continue;
    std::string why = f.check(f.numeric_value(s), style);
    if (!why.empty()) return why;
  }
  return "";
}

// The field of `list` with this key (nullptr when none).
template <class S>
const Field<S>* find_field(const FieldList<S>& list, const std::string& key) {
  for (const Field<S>& f : list)
    if (f.key == key) return &f;
  return nullptr;
}

}  // namespace obstab::io::fields
