#include "cli.hpp"

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <regex>
#include <sstream>
#include <streambuf>

#include "io/table_json.hpp"
#include "obstab/io/output.hpp"
#include "obstab/version.hpp"

namespace obstab::cli {

std::string fixed_text(double x, int digits) {
  std::string s = fmt::format("{:.{}f}", x, digits);
  if (!s.empty() && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string intervals_text(const std::vector<core::Interval>& intervals, int digits) {
  if (intervals.empty()) return "none";
  std::string s;
  for (const core::Interval& i : intervals)
    s += fmt::format("{}[{}, {}]", s.empty() ? "" : ", ", fixed_text(i.lo, digits), fixed_text(i.hi, digits));
  return s;
}

namespace {

// Keeps an error message on one line, and short: a word (a run without spaces, e.g. an echoed
// option value) longer than kMaxEchoedWord characters is cut there and marked "...".
constexpr std::size_t kMaxEchoedWord = 80;
std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  std::string out;
  std::size_t word = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    word = s[i] == ' ' ? 0 : word + 1;
    if (word <= kMaxEchoedWord) {
      out += s[i];
    } else if (word == kMaxEchoedWord + 1) {
      out += "...";
    }
  }
  return out;
}

class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return traits_type::not_eof(c); }
};

std::ostream& null_stream() {
  static NullBuffer buffer;
  static std::ostream stream(&buffer);
  return stream;
}

std::string shown(double value) { return fmt::format("{}", value); }

// The library's fields and arguments that a CLI option sets, and how the CLI writes them: a
// library message "<field> = <value>: <rule>" is shown as "<option><separator><value>: <rule>".
struct FieldName {
  const char* field;
  const char* option;
  const char* separator;
};
constexpr FieldName kFieldNames[] = {
    {"sim::PmsmValidationOptions::speed_pu", "--speed", " = "},
    {"sim::PmsmValidationOptions::current_pu", "--current", " = "},
    {"sim::PmsmValidationOptions::torque_sign", "--torque-sign", " = "},
    {"sim::PmsmValidationOptions::size", "--size", " = "},
    {"sim::PmsmValidationOptions::t_end", "--t-end", " = "},
    {"sim::PmsmValidationOptions::points", "--points", " = "},
    {"sim::ImValidationOptions::speed_rpm", "--speed-rpm", " = "},
    {"sim::ImValidationOptions::slip", "--slip", " = "},
    {"sim::ImValidationOptions::rotor_flux", "--rotor-flux", " = "},
    {"sim::ImValidationOptions::size", "--size", " = "},
    {"sim::ImValidationOptions::t_end", "--t-end", " = "},
    {"sim::ImValidationOptions::dt", "--dt", " = "},
    {"im::MapOptions::speed_rpm_min", "--speed-rpm-min", " = "},
    {"im::MapOptions::speed_rpm_max", "--speed-rpm-max", " = "},
    {"im::MapOptions::slip_min", "--slip-min", " = "},
    {"im::MapOptions::slip_max", "--slip-max", " = "},
    {"im::MapOptions::speed_points", "--speed-points", " = "},
    {"im::MapOptions::slip_points", "--slip-points", " = "},
    {"im::MapOptions::marginal_tolerance", "analysis.marginal_tolerance", " = "},
    {"im::MapOptions::threads", "analysis.threads", " = "},
    {"im::analyze_speed_loop::marginal_tolerance", "analysis.marginal_tolerance", " = "},
    {"tune.params", "--params", " = "},
    {"tune.algorithm", "--algorithm", " = "},
    {"tune.max_evaluations", "--max-evals", " = "},
    {"tune.xtol_rel", "--xtol-rel", " = "},
    {"tune.ftol_rel", "--ftol-rel", " = "},
    {"io::parse_format::text", "--format", " = "},
    {"io::OutputFile::path", "--out", " "},
    {"io::Config::merge_file::path", "--config", " "},
    {"sim::read_scenario_file::path", "--scenario-file", " "},
};

