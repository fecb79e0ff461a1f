#pragma once
// A guard in front of toml::parse (private to the library): the parser recurses once per part of
// a dotted key, so one key of some ten thousand parts ("a.a.a...") overflows the stack. No key of
// a configuration or scenario file has more than four parts, so a line with more than
// kMaxTomlDotsPerLine dots outside strings and comments is refused before it is parsed.
#include <cstddef>
#include <string>

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::io::detail {

constexpr std::size_t kMaxTomlDotsPerLine = 256;

// The 1-based number of the first line with more than kMaxTomlDotsPerLine dots outside one-line
// strings and comments; 0 when there is none.
inline std::size_t first_line_with_too_many_dots(const std::string& text) {
  std::size_t line = 1, dots = 0;
  char quote = 0;  // '"' or '\'' while inside a string (ends at the end of the line at the latest)
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      dots = 0;
      quote = 0;
    } else if (quote != 0) {
      if (c == '\\' && quote == '"' && i + 1 < text.size() && text[i + 1] != '\n') {
        ++i;  // an escaped character
      } else if (c == quote) {
        quote = 0;
      }
    } else if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '.' && ++dots > kMaxTomlDotsPerLine) {
      return line;
    }
  }
  return 0;
}

// Throws InputError "SOURCE:LINE: more than 256 dots ..." for such a line.
inline void require_shallow_toml(const std::string& text, const std::string& source) {
  if (const std::size_t line = first_line_with_too_many_dots(text)) {
    throw InputError(
        fmt::format("{}:{}: invalid TOML: more than {} dots outside strings on one line (a key "
                    "of so many parts is no obstab key; keys have at most 4)",
                    source, line, kMaxTomlDotsPerLine));
  }
}

}  // namespace obstab::io::detail
