#pragma once
// The shared machinery of the obstab command (private to src/cli/, not installed).
//
// A module adds its commands, configuration keys and report section from one function in its
// own file src/cli/<module>_commands.cpp, called by one line in src/cli/main.cpp:
//
//   // src/cli/pmsm_commands.cpp
//   #include "cli.hpp"
//   #include "obstab/pmsm/config.hpp"
//   namespace obstab::cli {
//   void register_pmsm_commands(Cli& cli) {
//     pmsm::register_config(cli.schema());                  // keys pmsm.*, with their checks
//     CLI::App& group = cli.add_group("pmsm", "PMSM adaptive observer (paper 001)");
//
//     // obstab pmsm poles --loop flux --speed-min -1 --speed-max 1 --points 201 --format csv
//     struct Poles { std::string loop = "flux"; double speed_min = -1, speed_max = 1; int points = 201; };
//     auto o = std::make_shared<Poles>();
//     CLI::App& poles = cli.add_command(group, "poles", "pole loci of (38) or (39) against speed",
//                                       Output::data, [o](Context& ctx) {
//       require_grid("--speed-min", o->speed_min, "--speed-max", o->speed_max, "--points", o->points);
//       const auto motor = pmsm::read_motor(ctx.config());   // module's reader of io::Config
//       io::Table t;
//       t.add_double_column("speed_pu").add_int_column("branch").add_double_column("re").add_double_column("im");
//       ...  t.add_row({speed, branch, re, im});
//       ctx.write(t);                                        // honours --format and --out
//     });
//     poles.add_option("--loop", o->loop, "flux (38) or resistance (39)")
//         ->check(CLI::IsMember({"flux", "resistance"}))->capture_default_str();
//     poles.add_option("--speed-min", o->speed_min, "lowest speed (p.u. of w_B)")
//         ->check(finite_number())->capture_default_str();
//
//     cli.add_report_section("PMSM (paper 001)", [](Context& ctx, std::ostream& out) {
//       out << "  (38) unstable for |w| < ...\n";
//     });
//   }
//   }  // namespace obstab::cli
//
//   // src/cli/commands.cpp, in register_all_commands:  register_pmsm_commands(cli);
//
// Handlers run after the whole command line is parsed and the configuration is loaded (defaults
// + --config + --set, cross-key checks passed). They report bad input by throwing
// obstab::InputError (exit code 2, "error: <message>" on stderr) and write their result once,
// at the end, with Context::write, or row by row through Context::stream; either way a failed
// run leaves no partial file.
#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "obstab/core/stability.hpp"
#include "obstab/error.hpp"
#include "obstab/io/arrays.hpp"
#include "obstab/io/config.hpp"
#include "obstab/io/tables.hpp"

namespace obstab::cli {

// x in fixed point with `digits` decimals, without the sign of a value that rounds to zero
// ("0.000000", not "-0.000000" for -4.8e-10).
std::string fixed_text(double x, int digits);
// Intervals as "[lo, hi], [lo, hi]", each end fixed_text(end, digits); "none" when there is none.
std::string intervals_text(const std::vector<core::Interval>& intervals, int digits);

// JSON documents written by commands keep the order in which fields are added.
using Json = nlohmann::ordered_json;

// What a command writes.
enum class Output {
  text,    // human-readable text on stdout; no --format / --out
  data,    // a table or JSON document; options --format csv|json (default csv) and --out FILE
  json,    // a JSON document only; options --format json (the only choice) and --out FILE
  arrays,  // named matrices: --format json (default), npy or mat (Context::write_arrays) and --out FILE
};

// Exit codes of the obstab command.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;   // a computation failed (e.g. a non-finite result), internal error
constexpr int kExitBadInput = 2;  // bad command line, configuration or input/output file

// Largest grid a command accepts (points per axis; a map's product is limited the same way by
// require_grid_product). About 16 MB of doubles per column: fails fast instead of exhausting memory.
constexpr long kMaxGridPoints = 2'000'000;

// Largest grid of a command whose CSV rows are streamed as they are computed (the memory does
// not grow with the grid; the limit bounds the run time, about 100 s at 10^6 points/s).
constexpr long kMaxStreamedPoints = 100'000'000;

// What a running command can use.
class Context {
 public:
  const io::Config& config() const { return *config_; }
  bool quiet() const { return quiet_; }
  // Progress messages for long runs: std::cerr, or a stream that discards them with --quiet.
  std::ostream& progress();
  // "warning: <message>" on stderr, one line (also with --quiet: warnings are not progress).
  void warn(const std::string& message);

  Output output() const { return output_; }
  io::Format format() const { return format_; }         // Data and Json commands
  const std::string& out_path() const { return out_; }  // "" = stdout

  // Writes the result (once, at the end of the command) in --format to --out or stdout.
  void write(const io::Table& table);
  // A table written while it is computed (io::TableWriter): opens --out (or stdout) now; the
  // command feeds rows and calls finish() at the end. Without finish() nothing is left behind.
  std::unique_ptr<io::TableWriter> stream(const io::Table& columns);
  // A JSON document; with --format csv this throws InputError ("--format csv: this command
  // writes JSON only"), so give such commands Output::json. NaN/Inf anywhere -> NonFiniteError.
  void write(const Json& document);
  void write(const nlohmann::json& document);  // (keys sorted by nlohmann::json itself)
  // Named matrices and lists (Arrays commands with --format npy or mat): one .npz or .mat.
  void write_arrays(const std::vector<io::Array>& arrays);
  // Text (Text commands).
  void write_text(const std::string& text);
  // The user's inputs beyond the defaults, for messages that name what led to a result:
  // "--config FILE, --set KEY=VALUE, ..." ("" when none).
  const std::string& inputs() const { return inputs_; }

