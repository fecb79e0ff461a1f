// The parts of `obstab reproduce` (see reproduce.hpp). Each part runs obstab's own commands with
// the run's configuration, checks the papers' statements with the numbers obstab measured, and
// declares the figures of its data.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <Eigen/Dense>
#include <limits>

#include "obstab/core/eigen.hpp"
#include "reproduce.hpp"

namespace obstab::cli {
namespace {

using nlohmann::json;

std::string num(double v) { return fmt::format("{:.6g}", v); }

std::string intervals_text(const json& intervals) {
  if (intervals.empty()) return "none";
  std::string s;
  for (const auto& iv : intervals)
    s += (s.empty() ? "" : ", ") + fmt::format("[{:.4f}, {:.4f}]", iv[0].get<double>(), iv[1].get<double>());
  return s;
}

Eigen::MatrixXd matrix_from_json(const json& rows) {
  const auto n = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd A(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) A(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>();
  return A;
}

// ---------------------------------------------------------------- paper 001 (PMSM)

void pmsm_poles(Reproduction& r) {
  r.run({"pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--points", "401",
         "--format", "csv", "--out", r.data("pmsm_fig5a_flux_poles.csv")});
  r.run({"--set", "pmsm.observer.psi_schedule=scheduled", "pmsm", "poles", "--loop", "flux", "--speed-min", "-1",
         "--speed-max", "1", "--points", "401", "--format", "csv", "--out", r.data("pmsm_flux_poles_scheduled.csv")});
  r.run({"pmsm", "poles", "--loop", "resistance", "--speed-min", "-0.13", "--speed-max", "0.13", "--points", "261",
         "--format", "csv", "--out", r.data("pmsm_fig5c_resistance_poles.csv")});
  r.figure({"pmsm_fig5a", "Paper 001 Fig. 5(a): eigenvalues of (38), speed and PM-flux adaptation, nominal current, k_psi constant",
            "pmsm_poles.gp",
            {{"file", "pmsm_fig5a_flux_poles.csv"}, {"title_text", "(38): speed and PM-flux adaptation, i_s = I_N (MTPA)"}}});
  r.figure({"pmsm_fig5b", "Paper 001 Fig. 5(b): the vicinity of the origin of Fig. 5(a)", "pmsm_poles.gp",
            {{"file", "pmsm_fig5a_flux_poles.csv"}, {"title_text", "(38), vicinity of the origin"},
             {"xrange", "[-120:20]"}, {"yrange", "[0:120]"}}});
  r.figure({"pmsm_fig5_scheduled", "Eigenvalues of (38) with k_psi scheduled by (35)", "pmsm_poles.gp",
            {{"file", "pmsm_flux_poles_scheduled.csv"}, {"title_text", "(38) with k_psi = k'_psi g(w) (35)"}}});
  r.figure({"pmsm_fig5c", "Paper 001 Fig. 5(c): eigenvalues of (39), speed and stator-resistance adaptation with HF injection",
            "pmsm_poles.gp",
            {{"file", "pmsm_fig5c_resistance_poles.csv"}, {"title_text", "(39): speed and R_s adaptation, |w| < w_Delta"},
             {"cbmax", "0.13"}}});
}

void pmsm_stability(Reproduction& r) {
  r.run({"pmsm", "stability", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--points", "2001",
         "--format", "json", "--out", r.data("pmsm_flux_stability.json")});
  const json flux = r.read_json("pmsm_flux_stability.json");
  double widest = 0;
  for (const auto& iv : flux["unstable"])
    widest = std::max({widest, std::abs(iv[0].get<double>()), std::abs(iv[1].get<double>())});
  r.claim({"001", "Sec. IV-D1, Fig. 5(a): (38) with k_psi = 0.2 w_B L_d at nominal current is stable above 0.05 p.u.",
           "unstable speeds (p.u.): " + intervals_text(flux["unstable"]), widest <= 0.05 + 1e-9,
           "boundaries refined to 1e-9 p.u. by bisection"});

  r.run({"pmsm", "stability", "--loop", "resistance", "--speed-min", "-0.1299", "--speed-max", "0.1299", "--points",
         "1001", "--format", "json", "--out", r.data("pmsm_resistance_stability.json")});
  const json res = r.read_json("pmsm_resistance_stability.json");
  r.claim({"001", "Sec. IV-D2, Fig. 5(c): (39) at nominal current is stable on (-w_Delta, w_Delta)",
           fmt::format("unstable speeds: {}; largest real part {} rad/s", intervals_text(res["unstable"]),
                       num(res["max_real_part"].get<double>())),
           res["unstable"].empty() && res["max_real_part"].get<double>() < 0, "grid of 1001 speeds on ±0.1299 p.u."});

  // Order drop at |w| = w_Delta: alpha_i -> 0 and k_R -> 0 by (17), (36).
  r.run({"pmsm", "matrix", "--loop", "resistance", "--speed", "0.13", "--format", "json", "--out",
         r.data("pmsm_resistance_matrix_w_delta.json")});
  const Eigen::MatrixXd A = matrix_from_json(r.read_json("pmsm_resistance_matrix_w_delta.json")["A"]);
  const Eigen::VectorXcd eig = core::eigenvalues(A);
  int zeros = 0;
  for (Eigen::Index i = 0; i < eig.size(); ++i) zeros += std::abs(eig(i)) < 1e-9 * std::max(1.0, A.norm()) ? 1 : 0;
  r.claim({"001", "Sec. IV-D2: the order of (39) drops from six to four at |w| = w_Delta",
           fmt::format("{} of {} eigenvalues are zero at w = w_Delta", zeros, eig.size()), zeros == 2, ""});
}

void pmsm_map(Reproduction& r) {
  r.run({"pmsm", "map", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1", "--speed-points", "201",
         "--current-min", "0.05", "--current-max", "1.5", "--current-points", "30", "--format", "csv", "--out",
         r.data("pmsm_flux_map.csv")});
  r.figure({"pmsm_flux_map", "Stability of (38) over speed and stator-current magnitude (MTPA, positive torque)",
            "stability_map.gp",
            {{"file", "pmsm_flux_map.csv"}, {"xcol", "speed_pu"}, {"ycol", "current_pu"},
             {"xlabel_text", "speed w_{m0} (p.u.)"}, {"ylabel_text", "stator current |i_s| (p.u.)"},
             {"title_text", "(38): speed x current stability map"}}});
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
  for (const char* k : {"1", "1.3"})
    r.run({"im", "poles", "--method", "conventional", "--k", k, "--speed-rpm-min", "10", "--speed-rpm-max", "1800",
           "--points", "180", "--format", "csv", "--out", r.data(fmt::format("im_fig3_poles_conventional_k{}.csv", k))});
  r.run({"im", "poles", "--method", "proposed", "--speed-rpm-min", "10", "--speed-rpm-max", "1800", "--points", "180",
         "--format", "csv", "--out", r.data("im_fig6_poles_proposed.csv")});
  r.figure({"im_fig3", "Paper 002 Fig. 3: observer poles with the conventional gains (k = 1) and motor poles, 10 to 1800 r/min",
            "im_poles.gp", {{"file", "im_fig3_poles_conventional_k1.csv"}, {"title_text", "conventional gains (12), k = 1"}}});
  r.figure({"im_fig3_k13", "Observer poles with the conventional gains, k = 1.3 (the experiments' value)", "im_poles.gp",
            {{"file", "im_fig3_poles_conventional_k1.3.csv"}, {"title_text", "conventional gains (12), k = 1.3"}}});
  r.figure({"im_fig6", "Paper 002 Fig. 6: observer poles with the proposed gains (22), zeta = 1, w_n = max(|w_r|, w_n,min)",
            "im_poles.gp", {{"file", "im_fig6_poles_proposed.csv"}, {"title_text", "proposed gains (22), zeta = 1"}}});

  r.run({"im", "gains", "--method", "conventional", "--k", "1", "--speed-rpm", "1800", "--format", "json", "--out",
         r.data("im_gains_conventional_1800.json")});
  const json g = r.read_json("im_gains_conventional_1800.json");
  const auto motor = dominant_pole(g["motor_poles"]);
  const auto observer = dominant_pole(g["observer_poles"]);
  const double w_e = 1800.0 / 60.0 * 2.0 * 3.14159265358979323846 * 2.0;  // 4 poles: 2 pole pairs
  r.claim({"002", "Sec. III-C: at 1800 r/min the dominant motor pole is about -160 ± j10 rad/s",
           "dominant motor pole " + pole_text(motor),
           std::abs(motor.real() + 160) < 30 && std::abs(std::abs(motor.imag()) - 10) < 15,
           "tolerance ±30 rad/s on the real part, ±15 rad/s on the imaginary part (the paper reads it off a plot)"});
  r.claim({"002", "Sec. IV, Fig. 3: with k = 1 the dominant observer poles at 1800 r/min (about -160 ± j40, 165 rad/s) "
                  "are slower than the 377 rad/s operating frequency",
           fmt::format("dominant observer pole {}, |p| = {:.0f} rad/s vs w = {:.0f} rad/s", pole_text(observer),
                       std::abs(observer), w_e),
           std::abs(observer) < w_e, ""});
}

void im_bode(Reproduction& r) {
  const std::vector<std::string> speeds = {"100", "500", "1000", "1800"};
  double min_phase[2] = {0, 0};
  const char* methods[2] = {"conventional", "proposed"};
  for (int m = 0; m < 2; ++m) {
    std::string files, titles;
    for (const auto& rpm : speeds) {
      const std::string name = fmt::format("im_fig{}_bode_{}_{}rpm.csv", m == 0 ? 4 : 7, methods[m], rpm);
      std::vector<std::string> args = {"im", "bode", "--method", methods[m], "--speed-rpm", rpm, "--w-min", "0.1",
                                       "--w-max", "10000", "--points", "400", "--format", "csv", "--out", r.data(name)};
      if (m == 0) args.insert(args.begin() + 4, {"--k", "1.3"});
      r.run(args);
      const auto cols = r.read_csv(name);
      for (double ph : cols.at("phase_deg")) min_phase[m] = std::min(min_phase[m], ph);
      files += (files.empty() ? "" : " ") + name;
      titles += (titles.empty() ? "" : " ") + rpm + "_r/min";
    }
    r.figure({fmt::format("im_fig{}", m == 0 ? 4 : 7),
              fmt::format("Paper 002 Fig. {}: Bode plot of G'22(s), {} gains{}", m == 0 ? 4 : 7, methods[m],
                          m == 0 ? " (k = 1.3)" : " (zeta = 1)"),
              "bode.gp", {{"files", files}, {"titles", titles}, {"title_text", fmt::format("G'_{{22}}(s), {} gains", methods[m])}}});
  }
  r.claim({"002", "Sec. III-A, Fig. 4: the phase of G'22 with the conventional gains reaches nearly -90 deg",
           fmt::format("most negative phase {:.1f} deg (100 to 1800 r/min, k = 1.3)", min_phase[0]),
           min_phase[0] <= -70 && min_phase[0] >= -95, "'nearly -90' read as -95 to -70 deg"});
  r.claim({"002", "Sec. III-C, Fig. 7: with the proposed gains the phase lag is reduced to at most about 45 deg, half the "
                  "conventional one",
           fmt::format("most negative phase {:.1f} deg; ratio conventional/proposed {:.2f}", min_phase[1],
                       min_phase[0] / min_phase[1]),
           min_phase[1] >= -50 && min_phase[0] / min_phase[1] > 1.5, "'up to -45' read as >= -50 deg, 'twice' as ratio > 1.5"});
}

void im_critical(Reproduction& r) {
  double max_abs[2] = {0, 0};
  const char* methods[2] = {"conventional", "proposed"};
  for (int m = 0; m < 2; ++m) {
    const std::string name = fmt::format("im_critical_{}.csv", methods[m]);
    std::vector<std::string> args = {"im", "critical", "--method", methods[m], "--speed-rpm-min", "-1800",
                                     "--speed-rpm-max", "1800", "--points", "361", "--format", "csv", "--out", r.data(name)};
    if (m == 0) args.insert(args.begin() + 4, {"--k", "1.3"});
    r.run(args);
    for (double wc : r.read_csv(name).at("omega_c")) max_abs[m] = std::max(max_abs[m], std::abs(wc));
  }
  r.figure({"im_critical", "Critical frequency w_c (14), (19) against rotor speed", "im_critical.gp",
            {{"files", "im_critical_conventional.csv im_critical_proposed.csv"}, {"titles", "conventional_k=1.3 proposed"}}});
  r.claim({"002", "Sec. III-B: with the conventional gains the critical frequency (14) is non-zero, so an unstable region exists",
           fmt::format("max |w_c| = {} rad/s over ±1800 r/min", num(max_abs[0])), max_abs[0] > 1e-3, ""});
  r.claim({"002", "Sec. III-C, (19)-(22): with the proposed gains the critical frequency is zero",
           fmt::format("max |w_c| = {} rad/s over ±1800 r/min", num(max_abs[1])), max_abs[1] < 1e-9, ""});
}

void im_map(Reproduction& r) {
  const char* methods[2] = {"conventional", "proposed"};
  for (int m = 0; m < 2; ++m) {
    std::vector<std::string> grid = {"--speed-rpm-min", "-300", "--speed-rpm-max", "300", "--speed-points", "61",
                                     "--slip-min", "-30", "--slip-max", "30", "--slip-points", "61"};
    for (const char* format : {"csv", "json"}) {
      std::vector<std::string> args = {"im", "map", "--method", methods[m]};
      if (m == 0) args.insert(args.end(), {"--k", "1.3"});
      args.insert(args.end(), grid.begin(), grid.end());
      args.insert(args.end(), {"--format", format, "--out", r.data(fmt::format("im_map_{}.{}", methods[m], format))});
      r.run(args);
    }
    r.figure({fmt::format("im_map_{}", methods[m]),
              fmt::format("Stability of the linearized observer + speed adaptation (5 states), {} gains", methods[m]),
              "stability_map.gp",
              {{"file", fmt::format("im_map_{}.csv", methods[m])}, {"xcol", "speed_rpm"}, {"ycol", "slip"},
               {"xlabel_text", "rotor speed (r/min)"}, {"ylabel_text", "slip frequency (rad/s)"},
               {"title_text", fmt::format("speed x slip stability map, {} gains", methods[m])}}});
  }
  const auto conv = r.read_csv("im_map_conventional.csv");
  int unstable = 0, regenerating = 0;
  for (std::size_t i = 0; i < conv.at("stable").size(); ++i)
    if (conv.at("stable")[i] < 0.5) {
      ++unstable;
      regenerating += conv.at("speed_rpm")[i] * conv.at("slip")[i] < 0 ? 1 : 0;
    }
  r.claim({"002", "Sec. I, III-B: the conventional gains have an unstable region in regenerating operation",
           fmt::format("{} unstable points of {}, {} of them regenerating (speed x slip < 0)", unstable,
                       conv.at("stable").size(), regenerating),
           unstable > 0 && regenerating == unstable, "grid ±300 r/min x ±30 rad/s slip, k = 1.3"});
  const json prop = r.read_json("im_map_proposed.json");
  const json convj = r.read_json("im_map_conventional.json");
  r.claim({"002", "Sec. III-C: the proposed gains minimise the unstable region",
           fmt::format("unstable points: {} (proposed) vs {} (conventional)", prop["unstable_points"].get<long>(),
                       convj["unstable_points"].get<long>()),
           prop["unstable_points"].get<long>() < convj["unstable_points"].get<long>(), ""});
  r.claim({"002", "Sec. III-B: condition (13) predicts the stability of the speed-adaptive observer",
           fmt::format("agreement with the 5-state eigenvalues: {:.1f} % (conventional), {:.1f} % (proposed)",
                       100 * convj["critical_condition_agreement"].get<double>(),
                       100 * prop["critical_condition_agreement"].get<double>()),
           convj["critical_condition_agreement"].get<double>() > 0.9, "(13) is a high-gain approximation: > 90 % expected"});
}

}  // namespace

const std::vector<ReproducePart>& reproduce_parts() {
  static const std::vector<ReproducePart> parts = {
      {"pmsm-poles", "paper 001 Fig. 5: pole loci of (38) and (39) against speed", pmsm_poles},
      {"pmsm-stability", "paper 001 Sec. IV-D: unstable speed ranges of (38) and (39)", pmsm_stability},
      {"pmsm-map", "paper 001: speed x current stability map of (38)", pmsm_map},
      {"im-poles", "paper 002 Figs. 3, 6: observer and motor pole loci against speed", im_poles},
      {"im-bode", "paper 002 Figs. 4, 7: Bode plots of G'22(s), conventional and proposed gains", im_bode},
      {"im-critical", "paper 002 (14), (19): critical frequency against speed", im_critical},
      {"im-map", "paper 002: speed x slip stability maps of the observer with speed adaptation", im_map},
  };
  return parts;
}

}  // namespace obstab::cli
