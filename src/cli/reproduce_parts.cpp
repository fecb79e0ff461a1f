// The parts of `obstab reproduce` (see reproduce.hpp). Each part runs obstab's own commands with
// the run's configuration, checks the papers' statements with the numbers obstab measured, and
// declares the figures of its data.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <map>

#include "obstab/constants.hpp"
#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/im/config.hpp"
#include "obstab/io/tables.hpp"
#include "obstab/pmsm/config.hpp"
#include "reproduce.hpp"

namespace obstab::cli {
namespace {

using nlohmann::json;
using Columns = std::map<std::string, std::vector<double>>;

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::string num(double v) { return fmt::format("{:.6g}", v); }

// ---- IM speeds of paper 002 as fractions of the configured motor's
//
// Paper 002's speeds are r/min of its motor, whose synchronous speed is 1800 r/min (= 1 p.u.).
// For another motor reproduce runs the same fractions of that motor's synchronous speed
// 60 f_N / (poles/2), and its slip frequencies the same fractions of its rated electrical
// frequency (paper: 2 pi 60 rad/s). paper_value x (motor's base / paper's base) is exact for the
// paper's motor (the factor is 1800 / 1800 = 60 / 60), so its values, file names and titles are
// the paper's integers.
constexpr double kPaperImSyncRpm = 1800.0;
constexpr double kPaperImFrequencyHz = 60.0;

struct ImScale {
  double sync_rpm = kPaperImSyncRpm;  // synchronous speed of the configured motor (r/min)
  double f_N = kPaperImFrequencyHz;   // its rated frequency (Hz)
  // Paper 002's r/min (of its 1800 r/min motor) -> the same fraction of this motor's (r/min).
  double rpm(double paper_rpm) const { return paper_rpm * sync_rpm / kPaperImSyncRpm; }
  // Paper 002's slip frequency (rad/s) -> the same fraction of this motor's rated frequency.
  double slip(double paper_slip) const { return paper_slip * f_N / kPaperImFrequencyHz; }
};

ImScale im_scale(const Reproduction& r) {
  const im::MotorParameters motor = im::read_motor(r.config());
  return {60.0 * motor.f_N / motor.pole_pairs(), motor.f_N};
}

// A speed or slip as a command-line argument: the shortest text that reads back as the same double.
std::string arg(double v) { return fmt::format("{}", v); }
// A speed or slip in file names, titles and texts: integers above 100, else 4 significant digits
// ("10", "1800" for the paper's motor; "8.333", "417", "1500" for a 1500 r/min one).
std::string label(double v) {
  return std::abs(v) >= 100 ? fmt::format("{:.0f}", v) : fmt::format("{:.4g}", v);
}

// A JSON list of [lo, hi] intervals as cli::intervals_text shows them, with 4 decimals.
std::string intervals_text(const json& intervals) {
  std::vector<core::Interval> v;
  for (const auto& iv : intervals) v.push_back({iv[0].get<double>(), iv[1].get<double>()});
  return cli::intervals_text(v, 4);
}

Eigen::MatrixXd matrix_from_json(const json& rows) {
  const auto n = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd A(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      A(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>();
  return A;
}

// ---------------------------------------------------------------- paper 001 (PMSM)

// Figure ranges in rad/s scale with omega_B: the observer gains are per unit of omega_B, so the
// loci of another motor sit about where the paper's would for omega_B = 2 pi 75 rad/s.
std::string scaled_range(double lo, double hi, double scale) {
  return fmt::format("[{:.4g}:{:.4g}]", lo * scale, hi * scale);
}

// The speeds (p.u.) where (38) crosses the imaginary axis: the boundaries of the unstable
// intervals of `pmsm stability` other than 0 (where the eigenvalue touches the origin).
std::vector<double> crossing_speeds(const json& stability) {
  std::vector<double> out;
  for (const auto& iv : stability["unstable"])
    for (const auto& b : iv)
      if (std::abs(b.get<double>()) > 1e-6) out.push_back(b.get<double>());
  return out;
}

void pmsm_poles(Reproduction& r) {
  const pmsm::ObserverTuning tuning = pmsm::read_observer_tuning(r.config());
  const double omega_B = 2 * pi<double> * pmsm::read_motor(r.config()).f_N;
  const double scale = omega_B / (2 * pi<double> * pmsm::MotorParameters{}.f_N);
  const std::string wd = num(tuning.omega_delta_pu);
  r.run({"pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--points", "401",
         "--format", "csv", "--out", r.data("pmsm_fig5a_flux_poles.csv")});
  r.run({"--set", "pmsm.observer.psi_schedule=scheduled", "pmsm", "poles", "--loop", "flux", "--speed-min",
         "-1", "--speed-max", "1", "--points", "401", "--format", "csv", "--out",
         r.data("pmsm_flux_poles_scheduled.csv")});
  const bool salient = pmsm::read_motor(r.config()).salient();  // (39) needs the HF injection
  if (salient)
    r.run({"pmsm", "poles", "--loop", "resistance", "--speed-min", "-" + wd, "--speed-max", wd, "--points",
           "261", "--format", "csv", "--out", r.data("pmsm_fig5c_resistance_poles.csv")});
  r.run({"pmsm", "stability", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--points", "2001",
         "--format", "json", "--out", r.data("pmsm_flux_stability.json")});
  const std::vector<double> crossings = crossing_speeds(r.read_json("pmsm_flux_stability.json"));
  r.figure({"pmsm_fig5a",
            r.figure_source("001", "Fig. 5(a)") +
                ": eigenvalues of (38), speed and PM-flux adaptation, nominal current, k_psi constant",
            "pmsm_poles.gp",
            {{"file", "pmsm_fig5a_flux_poles.csv"},
             {"title_text", "(38): speed and PM-flux adaptation, i_s = I_N (MTPA)"}}});
  r.figure({"pmsm_fig5b",
            r.figure_source("001", "Fig. 5(b)") + ": the vicinity of the origin of Fig. 5(a)",
            "pmsm_poles.gp",
            {{"file", "pmsm_fig5a_flux_poles.csv"},
             {"title_text", "(38), vicinity of the origin"},
             {"xrange", scaled_range(-120, 20, scale)},
             {"yrange", scaled_range(0, 120, scale)}}});
  // obstab's own zoom (the extracted paper gives no axis values for Fig. 5(b)) on the eigenvalue
  // that crosses the imaginary axis: at each speed from 0 to 2.5 times the crossing speed (the
  // crossing of largest magnitude, on its side) the eigenvalue of largest real part (upper
  // half-plane), with a margin.
  if (crossings.empty())
    r.not_run(
        "the zoom on the low-speed crossing of the imaginary axis (Fig. 5(a) closer still to the origin)",
        "the eigenvalues of (38) do not cross the imaginary axis on -1..1 p.u. (`pmsm stability`: no "
        "unstable interval ending away from 0)");
  if (!crossings.empty()) {
    double w_signed = 0;
    for (double w : crossings)
      if (std::abs(w) > std::abs(w_signed)) w_signed = w;
    const double w_cross = std::abs(w_signed);
    const Columns poles = r.read_csv("pmsm_fig5a_flux_poles.csv");
    std::map<double, std::pair<double, double>> critical;  // speed -> (re, im) of largest re
    for (std::size_t i = 0; i < poles.at("speed_pu").size(); ++i) {
      const double w = poles.at("speed_pu")[i], re = poles.at("re")[i], im = poles.at("im")[i];
      if (std::abs(w) > 2.5 * w_cross || w * w_signed < 0 || im < 0) continue;
      auto [it, fresh] = critical.emplace(w, std::make_pair(re, im));
      if (!fresh && re > it->second.first) it->second = {re, im};
    }
    double re_min = 0, im_max = 0;
    for (const auto& [w, p] : critical) {
      re_min = std::min(re_min, p.first);
      im_max = std::max(im_max, p.second);
    }
    const double y_top = std::max(1.0, 1.1 * im_max), x_left = std::min(-0.5, 1.1 * re_min);
    std::string at;
    for (double w : crossings) at += (at.empty() ? "" : ", ") + fmt::format("{:.4f}", w);
    r.figure({"pmsm_fig5b_origin",
              "Fig. 5(a) closer still to the origin: the low-speed crossing of the imaginary axis",
              "pmsm_poles.gp",
              {{"file", "pmsm_fig5a_flux_poles.csv"},
               {"title_text", fmt::format("(38), Im(s) < {:.3g} 1/s: the crossing at {} p.u.", y_top, at)},
               {"xrange", fmt::format("[{:.3g}:{:.3g}]", x_left, -0.25 * x_left)},
               {"yrange", fmt::format("[0:{:.3g}]", y_top)},
               {"cbmax", fmt::format("{:.3g}", 2.5 * w_cross)}}});
  }
  r.figure({"pmsm_fig5_scheduled",
            "Eigenvalues of (38) with k_psi scheduled by (35)",
            "pmsm_poles.gp",
            {{"file", "pmsm_flux_poles_scheduled.csv"},
             {"title_text", "(38) with k_{/Symbol y} = k_{/Symbol y}^{0} g({/Symbol w}) (35)"}}});
  if (!salient)
    r.not_run("Fig. 5(c), the eigenvalues of (39) (speed and R_s adaptation)",
              "the motor is non-salient (L_d = L_q): the HF injection that (39) rests on gives no position "
              "information");
  if (salient)
    r.figure({"pmsm_fig5c",
              r.figure_source("001", "Fig. 5(c)") +
                  ": eigenvalues of (39), speed and stator-resistance adaptation with HF injection",
              "pmsm_poles.gp",
              {{"file", "pmsm_fig5c_resistance_poles.csv"},
               {"title_text", "(39): speed and R_s adaptation, |{/Symbol w}| < {/Symbol w}_{/Symbol D}"},
               {"cbmax", wd},
               {"xrange", scaled_range(-110, 10, scale)},
               {"yrange", scaled_range(0, 60, scale)}}});
}

void pmsm_stability(Reproduction& r) {
  r.run({"pmsm", "stability", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--points", "2001",
         "--format", "json", "--out", r.data("pmsm_flux_stability.json")});
  const json flux = r.read_json("pmsm_flux_stability.json");
  double widest = 0;
  for (const auto& iv : flux["unstable"])
    widest = std::max({widest, std::abs(iv[0].get<double>()), std::abs(iv[1].get<double>())});
  r.claim(
      {"001",
       "Sec. IV-D1, Fig. 5(a): (38) with k_psi = 0.2 w_B L_d at nominal current is stable above 0.05 p.u.",
       "unstable speeds (p.u.): " + intervals_text(flux["unstable"]), holds(widest <= 0.05 + 1e-9),
       "boundaries refined to 1e-9 p.u. by bisection"});

  r.run({"pmsm", "stability", "--loop", "flux", "--model", "speed-only", "--speed-min", "-1", "--speed-max",
         "1", "--points", "2001", "--format", "json", "--out", r.data("pmsm_speed_only_stability.json")});
  const json speed_only = r.read_json("pmsm_speed_only_stability.json");
  auto width = [](const json& intervals) {
    double w = 0;
    for (const auto& iv : intervals) w += iv[1].get<double>() - iv[0].get<double>();
    return w;
  };
  const double w_flux = width(flux["unstable"]), w_speed = width(speed_only["unstable"]);
  r.claim(
      {"001",
       "Sec. IV-D1: PM-flux adaptation at low speeds would slightly enlarge the unstable region of the "
       "observer without it",
       fmt::format("unstable width {:.4f} p.u. with, {:.4f} p.u. without PM-flux adaptation ({})", w_flux,
                   w_speed, intervals_text(speed_only["unstable"])),
       holds(w_flux > w_speed),
       w_speed > 0
           ? fmt::format("graded on the enlargement, by {:.4f} p.u. ({:.0f} % relative); the paper does not "
                         "quantify 'slightly'",
                         w_flux - w_speed, 100 * (w_flux - w_speed) / w_speed)
           : std::string("no unstable region without PM-flux adaptation")});

  // (39) needs magnetic saliency (HF injection): for a non-salient motor its statements are
  // listed, not graded (such a motor is never the paper's).
  if (!pmsm::read_motor(r.config()).salient()) {
    const std::string na =
        "not applicable: non-salient motor (L_d = L_q), K_eps = 0, no HF-injection loop (39)";
    r.claim({"001", "Sec. IV-D2, Fig. 5(c): (39) at nominal current is stable on (-w_Delta, w_Delta)", na,
             Verdict::not_graded, ""});
    r.claim({"001", "Sec. IV-D2: the order of (39) drops from six to four at |w| = w_Delta", na,
             Verdict::not_graded, ""});
    return;
  }
  // Inside the open interval (-w_Delta, w_Delta): 1e-4 p.u. short of its ends.
  const double wd = pmsm::read_observer_tuning(r.config()).omega_delta_pu;
  const std::string inside = num(wd - 1e-4);
  r.run({"pmsm", "stability", "--loop", "resistance", "--speed-min", "-" + inside, "--speed-max", inside,
         "--points", "1001", "--format", "json", "--out", r.data("pmsm_resistance_stability.json")});
  const json res = r.read_json("pmsm_resistance_stability.json");
  r.claim({"001", "Sec. IV-D2, Fig. 5(c): (39) at nominal current is stable on (-w_Delta, w_Delta)",
           fmt::format("unstable speeds: {}; largest real part {} rad/s", intervals_text(res["unstable"]),
                       num(res["max_real_part"].get<double>())),
           holds(res["unstable"].empty() && res["max_real_part"].get<double>() < 0),
           "grid of 1001 speeds on ±" + inside + " p.u."});

  // Order drop at |w| = w_Delta: alpha_i -> 0 and k_R -> 0 by (17), (36).
  r.run({"pmsm", "matrix", "--loop", "resistance", "--speed", num(wd), "--format", "json", "--out",
         r.data("pmsm_resistance_matrix_w_delta.json")});
  const Eigen::MatrixXd A = matrix_from_json(r.read_json("pmsm_resistance_matrix_w_delta.json")["A"]);
  const Eigen::VectorXcd eig = core::eigenvalues(A);
  int zeros = 0;
  for (Eigen::Index i = 0; i < eig.size(); ++i)
    zeros += std::abs(eig(i)) < 1e-9 * std::max(1.0, A.norm()) ? 1 : 0;
  r.claim({"001", "Sec. IV-D2: the order of (39) drops from six to four at |w| = w_Delta",
           fmt::format("{} of {} eigenvalues are zero at w = w_Delta", zeros, eig.size()), holds(zeros == 2),
           ""});
}

void pmsm_map(Reproduction& r) {
  r.run({"pmsm",
         "map",
         "--loop",
         "flux",
         "--speed-min",
         "-1",
         "--speed-max",
         "1",
         "--speed-points",
         "201",
         "--current-min",
         "0.05",
         "--current-max",
         "1.5",
         "--current-points",
         "30",
         "--format",
         "csv",
         "--out",
         r.data("pmsm_flux_map.csv")});
  r.figure({"pmsm_flux_map",
            "Stability of (38) over speed and stator-current magnitude (MTPA, positive torque)",
            "stability_map.gp",
            {{"file", "pmsm_flux_map.csv"},
             {"xcol", "speed_pu"},
             {"ycol", "current_pu"},
             {"verdictcol", "verdict"},
             {"xlabel_text", "speed {/Symbol w}_{m0} (p.u.)"},
             {"ylabel_text", "stator current |i_s| (p.u.)"},
             {"title_text", "(38): speed x current stability map"}}});
  // The low-speed unstable band is a few columns of the full map: a zoom.
  r.run({"pmsm",
         "map",
         "--loop",
         "flux",
         "--speed-min",
         "-0.2",
         "--speed-max",
         "0.2",
         "--speed-points",
         "201",
         "--current-min",
         "0.05",
         "--current-max",
         "1.5",
         "--current-points",
         "30",
         "--format",
         "csv",
         "--out",
         r.data("pmsm_flux_map_low_speed.csv")});
  r.figure({"pmsm_flux_map_low_speed",
            "The low-speed part of the (38) stability map",
            "stability_map.gp",
            {{"file", "pmsm_flux_map_low_speed.csv"},
             {"xcol", "speed_pu"},
             {"ycol", "current_pu"},
             {"verdictcol", "verdict"},
             {"xlabel_text", "speed {/Symbol w}_{m0} (p.u.)"},
             {"ylabel_text", "stator current |i_s| (p.u.)"},
             {"title_text", "(38): speed x current stability map, |{/Symbol w}_{m0}| < 0.2 p.u."}}});
}

// Sampled-data analysis of the digital PMSM drive (docs/sampled.md): the equivalent s-plane
// eigenvalues of the drive against those of (38) (k_psi scheduled by (35), as the drive), above
// omega_Delta; the speed x sampling-frequency stability map with the drive's f_s marked.
void pmsm_sampled(Reproduction& r) {
  // A non-salient motor runs without the HF injection (as in pmsm-sim).
  const std::vector<std::string> injection =
      pmsm::read_motor(r.config()).salient() ? std::vector<std::string>{}
                                             : std::vector<std::string>{"--set", "sim.pmsm.injection=false"};
  const std::string wd = num(std::max(0.2, pmsm::read_observer_tuning(r.config()).omega_delta_pu * 1.5));
  r.run({"--set", "pmsm.observer.psi_schedule=scheduled", "pmsm", "poles", "--loop", "flux", "--speed-min",
         wd, "--speed-max", "1", "--points", "41", "--format", "csv", "--out",
         r.data("pmsm_sampled_continuous_poles.csv")});
  r.run(concat(injection, {"pmsm", "sampled", "poles", "--speed-min", wd, "--speed-max", "1", "--points",
                           "41", "--format", "csv", "--out", r.data("pmsm_sampled_poles.csv")}));
  r.run(
      concat(injection, {"pmsm", "sampled", "stability", "--speed-min", "-1", "--speed-max", "1", "--points",
                         "21", "--format", "json", "--out", r.data("pmsm_sampled_stability.json")}));
  const double f_s = 1.0 / r.read_json("pmsm_sampled_stability.json").at("sampling_period").get<double>();
  const double f_lo = std::min(2000.0, 0.4 * f_s), f_hi = std::max(10000.0, 2.0 * f_s);
  r.run(concat(injection, {"pmsm", "sampled", "map", "--speed-min", "-1", "--speed-max", "1", "--points",
                           "21", "--f-s-min", num(f_lo), "--f-s-max", num(f_hi), "--f-s-points", "17",
                           "--format", "csv", "--out", r.data("pmsm_sampled_map.csv")}));
  r.figure(
      {"pmsm_sampled_loci",
       "Eigenvalues of (38) (k_psi scheduled by (35)) and the equivalent s = ln(z) / (M T_s) of the sampled "
       "drive at f_s = " +
           num(f_s) + " Hz, " + wd + " .. 1 p.u., rated current",
       "sampled_loci.gp",
       {{"file", "pmsm_sampled_continuous_poles.csv"},
        {"sampled_file", "pmsm_sampled_poles.csv"},
        {"title_text", "(38) and the sampled drive at f_s = " + num(f_s) + " Hz"}}});
  r.figure(
      {"pmsm_sampled_map",
       "Stability of the sampled drive over speed and sampling frequency (spectral radius of the "
       "one-carrier-period map < 1), rated current; dashed: the drive's f_s",
       "stability_map.gp",
       {{"file", "pmsm_sampled_map.csv"},
        {"xcol", "speed_pu"},
        {"ycol", "f_s"},
        {"xlabel_text", "speed {/Symbol w}_{m0} (p.u.)"},
        {"ylabel_text", "sampling frequency f_s (Hz)"},
        {"title_text", "sampled drive: speed x f_s stability map"},
        {"hline", num(f_s)},
        {"hline_text", (r.paper_motor("001") && f_s == 5000.0 ? "paper 001: f_s = " : "the drive: f_s = ") +
                           num(f_s) + " Hz"}}});
}

// Time-domain PMSM drive (paper 001, Section V).

// Index of the first sample with t >= time.
std::size_t at(const Columns& c, double time) {
  const auto& t = c.at("t");
  return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin());
}

// Relative error |x_est - x| / |x| of two columns at sample i.
double rel(const Columns& c, const std::string& x, std::size_t i) {
  return std::abs(c.at(x + "_est")[i] - c.at(x)[i]) / std::abs(c.at(x)[i]);
}

// First time in [t0, t1) after which the relative error of x stays below tol (NaN if never).
double settling_time(const Columns& c, const std::string& x, double t0, double t1, double tol) {
  const std::size_t i0 = at(c, t0), i1 = std::min(at(c, t1), c.at("t").size());
  double settled = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = i0; i < i1; ++i) {
    if (rel(c, x, i) >= tol)
      settled = std::numeric_limits<double>::quiet_NaN();
    else if (std::isnan(settled))
      settled = c.at("t")[i];
  }
  return settled;
}

double mean_abs(const std::vector<double>& v, std::size_t i0, std::size_t i1) {
  double s = 0;
  for (std::size_t i = i0; i < i1; ++i) s += std::abs(v[i]);
  return i1 > i0 ? s / static_cast<double>(i1 - i0) : 0.0;
}

const std::map<std::string, std::string> kPmsmPanels = {{"p1", "omega_m omega_m_est omega_m_ref"},
                                                        {"y1", "speed (rad/s)"},
                                                        {"p2", "T_L T_e T_e_est"},
                                                        {"y2", "torque (N m)"},
                                                        {"p3", "theta_m_err"},
                                                        {"y3", "position error (rad)"}};

Figure pmsm_sim_figure(const std::string& name, const std::string& title, const std::string& file,
                       std::map<std::string, std::string> extra) {
  Figure f{name, title, "timeseries.gp", kPmsmPanels};
  f.variables["file"] = file;
  f.variables["title_text"] = title.substr(0, title.find(':'));
  for (auto& [k, v] : extra) f.variables[k] = v;
  return f;
}

void pmsm_sim(Reproduction& r) {
  // A non-salient motor runs without the HF injection (it gives no position information); the
  // resistance adaptation of Figs. 10, 13 needs it.
  const bool salient = pmsm::read_motor(r.config()).salient();
  const std::vector<std::string> injection =
      salient ? std::vector<std::string>{} : std::vector<std::string>{"--set", "sim.pmsm.injection=false"};
  // Fig. 7: PM-flux adaptation.
  r.run(concat(injection, {"simulate", "pmsm", "--scenario", "flux-adaptation", "--record-every", "5",
                           "--format", "csv", "--out", r.data("pmsm_fig7_flux_adaptation.csv")}));
  const Columns f7 = r.read_csv("pmsm_fig7_flux_adaptation.csv");
  const double err_before_load = rel(f7, "psi_pm", at(f7, 0.99));
  double worst_after_load = 0;
  for (std::size_t i = at(f7, 1.0); i < f7.at("t").size(); ++i)
    worst_after_load = std::max(worst_after_load, rel(f7, "psi_pm", i));
  r.claim({"001",
           "Sec. V-A, Fig. 7: a 15 % PM-flux error is practically removed after the acceleration, and the "
           "nominal load step does not disturb the estimate",
           fmt::format("|psi_pm error| {:.2f} % at t = 0.99 s, at most {:.2f} % after the load step at 1 s",
                       100 * err_before_load, 100 * worst_after_load),
           holds(err_before_load < 0.02 && worst_after_load < 0.02),
           "'practically removed' read as below 2 %"});
  r.figure(pmsm_sim_figure("pmsm_fig7",
                           r.figure_source("001", "Fig. 7") + ": PM-flux adaptation (simulation)",
                           "pmsm_fig7_flux_adaptation.csv",
                           {{"p4", "psi_pm psi_pm_est"}, {"y4", "PM flux (Vs)"}}));

  if (!salient) {
    r.not_run("the Fig. 10 and Fig. 13 simulations (stator-resistance adaptation, 15 % and 28 % R_s error)",
              "the motor is non-salient (L_d = L_q): without HF injection the drive has no resistance "
              "adaptation (39)");
    const std::string na =
        "not applicable: non-salient motor (L_d = L_q), no HF injection, no resistance adaptation";
    for (const char* statement :
         {"Sec. V-B, Fig. 10: the R_s estimate converges close to the actual resistance in less than 1 s",
          "Sec. V-B, Fig. 13: with a 15 % R_s error the position error after the acceleration at 2 s is "
          "smaller with the "
          "resistance adaptation",
          "Sec. V-B: with a 28 % resistance error the drive becomes unstable without the resistance "
          "adaptation"})
      r.claim({"001", statement, na, Verdict::not_graded, ""});
    return;
  }
  // Fig. 10: stator-resistance adaptation.
  r.run({"simulate", "pmsm", "--scenario", "resistance-adaptation", "--record-every", "5", "--format", "csv",
         "--out", r.data("pmsm_fig10_resistance_adaptation.csv")});
  const Columns f10 = r.read_csv("pmsm_fig10_resistance_adaptation.csv");
  const double t_end10 = f10.at("t").back();
  const double s1 = settling_time(f10, "R_s", 1.0, 2.0, 0.05) - 1.0;
  const double s2 = settling_time(f10, "R_s", 2.0, t_end10 + 1.0, 0.05) - 2.0;
  r.claim({"001",
           "Sec. V-B, Fig. 10: the R_s estimate converges close to the actual resistance in less than 1 s "
           "(after the load step at 1 s and after the 1-ohm step of R_s at 2 s)",
           fmt::format("within 5 % after {:.2f} s (load step) and {:.2f} s (R_s step)", s1, s2),
           holds(s1 < 1.0 && s2 < 1.0), "'close' read as within 5 % and staying there; NaN = never"});
  r.figure(pmsm_sim_figure(
      "pmsm_fig10", r.figure_source("001", "Fig. 10") + ": stator-resistance adaptation (simulation)",
      "pmsm_fig10_resistance_adaptation.csv",
      {{"p4", "omega_eps"}, {"y4", "w_eps (rad/s)"}, {"p5", "R_s R_s_est"}, {"y5", "R_s (ohm)"}}));

  // Fig. 13: 15 % resistance error, with and without adaptation.
  double err[2];
  const char* modes[2] = {"on", "off"};
  for (int k = 0; k < 2; ++k) {
    const std::string name = fmt::format("pmsm_fig13_resistance_error_adaptation_{}.csv", modes[k]);
    r.run({"simulate", "pmsm", "--scenario", "resistance-error", "--adaptation", modes[k], "--record-every",
           "5", "--format", "csv", "--out", r.data(name)});
    const Columns c = r.read_csv(name);
    err[k] = mean_abs(c.at("theta_m_err"), at(c, 2.5), c.at("t").size());
    r.figure(
        pmsm_sim_figure(fmt::format("pmsm_fig13{}", k == 0 ? "b" : "a"),
                        fmt::format("{}: 15 % R_s error, adaptation {} (simulation)",
                                    r.figure_source("001", k == 0 ? "Fig. 13(b)" : "Fig. 13(a)"), modes[k]),
                        name, {{"p4", "R_s R_s_est"}, {"y4", "R_s (ohm)"}}));
  }
  r.claim(
      {"001",
       "Sec. V-B, Fig. 13: with a 15 % R_s error the position error after the acceleration at 2 s is smaller "
       "with the resistance adaptation",
       fmt::format("mean |theta_m_err| on t > 2.5 s: {:.4f} rad with, {:.4f} rad without adaptation", err[0],
                   err[1]),
       holds(err[0] < err[1]), ""});
  const int lost = r.run_status({"simulate", "pmsm", "--scenario", "resistance-error", "--adaptation", "off",
                                 "--resistance-error", "1.28", "--record-every", "50", "--format", "csv",
                                 "--out", r.data("pmsm_resistance_error_28pct_off.csv")});
  double worst = 0;
  if (lost == 0) {
    const Columns c = r.read_csv("pmsm_resistance_error_28pct_off.csv");
    for (std::size_t i = at(c, 2.0); i < c.at("t").size(); ++i)
      worst = std::max(worst, std::abs(c.at("theta_m_err")[i]));
  }
  const bool unstable = lost != 0 || worst > pi<double> / 2;
  r.claim(
      {"001",
       "Sec. V-B: with a 28 % resistance error the drive becomes unstable without the resistance adaptation",
       lost != 0 ? "simulation diverged (non-finite states)"
                 : fmt::format("largest |theta_m_err| after 2 s: {:.3f} rad", worst),
       holds(unstable), "unstable = diverged or position error beyond pi/2 after the acceleration"});
}

// ---------------------------------------------------------------- paper 002 (induction motor)

// Dominant pole (smallest |Re|) of a list of {"re":..,"im":..} objects.
std::complex<double> dominant_pole(const json& poles) {
  std::complex<double> best(-std::numeric_limits<double>::infinity(), 0);
  for (const auto& p : poles) {
    const std::complex<double> z(p["re"].get<double>(), p["im"].get<double>());
    if (z.real() > best.real()) best = z;
  }
  return best;
}

std::string pole_text(std::complex<double> z) {
  return fmt::format("{:.1f} {} j{:.1f} rad/s", z.real(), z.imag() < 0 ? "-" : "+", std::abs(z.imag()));
}

void im_poles(Reproduction& r) {
  const ImScale s = im_scale(r);
  const double lo = s.rpm(10), hi = s.rpm(1800);  // paper: 10 to 1800 r/min
  for (const char* k : {"1", "1.3"})
    r.run({"im", "poles", "--method", "conventional", "--k", k, "--speed-rpm-min", arg(lo), "--speed-rpm-max",
           arg(hi), "--points", "180", "--format", "csv", "--out",
           r.data(fmt::format("im_fig3_poles_conventional_k{}.csv", k))});
  r.run({"im", "poles", "--method", "proposed", "--speed-rpm-min", arg(lo), "--speed-rpm-max", arg(hi),
         "--points", "180", "--format", "csv", "--out", r.data("im_fig6_poles_proposed.csv")});
  const im::MotorParameters motor = im::read_motor(r.config());
  const std::string zeta = num(im::read_observer(r.config()).zeta);
  const std::string gains_json = "im_gains_conventional_" + label(hi) + ".json";
  r.run({"im", "gains", "--method", "conventional", "--k", "1", "--speed-rpm", arg(hi), "--format", "json",
         "--out", r.data(gains_json)});
  const json g = r.read_json(gains_json);
  std::string motor_text;
  for (const auto& p : g["motor_poles"])
    if (p["im"].get<double>() >= 0)
      motor_text += (motor_text.empty() ? "" : ", ") +
                    fmt::format("{:.1f} ± j{:.1f}", p["re"].get<double>(), p["im"].get<double>());
  bool near_paper = false;
  for (const auto& p : g["motor_poles"])
    near_paper = near_paper || (std::abs(p["re"].get<double>() + 160) < 30 &&
                                std::abs(std::abs(p["im"].get<double>()) - 10) < 15);
  r.figure(
      {"im_fig3",
       r.figure_source("002", "Fig. 3") +
           fmt::format(": observer poles with the conventional gains (k = 1) and motor poles, {} to {} r/min "
                       "(motor poles at {} r/min: ",
                       label(lo), label(hi), label(hi)) +
           motor_text + " rad/s)",
       "im_poles.gp",
       {{"file", "im_fig3_poles_conventional_k1.csv"}, {"title_text", "conventional gains (12), k = 1"}}});
  r.figure({"im_fig3_k13",
            "Observer poles with the conventional gains, k = 1.3 (the experiments' value)",
            "im_poles.gp",
            {{"file", "im_fig3_poles_conventional_k1.3.csv"},
             {"title_text", "conventional gains (12), k = 1.3"}}});
  r.figure({"im_fig6",
            r.figure_source("002", "Fig. 6") + ": observer poles with the proposed gains (22), zeta = " +
                zeta + ", w_n = max(|w_r|, w_n,min)",
            "im_poles.gp",
            {{"file", "im_fig6_poles_proposed.csv"}, {"title_text", "proposed gains (22), zeta = " + zeta}}});

  const auto observer = dominant_pole(g["observer_poles"]);
  const double w_e = motor.rpm_to_electrical(hi);  // electrical rad/s at the synchronous speed (slip 0)
  // Trace of A(w_r) of (3), complex form: a_r11 - 1/tau_r, independent of the speed.
  const double re_sum = -(motor.R_s / (motor.sigma() * motor.L_s) + motor.R_r / (motor.sigma() * motor.L_r));
  r.claim({"002", "Sec. III-C: at 1800 r/min the dominant motor pole is about -160 ± j10 rad/s",
           "motor poles " + motor_text + " rad/s", holds(near_paper),
           fmt::format(
               "tolerance ±30 rad/s on Re, ±15 rad/s on Im. The real parts of the two motor poles add up to "
               "-(R_s/(sigma L_s) + R_r/(sigma L_r)) = {:.0f} rad/s at every speed, so -160 ± j10 cannot be "
               "a pole "
               "of this motor unless the other pole were unstable (the paper's Fig. 3 may use other data)",
               re_sum)});
  // Graded by the location: the distance of obstab's dominant observer pole to the claimed one
  // (or its conjugate) relative to the claimed |p|; PASS within 25 %, PARTIAL within 50 %.
  const std::complex<double> claimed(-160, 40);
  const double distance = std::min(std::abs(observer - claimed), std::abs(observer - std::conj(claimed)));
  const double rel_distance = distance / std::abs(claimed);
  double nearest_rel = INFINITY;
  for (const auto& p : g["observer_poles"]) {
    const std::complex<double> z(p["re"].get<double>(), p["im"].get<double>());
    nearest_rel = std::min(nearest_rel, std::min(std::abs(z - claimed), std::abs(z - std::conj(claimed))) /
                                            std::abs(claimed));
  }
  r.claim(
      {"002",
       "Sec. IV, Fig. 3: with k = 1 the dominant observer poles at 1800 r/min (about -160 ± j40, 165 rad/s) "
       "are slower than the 377 rad/s operating frequency",
       fmt::format(
           "dominant observer pole {}, |p| = {:.0f} rad/s vs w = {:.0f} rad/s; its distance to -160 ± j40 is "
           "{:.0f} % of 165 rad/s (nearest observer pole: {:.0f} %)",
           pole_text(observer), std::abs(observer), w_e, 100 * rel_distance, 100 * nearest_rel),
       rel_distance <= 0.25  ? holds(std::abs(observer) < w_e)
       : rel_distance <= 0.5 ? Verdict::partial
                             : Verdict::fail,
       fmt::format(
           "graded by the location (PASS within 25 % of |p|, PARTIAL within 50 %), not by |p| < w alone, "
           "which holds ({:.0f} < {:.0f} rad/s) but only by {:.1f} %. Erratum: with k = 1 the observer poles "
           "of "
           "(12) are the motor poles (the paper says so), whose real parts add up to {:.0f} rad/s; -160 ± "
           "j40 "
           "cannot be reproduced from (3), (12) and Table I, and contradicts the paper's own -160 ± j10 for "
           "the "
           "motor at the same speed",
           std::abs(observer), w_e, 100 * (1 - std::abs(observer) / w_e), re_sum)});
}

void im_bode(Reproduction& r) {
  const ImScale scale = im_scale(r);
  std::vector<double> rpms;         // paper: 100, 500, 1000, 1800 r/min
  std::vector<std::string> speeds;  // their labels
  for (double paper_rpm : {100.0, 500.0, 1000.0, 1800.0}) {
    rpms.push_back(scale.rpm(paper_rpm));
    speeds.push_back(label(rpms.back()));
  }
  const char* methods[2] = {"conventional", "proposed"};
  const std::string zeta = num(im::read_observer(r.config()).zeta);
  // Per method and speed: the gain crossover w_gc of the speed loop (10) of that method (slip 0,
  // as the Bode data). Per speed the speed-loop band is 0.1 rad/s <= w <= the larger crossover of
  // the two gain sets (where the phase of G'22 sets the phase margin of either loop); the most
  // negative phase of G'22 on that band, the same band for both gain sets, and on all of
  // 0.1..1e4 rad/s.
  double w_gc[2][4], band[4], band_phase[2][4], full_phase[2] = {0, 0};
  Columns bode[2][4];
  for (int m = 0; m < 2; ++m) {
    std::string files, titles, marks;
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      const std::string& rpm = speeds[i];
      const std::string rpm_arg = arg(rpms[i]);
      const std::string name = fmt::format("im_fig{}_bode_{}_{}rpm.csv", m == 0 ? 4 : 7, methods[m], rpm);
      std::vector<std::string> args = {"im",       "bode", "--method", methods[m],  "--speed-rpm", rpm_arg,
                                       "--w-min",  "0.1",  "--w-max",  "10000",     "--points",    "400",
                                       "--format", "csv",  "--out",    r.data(name)};
      if (m == 0) args.insert(args.begin() + 4, {"--k", "1.3"});
      r.run(args);
      const std::string loop = fmt::format("im_fig{}_loop_{}_{}rpm.json", m == 0 ? 4 : 7, methods[m], rpm);
      std::vector<std::string> loop_args = {"im",          "bode",    "--loop", "--method",  methods[m],
                                            "--speed-rpm", rpm_arg,   "--slip", "0",         "--w-min",
                                            "0.1",         "--w-max", "10000",  "--points",  "2",
                                            "--format",    "json",    "--out",  r.data(loop)};
      if (m == 0) loop_args.insert(loop_args.begin() + 5, {"--k", "1.3"});
      r.run(loop_args);
      const json gc = r.read_json(loop)["margins"]["gain_crossover_w"];
      w_gc[m][i] = gc.is_null() ? std::numeric_limits<double>::quiet_NaN() : gc.get<double>();
      bode[m][i] = r.read_csv(name);
      for (double ph : bode[m][i].at("phase_deg")) full_phase[m] = std::min(full_phase[m], ph);
      files += (files.empty() ? "" : " ") + name;
      titles += (titles.empty() ? "" : " ") + rpm + "_r/min";
      marks += (marks.empty() ? "" : " ") +
               (std::isfinite(w_gc[m][i]) ? fmt::format("{:.6g}", w_gc[m][i]) : std::string("NaN"));
    }
    r.figure(
        {fmt::format("im_fig{}", m == 0 ? 4 : 7),
         fmt::format("{}: Bode plot of G'22(s), {} gains{}; dashed: gain crossover of the speed loop (10)",
                     r.figure_source("002", m == 0 ? "Fig. 4" : "Fig. 7"), methods[m],
                     m == 0 ? " (k = 1.3)" : " (zeta = " + zeta + ")"),
         "bode.gp",
         {{"files", files},
          {"titles", titles},
          {"marks", marks},
          {"title_text",
           fmt::format("G′_{{22}}(s), {} gains (dashed: speed-loop gain crossover)", methods[m])}}});
  }
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    band[i] = std::max(w_gc[0][i], w_gc[1][i]);  // NaN when either loop has no crossover
    for (int m = 0; m < 2; ++m) {
      band_phase[m][i] = 0;
      for (std::size_t k = 0; k < bode[m][i].at("phase_deg").size(); ++k)
        if (bode[m][i].at("w_rad_s")[k] <= band[i])
          band_phase[m][i] = std::min(band_phase[m][i], bode[m][i].at("phase_deg")[k]);
    }
  }
  auto band_text = [&](std::size_t i) {
    return std::isfinite(band[i])
               ? fmt::format("w <= {:.3g} rad/s (w_gc {:.3g} conventional, {:.3g} proposed)", band[i],
                             w_gc[0][i], w_gc[1][i])
               : std::string("no gain crossover in 0.1..1e4 rad/s");
  };
  // Fig. 4: 'nearly -90' read as -95 to -70 deg on the speed-loop band.
  std::string held, missed, detail;
  int n_held = 0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const bool ok = std::isfinite(band[i]) && band_phase[0][i] <= -70 && band_phase[0][i] >= -95;
    n_held += ok ? 1 : 0;
    (ok ? held : missed) += ((ok ? held : missed).empty() ? "" : ", ") + speeds[i];
    detail += (detail.empty() ? "" : "; ") +
              fmt::format("{} r/min: {:.1f} deg on {}", speeds[i], band_phase[0][i], band_text(i));
  }
  auto where = [](const std::string& yes, const std::string& no) {
    return "holds at " + (yes.empty() ? std::string("no speed") : yes + " r/min") + ", not at " +
           (no.empty() ? std::string("any other") : no + " r/min");
  };
  r.claim({"002", "Sec. III-A, Fig. 4: the phase of G'22 with the conventional gains reaches nearly -90 deg",
           fmt::format("{}; {} (k = 1.3; on all of 0.1..1e4 rad/s: {:.1f} deg)", where(held, missed), detail,
                       full_phase[0]),
           holds_in(n_held, static_cast<int>(speeds.size())),
           "'nearly -90' read as -95 to -70 deg on the speed-loop band: 0.1 rad/s up to the larger gain "
           "crossover w_gc "
           "of the speed loops (10) of the two gain sets, slip 0. Above the band the phase of G'22 tends to "
           "-90 deg for any gains (see Fig. 7), so the "
           "whole frequency range would not distinguish the gains"});
  // Fig. 7: on the band of each gain set, proposed >= -50 deg and conventional / proposed > 1.5.
  held.clear();
  missed.clear();
  detail.clear();
  n_held = 0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const bool ok = std::isfinite(band[i]) && band_phase[1][i] >= -50 && band_phase[1][i] < 0 &&
                    band_phase[0][i] / band_phase[1][i] > 1.5;
    n_held += ok ? 1 : 0;
    (ok ? held : missed) += ((ok ? held : missed).empty() ? "" : ", ") + speeds[i];
    detail += (detail.empty() ? "" : "; ") +
              fmt::format("{} r/min: {:.1f} deg proposed, {:.1f} deg conventional on {}", speeds[i],
                          band_phase[1][i], band_phase[0][i], band_text(i));
  }
  r.claim({"002",
           "Sec. III-C, Fig. 7: with the proposed gains the phase lag is reduced to at most about 45 deg, "
           "half the "
           "conventional one",
           fmt::format("{}; {}", where(held, missed), detail),
           holds_in(n_held, static_cast<int>(speeds.size())),
           "on the speed-loop band, the same for both gain sets (0.1 rad/s up to the larger gain crossover "
           "w_gc of "
           "their speed loops (10), slip 0): 'up to -45' read as >= -50 deg, 'twice' as a ratio > 1.5. G'22 "
           "tends to 1/(c s) at high frequency "
           "(the numerator of (9) is of degree 3, the denominator of degree 4), so its phase tends to -90 "
           "deg for any "
           "gains: the paper's -45 deg can only hold on a limited frequency range, which it does not give"});
}

