// `obstab reproduce --out DIR [--only NAME,...] [--list]`: see reproduce.hpp.
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include "obstab/im/config.hpp"
#include "obstab/io/tables.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/version.hpp"
#include "reproduce.hpp"

namespace obstab::cli {
namespace fs = std::filesystem;

namespace {

// gnuplot -e "k='v'" takes the value between single quotes: refuse anything that would break out.
std::string gnuplot_string(const std::string& key, const std::string& value) {
  if (value.find_first_of("'\"\\\n") != std::string::npos)
    throw std::runtime_error(fmt::format("figure variable {} = {}: must not contain quotes", key, value));
  return fmt::format("{}='{}'", key, value);
}

// Single-quoted for the POSIX shell.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

extern "C" char** environ;

// `/bin/sh -c command`, its exit status (-1 when it cannot be started). Unlike std::system, the
// caller does not ignore SIGINT while the command runs: an interrupt stops reproduce at once (its
// handler removes the temporaries), and a command ended by SIGINT, SIGTERM or SIGHUP (Ctrl-C
// reaches the whole process group) ends reproduce by the same signal instead of counting as a
// failed figure.
int run_shell(const std::string& command) {
  const char* argv[] = {"sh", "-c", command.c_str(), nullptr};
  pid_t pid = 0;
  if (::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0)
    return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) std::raise(sig);
    return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool gnuplot_available() { return run_shell("gnuplot --version > /dev/null 2>&1") == 0; }

// Markdown table cell: no pipes or newlines.
std::string cell(std::string s) {
  for (char& c : s)
    if (c == '|' || c == '\n') c = (c == '|') ? '/' : ' ';
  return s;
}

std::string shorten(const std::string& s, std::size_t n) {
  return s.size() <= n ? s : s.substr(0, n - 3) + "...";
}

}  // namespace

std::string to_string(Verdict v) {
  switch (v) {
    case Verdict::pass:
      return "PASS";
    case Verdict::partial:
      return "PARTIAL";
    case Verdict::fail:
      return "FAIL";
    case Verdict::not_graded:
      return "n/a";
  }
  return "?";
}

Verdict holds_in(int held, int n) {
  if (n > 0 && held == n) return Verdict::pass;
  return held > 0 ? Verdict::partial : Verdict::fail;
}

Reproduction::Reproduction(std::string out_dir, std::string config_file, const io::Config& config, bool quiet)
    : out_dir_(std::move(out_dir)), config_file_(std::move(config_file)), config_(&config), quiet_(quiet) {
  // An invalid motor of one family stops that family's parts (with the reader's message); here
  // it only counts as not the paper's.
  try {
    paper_motor_["001"] = pmsm::is_paper_motor(config);
    motor_identity_["001"] = pmsm::motor_identity(config);
  } catch (const std::exception& e) {
    paper_motor_["001"] = false;
    motor_identity_["001"] = std::string("invalid motor: ") + e.what();
  }
  try {
    paper_motor_["002"] = im::is_paper_motor(config);
    motor_identity_["002"] = im::motor_identity(config);
  } catch (const std::exception& e) {
    paper_motor_["002"] = false;
    motor_identity_["002"] = std::string("invalid motor: ") + e.what();
  }
}

bool Reproduction::paper_motor(const std::string& paper) const {
  const auto it = paper_motor_.find(paper);
  return it != paper_motor_.end() && it->second;
}

const std::string& Reproduction::motor_identity(const std::string& paper) const {
  return motor_identity_.at(paper);
}

std::string Reproduction::figure_source(const std::string& paper, const std::string& figure) const {
  return paper_motor(paper) ? fmt::format("Paper {} {}", paper, figure)
                            : fmt::format("Your motor (as paper {} {})", paper, figure);
}

void Reproduction::claim(Claim c) {
  if (c.of_paper && !paper_motor(c.paper)) c.verdict = Verdict::not_graded;
  claims_.push_back(std::move(c));
}

std::ostream& Reproduction::progress() const {
  static std::ostream null_stream(nullptr);
  return quiet_ ? null_stream : std::cerr;
}

void Reproduction::run(std::vector<std::string> args) const {
  std::string error;
  const int code = run_status(args, &error);
  if (code != 0) {
    std::string line;
    for (const auto& a : args) line += (line.empty() ? "" : " ") + a;
    throw std::runtime_error(
        fmt::format("`obstab {}` exited with code {}{}", line, code, error.empty() ? "" : ": " + error));
  }
}

int Reproduction::run_status(std::vector<std::string> args, std::string* error) const {
  Cli sub;
  register_all_commands(sub);
  std::vector<std::string> full = {"obstab", "--quiet", "--config", config_file_};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<const char*> argv;
  for (const auto& a : full) argv.push_back(a.c_str());
  // The command's stderr is taken in: its warnings are passed on, its error line becomes part of the
  // part's failure (one error line for the whole run), without the configuration file reproduce
  // wrote for it (the user's inputs are named at the end).
  std::ostringstream captured;
  std::streambuf* const saved = std::cerr.rdbuf(captured.rdbuf());
  int code = 0;
  try {
    code = sub.run(static_cast<int>(argv.size()), argv.data());
  } catch (...) {
    std::cerr.rdbuf(saved);
    throw;
  }
  std::cerr.rdbuf(saved);
  std::istringstream lines(captured.str());
  const std::string inputs = " (with --config " + config_file_ + ")";
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind("error: ", 0) != 0) {
      std::cerr << l << "\n";
      continue;
    }
    l.erase(0, 7);
    if (l.size() >= inputs.size() && l.compare(l.size() - inputs.size(), inputs.size(), inputs) == 0)
      l.erase(l.size() - inputs.size());
    if (error != nullptr) *error += (error->empty() ? "" : "; ") + l;
  }
  return code;
}

