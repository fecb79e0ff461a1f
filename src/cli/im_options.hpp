#pragma once
// The observer-gain options of the im commands (private to src/cli/; defined in im_commands.cpp).
#include <string>

#include "cli.hpp"
#include "obstab/im/observer_gains.hpp"

namespace obstab::cli {

// --method/--k/--zeta/--wn-min: override im.observer.* for one command.
struct MethodOptions {
  std::string method;
  double k = 0.0, zeta = 0.0, wn_min = 0.0;
  CLI::Option *method_opt = nullptr, *k_opt = nullptr, *zeta_opt = nullptr, *wn_min_opt = nullptr;
};

void add_method_options(CLI::App& cmd, MethodOptions& m);
// im.observer.* of the configuration with the options applied, validated; warns about options of
// another method.
im::ObserverOptions observer_from(Context& ctx, const MethodOptions& m);

}  // namespace obstab::cli