void im_critical(Reproduction& r) {
  const double sync = im_scale(r).rpm(1800);  // paper: ±1800 r/min
  double max_abs[2] = {0, 0};
  const char* methods[2] = {"conventional", "proposed"};
  for (int m = 0; m < 2; ++m) {
    const std::string name = fmt::format("im_critical_{}.csv", methods[m]);
    std::vector<std::string> args = {"im",
                                     "critical",
                                     "--method",
                                     methods[m],
                                     "--speed-rpm-min",
                                     arg(-sync),
                                     "--speed-rpm-max",
                                     arg(sync),
                                     "--points",
                                     "361",
                                     "--format",
                                     "csv",
                                     "--out",
                                     r.data(name)};
    if (m == 0) args.insert(args.begin() + 4, {"--k", "1.3"});
    r.run(args);
    const auto table = r.read_csv(name);  // a named table: .at() of a temporary would dangle in the loop
    for (double wc : table.at("omega_c")) max_abs[m] = std::max(max_abs[m], std::abs(wc));
  }
  r.figure({"im_critical",
            "Critical frequency w_c (14), (19) against rotor speed",
            "im_critical.gp",
            {{"files", "im_critical_conventional.csv im_critical_proposed.csv"},
             {"titles", "conventional_k=1.3 proposed"}}});
  r.claim({"002",
           "Sec. III-B: with the conventional gains the critical frequency (14) is non-zero, so an unstable "
           "region exists",
           fmt::format("max |w_c| = {} rad/s over ±{} r/min", num(max_abs[0]), label(sync)),
           holds(max_abs[0] > 1e-3), ""});
  r.claim({"002", "Sec. III-C, (19)-(22): with the proposed gains the critical frequency is zero",
           fmt::format("max |w_c| = {} rad/s over ±{} r/min", num(max_abs[1]), label(sync)),
           holds(max_abs[1] < 1e-9), ""});
}

