#pragma once
// Error policy (docs/architecture.md, "Options, validation and errors"):
//  - bad user input throws obstab::InputError with a one-line message naming the key (or field),
//    the value and the rule, e.g. "pmsm.L_d = -0.036: must be > 0 (H)";
//  - the CLI catches it at main, prints "error: <message>" to stderr and exits with code 2;
//  - numerical outcomes that are not errors (a marginal eigenvalue, NLopt stopped by roundoff)
//    are reported in result structs with a status and a message, never thrown.
#include <charconv>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

namespace obstab {

class InputError : public std::invalid_argument {
 public:
  explicit InputError(const std::string& message) : std::invalid_argument(message) {}
};

// An InputError about one field of a library struct or one argument of a library function, in
// the library's own names: field "sim::ImValidationOptions::t_end", value "1e+06" (as shown),
// rule "must be <= 20 (s; ...)"; what() is "<field> = <value>: <rule>". A front end translates
// the field (and the fields named in the rule) into its own vocabulary: the CLI shows "--t-end =
// 1e+06: ..." (src/cli/cli.cpp, the table of field names).
class FieldError : public InputError {
 public:
  FieldError(std::string field, std::string value, std::string rule)
      : InputError(field + " = " + value + ": " + rule),
        field_(std::move(field)),
        value_(std::move(value)),
        rule_(std::move(rule)) {}
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string field_, value_, rule_;
};

// Throws when message is non-empty: a FieldError when the message has the one-line form
// "<field> = <value>: <rule>" (a field without spaces), an InputError(message) otherwise. Pairs
// with the validate() members of the options structs, which return "" when valid and the
// one-line reason otherwise.
inline void throw_if_invalid(const std::string& message) {
  if (message.empty()) return;
  const std::size_t eq = message.find(" = ");
  const std::size_t colon = eq == std::string::npos ? eq : message.find(": ", eq + 3);
  if (eq != std::string::npos && eq > 0 && colon != std::string::npos && message.find(' ') == eq) {
    throw FieldError(message.substr(0, eq), message.substr(eq + 3, colon - eq - 3),
                     message.substr(colon + 2));
  }
  throw InputError(message);
}

// The value as the user would write it: the shortest decimal that reads back to the same double
// ("0.036", "1e-09", "inf", "nan"), so a message quotes the number that was given.
inline std::string format_value(double value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("?");
}

// The one-line message of the error policy: "key = value: rule", e.g.
// rule_message("pmsm.L_d", -0.036, "must be > 0 (H)") -> "pmsm.L_d = -0.036: must be > 0 (H)".
inline std::string rule_message(const std::string& key, double value, const std::string& rule) {
  return key + " = " + format_value(value) + ": " + rule;
}
inline std::string rule_message(const std::string& key, int value, const std::string& rule) {
  return key + " = " + std::to_string(value) + ": " + rule;
}

}  // namespace obstab
