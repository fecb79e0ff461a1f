// The parts of `obstab reproduce` (see reproduce.hpp). Each part runs obstab's own commands with
// the run's configuration, checks the papers' statements with the numbers obstab measured, and
// declares the figures of its data.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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

}  // namespace

const std::vector<ReproducePart>& reproduce_parts() {
  static const std::vector<ReproducePart> parts = {
      {"pmsm-poles", "paper 001 Fig. 5: pole loci of (38) and (39) against speed", pmsm_poles},
      {"pmsm-stability", "paper 001 Sec. IV-D: unstable speed ranges of (38) and (39)", pmsm_stability},
      {"pmsm-map", "paper 001: speed x current stability map of (38)", pmsm_map},
  };
  return parts;
}

}  // namespace obstab::cli