void im_map(Reproduction& r) {
  const char* methods[2] = {"conventional", "proposed"};
  const ImScale scale = im_scale(r);
  const double speed = scale.rpm(300), slip = scale.slip(30);  // paper: ±300 r/min x ±30 rad/s
  for (int m = 0; m < 2; ++m) {
    std::vector<std::string> grid = {"--speed-rpm-min", arg(-speed), "--speed-rpm-max", arg(speed),
                                     "--speed-points",  "61",        "--slip-min",      arg(-slip),
                                     "--slip-max",      arg(slip),   "--slip-points",   "61"};
    for (const char* format : {"csv", "json"}) {
      std::vector<std::string> args = {"im", "map", "--method", methods[m]};
      if (m == 0) args.insert(args.end(), {"--k", "1.3"});
      args.insert(args.end(), grid.begin(), grid.end());
      args.insert(args.end(),
                  {"--format", format, "--out", r.data(fmt::format("im_map_{}.{}", methods[m], format))});
      r.run(args);
    }
    r.figure({fmt::format("im_map_{}", methods[m]),
              fmt::format("Stability of the linearized observer + speed adaptation (5 states), {} gains",
                          methods[m]),
              "stability_map.gp",
              {{"file", fmt::format("im_map_{}.csv", methods[m])},
               {"xcol", "speed_rpm"},
               {"ycol", "slip"},
               {"xlabel_text", "rotor speed (r/min)"},
               {"ylabel_text", "slip frequency (rad/s)"},
               {"title_text", fmt::format("speed x slip stability map, {} gains", methods[m])}}});
  }
  const auto conv = r.read_csv("im_map_conventional.csv");
  int unstable = 0, regenerating = 0;
  for (std::size_t i = 0; i < conv.at("stable").size(); ++i)
    if (conv.at("stable")[i] < 0.5 &&
        std::abs(conv.at("omega_e")[i]) > 1e-9) {  // w_e = 0: unobservable for any gains
      ++unstable;
      regenerating += conv.at("speed_rpm")[i] * conv.at("slip")[i] < 0 ? 1 : 0;
    }
  r.claim({"002", "Sec. I, III-B: the conventional gains have an unstable region in regenerating operation",
           fmt::format("{} unstable points (w_e != 0) of {}, {} of them regenerating (speed x slip < 0)",
                       unstable, conv.at("stable").size(), regenerating),
           holds(unstable > 0 && regenerating == unstable),
           fmt::format("grid ±{} r/min x ±{} rad/s slip, k = 1.3", label(speed), label(slip))});
  const json prop = r.read_json("im_map_proposed.json");
  const json convj = r.read_json("im_map_conventional.json");
  const auto propc = r.read_csv("im_map_proposed.csv");
  int prop_unstable = 0;
  for (std::size_t i = 0; i < propc.at("stable").size(); ++i)
    prop_unstable += propc.at("stable")[i] < 0.5 && std::abs(propc.at("omega_e")[i]) > 1e-9 ? 1 : 0;
  const long n_prop = prop["summary"]["unstable_points"].get<long>(),
             n_conv = convj["summary"]["unstable_points"].get<long>();
  // PASS: no unstable point left where the speed is observable (w_e != 0); PARTIAL: fewer than
  // the conventional gains, but some.
  r.claim(
      {"002", "Sec. III-C: the proposed gains minimise the unstable region",
       fmt::format("unstable points: {} (proposed; {} with w_e != 0) vs {} (conventional; {} with w_e != 0)",
                   n_prop, prop_unstable, n_conv, unstable),
       prop_unstable == 0         ? Verdict::pass
       : prop_unstable < unstable ? Verdict::partial
                                  : Verdict::fail,
       "graded on the points with w_e != 0: at w_e = 0 no observer can see the speed"});
  const double agree_conv = convj["summary"]["critical_condition_agreement"].get<double>();
  const double agree_prop = prop["summary"]["critical_condition_agreement"].get<double>();
  r.claim({"002", "Sec. III-B: condition (13) predicts the stability of the speed-adaptive observer",
           fmt::format("agreement with the 5-state eigenvalues: {:.1f} % (conventional), {:.1f} % (proposed)",
                       100 * agree_conv, 100 * agree_prop),
           holds_in((agree_conv > 0.9 ? 1 : 0) + (agree_prop > 0.9 ? 1 : 0), 2),
           "(13) is a high-gain approximation: > 90 % expected for both gain sets (PARTIAL: for one)"});
}

