// obstab command-line tool: `obstab <model> <verb> [options]` (ARCHITECTURE.md, "CLI and output").
// The machinery is in cli.hpp; each module registers its configuration keys, commands and report
// section from src/cli/<module>_commands.cpp with one line in register_all_commands below.
#include "cli.hpp"

namespace obstab::cli {
// Defined in the module's src/cli/<module>_commands.cpp:
void register_reproduce_command(Cli& cli);
void register_check_command(Cli& cli);

// Every command of obstab (also used by `obstab reproduce` to run commands in-process).
void register_all_commands(Cli& cli) {
  // One line per module:
  register_reproduce_command(cli);
  register_check_command(cli);
}
}  // namespace obstab::cli

int main(int argc, char** argv) {
  obstab::cli::Cli cli;
  obstab::cli::register_all_commands(cli);
  return cli.run(argc, argv);
}
