// libFuzzer target: the obstab command-line path (parsing, configuration, every command's option
// checks). The input is split into arguments at NUL and newline bytes. Exit codes 0/1/2 are all
// fine; a crash, a sanitizer report or an uncaught exception is a finding (Cli::run never throws).
// Inputs asking for very large grids ("points", "--points") are skipped: they are valid requests
// for long computations, not bugs, and would only report libFuzzer timeouts.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/cli.hpp"

namespace obstab::cli {
void register_all_commands(Cli& cli);
}

// src/cli/main.cpp without its main(): register_all_commands is defined there.
#define main obstab_cli_main_unused
#include "cli/main.cpp"
#undef main

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find("points") != std::string::npos || text.find("reproduce") != std::string::npos ||
      text.find("--out") != std::string::npos)
    return 0;  // long computations / file output (see the file comment)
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