// Time-domain IM drive (paper 002, Section IV, in simulation).
const std::map<std::string, std::string> kImPanels = {{"p1", "speed_rpm speed_rpm_est speed_rpm_ref"},
                                                      {"y1", "speed (r/min)"},
                                                      {"p2", "T_L T_e"},
                                                      {"y2", "torque (N m)"},
                                                      {"p3", "rotor_flux rotor_flux_est"},
                                                      {"y3", "rotor flux (Vs)"},
                                                      {"p4", "i_ds i_ds_est"},
                                                      {"y4", "i_ds, stationary frame (A)"},
                                                      {"p5", "current_error"},
                                                      {"y5", "|e_i| (A)"},
                                                      {"logy5", "1"}};

// NaN for an empty range (a run that stopped before i0).
double rms(const std::vector<double>& v, std::size_t i0, std::size_t i1) {
  double s = 0;
  for (std::size_t i = i0; i < i1; ++i) s += v[i] * v[i];
  return i1 > i0 ? std::sqrt(s / static_cast<double>(i1 - i0)) : std::numeric_limits<double>::quiet_NaN();
}

void im_sim(Reproduction& r) {
  const char* methods[2] = {"conventional", "proposed"};
  // The scenarios' speeds are p.u. of the synchronous speed: the paper's r/min of its motor, the
  // same fractions of this one's.
  const ImScale scale = im_scale(r);
  auto rpm_at = [&](double paper_rpm) { return label(scale.rpm(paper_rpm)) + " r/min"; };
  const std::vector<std::pair<std::string, std::string>> scenarios =
      {{"steady-100", "Fig. 8: " + rpm_at(100) + " steady state"},
       {"steady-1800", "Fig. 9: " + rpm_at(1800) + " steady state"},
       {"motoring-30", "Fig. 10: " + rpm_at(30) + " motoring, 125 % and 150 % load steps"},
       {"regenerating-110", "Fig. 11: " + rpm_at(110) + " regenerating, 125 % and 150 % load steps"},
       {"motoring-1800", "Fig. 12: " + rpm_at(1800) + " motoring, 125 % and 150 % load steps"},
       {"regenerating-1800", "Fig. 13: " + rpm_at(1800) + " regenerating, 125 % and 150 % load steps"},
       {"ramp-110", "Fig. 14: " + rpm_at(110) + " regenerating, 0 to 150 % load ramp over 15 s"},
       {"unstable-regen", "a regenerating point inside the conventional gains' unstable region"}};
  std::map<std::string, double> end_time, error_rms;
  // The operating point the unstable-regen scenario picked for this motor (from its run): speed
  // reference and load in % of the rated torque.
  std::string picked;
  const double rated_torque = im::read_motor(r.config()).rated_torque();
  // "Fig. 8: 100 r/min steady state" -> "Paper 002 Fig. 8: ..." or "Your motor (as paper 002 Fig. 8): ..."
  auto paper_title = [&](const std::string& title) {
    const auto colon = title.find(':');
    if (title.rfind("Fig.", 0) == 0 && colon != std::string::npos)
      return r.figure_source("002", title.substr(0, colon)) + title.substr(colon);
    return r.paper_motor("002") ? "Paper 002 Sec. III-B: " + title
                                : "Your motor: the point " + picked + " (" + title + ")";
  };
  for (const auto& [scenario, title] : scenarios) {
    for (int m = 0; m < 2; ++m) {
      // The experiments of Figs. 10-14 use the proposed gains only; both are run where the paper compares.
      const bool compare = scenario.rfind("steady", 0) == 0 || scenario == "unstable-regen";
      if (m == 0 && !compare) continue;
      const std::string name = fmt::format("im_sim_{}_{}.csv", scenario, methods[m]);
      std::vector<std::string> args = {"simulate", "im", "--scenario", scenario, "--method", methods[m]};
      if (m == 0) args.insert(args.end(), {"--k", "1.3"});
      args.insert(args.end(), {"--format", "csv", "--out", r.data(name)});
      r.run(args);
      const Columns c = r.read_csv(name);
      if (scenario == "unstable-regen" && picked.empty())
        picked = fmt::format("{} r/min, {:.0f} % load", label(c.at("speed_rpm_ref").front()),
                             100 * c.at("T_L").front() / rated_torque);
      end_time[name] = c.at("t").back();
      error_rms[name] = rms(c.at("current_error"), at(c, 0.05), c.at("t").size());
      Figure f{"im_sim_" + scenario + "_" + methods[m],
               fmt::format("{} ({} gains, simulation)", paper_title(title), methods[m]), "timeseries.gp",
               kImPanels};
      f.variables["file"] = name;
      f.variables["title_text"] = fmt::format("{}, {} gains", scenario, methods[m]);
      r.figure(f);
    }
  }
  const std::string conv_csv = "im_sim_steady-1800_conventional.csv",
                    prop_csv = "im_sim_steady-1800_proposed.csv";
  const double conv = error_rms[conv_csv], prop = error_rms[prop_csv];
  // A run that lost the speed estimate before 0.05 s has no RMS: its error is the larger one when
  // the other run lasted longer.
  auto rms_text = [&](const std::string& csv) {
    return std::isfinite(error_rms[csv]) ? fmt::format("{:.4g} A", error_rms[csv])
                                         : fmt::format("none (estimate lost at {:.3f} s)", end_time[csv]);
  };
  const bool conv_lost_first = !std::isfinite(conv) && end_time[conv_csv] < end_time[prop_csv];
  r.claim(
      {"002",
       "Sec. IV, Figs. 8, 9: at 1800 r/min the current estimation error is markedly larger with the "
       "conventional gains (k = 1.3) than with the proposed gains",
       fmt::format("RMS |e_i| after 0.05 s: {} conventional, {} proposed{}", rms_text(conv_csv),
                   rms_text(prop_csv),
                   std::isfinite(conv) && std::isfinite(prop) ? fmt::format(" (ratio {:.0f})", conv / prop)
                                                              : ""),
       holds(conv_lost_first || conv > 3 * prop),
       "'markedly' read as more than 3 times; the observer starts with a 10 % flux error"});
  bool all_stable = true;
  std::string lost;
  for (const auto& [scenario, title] : scenarios) {
    if (scenario == "unstable-regen") continue;
    (void)title;
    const std::string csv = fmt::format("im_sim_{}_proposed.csv", scenario);
    const auto it = end_time.find(csv);
    if (it == end_time.end()) continue;
    const Columns c = r.read_csv(csv);
    double worst = 0;
    for (std::size_t i = 0; i < c.at("t").size(); ++i)
      worst = std::max(worst, std::abs(c.at("speed_rpm_est")[i] - c.at("speed_rpm")[i]));
    if (worst > 100) {
      all_stable = false;
      lost += " " + scenario;
    }
  }
  r.claim(
      {"002",
       "Sec. IV, Figs. 10-14: with the proposed gains the drive is stable in all the load tests, up to 150 % "
       "load, motoring and regenerating, at 30, 110 and 1800 r/min",
       all_stable ? "speed estimate within 100 r/min in every scenario" : "estimate lost in:" + lost,
       holds(all_stable),
       fmt::format("inertia J = sim.im.J = {} kg m^2 assumed (Table I gives none)",
                   num(r.config().get_double("sim.im.J")))});
  const double t_conv = end_time["im_sim_unstable-regen_conventional.csv"];
  const double t_prop = end_time["im_sim_unstable-regen_proposed.csv"];
  r.claim(
      {"002",
       "Sec. III-B: inside the regenerating unstable region of the conventional gains the drive loses the "
       "speed estimate; the proposed gains keep it",
       fmt::format("conventional run ends at {:.2f} s (estimate lost), proposed runs to {:.2f} s", t_conv,
                   t_prop),
       holds(t_conv < t_prop), "operating point picked from the im map: " + picked});
}

