#pragma once
// Error policy (ARCHITECTURE.md, "Options, validation and errors"):
//  - bad user input throws obstab::InputError with a one-line message naming the key (or field),
//    the value and the rule, e.g. "pmsm.L_d = -0.036: must be > 0 (H)";
//  - the CLI catches it at main, prints "error: <message>" to stderr and exits with code 2;
//  - numerical outcomes that are not errors (a marginal eigenvalue, NLopt stopped by roundoff)
//    are reported in result structs with a status and a message, never thrown.
#include <stdexcept>
#include <string>

namespace obstab {

class InputError : public std::invalid_argument {
 public:
  explicit InputError(const std::string& message) : std::invalid_argument(message) {}
};

// Throws InputError(message) when message is non-empty. Pairs with the validate() members of the
// options structs, which return "" when valid and the one-line reason otherwise.
inline void throw_if_invalid(const std::string& message) {
  if (!message.empty()) throw InputError(message);
}

}  // namespace obstab