 private:
  friend class Cli;
  const io::Config* config_ = nullptr;
  std::string inputs_;
  bool quiet_ = false;
  Output output_ = Output::text;
  io::Format format_ = io::Format::csv;
  std::string out_;
};

using Handler = std::function<void(Context&)>;
using ReportSection = std::function<void(Context& ctx, std::ostream& out)>;

class Cli {
 public:
  Cli();
  Cli(const Cli&) = delete;
  Cli& operator=(const Cli&) = delete;

  // The configuration schema: modules add their keys before run().
  io::Schema& schema() { return schema_; }
  // The CLI11 root application (for anything the helpers below do not cover).
  CLI::App& app() { return app_; }

  // A command group, `obstab <name> <verb>`; a verb is required.
  CLI::App& add_group(const std::string& name, const std::string& description);
  // A command `obstab [group] <name>` (parent = app() for a top-level command). Data and Json
  // commands get --format and --out. The handler runs with the loaded configuration.
  CLI::App& add_command(CLI::App& parent, const std::string& name, const std::string& description,
                        Output output, Handler handler);
  // The keys among a paper's tuning and assumptions (io::Schema::mark_paper_value) that `command`
  // uses, each a key or a table ("sim.im": all its keys): the warning that a paper's value is kept
  // for another motor names only those, and a command that uses none (the default) gives none.
  void uses_paper_values(CLI::App& command, std::vector<std::string> keys);
  // A section of `obstab report`, printed in registration order under "== <title> ==".
  void add_report_section(const std::string& title, ReportSection section);

  // Parses argv, loads the configuration, runs the selected command; returns the exit code.
  // Call it once per Cli (option variables keep their parsed values).
  // Never throws: InputError and CLI11 parse errors -> "error: <message>" + kExitBadInput,
  // other exceptions -> "error: <message>" + kExitFailure.
  int run(int argc, const char* const* argv);

 private:
  struct Command {
    Output output;
    Handler handler;
    std::string format = "csv";
    std::string out;
    std::vector<std::string> paper_values;  // see uses_paper_values
  };
  void add_builtin_commands();
  int dispatch();
  std::string user_inputs() const;

  CLI::App app_;
  io::Schema schema_;
  std::map<const CLI::App*, std::unique_ptr<Command>> commands_;
  std::vector<std::pair<std::string, ReportSection>> report_sections_;
  // Global options.
  std::string config_file_;
  std::vector<std::string> sets_;
  bool quiet_ = false;
  // Built-in command options.
  bool config_list_ = false;
  bool config_defaults_ = false;
  std::string config_explain_;
  std::string init_family_;
};

// `obstab init pmsm|im`: a starter TOML with the family's motor keys (the paper's values, marked as
// placeholders) and, as comments, the keys derived from them with their rules.
std::string init_toml(const io::Schema& schema, const std::string& family);

// The general keys analysis.* (registered by Cli itself): boundary_tolerance, marginal_tolerance,
// max_bisections (core::StabilityOptions) and threads (core::StabilityMapOptions). Commands that
// compute stability intervals or maps take their options from these two functions.
void register_analysis_config(io::Schema& schema);
core::StabilityOptions stability_options(const io::Config& config);
core::StabilityMapOptions stability_map_options(const io::Config& config);

// ---- helpers for option checks (throw InputError "<option> = <value>: <rule>") ----

// A CLI11 validator rejecting NaN, Inf and non-numbers: add_option(...)->check(finite_number()).
CLI::Validator finite_number();
// The message of an exception in the CLI's vocabulary: a library FieldError's field (a struct
// field or function argument, e.g. "sim::ImValidationOptions::t_end") becomes the option that
// sets it ("--t-end"), also where a rule names other fields; an io::OutputError names --out.
std::string message_in_cli_terms(const std::exception& e);
// A CLI11 validator accepting exactly one of `choices`; otherwise "'<text>' is not one of a, b, c
// (did you mean 'b'?)" with the closest choice by edit distance, when one is close.
CLI::Validator one_of(std::vector<std::string> choices);
void require_finite(const std::string& option, double value);
// Largest stator-current magnitude a command accepts (p.u. of I_B).
constexpr double kMaxCurrentPu = 1000;
// InputError "<option> = <value>: must be <= kMaxCurrentPu (p.u. ...)" above it.
void require_current_in_range(const std::string& option, double value_pu);
void require_positive(const std::string& option, double value);
// min <= max (strictly < when points > 1), both finite, 2 <= points <= max_points.
void require_grid(const std::string& min_option, double min, const std::string& max_option, double max,
                  const std::string& points_option, long points, long max_points = kMaxGridPoints);
// points1 * points2 <= kMaxGridPoints (for maps).
void require_grid_product(const std::string& points1_option, long points1, const std::string& points2_option,
                          long points2);

// The column-oriented JSON object of a table, to which a command may add fields before
// Context::write (e.g. a summary). Throws NonFiniteError for a non-finite strict cell.
Json to_json(const io::Table& table);

}  // namespace obstab::cli