std::string Reproduction::data(const std::string& name) const {
  return (fs::path(out_dir_) / "data" / name).string();
}

nlohmann::json Reproduction::read_json(const std::string& name) const {
  std::ifstream in(data(name));
  if (!in) throw std::runtime_error("cannot read " + data(name));
  return nlohmann::json::parse(in);
}

std::map<std::string, std::vector<double>> Reproduction::read_csv(const std::string& name) const {
  std::ifstream in(data(name));
  if (!in) throw std::runtime_error("cannot read " + data(name));
  std::string line;
  std::vector<std::string> header;
  std::map<std::string, std::vector<double>> columns;
  auto split = [](const std::string& l) {
    std::vector<std::string> fields;
    std::stringstream ss(l);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    if (!l.empty() && l.back() == ',') fields.emplace_back();
    return fields;
  };
  if (!std::getline(in, line)) throw std::runtime_error(data(name) + " is empty");
  header = split(line);
  for (const auto& h : header) columns[h];
  while (std::getline(in, line)) {
    const auto fields = split(line);
    for (std::size_t i = 0; i < header.size(); ++i) {
      double v = std::numeric_limits<double>::quiet_NaN();
      if (i < fields.size() && !fields[i].empty()) {
        try {
          std::size_t used = 0;
          v = std::stod(fields[i], &used);
          if (used != fields[i].size()) v = std::numeric_limits<double>::quiet_NaN();
        } catch (const std::exception&) {
        }
      }
      columns[header[i]].push_back(v);
    }
  }
  return columns;
}

