// Parsing of --mismatch and --vary. See mismatch.hpp.
#include "mismatch.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "obstab/error.hpp"

namespace obstab::cli {

namespace {

// The motor families whose keys a user might give to the other family's commands.
const std::vector<std::string>& families() {
  static const std::vector<std::string> f = {"im", "pmsm"};
  return f;
}

[[noreturn]] void fail(const std::string& option, const std::string& typed, const std::string& rule) {
  throw InputError(option + ": " + typed + ": " + rule);
}

// A whole string as a finite double (no trailing text).
bool parse_number(const std::string& text, double& value) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return false;
  errno = 0;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno == 0 && std::isfinite(value);
}

// Splits "KEY=VALUE" and checks the key; returns VALUE.
std::string split_key(const std::string& option, const std::string& typed, const MismatchSpec& spec,
                      std::string& key, const std::string& form) {
  const std::size_t eq = typed.find('=');
  if (eq == std::string::npos || eq == 0) fail(option, typed, "expected " + form);
  key = typed.substr(0, eq);
  if (std::find(spec.keys.begin(), spec.keys.end(), key) != spec.keys.end()) return typed.substr(eq + 1);
  const std::size_t dot = key.find('.');
  const std::string prefix = dot == std::string::npos ? "" : key.substr(0, dot);
  if (prefix != spec.family && std::find(families().begin(), families().end(), prefix) != families().end())
    fail(option, typed,
         "a key of the " + prefix + " motor; the " + spec.family + " commands take " + spec.key_list());
  fail(option, typed, "unknown key; one of " + spec.key_list());
}

void require_rel(const std::string& option, const std::string& typed, const std::string& text, double& rel,
                 const std::string& what) {
  if (!parse_number(text, rel)) fail(option, typed, what + " '" + text + "' is not a finite number");
  if (!(rel > -1.0))
    fail(option, typed, what + " must be > -1 (the observer's value (1 + REL) x the motor's must be > 0)");
}

}  // namespace

std::string MismatchSpec::key_list() const {
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

bool Mismatch::has(const std::string& key) const {
  return std::any_of(entries.begin(), entries.end(), [&](const auto& e) { return e.first == key; });
}

double Mismatch::rel(const std::string& key) const {
  for (const auto& e : entries)
    if (e.first == key) return e.second;
  return 0.0;
}

void Mismatch::set(const std::string& key, double rel, const std::string& typed_text) {
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].first == key) {
      entries[i].second = rel;
      typed[i] = typed_text;
      return;
    }
  entries.emplace_back(key, rel);
  typed.push_back(typed_text);
}

std::string Mismatch::text() const {
  std::string out;
  for (const std::string& t : typed) out += (out.empty() ? "" : ", ") + t;
  return out;
}

void require_compatible(const std::string& option, const std::string& typed, const std::string& key,
                        const std::vector<std::string>& given, const MismatchSpec& spec) {
  if (std::find(given.begin(), given.end(), key) != given.end()) fail(option, typed, key + " given twice");
  for (const auto& [a, others] : spec.exclusions)
    for (const std::string& b : others)
      for (const auto& [k1, k2] : {std::make_pair(a, b), std::make_pair(b, a)})
        if (key == k1 && std::find(given.begin(), given.end(), k2) != given.end())
          fail(option, typed, "not with " + k2 + " (give " + a + " or the inductances it is made of)");
}

Mismatch parse_mismatch(const std::string& option, const std::vector<std::string>& typed,
                        const MismatchSpec& spec) {
  Mismatch m;
  std::vector<std::string> given;
  for (const std::string& t : typed) {
    std::string key;
    const std::string value = split_key(option, t, spec, key, "KEY=REL, e.g. " + spec.keys.front() + "=-0.1");
    require_compatible(option, t, key, given, spec);
    double rel = 0.0;
    require_rel(option, t, value, rel, "REL");
    given.push_back(key);
    m.set(key, rel, t);
  }
  return m;
}

MismatchAxis parse_mismatch_axis(const std::string& option, const std::string& typed,
                                 const MismatchSpec& spec) {
  MismatchAxis a;
  a.typed = typed;
  const std::string value =
      split_key(option, typed, spec, a.key, "KEY=LO:HI:N, e.g. " + spec.keys.front() + "=-0.5:0.5:21");
  const std::size_t c1 = value.find(':');
  const std::size_t c2 = c1 == std::string::npos ? c1 : value.find(':', c1 + 1);
  if (c2 == std::string::npos || value.find(':', c2 + 1) != std::string::npos)
    fail(option, typed, "expected KEY=LO:HI:N, e.g. " + spec.keys.front() + "=-0.5:0.5:21");
  require_rel(option, typed, value.substr(0, c1), a.lo, "LO");
  require_rel(option, typed, value.substr(c1 + 1, c2 - c1 - 1), a.hi, "HI");
  if (!(a.lo < a.hi)) fail(option, typed, "LO must be < HI");
  const std::string n = value.substr(c2 + 1);
  double points = 0.0;
  if (!parse_number(n, points) || points != std::floor(points) || points < 2 || points > 100000)
    fail(option, typed, "N '" + n + "' must be an integer from 2 to 100000");
  a.points = static_cast<long>(points);
  return a;
}

MismatchBox parse_mismatch_box(const std::string& option, const std::vector<std::string>& typed,
                               const MismatchSpec& spec) {
  MismatchBox b;
  std::vector<std::string> given;
  for (const std::string& t : typed) {
    std::string key;
    const std::string form = "KEY=+-REL, e.g. " + spec.keys.front() + "=+-0.2";
    const std::string value = split_key(option, t, spec, key, form);
    if (value.rfind("+-", 0) != 0) fail(option, t, "expected " + form);
    require_compatible(option, t, key, given, spec);
    double rel = 0.0;
    const std::string number = value.substr(2);
    if (!parse_number(number, rel)) fail(option, t, "REL '" + number + "' is not a finite number");
    if (!(rel > 0.0 && rel < 1.0))
      fail(option, t, "REL must be > 0 and < 1 (the observer's value (1 - REL) x the motor's must be > 0)");
    given.push_back(key);
    b.half_widths.emplace_back(key, rel);
    b.typed.push_back(t);
  }
  return b;
}

}  // namespace obstab::cli
