#include "obstab/core/plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::core {

namespace {

bool contains(const std::vector<std::string>& list, const std::string& key) {
  return std::find(list.begin(), list.end(), key) != list.end();
}

std::string number(double value) { return fmt::format("{:.3g}", value); }

PlausibilityFinding make_finding(const std::string& quantity, double value, double low, double high,
                                 const PlausibilityCandidate& named,
                                 const std::vector<PlausibilityCandidate>& candidates) {
  PlausibilityFinding f;
  f.key = named.key;
  f.key_value = named.value;
  f.quantity = quantity;
  f.value = value;
  f.low = low;
  f.high = high;
  f.hint = std::isfinite(value) && value < low ? named.hint_low : named.hint_high;
  for (const auto& c : candidates) f.keys.push_back(c.key);
  return f;
}

}  // namespace

std::string PlausibilityFinding::message() const {
  std::string text = key + " = " + format_value(key_value) + ": " + quantity + " = " + number(value);
  if (reason.empty())
    text += ", usually " + number(low) + " to " + number(high);
  else
    text += ", must be <= " + number(high) + " (" + reason + ")";
  if (!hint.empty()) text += "; " + hint;
  return text;
}

PlausibilityCandidate flipped(PlausibilityCandidate c) {
  std::swap(c.hint_high, c.hint_low);
  return c;
}

const PlausibilityCandidate* pick_candidate(const std::vector<PlausibilityCandidate>& candidates,
                                            const ChangedKeys& changed) {
  if (candidates.empty()) return nullptr;
  if (!changed) return &candidates.front();
  std::vector<const PlausibilityCandidate*> set;
  for (const auto& c : candidates)
    if (changed(c.key)) set.push_back(&c);
  if (set.empty()) return nullptr;
  if (set.size() == 1) return set.front();
  const bool new_ratings =
      std::any_of(set.begin(), set.end(), [](const PlausibilityCandidate* c) { return c->rating; });
  if (new_ratings)
    for (const auto& c : candidates)
      if (c.informative && !changed(c.key)) return &c;
  return set.front();
}

void PlausibilityChecker::range(const std::string& quantity, double value, double low, double high,
                                const std::vector<PlausibilityCandidate>& candidates) {
  if (std::isfinite(value) && value >= low && value <= high) return;
  // One warning per problem: a check that involves a key an earlier warning named is explained by it.
  for (const auto& c : candidates)
    if (contains(named_, c.key)) return;
  const PlausibilityCandidate* named = pick_candidate(candidates, changed_);
  if (!named) return;
  named_.push_back(named->key);
  warnings_.push_back(make_finding(quantity, value, low, high, *named, candidates));
}

PlausibilityFinding limit_error(const std::string& quantity, double value, double limit,
                                const std::string& reason,
                                const std::vector<PlausibilityCandidate>& candidates,
                                const ChangedKeys& changed) {
  if (std::isfinite(value) && value <= limit) return {};
  const PlausibilityCandidate* named = pick_candidate(candidates, changed);
  if (!named) named = &candidates.front();
  PlausibilityFinding f =
      make_finding(quantity, value, -std::numeric_limits<double>::infinity(), limit, *named, candidates);
  f.reason = reason;
  return f;
}

void take_config_value(PlausibilityFinding& f, const KeyValue& value_of) {
  if (const std::optional<double> v = value_of(f.key)) f.key_value = *v;
}

std::vector<std::string> messages(const std::vector<PlausibilityFinding>& findings) {
  std::vector<std::string> out;
  for (const auto& f : findings) out.push_back(f.message());
  return out;
}

}  // namespace obstab::core