namespace {

struct PartOutcome {
  std::string name;
  double seconds = 0;
  std::string error;  // "" when the part ran
};

// "3 PASS, 1 PARTIAL, 0 FAIL, 2 n/a of 6 claims"
std::string claim_summary(const std::vector<Claim>& claims) {
  std::map<Verdict, int> n;
  for (const auto& c : claims) ++n[c.verdict];
  return fmt::format("{} PASS, {} PARTIAL, {} FAIL, {} n/a of {} claims", n[Verdict::pass],
                     n[Verdict::partial], n[Verdict::fail], n[Verdict::not_graded], claims.size());
}

std::string render_report(const Reproduction& rep, const std::vector<PartOutcome>& outcomes,
                          const std::map<std::string, bool>& rendered, bool plotted,
                          const std::string& config_source) {
  std::ostringstream md;
  const auto& claims = rep.claims();
  md << "# obstab reproduction report\n\n"
     << "obstab " << OBSTAB_VERSION << ", configuration: " << config_source
     << " (the effective configuration is in `config.toml`; figure data in `data/`, gnuplot "
        "scripts in `plots/`).\n\n"
     << "Papers: [001] Piippo, Hinkkanen, Luomi, \"Adaptation of motor parameters in sensorless "
        "PMSM drives\", IEEE Trans. Ind. Appl. 45(1), 2009; [002] Yoo et al., \"Gain design of an "
        "adaptive full-order observer using a pole placement technique for speed sensorless "
        "induction motor drives\", J. Power Electron. 16(4), 2016.\n\n"
     << "Motors: PMSM: " << rep.motor_identity("001") << "; IM: " << rep.motor_identity("002") << ".\n\n"
     << "## Claims\n\n"
     << claim_summary(claims) << ".\n\n"
     << "PASS: the statement holds; PARTIAL: it holds only in part (the measured value says where); "
        "FAIL: it does not hold.";
  for (const char* paper : {"001", "002"})
    if (!rep.paper_motor(paper))
      md << " The statements of paper " << paper << " are the paper's, about its own motor: for "
         << (std::string(paper) == "001" ? "the PMSM" : "the induction motor")
         << " configured here they are not graded (n/a), and the measured value is this motor's.";
  md << "\n\n"
     << "| # | paper | statement | obstab measured | verdict | note |\n"
     << "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const auto& c = claims[i];
    const std::string verdict = c.verdict == Verdict::not_graded ? "n/a (not the paper's motor)"
                                : c.verdict == Verdict::pass     ? "PASS"
                                                                 : "**" + to_string(c.verdict) + "**";
    md << "| " << i + 1 << " | " << c.paper << " | " << cell(c.statement) << " | "
       << (c.verdict == Verdict::not_graded ? "your motor: " : "") << cell(c.measured) << " | " << verdict
       << " | " << cell(c.note) << " |\n";
  }
  bool any_error = false;
  for (const auto& o : outcomes) any_error = any_error || !o.error.empty();
  md << "\n## Parts\n\n| part | seconds | outcome |\n|---|---|---|\n";
  for (const auto& o : outcomes)
    md << "| " << o.name << " | " << fmt::format("{:.2f}", o.seconds) << " | "
       << (o.error.empty() ? "ran" : "**error**: " + cell(o.error)) << " |\n";
  if (any_error) md << "\nA part that stopped with an error contributes no claims or figures.\n";
  md << "\n## Figures\n\n";
  // What this motor left out, one line each (none for the papers' motors).
  for (const std::string& note : rep.not_run_notes()) md << note << ".\n\n";
  if (!plotted)
    md << "gnuplot was not found: the figures were not rendered. Install it (Debian: gnuplot-nox) "
          "and run the scripts in `plots/` (see `plots/README.txt`).\n\n";
  for (const auto& f : rep.figures()) {
    md << "### " << f.title << "\n\n";
    const auto it = rendered.find(f.name);
    if (it != rendered.end() && it->second)
      md << "![" << f.title << "](" << f.name << ".png)\n\n[SVG](" << f.name << ".svg) · script `plots/"
         << f.script << "`\n\n";
    else
      md << "(not rendered; script `plots/" << f.script << "`)\n\n";
  }
  return md.str();
}

}  // namespace

