#include "obstab/core/frequency_response.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "obstab/error.hpp"

namespace obstab::core {

namespace {

using cd = std::complex<double>;
constexpr double kRadToDeg = 57.295779513082320876798154814105;  // 180 / pi

void check_w(const std::vector<double>& w, const char* who) {
  if (w.empty()) throw InputError(std::string(who) + ": w is empty: need at least 1 frequency");
  for (std::size_t k = 0; k < w.size(); ++k)
    if (!std::isfinite(w[k]))
      throw InputError(std::string(who) + ": w[" + std::to_string(k) + "] = " + format_value(w[k]) +
                       ": must be finite (rad/s)");
}

void check_finite_value(cd g, double w, const char* who) {
  if (!std::isfinite(g.real()) || !std::isfinite(g.imag()))
    throw InputError(std::string(who) + ": G(jw) at w = " + format_value(w) +
                     " rad/s is not finite: a pole on the imaginary axis at a grid frequency "
                     "(move the grid point)");
}

// Solves M z = b in place for upper-Hessenberg M (overwritten) by Gaussian elimination with
// partial pivoting between rows k and k+1 (the only candidates in a Hessenberg column).
// Returns false on an exactly zero pivot.
bool hessenberg_solve(Eigen::MatrixXcd& M, Eigen::VectorXcd& z) {
  const Eigen::Index n = M.rows();
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (std::abs(M(k + 1, k)) > std::abs(M(k, k))) {
      M.row(k).tail(n - k).swap(M.row(k + 1).tail(n - k));
      std::swap(z(k), z(k + 1));
    }
    if (M(k, k) == cd(0.0, 0.0)) return false;
    const cd l = M(k + 1, k) / M(k, k);
    if (l != cd(0.0, 0.0)) {
      M.row(k + 1).tail(n - k - 1) -= l * M.row(k).tail(n - k - 1);
      z(k + 1) -= l * z(k);
    }
    M(k + 1, k) = 0.0;
  }
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    if (M(k, k) == cd(0.0, 0.0)) return false;
    cd s = z(k);
    for (Eigen::Index j = k + 1; j < n; ++j) s -= M(k, j) * z(j);
    z(k) = s / M(k, k);
  }
  return true;
}

template <class Scalar>
FrequencyResponse state_space_response(const StateSpace<Scalar>& sys, const std::vector<double>& w, int input,
                                       int output) {
  const ChannelResponse G(sys, input, output);
  check_w(w, "frequency_response");
  std::vector<cd> value(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) value[k] = G(w[k]);
  return make_frequency_response(w, std::move(value));
}

}  // namespace

template <class Scalar>
void ChannelResponse::init(const StateSpace<Scalar>& sys, int input, int output) {
  throw_if_invalid(sys.validate());
  if (input < 0 || input >= sys.n_inputs())
    throw InputError("frequency_response: input = " + std::to_string(input) + ": must be in [0, " +
                     std::to_string(sys.n_inputs() - 1) + "]");
  if (output < 0 || output >= sys.n_outputs())
    throw InputError("frequency_response: output = " + std::to_string(output) + ": must be in [0, " +
                     std::to_string(sys.n_outputs() - 1) + "]");
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const Eigen::Index n = sys.n_states();
  Eigen::MatrixXcd Q;
  if (n == 1) {
    H_ = sys.A.template cast<cd>();
    Q = Eigen::MatrixXcd::Identity(1, 1);
  } else {
    const Eigen::HessenbergDecomposition<Matrix> hd(sys.A);
    H_ = Matrix(hd.matrixH()).template cast<cd>();
    Q = Matrix(hd.matrixQ()).template cast<cd>();
  }
  b_ = Q.adjoint() * sys.B.col(input).template cast<cd>();
  c_ = sys.C.row(output).template cast<cd>() * Q;
  d_ = static_cast<cd>(sys.D(output, input));
  M_.resize(n, n);
  z_.resize(n);
}

ChannelResponse::ChannelResponse(const RealStateSpace& sys, int input, int output) {
  init(sys, input, output);
}
ChannelResponse::ChannelResponse(const ComplexStateSpace& sys, int input, int output) {
  init(sys, input, output);
}

cd ChannelResponse::operator()(double w) const {
  if (!std::isfinite(w))
    throw InputError("frequency_response: w = " + format_value(w) + ": must be finite (rad/s)");
  M_ = -H_;
  M_.diagonal().array() += cd(0.0, w);
  z_ = b_;
  if (!hessenberg_solve(M_, z_))
    throw InputError("frequency_response: jw I - A is singular at w = " + format_value(w) +
                     " rad/s: a pole on the imaginary axis at a grid frequency (move the grid point)");
  const cd value = (c_ * z_).value() + d_;
  check_finite_value(value, w, "frequency_response");
  return value;
}