const FieldName* cli_name_of(const std::string& field) {
  for (const FieldName& f : kFieldNames)
    if (field == f.field) return &f;
  return nullptr;
}

// text with every field of the table that occurs in it as a whole name replaced by its option.
std::string fields_to_options(std::string text) {
  const auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':';
  };
  for (const FieldName& f : kFieldNames) {
    const std::string field = f.field;
    for (std::size_t at = text.find(field); at != std::string::npos; at = text.find(field, at)) {
      const std::size_t end = at + field.size();
      if ((at > 0 && name_char(text[at - 1])) || (end < text.size() && name_char(text[end]))) {
        at = end;
        continue;
      }
      text.replace(at, field.size(), f.option);
      at += std::char_traits<char>::length(f.option);
    }
  }
  return text;
}

// Integer options read decimal only, as --set does: CLI11 alone reads "010" as octal 8 and
// refuses "08". Leading zeros are dropped ("010" -> 10); anything but [+-]digits is refused.
CLI::Validator decimal_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::size_t start = !text.empty() && (text[0] == '+' || text[0] == '-') ? 1 : 0;
        if (start == text.size()) return "must be a decimal integer, got '" + text + "'";
        for (std::size_t i = start; i < text.size(); ++i) {
          if (text[i] < '0' || text[i] > '9') return "must be a decimal integer, got '" + text + "'";
        }
        std::size_t first = start;
        while (first + 1 < text.size() && text[first] == '0') ++first;
        // Beyond 64 bits CLI11 would saturate silently (and show 9223372036854775807): refuse it
        // here, quoting the value as typed.
        const std::string digits = text.substr(first);
        const bool negative = start == 1 && text[0] == '-';
        if (digits.size() > 19 ||
            (digits.size() == 19 && digits > (negative ? "9223372036854775808" : "9223372036854775807")))
          return "must be a decimal integer between -9223372036854775808 and 9223372036854775807, got '" +
                 text + "'";
        text = (negative ? "-" : "") + digits;
        return "";
      },
      "", "");
}

void require_decimal_integers(CLI::App& app) {
  for (CLI::Option* option : app.get_options({})) {
    const std::string type = option->get_type_name();
    if (type.rfind("INT", 0) == 0 || type.rfind("UINT", 0) == 0) option->transform(decimal_integer());
  }
  for (CLI::App* sub : app.get_subcommands({})) require_decimal_integers(*sub);
}

}  // namespace

std::string message_in_cli_terms(const std::exception& e) {
  if (const auto* f = dynamic_cast<const FieldError*>(&e)) {
    if (const FieldName* name = cli_name_of(f->field()))
      return std::string(name->option) + name->separator + f->value() + ": " + fields_to_options(f->rule());
  }
  if (const auto* o = dynamic_cast<const io::OutputError*>(&e))
    return "--out " + o->path() + ": " + o->detail();
  // The tuner's "tune.bounds.NAME = [LO, HI]" is what --bounds NAME=LO:HI gave.
  static const std::regex bounds(R"(tune\.bounds\.([A-Za-z0-9_]+) = \[([^,\]]*), ([^\]]*)\])");
  return fields_to_options(std::regex_replace(std::string(e.what()), bounds, "--bounds = $1=$2:$3"));
}

// --------------------------------------------------------------------------------------- Context

std::ostream& Context::progress() { return quiet_ ? null_stream() : std::cerr; }

void Context::warn(const std::string& message) { std::cerr << "warning: " << one_line(message) << "\n"; }

void Context::write(const io::Table& table) {
  if (output_ == Output::text) {
    write_text(io::to_csv(table));
    return;
  }
  io::OutputFile out(out_);
  io::write_table(table, format_, out);
  out.commit();
}

std::unique_ptr<io::TableWriter> Context::stream(const io::Table& columns) {
  return std::make_unique<io::TableWriter>(columns, output_ == Output::text ? io::Format::csv : format_,
                                           out_);
}

