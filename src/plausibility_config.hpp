#pragma once
// The plausibility checks of a motor module registered with the configuration schema (private to
// the pmsm and im layers, which depend on both core and io; core itself does not know io).
#include <optional>
#include <string>
#include <vector>

#include "obstab/core/plausibility.hpp"
#include "obstab/io/config.hpp"

namespace obstab::detail {

// The keys the user set in a configuration: a key counts as set when its value does not come from
// the embedded defaults. The configuration must outlive the returned function.
inline core::ChangedKeys user_set_keys(const io::Config& config) {
  return [&config](const std::string& key) { return config.has(key) && config.origin(key) != "default"; };
}

// The value of a numeric key as set (core::take_config_value).
inline core::KeyValue config_key_value(const io::Config& c) {
  return [&c](const std::string& key) -> std::optional<double> {
    const io::KeySpec* spec = c.schema().find(key);
    if (!spec || !c.has(key)) return std::nullopt;
    if (spec->type == io::ValueType::real) return c.get_double(key);
    if (spec->type == io::ValueType::integer) return static_cast<double>(c.get_int(key));
    return std::nullopt;
  };
}

// How a motor module's checks see a configuration.
using ConfigChangedKeys = std::function<core::ChangedKeys(const io::Config&)>;
using ConfigImpossibility =
    std::function<core::PlausibilityFinding(const io::Config&, const core::ChangedKeys&)>;
using ConfigPlausibility =
    std::function<std::vector<core::PlausibilityFinding>(const io::Config&, const core::ChangedKeys&)>;

// Registers "<family> motor data physically possible" (a check: the impossibility finding, prefixed
// with the origin of its key unless that is the defaults) and "<family> motor data plausible" (an
// advisory: the plausibility findings), both with the configuration's values of the keys they name.
inline void register_plausibility(io::Schema& schema, const std::string& family,
                                  ConfigImpossibility impossibility, ConfigPlausibility plausibility,
                                  ConfigChangedKeys changed_keys = user_set_keys) {
  schema.add_check(family + " motor data physically possible",
                   [impossibility, changed_keys](const io::Config& c) -> std::string {
                     core::PlausibilityFinding f = impossibility(c, changed_keys(c));
                     if (f.key.empty()) return "";
                     core::take_config_value(f, config_key_value(c));
                     const std::string origin = c.origin(f.key);
                     return (origin == "default" ? std::string() : origin + ": ") + f.message();
                   });
  schema.add_advisory(family + " motor data plausible", [plausibility, changed_keys](const io::Config& c) {
    std::vector<core::PlausibilityFinding> findings = plausibility(c, changed_keys(c));
    for (core::PlausibilityFinding& f : findings) core::take_config_value(f, config_key_value(c));
    return core::messages(findings);
  });
}

}  // namespace obstab::detail
