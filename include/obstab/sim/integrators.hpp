#pragma once
// ODE integrators for the time-domain plants (obstab::sim).
//
// Two integrators, both templated on the state type and on the right-hand side:
//   - rk4_step / rk4_integrate: classical fixed-step fourth-order Runge-Kutta. This is what the
//     sampled drives use on the sub-steps of a sampling period (the input is held constant, so
//     the right-hand side is smooth inside a step and the method keeps its order 4).
//   - integrate_adaptive: Dormand-Prince 5(4) with error control (Hairer, Norsett, Wanner,
//     "Solving ODEs I", II.4 and II.5), for the small-signal validation where the trajectory is
//     compared with exp(A t) x0 and the integration error must be far below the quantity measured.
//
// State type requirements: copyable, `x + h * k` and `h * k` with double h give a State (double,
// Eigen fixed or dynamic vectors; Eigen expressions are evaluated into State explicitly here).
// Right-hand side: `State f(double t, const State& x)`, a generic callable (lambda), called
// without type erasure so that it inlines.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Core>

namespace obstab::sim {

// One classical RK4 step from (t, x) with step h. Local error O(h^5), global O(h^4).
template <class State, class F>
State rk4_step(F&& f, double t, const State& x, double h) {
  const double h2 = 0.5 * h;
  const State k1 = f(t, x);
  const State k2 = f(t + h2, State(x + h2 * k1));
  const State k3 = f(t + h2, State(x + h2 * k2));
  const State k4 = f(t + h, State(x + h * k3));
  return State(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
}

// n equal RK4 steps from t0 to t1 (n >= 1; t1 < t0 integrates backwards).
template <class State, class F>
State rk4_integrate(F&& f, double t0, State x, double t1, int n) {
  if (n < 1) n = 1;
  const double h = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) x = rk4_step(f, t0 + i * h, x, h);
  return x;
}

// Options of the error-controlled integrator. The local error estimate e of a step is accepted
// when  sqrt(mean_i (e_i / (abs_tol + rel_tol * max(|x_i|, |x_new_i|)))^2) <= 1.
struct AdaptiveOptions {
  double rel_tol = 1e-9;    // relative tolerance, > 0
  double abs_tol = 1e-12;   // absolute tolerance (units of the state), > 0
  double initial_step = 0;  // first step (s); 0 = chosen from the tolerances and f(t0, x0)
  double max_step = std::numeric_limits<double>::infinity();  // largest step (s), > 0
  double min_step = 1e-14;                                    // smallest step (s) before giving up, >= 0
  long max_steps = 10000000;     // accepted + rejected steps before giving up, >= 1
  std::string validate() const;  // "" when valid (src/sim/integrators.cpp)
};

template <class State>
struct AdaptiveResult {
  State x;               // state at t (t == t1 on success)
  double t = 0;          // time reached (s)
  double last_step = 0;  // proposed next step (s): pass as initial_step of a continuing call
  long accepted = 0;     // accepted steps
  long rejected = 0;     // rejected steps
  bool success = false;  // false: min_step or max_steps hit, or a non-finite state; see message
  std::string message;   // "" on success
};

namespace detail {
inline double scaled_sq_error(double e, double x0, double x1, double atol, double rtol, int& n) {
  n = 1;
  const double s = atol + rtol * std::max(std::abs(x0), std::abs(x1));
  return (e / s) * (e / s);
}
template <class D0, class D1, class D2>
double scaled_sq_error(const Eigen::MatrixBase<D0>& e, const Eigen::MatrixBase<D1>& x0,
                       const Eigen::MatrixBase<D2>& x1, double atol, double rtol, int& n) {
  n = static_cast<int>(e.size());
  double sum = 0;
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const double s = atol + rtol * std::max(std::abs(x0(i)), std::abs(x1(i)));
    sum += (e(i) / s) * (e(i) / s);
  }
  return sum;
}
inline bool all_finite(double x) { return std::isfinite(x); }
template <class D>
bool all_finite(const Eigen::MatrixBase<D>& x) {
  return x.allFinite();
}
}  // namespace detail