void Context::write(const Json& document) {
  if (output_ == Output::data && format_ != io::Format::json) {
    throw InputError(fmt::format("--format {}: this command writes JSON only (use --format json)",
                                 io::to_string(format_)));
  }
  io::write_output(io::detail::dump_json(document), out_);
}

void Context::write(const nlohmann::json& document) {
  if (output_ == Output::data && format_ != io::Format::json) {
    throw InputError(fmt::format("--format {}: this command writes JSON only (use --format json)",
                                 io::to_string(format_)));
  }
  io::write_output(io::detail::dump_json(document), out_);
}

void Context::write_arrays(const std::vector<io::Array>& arrays) {
  io::OutputFile out(out_);
  io::write_arrays(arrays, format_, out);
  out.commit();
}

void Context::write_text(const std::string& text) { io::write_output(text, out_); }

// ------------------------------------------------------------------------------------------- Cli

Cli::Cli()
    : app_("obstab " OBSTAB_VERSION ": small-signal stability analysis of sensorless motor-drive observers",
           "obstab") {
  app_.set_version_flag("--version", std::string("obstab ") + OBSTAB_VERSION, "print the version and exit");
  app_.require_subcommand(1);
  app_.fallthrough();
  app_.add_option("--config", config_file_,
                  "TOML file merged over the embedded defaults (see `obstab config`)")
      ->type_name("FILE");
  app_.add_option("--set", sets_, "override one configuration key, e.g. --set pmsm.L_d=0.036 (repeatable)")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);
  app_.add_flag("-q,--quiet", quiet_, "no progress messages on stderr (warnings and errors remain)");
  app_.footer(
      "Exit codes: 0 success, 1 computation failed, 2 bad input (command line, configuration, "
      "files).\nRun `obstab <command> --help` for the options of a command.");
  schema_.set_vocabulary(
      io::Vocabulary{"--set", "--explain", "`obstab config --list`", "`obstab config --explain KEY`"});
  register_analysis_config(schema_);
  add_builtin_commands();
}

void register_analysis_config(io::Schema& schema) {
  const core::StabilityOptions stability;
  schema.add_double("analysis.boundary_tolerance", stability.tolerance, "", "> 0",
                    "bisection tolerance of stability boundaries, in the swept parameter's unit "
                    "(core::StabilityOptions::tolerance)");
  schema.add_double("analysis.marginal_tolerance", stability.marginal_tolerance, "", ">= 0",
                    "an eigenvalue with |Re| at or below this (relative to max(1, |eig|)) is "
                    "marginal, not unstable (core::StabilityOptions::marginal_tolerance)");
  schema.add_int("analysis.max_bisections", stability.max_bisections, "", ">= 1 and <= 10000",
                 "safety cap on bisection steps per boundary (core::StabilityOptions::max_bisections)");
  schema.add_int("analysis.threads", 1, "", ">= 0 and <= 256",
                 "worker threads for stability maps, 0 = one per hardware thread "
                 "(core::StabilityMapOptions::threads)");
  schema.set_default_source("analysis", "obstab choice");
}

core::StabilityOptions stability_options(const io::Config& config) {
  core::StabilityOptions o;
  o.tolerance = config.get_double("analysis.boundary_tolerance");
  o.marginal_tolerance = config.get_double("analysis.marginal_tolerance");
  o.max_bisections = static_cast<int>(config.get_int("analysis.max_bisections"));
  return o;
}

core::StabilityMapOptions stability_map_options(const io::Config& config) {
  core::StabilityMapOptions o;
  o.marginal_tolerance = config.get_double("analysis.marginal_tolerance");
  o.threads = static_cast<int>(config.get_int("analysis.threads"));
  return o;
}

CLI::App& Cli::add_group(const std::string& name, const std::string& description) {
  CLI::App* group = app_.add_subcommand(name, description);
  group->require_subcommand(1);
  group->fallthrough();
  return *group;
}

