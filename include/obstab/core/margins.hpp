#pragma once
// Gain and phase margins of a SISO loop L(j w) under unity negative feedback, closed-loop models.
//
// Definitions (w in rad/s, margins in dB and degrees):
//  - gain crossover w_gc: |L(j w_gc)| = 1; phase margin PM = 180 + arg L(j w_gc), the phase
//    taken as the principal value so PM is in (-180, 180] deg;
//  - phase crossover w_pc: the continuously unwrapped phase of L crosses -180 + 360 k deg for
//    some integer k; gain margin GM = -20 log10 |L(j w_pc)| dB (> 0: the gain may rise by GM).
//  - When there are several crossovers, the reported margin is the one smallest in magnitude
//    (the closest approach to instability in gain or phase); all crossovers and their margins
//    are listed too.
//  - No phase crossover in [w_min, w_max]: GM = +inf, phase_crossover_w = NaN. No gain crossover:
//    PM = +inf, gain_crossover_w = NaN. (Documented exceptions to "no silent Inf/NaN".)
// Method: L is sampled on a logarithmic grid of `points` frequencies; every bracketed crossing
// is refined by bisection in log w to a relative width of 1e-14 (at most 100 halvings). Two
// crossings closer than one grid step, and phase jumps of 180 deg or more between grid points,
// are not resolved: raise `points`.
#include <complex>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "obstab/core/state_space.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

struct Margins {
  double gain_margin_db;                  ///< dB; +inf when the phase never crosses -180 deg (mod 360)
  double phase_crossover_w;               ///< rad/s; NaN when none
  double phase_margin_deg;                ///< deg; +inf when |L| never crosses 1
  double gain_crossover_w;                ///< rad/s; NaN when none
  std::vector<double> phase_crossovers;   ///< every phase crossover found (rad/s, ascending)
  std::vector<double> gain_margins_db;    ///< GM at each phase crossover (dB)
  std::vector<double> gain_crossovers;    ///< every gain crossover found (rad/s, ascending)
  std::vector<double> phase_margins_deg;  ///< PM at each gain crossover (deg)
};

/// Margins of L over [w_min, w_max] (0 < w_min < w_max, rad/s) with `points` >= 2 grid points.
/// L takes w (rad/s) and returns L(j w). Throws InputError on bad arguments or non-finite L.
Margins margins(const std::function<std::complex<double>(double w)>& L, double w_min, double w_max,
                int points = 2000);

/// Margins of the SISO loop given as a real state space (L(j w) = C (j w I - A)^-1 B + D,
/// evaluated with ChannelResponse). Throws InputError when L is not SISO or invalid.
Margins margins(const RealStateSpace& L, double w_min, double w_max, int points = 2000);

/// Unity negative feedback u = r - y around a SISO real state space L (x' = A x + B u,
/// y = C x + D u): x' = (A - B C/(1+D)) x + B/(1+D) r, y = C/(1+D) x + D/(1+D) r.
/// Throws InputError when L is invalid, not SISO, or 1 + D = 0 (algebraic loop).
RealStateSpace feedback(const RealStateSpace& L);

/// Eigenvalues of the closed-loop state matrix A - B C/(1+D) (unsorted, 1/s).
Eigen::VectorXcd closed_loop_poles(const RealStateSpace& L);

}  // namespace obstab::core