// Integrates x' = f(t, x) from (t0, x0) to t1 > t0 with Dormand-Prince 5(4) (local
// extrapolation: the 5th-order solution is propagated), PI-free standard step control
// h_new = h * clamp(0.9 err^(-1/5), 0.2, 5). Does not throw on numerical failure: the result
// says so. Options are assumed valid (call options.validate() at the input boundary).
template <class State, class F>
AdaptiveResult<State> integrate_adaptive(F&& f, double t0, const State& x0, double t1,
                                         const AdaptiveOptions& options = {}) {
  // Butcher tableau of Dormand and Prince (1980).
  constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  constexpr double a21 = 1.0 / 5;
  constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
  constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                   a65 = -5103.0 / 18656;
  constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
  // e = b(5th) - b(4th)
  constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                   e6 = 22.0 / 525, e7 = -1.0 / 40;

  AdaptiveResult<State> r{x0, t0, 0, 0, 0, false, ""};
  if (!(t1 > t0)) {
    r.success = (t1 == t0);
    if (!r.success) r.message = "integrate_adaptive: t1 < t0";
    return r;
  }
  State k1 = f(t0, x0);
  double h = options.initial_step;
  if (!(h > 0)) {  // Hairer's simple starting-step heuristic
    int n = 0;
    const State zero = State(0.0 * k1);
    const double d0 = std::sqrt(detail::scaled_sq_error(x0, zero, x0, options.abs_tol, 0, n) / n);
    const double d1 =
        std::sqrt(detail::scaled_sq_error(k1, zero, x0, options.abs_tol, options.rel_tol, n) / n);
    h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  }
  h = std::min({h, options.max_step, t1 - t0});
  double t = t0;
  State x = x0;
  while (t < t1) {
    if (r.accepted + r.rejected >= options.max_steps) {
      r.message = "integrate_adaptive: max_steps reached";
      break;
    }
    bool last = false;
    const double h_untruncated = h;
    if (t + h >= t1) {
      h = t1 - t;
      last = true;
    }
    const State k2 = f(t + c2 * h, State(x + h * (a21 * k1)));
    const State k3 = f(t + c3 * h, State(x + h * (a31 * k1 + a32 * k2)));
    const State k4 = f(t + c4 * h, State(x + h * (a41 * k1 + a42 * k2 + a43 * k3)));
    const State k5 = f(t + c5 * h, State(x + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4)));
    const State k6 = f(t + h, State(x + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5)));
    const State x_new = State(x + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6));
    const State k7 = f(t + h, x_new);  // FSAL: k1 of the next step
    const State err = State(h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7));
    int n = 0;
    const double sq = detail::scaled_sq_error(err, x, x_new, options.abs_tol, options.rel_tol, n);
    const double err_norm = std::sqrt(sq / n);
    if (!std::isfinite(err_norm) || !detail::all_finite(x_new)) {
      ++r.rejected;
      h *= 0.2;
      if (h < options.min_step) {
        r.message = "integrate_adaptive: non-finite state";
        break;
      }
      continue;
    }
    const double factor = std::clamp(0.9 * std::pow(std::max(err_norm, 1e-10), -0.2), 0.2, 5.0);
    if (err_norm <= 1.0) {
      ++r.accepted;
      t = last ? t1 : t + h;
      x = x_new;
      k1 = k7;
      // After a step shortened to hit t1, propose the step that was planned before shortening.
      h = last ? h_untruncated : std::min(h * factor, options.max_step);
      r.last_step = h;
    } else {
      ++r.rejected;
      h *= std::min(1.0, factor);
      if (h < options.min_step) {
        r.message = "integrate_adaptive: step size below min_step";
        break;
      }
    }
  }
  r.x = x;
  r.t = t;
  r.success = r.message.empty() && t >= t1;
  return r;
}

}  // namespace obstab::sim
