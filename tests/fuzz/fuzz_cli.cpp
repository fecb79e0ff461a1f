// libFuzzer target: the obstab command-line path (parsing, configuration, every command's option
// checks). The input is split into arguments at NUL and newline bytes. Exit codes 0/1/2 are all
// fine; a crash, a sanitizer report or an uncaught exception is a finding (Cli::run never throws).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli.hpp"

namespace obstab::cli {
void register_all_commands(Cli& cli);  // src/cli/commands.cpp (in obstab_cli_core)
}  // namespace obstab::cli

namespace {
// Commands that start long computations (time-domain simulations, tuning runs, reproduce) or
// write files are skipped: they are valid requests, not bugs, and under the sanitizers would only
// report libFuzzer timeouts. Their option checks are covered by the table-driven CLI cases.
bool skipped(const std::string& text) {
  for (const char* word : {"points", "reproduce", "--out", "simulate", "validate", "tune", "map", "t-end"})
    if (text.find(word) != std::string::npos) return true;
  return false;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (skipped(text)) return 0;
  std::vector<std::string> args{"obstab"};
  std::string cur;
  for (char ch : text) {
    if (ch == '\0' || ch == '\n') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  args.push_back(cur);
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  obstab::cli::Cli cli;
  obstab::cli::register_all_commands(cli);
  const int code = cli.run(static_cast<int>(argv.size()), argv.data());
  if (code != 0 && code != 1 && code != 2) __builtin_trap();
  return 0;
}