CLI::App& Cli::add_command(CLI::App& parent, const std::string& name, const std::string& description,
                           Output output, Handler handler) {
  CLI::App* sub = parent.add_subcommand(name, description);
  sub->fallthrough();
  auto command = std::make_unique<Command>();
  command->output = output;
  command->handler = std::move(handler);
  if (output == Output::data) {
    sub->add_option("--format", command->format,
                    "output format: csv, json, npy (NumPy .npz of the columns) or mat (MATLAB)")
        ->check(one_of({"csv", "json", "npy", "mat"}))
        ->capture_default_str();
  } else if (output == Output::arrays) {
    command->format = "json";
    sub->add_option("--format", command->format,
                    "output format: json, npy (NumPy .npz of the matrices and name lists) or mat (MATLAB)")
        ->check(one_of({"json", "npy", "mat"}))
        ->capture_default_str();
  } else if (output == Output::json) {
    command->format = "json";
    sub->add_option("--format", command->format, "output format (this command writes JSON only)")
        ->check(one_of({"json"}))
        ->capture_default_str();
  }
  if (output != Output::text) {
    sub->add_option("--out", command->out,
                    "output file (default: stdout); written atomically, no partial file on failure")
        ->type_name("FILE");
  }
  commands_[sub] = std::move(command);
  return *sub;
}

void Cli::uses_paper_values(CLI::App& command, std::vector<std::string> keys) {
  const auto it = commands_.find(&command);
  if (it == commands_.end()) throw std::logic_error("obstab::cli::Cli::uses_paper_values: not a command");
  it->second->paper_values = std::move(keys);
}

void Cli::add_report_section(const std::string& title, ReportSection section) {
  report_sections_.emplace_back(title, std::move(section));
}

void Cli::add_builtin_commands() {
  // obstab config [--list | --defaults | --explain KEY]
  CLI::App& config =
      add_command(app_, "config", "print the effective configuration (defaults + --config + --set) as TOML",
                  Output::text, [this](Context& ctx) {
                    const int modes =
                        int(config_list_) + int(config_defaults_) + int(!config_explain_.empty());
                    if (modes > 1) {
                      throw InputError("obstab config: --list, --defaults and --explain exclude each other");
                    }
                    if (config_list_) {
                      ctx.write_text(schema_.markdown());
                    } else if (config_defaults_) {
                      ctx.write_text(schema_.defaults_toml());
                    } else if (!config_explain_.empty()) {
                      ctx.write_text(ctx.config().explain(config_explain_));
                    } else {
                      ctx.write_text(ctx.config().to_toml());
                    }
                  });
  // The configuration written out holds every value, for use in later runs.
  uses_paper_values(config, {"pmsm", "im", "sim"});
  config.add_flag("--list", config_list_,
                  "list the known keys (type, default, unit, rule) as a Markdown table");
  config.add_flag("--defaults", config_defaults_, "print the embedded defaults only");
  config
      .add_option("--explain", config_explain_,
                  "print one key: value, unit, origin (default, derived, FILE:LINE, --set), the rule of "
                  "a derived key and its inputs with their values and origins")
      ->type_name("KEY");
  config
      .add_option("--out", commands_.at(&config)->out,
                  "write to FILE instead of stdout (a starting point for --config FILE)")
      ->type_name("FILE");

  // obstab init pmsm|im: a starter configuration for the user's own motor.
  CLI::App& init = add_command(
      app_, "init",
      "write a commented starter configuration for your own motor (pmsm or im): the motor keys to "
      "fill in and the values that will be derived from them",
      Output::text, [this](Context& ctx) { ctx.write_text(init_toml(schema_, init_family_)); });
  init.add_option("family", init_family_, "motor type: pmsm or im")
      ->required()
      ->check(CLI::IsMember({"pmsm", "im"}));
  init.add_option("--out", commands_.at(&init)->out,
                  "write to FILE instead of stdout (then use --config FILE)")
      ->type_name("FILE");

  // obstab keys: the schema as a table, for scripts and documentation.
  add_command(app_, "keys",
              "list the known configuration keys as a table (columns key,type,default,unit,rule,doc)",
              Output::data, [this](Context& ctx) {
                io::Table t;
                t.add_string_column("key").add_string_column("type").add_string_column("default");
                t.add_string_column("unit").add_string_column("rule").add_string_column("doc");
                for (const io::KeySpec& k : schema_.keys()) {
                  std::string rule = k.rule.text();
                  if (k.type == io::ValueType::choice) {
                    for (const auto& c : k.choices) rule += (rule.empty() ? "" : "|") + c;
                  }
                  std::string doc = k.doc;
                  if (k.derived()) {
                    std::string inputs;
                    for (const auto& in : k.derivation->inputs) inputs += (inputs.empty() ? "" : ", ") + in;
                    doc += "; derived unless set: " + k.derivation->rule + " (from " + inputs + ")";
                  }
                  t.add_row({k.key, io::to_string(k.type),
                             k.default_value ? io::format_value(*k.default_value) : std::string(), k.unit,
                             rule, doc});
                }
                ctx.write(t);
              });

  // obstab report
  add_command(app_, "report", "print a short stability summary of the configured models", Output::text,
              [this](Context& ctx) {
                std::ostringstream out;
                out << "obstab " << OBSTAB_VERSION << " stability report\n";
                out << "configuration: " << ctx.config().source() << "\n";
                if (report_sections_.empty()) {
                  out << "\n(no model sections registered yet)\n";
                }
                for (const auto& [title, section] : report_sections_) {
                  out << "\n== " << title << " ==\n";
                  section(ctx, out);
                }
                ctx.write_text(out.str());
              });
  // The IM section analyses the configured observer.
  uses_paper_values(*app_.get_subcommand("report"), {"im.observer"});
}

