#pragma once
// `obstab reproduce`: rebuilds the two papers' analyses end to end.
//
// A reproduction is a list of named parts (pmsm-poles, im-bode, ...). Each part
//  - runs obstab's own commands in-process (the same code, options and output contracts a user
//    gets from the command line) with the effective configuration of the reproduce run, writing
//    the figure data to DIR/data/*.csv or *.json;
//  - checks the papers' statements against the numbers it measured (Claim: PASS / PARTIAL / FAIL,
//    with a note where obstab departs from the printed paper). A statement of a paper is graded
//    only when the configured motor of its family is the paper's (pmsm::is_paper_motor,
//    im::is_paper_motor); for another motor it is listed as n/a with that motor's value;
//  - declares figures: a gnuplot script of analysis/ (embedded in the binary at build time and
//    copied to DIR/plots/ so that users can restyle and re-run them) with its variables.
// After the parts, the figures are rendered to DIR/*.png and DIR/*.svg by gnuplot in a separate
// process (when gnuplot is missing this is said once; data and report are still written), and
// DIR/report.md is written with the figures embedded and the table of claims.
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli.hpp"

namespace obstab::cli {

// PASS: the statement holds; PARTIAL: it holds only in part (the measured text states where);
// FAIL: it does not hold; not_graded: the statement is the paper's, about its motor, and the
// configured motor of that family is another one (the measured text is that motor's value).
enum class Verdict { pass, partial, fail, not_graded };
std::string to_string(Verdict v);  // "PASS", "PARTIAL", "FAIL", "n/a"
inline Verdict holds(bool pass) { return pass ? Verdict::pass : Verdict::fail; }
// Pass when every one of n cases holds, Partial when some do, Fail when none (n > 0).
Verdict holds_in(int held, int n);

struct Claim {
  std::string paper;      // "001" or "002"
  std::string statement;  // what the paper says, with its equation or figure number
  std::string measured;   // what obstab computed, with units
  Verdict verdict = Verdict::fail;
  std::string note;      // erratum or departure from the printed paper, with the reason
  bool of_paper = true;  // false: a check of obstab itself (graded for any motor)
};

struct Figure {
  std::string name;                              // file name without extension (DIR/<name>.png, .svg)
  std::string title;                             // caption in the report
  std::string script;                            // analysis/<script>
  std::map<std::string, std::string> variables;  // gnuplot -e "key='value'" (strings)
};

class Reproduction {
 public:
  // config: the effective configuration, saved as config_file.
  Reproduction(std::string out_dir, std::string config_file, const io::Config& config, bool quiet);

  const io::Config& config() const { return *config_; }
  // Whether the configured motor of paper 001 (PMSM) or 002 (IM) is that paper's Table I motor.
  bool paper_motor(const std::string& paper) const;
  // "paper 001, Table I" or "your motor (R_s = ...)".
  const std::string& motor_identity(const std::string& paper) const;
  // Figure caption prefix: "Paper 001 Fig. 5(a)" for the paper's motor, "Your motor (as paper
  // 001 Fig. 5(a))" for another one.
  std::string figure_source(const std::string& paper, const std::string& figure) const;

  // Runs `obstab <args...> --config <the run's configuration>` in-process; throws
  // std::runtime_error with the command line and the command's error message when it does not
  // exit with code 0.
  void run(std::vector<std::string> args) const;
  // The same, returning the exit code instead of throwing (for runs that are expected to fail).
  // The command's warnings go to stderr; its error line is not printed but stored in *error.
  int run_status(std::vector<std::string> args, std::string* error = nullptr) const;
  // Path of a data file: DIR/data/<name>.
  std::string data(const std::string& name) const;
  // Reads a JSON file written by run().
  nlohmann::json read_json(const std::string& name) const;
  // Reads a CSV file written by run() as named columns of doubles (non-numeric cells -> NaN).
  std::map<std::string, std::vector<double>> read_csv(const std::string& name) const;

  // Adds a claim; a statement of a paper whose family's motor is not the paper's becomes
  // not_graded (see Verdict).
  void claim(Claim c);
  void figure(Figure f) { figures_.push_back(std::move(f)); }
  // An analysis or figure a part leaves out for this motor, with the reason: one line
  // "not run: <what> because <why>" in report.md and on stdout.
  void not_run(const std::string& what, const std::string& why) {
    not_run_.push_back("not run: " + what + " because " + why);
  }
  const std::vector<std::string>& not_run_notes() const { return not_run_; }
  std::ostream& progress() const;

  const std::vector<Claim>& claims() const { return claims_; }
  const std::vector<Figure>& figures() const { return figures_; }
  const std::string& out_dir() const { return out_dir_; }

 private:
  std::string out_dir_;
  std::string config_file_;
  const io::Config* config_;
  bool quiet_;
  std::map<std::string, bool> paper_motor_;
  std::map<std::string, std::string> motor_identity_;
  std::vector<Claim> claims_;
  std::vector<Figure> figures_;
  std::vector<std::string> not_run_;
};

struct ReproducePart {
  std::string name;
  std::string description;
  std::function<void(Reproduction&)> run;
};

// The parts, in the order they run (defined in src/cli/reproduce_parts.cpp).
const std::vector<ReproducePart>& reproduce_parts();

// Registers every command of obstab on cli (defined in main.cpp); reproduce uses it to run
// commands in-process.
void register_all_commands(Cli& cli);

// The embedded analysis/ scripts: file name -> contents (generated at build time).
const std::map<std::string, std::string>& analysis_scripts();

}  // namespace obstab::cli