// ---------------------------------------------------------------- tuned against paper gains

// "--set key=value" pairs for the tuned parameters of a `tune` JSON result.
std::vector<std::string> tuned_sets(const json& result, const std::string& prefix) {
  std::vector<std::string> sets;
  for (const auto& [name, value] : result["params"].items())
    sets.insert(sets.end(), {"--set", fmt::format("{}{}={}", prefix, name, value.get<double>())});
  return sets;
}

// NaN (not plotted; gnuplot breaks the line there) outside a curve's domain.
std::string csv_number(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "NaN"; }

void tune_part(Reproduction& r) {
  // ---- PMSM flux loop (38): worst spectral abscissa over |w| >= w_Delta, damping >= 0.2
  r.run({"tune", "pmsm", "--loop", "flux", "--points", "201", "--format", "json", "--out",
         r.data("tune_pmsm_flux.json")});
  const json pm = r.read_json("tune_pmsm_flux.json");
  const std::vector<std::string> poles = {"pmsm",     "poles",       "--loop", "flux",     "--speed-min",
                                          "-1",       "--speed-max", "1",      "--points", "201",
                                          "--format", "csv",         "--out"};
  r.run(concat(poles, {r.data("tune_pmsm_poles_paper.csv")}));
  r.run(concat(concat(tuned_sets(pm, "pmsm.observer."), poles), {r.data("tune_pmsm_poles_tuned.csv")}));
  // spectral abscissa per speed from the pole loci of `pmsm poles` (an analysis command, not the tuner)
  auto abscissa = [&](const std::string& name) {
    const Columns c = r.read_csv(name);
    std::map<double, double> out;
    for (std::size_t i = 0; i < c.at("speed_pu").size(); ++i) {
      auto [it, fresh] = out.emplace(c.at("speed_pu")[i], c.at("re")[i]);
      if (!fresh) it->second = std::max(it->second, c.at("re")[i]);
    }
    return out;
  };
  const auto paper = abscissa("tune_pmsm_poles_paper.csv"), tuned = abscissa("tune_pmsm_poles_tuned.csv");
  const double w_delta = pm["grid"]["omega_delta_pu"].get<double>();
  std::string csv = "speed_pu,paper,tuned\n";
  double worst_paper = -INFINITY, worst_tuned = -INFINITY;
  for (const auto& [w, a] : paper) {
    const bool active = std::abs(w) >= w_delta - 1e-12;  // tune pmsm's grid filter
    if (active) {
      worst_paper = std::max(worst_paper, a);
      worst_tuned = std::max(worst_tuned, tuned.at(w));
    }
    csv += fmt::format("{},{},{}\n", w, csv_number(active ? a : NAN), csv_number(active ? tuned.at(w) : NAN));
  }
  io::write_output(csv, r.data("tune_pmsm_abscissa.csv"));
  const double obj = pm["objective"].get<double>(), base = pm["baseline_objective"].get<double>();
  std::string params;
  for (const auto& [name, value] : pm["params"].items())
    params += fmt::format("{}{} = {:.4g}", params.empty() ? "" : ", ", name, value.get<double>());
  r.figure({"tune_pmsm",
            "Tuned against paper gains, PMSM flux loop (38): spectral abscissa against speed where the "
            "PM-flux adaptation is active",
            "tune_compare.gp",
            {{"file", "tune_pmsm_abscissa.csv"},
             {"xcol", "speed_pu"},
             {"ycols", "paper tuned"},
             {"titles", "paper_gains_(Sec._V) tuned_(obstab_tune_pmsm)"},
             {"xlabel_text", "speed {/Symbol w}_{m0} (p.u.)"},
             {"ylabel_text", "max Re of the eigenvalues of (38) (1/s)"},
             {"title_text", "(38) spectral abscissa, |w| >= w_{/Symbol D}: paper vs tuned gains"},
             {"key_pos", "bottom center"}}});
  r.claim({"001",
           "obstab tuning: tuned alpha_fo, k_psi give a worst spectral abscissa of (38) over |w| >= w_Delta "
           "no worse than the paper's Sec. V gains, with damping >= 0.2",
           fmt::format(
               "worst abscissa {:.4f} 1/s tuned ({}) vs {:.4f} 1/s paper; min damping {:.3f} vs {:.3f}; {}",
               obj, params, base, pm["min_damping"].get<double>(), pm["baseline_min_damping"].get<double>(),
               pm["nlopt_result"].get<std::string>()),
           holds(obj <= base && pm["feasible"].get<bool>()),
           "not a claim of the paper: a check of obstab's tuner against the paper's gains", false});
  const double tol = 1e-9 * std::max(1.0, std::abs(obj));
  r.claim({"001",
           "obstab tuning: the reported objective equals the worst abscissa of `obstab pmsm poles` for the "
           "returned gains",
           fmt::format("pmsm poles: {:.12g} (tuned), {:.12g} (paper); tune pmsm: {:.12g}, {:.12g}",
                       worst_tuned, worst_paper, obj, base),
           holds(std::abs(worst_tuned - obj) <= tol &&
                 std::abs(worst_paper - base) <= 1e-9 * std::max(1.0, std::abs(base))),
           "same 201-point grid; tolerance 1e-9 relative (fixed-size vs dynamic eigen solver)", false});

  // ---- IM proposed gains: worst speed-loop phase margin, speed x slip map stable (w_e != 0)
  // The tune im grid (paper: ±1800 r/min x ±30 rad/s, its defaults) as fractions of this motor's
  // synchronous speed and rated frequency.
  const ImScale scale = im_scale(r);
  const double sync = scale.rpm(1800), slip = scale.slip(30);
  const std::vector<std::string> tune_grid = {"--speed-rpm-min", arg(-sync), "--speed-rpm-max", arg(sync),
                                              "--slip-min",      arg(-slip), "--slip-max",      arg(slip)};
  r.run(concat(concat({"tune", "im", "--method", "proposed"}, tune_grid),
               {"--format", "json", "--out", r.data("tune_im_proposed.json")}));
  const json im = r.read_json("tune_im_proposed.json");
  const std::vector<std::string> im_sets =
      concat({"--set", "im.observer.method=proposed"}, tuned_sets(im, "im.observer."));
  // phase margin against speed from `obstab im bode --loop` (the tune im defaults: slip 0, 0.1..1e4 rad/s,
  // 2000-point margin search) on 73 speeds (paper: every 50 r/min); every third one is a point of the
  // 25-speed tuning grid (paper: every 150 r/min), computed as tune im computes it.
  std::string pm_csv = "speed_rpm,paper,tuned\n";
  double worst_paper_pm = INFINITY, worst_tuned_pm = INFINITY;
  for (std::size_t i = 0; i <= 72; ++i) {
    const bool tuning_point = i % 3 == 0;
    const double rpm = tuning_point ? core::linspace_point(-sync, sync, 25, i / 3)
                                    : core::linspace_point(-sync, sync, 73, i);
    if (i == 36) {  // w_e = 0 at slip 0: unobservable, left out by tune im
      pm_csv += "0,NaN,NaN\n";
      continue;
    }
    double margin[2];
    for (int k = 0; k < 2; ++k) {
      const std::string name =
          fmt::format("tune_im_loop_{}_{}rpm.json", k == 0 ? "paper" : "tuned", label(rpm));
      std::vector<std::string> args = {"im",          "bode",    "--loop", "--method",  "proposed",
                                       "--speed-rpm", arg(rpm),  "--slip", "0",         "--w-min",
                                       "0.1",         "--w-max", "10000",  "--points",  "2",
                                       "--format",    "json",    "--out",  r.data(name)};
      r.run(k == 0 ? args : concat(im_sets, args));
      const json m = r.read_json(name)["margins"]["phase_margin_deg"];
      margin[k] = m.is_null() ? INFINITY : m.get<double>();
    }
    if (tuning_point) {
      worst_paper_pm = std::min(worst_paper_pm, margin[0]);
      worst_tuned_pm = std::min(worst_tuned_pm, margin[1]);
    }
    pm_csv += fmt::format("{},{},{}\n", rpm, csv_number(margin[0]), csv_number(margin[1]));
  }
  io::write_output(pm_csv, r.data("tune_im_phase_margin.csv"));
  // the map of `obstab im map` for the tuned gains on the tuning grid (25 x 13)
  r.run(concat(im_sets, {"im",
                         "map",
                         "--method",
                         "proposed",
                         "--speed-rpm-min",
                         arg(-sync),
                         "--speed-rpm-max",
                         arg(sync),
                         "--speed-points",
                         "25",
                         "--slip-min",
                         arg(-slip),
                         "--slip-max",
                         arg(slip),
                         "--slip-points",
                         "13",
                         "--format",
                         "csv",
                         "--out",
                         r.data("tune_im_map_tuned.csv")}));
  const Columns map = r.read_csv("tune_im_map_tuned.csv");
  int map_unstable = 0;
  for (std::size_t i = 0; i < map.at("stable").size(); ++i)
    map_unstable += map.at("stable")[i] < 0.5 && std::abs(map.at("omega_e")[i]) > 1e-9 ? 1 : 0;
  std::string im_params;
  for (const auto& [name, value] : im["params"].items())
    im_params += fmt::format("{}{} = {:.4g}", im_params.empty() ? "" : ", ", name, value.get<double>());
  r.figure({"tune_im",
            "Tuned against paper gains, IM proposed gains: phase margin of the speed loop (10) against speed "
            "(slip 0)",
            "tune_compare.gp",
            {{"file", "tune_im_phase_margin.csv"},
             {"xcol", "speed_rpm"},
             {"ycols", "paper tuned"},
             {"titles", "paper_gains_(Sec._III-C) tuned_(obstab_tune_im)"},
             {"xrange", fmt::format("[{}:{}]", arg(-sync), arg(sync))},
             {"xlabel_text", "rotor speed (r/min)"},
             {"ylabel_text", "phase margin of L(s) (10) (deg)"},
             {"title_text", "speed-loop (10) phase margin at slip 0, proposed gains: paper vs tuned"},
             {"yrange", "[0:*]"},
             {"key_pos", "bottom center"}}});
  const double iobj = im["objective"].get<double>(), ibase = im["baseline_objective"].get<double>();
  r.claim(
      {"002",
       "obstab tuning: tuned zeta, wn_min, wn_factor give a worst speed-loop phase margin no smaller than "
       "the paper's proposed gains, with no unstable point of the speed x slip map (w_e != 0)",
       fmt::format(
           "worst PM {:.2f} deg tuned ({}) vs {:.2f} deg paper; map max Re {:.4g} 1/s, `im map`: {} unstable "
           "points with w_e != 0; {}",
           iobj, im_params, ibase, im["map_max_real_part"].get<double>(), map_unstable,
           im["nlopt_result"].get<std::string>()),
       holds(iobj >= ibase && im["feasible"].get<bool>() && map_unstable == 0),
       "not a claim of the paper; w_n = wn_factor |w_r| generalises the paper's w_n = |w_r| (wn_factor = 1)",
       false});
  r.claim({"002",
           "obstab tuning: the reported phase margins equal those of `obstab im bode --loop` for the "
           "returned gains",
           fmt::format("im bode --loop: {:.12g} (tuned), {:.12g} (paper); tune im: {:.12g}, {:.12g}",
                       worst_tuned_pm, worst_paper_pm, iobj, ibase),
           holds(std::abs(worst_tuned_pm - iobj) <= 1e-9 * std::abs(iobj) &&
                 std::abs(worst_paper_pm - ibase) <= 1e-9 * std::abs(ibase)),
           fmt::format("speeds every {} r/min of ±{} without 0 (the tune im grid); tolerance 1e-9 relative",
                       label(sync / 12), label(sync)),
           false});
}
}  // namespace

