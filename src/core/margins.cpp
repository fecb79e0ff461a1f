#include "obstab/core/margins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "obstab/core/eigen.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

namespace {

using cd = std::complex<double>;
constexpr double kRadToDeg = 57.295779513082320876798154814105;
constexpr double kRelTol = 1e-14;
constexpr int kMaxHalvings = 100;

cd eval(const std::function<cd(double)>& L, double w) {
  const cd v = L(w);
  if (!std::isfinite(v.real()) || !std::isfinite(v.imag()))
    // A failed computation (the inputs overflow the loop), not bad input: the caller names them.
    throw std::runtime_error("margins: L(jw) at w = " + format_value(w) +
                             " rad/s is not finite (overflow; are the inputs in range?)");
  return v;
}

// Bisection in log w on [a, b] for a sign change of g (g(a) and g(b) of opposite signs or zero).
template <class G>
double bisect_log(double a, double b, G g) {
  const bool ga = g(a) > 0.0;
  for (int it = 0; it < kMaxHalvings && (b - a) > kRelTol * b; ++it) {
    const double mid = std::sqrt(a * b);
    if (mid <= a || mid >= b) break;
    if ((g(mid) > 0.0) == ga)
      a = mid;
    else
      b = mid;
  }
  return std::sqrt(a * b);
}

}  // namespace

Margins margins(const std::function<cd(double)>& L, double w_min, double w_max, int points) {
  if (!(w_min > 0.0) || !std::isfinite(w_min))
    throw InputError("margins: w_min = " + format_value(w_min) + ": must be > 0 and finite (rad/s)");
  if (!(w_max > w_min) || !std::isfinite(w_max))
    throw InputError("margins: w_max = " + format_value(w_max) +
                     ": must be finite and > w_min = " + format_value(w_min) + " (rad/s)");
  if (points < 2) throw InputError("margins: points = " + std::to_string(points) + ": must be >= 2");
  const FrequencyResponse fr =
      frequency_response(std::function<cd(double)>([&](double w) { return eval(L, w); }),
                         logspace(w_min, w_max, points));
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Margins m{inf, nan, inf, nan, {}, {}, {}, {}};
  const std::size_t n = fr.w.size();
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double w0 = fr.w[k], w1 = fr.w[k + 1];
    // Gain crossover: log|L| changes sign (a grid point exactly at |L| = 1 counts once, as the
    // start of the bracket it begins).
    const double g0 = fr.mag_db[k], g1 = fr.mag_db[k + 1];
    if ((g0 >= 0.0) != (g1 >= 0.0) || (g0 == 0.0 && k == 0)) {
      const double wc =
          (g0 == 0.0) ? w0 : bisect_log(w0, w1, [&](double w) { return std::abs(eval(L, w)) - 1.0; });
      m.gain_crossovers.push_back(wc);
      m.phase_margins_deg.push_back(180.0 + std::arg(eval(L, wc)) * kRadToDeg);
    }
    // Phase crossovers: every level -180 + 360 j passed between the grid points, taken in
    // (p0, p1] (or [p1, p0) when the phase falls) so a grid point exactly on a level is counted
    // once, by the bracket that ends there (the first grid point is checked on its own). Inside
    // the bracket the phase is continued from the left grid point.
    const double p0 = fr.phase_deg[k], p1 = fr.phase_deg[k + 1];
    const cd L0 = fr.value[k];
    const auto phase_at = [&](double w) { return p0 + std::arg(eval(L, w) / L0) * kRadToDeg; };
    const auto add_phase_crossover = [&](double wc) {
      m.phase_crossovers.push_back(wc);
      m.gain_margins_db.push_back(-20.0 * std::log10(std::abs(eval(L, wc))));
    };
    if (k == 0 && std::fmod(std::abs(p0 + 180.0), 360.0) == 0.0) add_phase_crossover(w0);
    if (p1 > p0) {
      for (double level = 360.0 * std::floor((p0 + 180.0) / 360.0) + 180.0; level <= p1; level += 360.0)
        add_phase_crossover(level == p1 ? w1
                                        : bisect_log(w0, w1, [&](double w) { return phase_at(w) - level; }));
    } else if (p1 < p0) {
      for (double level = 360.0 * std::ceil((p1 + 180.0) / 360.0) - 180.0; level < p0; level += 360.0)
        add_phase_crossover(level == p1 ? w1
                                        : bisect_log(w0, w1, [&](double w) { return phase_at(w) - level; }));
    }
  }
  {  // ascending frequency (a falling phase lists the levels of one bracket downwards)
    std::vector<std::pair<double, double>> pc;
    for (std::size_t i = 0; i < m.phase_crossovers.size(); ++i)
      pc.emplace_back(m.phase_crossovers[i], m.gain_margins_db[i]);
    std::sort(pc.begin(), pc.end());
    for (std::size_t i = 0; i < pc.size(); ++i) {
      m.phase_crossovers[i] = pc[i].first;
      m.gain_margins_db[i] = pc[i].second;
    }
  }
  for (std::size_t i = 0; i < m.gain_crossovers.size(); ++i)
    if (std::abs(m.phase_margins_deg[i]) < std::abs(m.phase_margin_deg)) {
      m.phase_margin_deg = m.phase_margins_deg[i];
      m.gain_crossover_w = m.gain_crossovers[i];
    }
  for (std::size_t i = 0; i < m.phase_crossovers.size(); ++i)
    if (std::abs(m.gain_margins_db[i]) < std::abs(m.gain_margin_db)) {
      m.gain_margin_db = m.gain_margins_db[i];
      m.phase_crossover_w = m.phase_crossovers[i];
    }
  return m;
}

Margins margins(const RealStateSpace& L, double w_min, double w_max, int points) {
  throw_if_invalid(L.validate());
  if (L.n_inputs() != 1 || L.n_outputs() != 1)
    throw InputError("margins: L has " + std::to_string(L.n_inputs()) + " inputs and " +
                     std::to_string(L.n_outputs()) + " outputs: must be SISO (1 and 1)");
  const ChannelResponse G(L);
  return margins(std::function<cd(double)>([&G](double w) { return G(w); }), w_min, w_max, points);
}

RealStateSpace feedback(const RealStateSpace& L) {
  throw_if_invalid(L.validate());
  if (L.n_inputs() != 1 || L.n_outputs() != 1)
    throw InputError("feedback: L has " + std::to_string(L.n_inputs()) + " inputs and " +
                     std::to_string(L.n_outputs()) + " outputs: must be SISO (1 and 1)");
  const double s = 1.0 + L.D(0, 0);
  if (s == 0.0) throw InputError("feedback: L.D = -1: 1 + D must be nonzero (algebraic loop)");
  RealStateSpace cl;
  cl.A = L.A - L.B * L.C / s;
  cl.B = L.B / s;
  cl.C = L.C / s;
  cl.D = L.D / s;
  cl.state_names = L.state_names;
  cl.input_names = {"r"};
  cl.output_names = L.output_names;
  return cl;
}

Eigen::VectorXcd closed_loop_poles(const RealStateSpace& L) { return eigenvalues(feedback(L).A); }

}  // namespace obstab::core
