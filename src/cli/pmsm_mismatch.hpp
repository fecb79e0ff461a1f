#pragma once
// --mismatch KEY=REL of the PMSM observer (pmsm/nonlinear.hpp) shared by the pmsm commands
// (defined in pmsm_commands.cpp). Private to src/cli/.
#include <string>
#include <vector>

#include "cli.hpp"
#include "mismatch.hpp"
#include "obstab/pmsm/nonlinear.hpp"

namespace obstab::cli {

struct PmsmMismatchOption {
  std::vector<std::string> typed;
  CLI::Option* opt = nullptr;
  bool given() const { return opt != nullptr && opt->count() > 0; }
};

// The keys pmsm.R_s, pmsm.L_d, pmsm.L_q, pmsm.psi_pm.
const MismatchSpec& pmsm_mismatch_spec();
// Adds the repeatable --mismatch KEY=REL; `effect` ends the help text (what the command does with it).
void add_pmsm_mismatch_option(CLI::App& cmd, PmsmMismatchOption& m, const std::string& effect);
// The observer's parameters under the parameter errors of --mismatch.
pmsm::MotorParameters pmsm_observer_parameters(const pmsm::MotorParameters& motor, const Mismatch& m);
// {"pmsm.L_q": -0.1, ...}
Json pmsm_mismatch_json(const Mismatch& m);
// The steady-state estimation errors of the equilibrium ("equilibrium" of pmsm matrix).
Json pmsm_equilibrium_json(const pmsm::LoopLinearization& lin);

}  // namespace obstab::cli
