// obstab command-line tool: `obstab <model> <verb> [options]` (ARCHITECTURE.md, "CLI and output").
// The machinery is in cli.hpp; each module registers its configuration keys, commands and report
// section from src/cli/<module>_commands.cpp with one line below.
#include "cli.hpp"

namespace obstab::cli {
// Declared here, defined in the module's src/cli/<module>_commands.cpp:
// void register_pmsm_commands(Cli& cli);
// void register_im_commands(Cli& cli);
void register_sim_pmsm_commands(Cli& cli);  // src/cli/sim_pmsm_commands.cpp
}  // namespace obstab::cli

int main(int argc, char** argv) {
  obstab::cli::Cli cli;
  // One line per module:
  // obstab::cli::register_pmsm_commands(cli);
  // obstab::cli::register_im_commands(cli);
  obstab::cli::register_sim_pmsm_commands(cli);
  return cli.run(argc, argv);
}
