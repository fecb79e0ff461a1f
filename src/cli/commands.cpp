// Every command of obstab, registered on a Cli (used by main.cpp and, to run commands
// in-process, by `obstab reproduce`). Each module registers its configuration keys, commands and
// report section from src/cli/<module>_commands.cpp with ONE line below.
#include "cli.hpp"

namespace obstab::cli {
// Defined in the module's src/cli/<module>_commands.cpp:
void register_pmsm_commands(Cli& cli);
void register_im_commands(Cli& cli);
void register_sim_im_commands(Cli& cli);
void register_check_command(Cli& cli);
void register_reproduce_command(Cli& cli);
void register_sim_pmsm_commands(Cli& cli);  // sim_pmsm_commands.cpp
void register_tune_commands(Cli& cli);      // tune_commands.cpp
void register_ss_commands(Cli& cli);        // ss_commands.cpp (pmsm ss, im ss)
void register_sampled_commands(Cli& cli);   // sampled_commands.cpp (pmsm sampled, im sampled)
void register_merge_command(Cli& cli);      // merge_commands.cpp (obstab merge)

void register_all_commands(Cli& cli) {
  // One line per module:
  register_pmsm_commands(cli);
  register_im_commands(cli);
  register_ss_commands(cli);
  register_sim_im_commands(cli);
  register_check_command(cli);
  register_reproduce_command(cli);
  register_sim_pmsm_commands(cli);
  register_tune_commands(cli);
  register_sampled_commands(cli);
  register_merge_command(cli);
}
}  // namespace obstab::cli