const std::vector<ReproducePart>& reproduce_parts() {
  static const std::vector<ReproducePart> parts = {
      {"pmsm-poles", "paper 001 Fig. 5: pole loci of (38) and (39) against speed", pmsm_poles},
      {"pmsm-stability", "paper 001 Sec. IV-D: unstable speed ranges of (38) and (39)", pmsm_stability},
      {"pmsm-map", "paper 001: speed x current stability map of (38)", pmsm_map},
      {"pmsm-sampled", "sampled-data analysis of the digital PMSM drive: loci against (38), speed x f_s map",
       pmsm_sampled},
      {"pmsm-sim", "paper 001 Figs. 7, 10, 13: time-domain drive with PM-flux and R_s adaptation", pmsm_sim},
      {"im-poles", "paper 002 Figs. 3, 6: observer and motor pole loci against speed", im_poles},
      {"im-bode", "paper 002 Figs. 4, 7: Bode plots of G'22(s), conventional and proposed gains", im_bode},
      {"im-critical", "paper 002 (14), (19): critical frequency against speed", im_critical},
      {"im-map", "paper 002: speed x slip stability maps of the observer with speed adaptation", im_map},
      {"im-sim", "paper 002 Figs. 8-14: time-domain drive with conventional and proposed gains", im_sim},
      {"tune", "obstab tune: tuned against paper gains (PMSM flux loop, IM proposed gains)", tune_part},
  };
  return parts;
}

}  // namespace obstab::cli
