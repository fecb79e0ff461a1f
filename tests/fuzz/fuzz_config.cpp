// libFuzzer target: configuration parsing and validation (io::Config over a schema with every
// value type, rules, an enum, an optional key and a cross-key check). InputError is the expected
// outcome for bad input; anything else escaping (std::logic_error, a crash) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "obstab/error.hpp"
#include "obstab/io/config.hpp"

namespace {
const obstab::io::Schema& schema() {
  static const obstab::io::Schema s = [] {
    obstab::io::Schema sc;
    sc.add_double("pmsm.L_d", 0.036, "H", "> 0", "d-axis inductance");
    sc.add_double("pmsm.observer.alpha_fo_pu", 0.667, "p.u.", "> 0 and < 10", "bandwidth");
    sc.add_double("pmsm.observer.omega_delta_pu", 0.13, "p.u.", "> 0", "transition speed");
    sc.add_double("pmsm.observer.omega_psi_pu", 0.2, "p.u.", "> 0", "speed");
    sc.add_int("pmsm.pole_pairs", 3, "", ">= 1", "pole pairs");
    sc.add_bool("analysis.verbose", false, "flag");
    sc.add_string("analysis.name", "x", "a name");
    sc.add_enum("im.observer.method", "proposed", {"conventional", "proposed", "poles"}, "gains");
    sc.add_optional_double("im.L_s", "H", "> 0", "optional");
    sc.add_check("omega_delta < omega_psi", [](const obstab::io::Config& c) -> std::string {
      return c.get_double("pmsm.observer.omega_delta_pu") < c.get_double("pmsm.observer.omega_psi_pu")
                 ? ""
                 : "pmsm.observer.omega_delta_pu: must be < pmsm.observer.omega_psi_pu";
    });
    return sc;
  }();
  return s;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  obstab::io::Config config(schema());
  try {
    config.merge_toml(text, "fuzz.toml");
    config.validate();
    // Round trip: the effective configuration as TOML reads back.
    obstab::io::Config again(schema());
    again.merge_toml(config.to_toml(), "roundtrip.toml");
  } catch (const obstab::InputError&) {
  }
  // --set path with the same bytes split at the first '='.
  try {
    obstab::io::Config c2(schema());
    c2.set(text);
  } catch (const obstab::InputError&) {
  }
  return 0;
}