std::string Cli::user_inputs() const {
  std::string inputs;
  if (!config_file_.empty()) inputs += "--config " + config_file_;
  for (const std::string& s : sets_) inputs += (inputs.empty() ? "--set " : ", --set ") + s;
  return inputs;
}

int Cli::dispatch() {
  const CLI::App* selected = &app_;
  for (;;) {
    const auto subs = selected->get_subcommands();
    if (subs.empty()) break;
    selected = subs.front();
  }
  const auto it = commands_.find(selected);
  if (it == commands_.end()) {
    throw CLI::RequiredError("A subcommand");  // a group without its verb; CLI11 normally catches it
  }
  Command& command = *it->second;
  io::Config loaded = io::Config::load(schema_, config_file_, sets_);
  loaded.set_keys_in_use([&used = command.paper_values](const std::string& key) {
    for (const std::string& u : used)
      if (key == u || key.rfind(u + ".", 0) == 0) return true;
    return false;
  });
  const io::Config& config = loaded;
  Context ctx;
  ctx.config_ = &config;
  ctx.inputs_ = user_inputs();
  ctx.quiet_ = quiet_;
  ctx.output_ = command.output;
  ctx.out_ = command.out;
  if (command.output != Output::text) ctx.format_ = io::parse_format(command.format);
  if ((ctx.format_ == io::Format::npy || ctx.format_ == io::Format::mat) &&
      (command.out.empty() || command.out == "-" || command.out == "/dev/stdout") && ::isatty(1)) {
    throw InputError("--format " + command.format +
                     ": binary output is not written to a terminal (give --out FILE)");
  }
  // The configuration's warnings are printed once the command has run (or failed in its
  // computation): bad input is reported by its one error line alone.
  const std::vector<std::string> warnings = config.advisories();
  try {
    command.handler(ctx);
  } catch (const InputError&) {
    throw;
  } catch (...) {
    for (const std::string& message : warnings) ctx.warn(message);
    throw;
  }
  for (const std::string& message : warnings) ctx.warn(message);
  return kExitOk;
}