std::vector<double> linspace(double lo, double hi, int n) {
  if (n < 1) throw InputError("linspace: n = " + std::to_string(n) + ": must be >= 1");
  if (!std::isfinite(lo) || !std::isfinite(hi))
    throw InputError("linspace: lo = " + format_value(lo) + ", hi = " + format_value(hi) +
                     ": must be finite");
  std::vector<double> v(static_cast<std::size_t>(n));
  if (n == 1) {
    v[0] = lo;
    return v;
  }
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = linspace_point(lo, hi, v.size(), i);
  v.back() = hi;  // exact end point
  return v;
}

std::vector<double> logspace(double lo, double hi, int n) {
  if (!(lo > 0.0) || !(hi > 0.0) || !std::isfinite(lo) || !std::isfinite(hi))
    throw InputError("logspace: lo = " + format_value(lo) + ", hi = " + format_value(hi) +
                     ": must be > 0 and finite (the frequencies, not exponents)");
  if (n < 1) throw InputError("logspace: n = " + std::to_string(n) + ": must be >= 1");
  std::vector<double> v(static_cast<std::size_t>(n));
  const double a = std::log(lo), b = std::log(hi);
  for (int i = 0; i < n; ++i)
    v[static_cast<std::size_t>(i)] = std::exp(n == 1 ? a : a + (b - a) * (static_cast<double>(i) / (n - 1)));
  v.front() = lo;  // exact end points
  if (n > 1) v.back() = hi;
  return v;
}

cd polyval(const std::vector<cd>& c, cd s) {
  cd acc(0.0, 0.0);
  for (const cd& a : c) acc = acc * s + a;
  return acc;
}

cd ComplexRational::operator()(cd s) const { return polyval(num, s) / polyval(den, s); }

std::string ComplexRational::validate() const {
  if (num.empty()) return "complex_rational.num is empty: need at least one coefficient";
  if (den.empty()) return "complex_rational.den is empty: need at least one coefficient";
  bool nonzero = false;
  for (const auto* v : {&num, &den})
    for (const cd& a : *v)
      if (!std::isfinite(a.real()) || !std::isfinite(a.imag()))
        return "complex_rational: every coefficient must be finite";
  for (const cd& a : den) nonzero = nonzero || a != cd(0.0, 0.0);
  if (!nonzero) return "complex_rational.den = 0: must not be identically zero";
  return "";
}

FrequencyResponse make_frequency_response(std::vector<double> w, std::vector<cd> value) {
  if (w.size() != value.size())
    throw InputError("make_frequency_response: w has " + std::to_string(w.size()) + " points and value " +
                     std::to_string(value.size()) + ": sizes must match");
  FrequencyResponse r;
  const std::size_t n = w.size();
  r.mag_db.resize(n);
  r.phase_deg.resize(n);
  cd prev(0.0, 0.0);
  double phase = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const cd g = value[k];
    r.mag_db[k] = 20.0 * std::log10(std::abs(g));
    if (g != cd(0.0, 0.0)) {
      // First nonzero value: principal value; afterwards the principal value of the step.
      phase += (prev == cd(0.0, 0.0)) ? std::arg(g) * kRadToDeg : std::arg(g / prev) * kRadToDeg;
      prev = g;
    }
    r.phase_deg[k] = phase;
  }
  r.w = std::move(w);
  r.value = std::move(value);
  return r;
}

FrequencyResponse frequency_response(const RealStateSpace& sys, const std::vector<double>& w, int input,
                                     int output) {
  return state_space_response(sys, w, input, output);
}

FrequencyResponse frequency_response(const ComplexStateSpace& sys, const std::vector<double>& w, int input,
                                     int output) {
  return state_space_response(sys, w, input, output);
}

FrequencyResponse frequency_response(const ComplexRational& G, const std::vector<double>& w) {
  throw_if_invalid(G.validate());
  check_w(w, "frequency_response");
  std::vector<cd> value(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) {
    const cd s(0.0, w[k]);
    const cd den = polyval(G.den, s);
    if (den == cd(0.0, 0.0))
      throw InputError("frequency_response: D(jw) = 0 at w = " + format_value(w[k]) +
                       " rad/s: a pole on the imaginary axis at a grid frequency");
    value[k] = polyval(G.num, s) / den;
    check_finite_value(value[k], w[k], "frequency_response");
  }
  return make_frequency_response(w, std::move(value));
}

FrequencyResponse frequency_response(const std::function<cd(double w)>& G, const std::vector<double>& w) {
  check_w(w, "frequency_response");
  std::vector<cd> value(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) {
    value[k] = G(w[k]);
    check_finite_value(value[k], w[k], "frequency_response");
  }
  return make_frequency_response(w, std::move(value));
}

}  // namespace obstab::core