void register_reproduce_command(Cli& cli) {
  struct Options {
    std::string out;
    std::vector<std::string> only;
    bool list = false;
  };
  auto o = std::make_shared<Options>();
  // obstab reproduce --out out            (everything)
  // obstab reproduce --out out --only pmsm-poles,im-bode
  CLI::App& cmd = cli.add_command(
      cli.app(), "reproduce",
      "rebuild the papers' analyses: figure data, figures (gnuplot) and DIR/report.md with claims",
      Output::text, [o](Context& ctx) {
        const auto& parts = reproduce_parts();
        if (o->list) {
          std::ostringstream s;
          for (const auto& p : parts) s << fmt::format("{:<22} {}\n", p.name, p.description);
          ctx.write_text(s.str());
          return;
        }
        if (o->out.empty()) throw InputError("--out: required (the output directory)");
        std::set<std::string> selected;
        for (const auto& name : o->only) {
          bool known = false;
          for (const auto& p : parts) known = known || p.name == name;
          if (!known) {
            std::string names;
            for (const auto& p : parts) names += (names.empty() ? "" : ", ") + p.name;
            throw InputError(fmt::format("--only = {}: must be one of {}", name, names));
          }
          selected.insert(name);
        }
        std::error_code ec;
        fs::create_directories(fs::path(o->out) / "data", ec);
        if (!ec) fs::create_directories(fs::path(o->out) / "plots", ec);
        if (ec)
          throw InputError(fmt::format("--out = {}: cannot create the directory ({})", o->out, ec.message()));
        const std::string config_file = (fs::path(o->out) / "config.toml").string();
        io::write_file_atomic(config_file, ctx.config().to_toml());

        Reproduction rep(o->out, config_file, ctx.config(), ctx.quiet());
        std::vector<PartOutcome> outcomes;
        const auto t_start = std::chrono::steady_clock::now();
        std::size_t k = 0;
        const std::size_t n = selected.empty() ? parts.size() : selected.size();
        for (const auto& part : parts) {
          if (!selected.empty() && selected.count(part.name) == 0) continue;
          ++k;
          ctx.progress() << fmt::format("[{}/{}] {}: {}\n", k, n, part.name, part.description);
          const auto t0 = std::chrono::steady_clock::now();
          PartOutcome outcome{part.name, 0, ""};
          const auto claims_before = rep.claims().size();
          try {
            part.run(rep);
          } catch (const std::exception& e) {
            outcome.error = message_in_cli_terms(e);
            ctx.warn(fmt::format("reproduce part {} failed: {}", part.name, outcome.error));
          }
          (void)claims_before;
          outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          outcomes.push_back(outcome);
        }

        // Scripts next to the data, so that users can restyle and re-run them.
        std::ostringstream how;
        how << "Figures of `obstab reproduce`, rendered by gnuplot from ../data/*.csv.\n"
               "Re-run one (from this folder):\n";
        for (const auto& [name, text] : analysis_scripts())
          io::write_file_atomic((fs::path(o->out) / "plots" / name).string(), text);
        std::map<std::string, bool> rendered;
        const bool plotted = !rep.figures().empty() && gnuplot_available();
        if (!rep.figures().empty() && !plotted)
          ctx.warn(
              "gnuplot not found: figures not rendered (data and report are written; install gnuplot-nox)");
        for (const auto& f : rep.figures()) {
          std::string vars = "datadir='../data'; outbase='../" + f.name + "'";
          for (const auto& [key, value] : f.variables) vars += "; " + gnuplot_string(key, value);
          how << "  gnuplot -e \"" << vars << "; fmt='png'\" " << f.script << "\n";
          if (!plotted) continue;
          bool ok = true;
          for (const char* format : {"png", "svg"}) {
            const std::string command = "cd " + shell_quote((fs::path(o->out) / "plots").string()) +
                                        " && gnuplot -e " + shell_quote(vars + "; fmt='" + format + "'") +
                                        " " + shell_quote(f.script) + " > " + shell_quote(f.name + ".log") +
                                        " 2>&1";
            ok = ok && run_shell(command) == 0;
          }
          rendered[f.name] = ok;
          if (!ok)
            ctx.warn(fmt::format("figure {} failed to render (see {}/plots/{}.log)", f.name, o->out, f.name));
        }
        io::write_file_atomic((fs::path(o->out) / "plots" / "README.txt").string(), how.str());
        io::write_file_atomic((fs::path(o->out) / "report.md").string(),
                              render_report(rep, outcomes, rendered, plotted, ctx.config().source()));

        // The same table in short on stdout, after the motors it grades.
        std::ostringstream s;
        s << "motors: PMSM: " << rep.motor_identity("001") << "; IM: " << rep.motor_identity("002") << "\n";
        for (const auto& c : rep.claims())
          s << fmt::format("{:<4} [{}] {} -- {}\n", to_string(c.verdict), c.paper, shorten(c.statement, 70),
                           shorten(c.measured, 60));
        for (const std::string& note : rep.not_run_notes()) s << note << "\n";
        bool any_error = false;
        for (const auto& out : outcomes)
          if (!out.error.empty()) {
            any_error = true;
            s << fmt::format("ERR  part {}: {}\n", out.name, out.error);
          }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        s << fmt::format("{}; {} figures; report: {}/report.md ({:.1f} s)\n", claim_summary(rep.claims()),
                         rep.figures().size(), o->out, seconds);
        ctx.write_text(s.str());
        if (any_error) throw std::runtime_error("some reproduce parts failed (see above)");
      });
  cli.uses_paper_values(cmd, {"pmsm", "im", "sim"});
  cmd.add_option("--out", o->out, "output directory (created; data/, plots/, report.md, figures)");
  cmd.add_option("--only", o->only, "run only these parts (comma-separated; see --list)")->delimiter(',');
  cmd.add_flag("--list", o->list, "list the parts and exit");
}

}  // namespace obstab::cli