int Cli::run(int argc, const char* const* argv) {
  try {
    try {
      require_decimal_integers(app_);
      app_.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::cout << app_.help() << "\n";
      return kExitOk;
    } catch (const CLI::CallForAllHelp&) {
      std::cout << app_.help("", CLI::AppFormatMode::All) << "\n";
      return kExitOk;
    } catch (const CLI::CallForVersion& e) {
      std::cout << e.what() << "\n";
      return kExitOk;
    } catch (const CLI::ParseError& e) {
      // The deepest command reached, for the hint and for "unknown command" messages.
      const CLI::App* reached = &app_;
      while (!reached->get_subcommands().empty()) reached = reached->get_subcommands().front();
      // Unmatched arguments may be collected by the command or, with fallthrough, by a parent.
      auto extra = reached->remaining();
      if (extra.empty()) extra = app_.remaining(true);
      std::string help = "obstab";
      for (const CLI::App* a = reached; a != &app_; a = a->get_parent()) help.insert(6, " " + a->get_name());
      if (!extra.empty() && reached->get_require_subcommand_min() > 0 && reached->get_subcommands().empty() &&
          extra.front().rfind('-', 0) != 0) {
        std::cerr << "error: unknown command '" << one_line(extra.front()) << "' (run '" << help
                  << " --help' for the list)\n";
      } else {
        std::cerr << "error: " << one_line(e.what()) << " (run '" << help << " --help')\n";
      }
      return kExitBadInput;
    }
    return dispatch();
  } catch (const InputError& e) {
    std::cerr << "error: " << one_line(message_in_cli_terms(e)) << "\n";
    return kExitBadInput;
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << one_line(e.what()) << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    // A failed computation: name the user's inputs that led there (beyond the defaults).
    const std::string inputs = user_inputs();
    std::cerr << "error: "
              << one_line(message_in_cli_terms(e) + (inputs.empty() ? "" : " (with " + inputs + ")")) << "\n";
    return kExitFailure;
  } catch (...) {
    std::cerr << "error: unknown internal error\n";
    return kExitFailure;
  }
}

// ------------------------------------------------------------------------------------ init

std::string init_toml(const io::Schema& schema, const std::string& family) {
  const io::Config defaults(schema);
  const std::vector<std::string>& motor = schema.motor_keys(family);
  if (motor.empty()) throw InputError("init " + family + ": unknown motor type (expected pmsm or im)");
  const std::string paper =
      family == "im" ? "paper 002 (Yoo et al. 2016), Table I" : "paper 001 (Piippo et al. 2009), Table I";
  std::string out;
  out += "# obstab starter configuration for your own " +
         std::string(family == "im" ? "induction motor" : "PMSM") + ".\n";
  out += "# Use it with: obstab --config FILE <command>\n#\n";
  out += "# PLACEHOLDERS: the values below are the motor of " + paper + ",\n";
  out += "# not yours. Replace each of them with your motor's nameplate and equivalent-circuit data.\n";
  out += "# Every other key keeps its embedded default or is derived from these (see the end of the file);\n";
  out += "# `obstab --config FILE config` shows the effective configuration and each value's origin.\n\n";
  out += "[" + family + "]\n";
  for (const std::string& key : motor) {
    const io::KeySpec& spec = *schema.find(key);
    const std::string leaf = key.substr(key.rfind('.') + 1);
    std::string comment = spec.unit;
    comment += (comment.empty() ? "" : "; ") + spec.doc;
    if (spec.optional) {
      out += "# " + leaf + " = ...  # " + comment + "\n";
    } else {
      out += leaf + " = " + io::format_value(*spec.default_value) + "  # PLACEHOLDER; " + comment + "\n";
    }
  }
  // The inertia is not derived: until it is set, a warning lists it with the paper's other values.
  if (family == "pmsm" && schema.find("pmsm.J")) {
    out += "# J = " + io::format_value(*schema.find("pmsm.J")->default_value) +
           "  # kg m^2; total moment of inertia of motor and load (default: paper 001's); set it\n";
  }
  if (family == "im" && schema.find("sim.im.J")) {
    out +=
        "\n[sim.im]\n# J = " + io::format_value(*schema.find("sim.im.J")->default_value) +
        "  # kg m^2; inertia of motor and load for simulations (default assumed, not in paper 002); set it\n";
  }
  out += "\n# Derived from the keys above unless you set them (obstab config --explain KEY):\n";
  for (const io::KeySpec* spec : schema.derivation_order()) {
    bool ours = false;
    for (const std::string& in : spec->derivation->inputs) {
      if (in.rfind(family + ".", 0) == 0) ours = true;
    }
    if (!ours) continue;
    out += "#   " + spec->key + " (" + spec->unit +
           "; Table I motor: " + io::format_value(defaults.get_double(spec->key)) +
           "): " + spec->derivation->rule + "\n";
  }
  return out;
}

// ------------------------------------------------------------------------------------ helpers

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        // Decimal only, as --set reads numbers: strtod's hexadecimal forms (0x10, 0x1p3) are refused.
        if (text.empty() || text.find_first_of("xXpP") != std::string::npos ||
            end != text.c_str() + text.size())
          return "must be a number, got '" + text + "'";
        if (!std::isfinite(v)) return "must be finite, got '" + text + "'";
        return "";
      },
      "FINITE");
}

CLI::Validator one_of(std::vector<std::string> choices) {
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  return CLI::Validator(
      [choices, list](std::string& text) -> std::string {
        if (std::find(choices.begin(), choices.end(), text) != choices.end()) return "";
        const std::string best = io::closest_match(text, choices);
        return "'" + text + "' is not one of " + list +
               (best.empty() ? "" : " (did you mean '" + best + "'?)");
      },
      "{" + list + "}");
}

void require_current_in_range(const std::string& option, double value_pu) {
  if (value_pu > kMaxCurrentPu)
    throw InputError(
        fmt::format("{} = {}: must be <= {} (p.u. of I_B; no drive runs at more, and beyond it the "
                    "models lose their precision or overflow)",
                    option, shown(value_pu), kMaxCurrentPu));
}

void require_finite(const std::string& option, double value) {
  if (!std::isfinite(value)) throw InputError(option + " = " + shown(value) + ": must be finite");
}

void require_positive(const std::string& option, double value) {
  require_finite(option, value);
  if (!(value > 0)) throw InputError(option + " = " + shown(value) + ": must be > 0");
}

void require_grid(const std::string& min_option, double min, const std::string& max_option, double max,
                  const std::string& points_option, long points, long max_points) {
  require_finite(min_option, min);
  require_finite(max_option, max);
  if (points < 2) {
    throw InputError(fmt::format("{} = {}: must be >= 2", points_option, points));
  }
  if (points > max_points) {
    throw InputError(
        fmt::format("{} = {}: must be <= {} (grid size limit)", points_option, points, max_points));
  }
  if (!(min < max)) {
    throw InputError(
        fmt::format("{} = {}: must be < {} = {}", min_option, shown(min), max_option, shown(max)));
  }
  // The points must be distinct in double precision: the spacing well above the rounding error of
  // the ends (4 eps max(|min|, |max|)).
  const double spacing = (max - min) / static_cast<double>(points - 1);
  const double resolution =
      4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(min), std::abs(max));
  if (!(spacing > resolution)) {
    throw InputError(
        fmt::format("{} = {}: must differ from {} = {} by more than {} for {} = {} distinct "
                    "points in double precision",
                    max_option, shown(max), min_option, shown(min),
                    shown(resolution * static_cast<double>(points - 1)), points_option, points));
  }
}

void require_grid_product(const std::string& points1_option, long points1, const std::string& points2_option,
                          long points2) {
  if (points1 > 0 && points2 > 0 && points1 > kMaxGridPoints / points2) {
    throw InputError(fmt::format("{} x {} = {} x {}: must be <= {} points (grid size limit)", points1_option,
                                 points2_option, points1, points2, kMaxGridPoints));
  }
}

Json to_json(const io::Table& table) { return io::detail::table_to_json(table); }

}  // namespace obstab::cli
