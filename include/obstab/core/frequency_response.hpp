#pragma once
// Frequency responses G(j w) of SISO channels.
//
// Conventions: w in rad/s; value = G(j w); mag_db = 20 log10 |G| (dB); phase_deg in degrees,
// the principal value in (-180, 180] at the first grid point and then unwrapped continuously
// along the grid in the given order: each step adds the principal value of
// arg(G_k / G_{k-1}), i.e. the grid must be fine enough that the true phase changes by less
// than 180 degrees between neighbouring points. Where |G| = 0 exactly, mag_db = -inf and the
// phase keeps its previous value (documented exception to "no silent Inf").
//
// State-space models: G(j w) = C (j w I - A)^{-1} B + D is evaluated with one Hessenberg
// reduction A = Q H Q^* (Eigen::HessenbergDecomposition, O(n^3) once) and, per frequency, a
// Gaussian elimination with partial pivoting on the Hessenberg matrix (j w I - H) (O(n^2));
// no inverse is ever formed. Backward stable: relative error ~ eps * cond(j w I - A).
#include <complex>
#include <cstddef>
#include <functional>
#include <vector>

#include "obstab/core/state_space.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

/// n points from lo to hi inclusive, equally spaced (n >= 1; n = 1 gives {lo}); finite ends. The
/// points of numpy.linspace(lo, hi, n): i (hi - lo)/(n - 1) + lo, the last exactly hi.
std::vector<double> linspace(double lo, double hi, int n);
/// Point i of linspace(lo, hi, n), computed alone (a grid too long to hold: streamed sweeps and
/// scans); equal to linspace(lo, hi, n)[i].
inline double linspace_point(double lo, double hi, std::size_t n, std::size_t i) {
  if (n == 1) return lo;
  if (i + 1 == n) return hi;
  return static_cast<double>(i) * ((hi - lo) / static_cast<double>(n - 1)) + lo;
}
/// n points from lo to hi inclusive, equally spaced in log w; lo, hi are the frequencies
/// themselves (not exponents), both > 0 and finite; n >= 1 (n = 1 gives {lo}).
std::vector<double> logspace(double lo, double hi, int n);

struct FrequencyResponse {
  std::vector<double> w;                    ///< rad/s
  std::vector<std::complex<double>> value;  ///< G(j w)
  std::vector<double> mag_db;               ///< 20 log10 |G| (dB)
  std::vector<double> phase_deg;            ///< unwrapped continuously along the grid (deg)
};

/// N(s)/D(s) with complex coefficients in DESCENDING powers of s: num = {n_k, ..., n_1, n_0}
/// means n_k s^k + ... + n_0. Evaluated by Horner's rule.
struct ComplexRational {
  std::vector<std::complex<double>> num, den;
  /// N(s)/D(s); Inf/NaN when D(s) = 0 (frequency_response() turns that into InputError).
  std::complex<double> operator()(std::complex<double> s) const;
  /// "" when num and den are non-empty, finite and den is not identically zero.
  std::string validate() const;
};

/// G(j w) of one SISO channel (input -> output) of a state space, Hessenberg-reduced once in the
/// constructor (O(n^3)); each call then costs one O(n^2) Hessenberg solve. Throws InputError
/// like frequency_response(). Not thread-safe (it reuses a workspace): copy it per thread.
class ChannelResponse {
 public:
  ChannelResponse(const RealStateSpace& sys, int input = 0, int output = 0);
  ChannelResponse(const ComplexStateSpace& sys, int input = 0, int output = 0);
  /// G(j w) at w (rad/s).
  std::complex<double> operator()(double w) const;

 private:
  template <class Scalar>
  void init(const StateSpace<Scalar>& sys, int input, int output);
  Eigen::MatrixXcd H_;     // Q^* A Q, upper Hessenberg
  Eigen::VectorXcd b_;     // Q^* B(:, input)
  Eigen::RowVectorXcd c_;  // C(output, :) Q
  std::complex<double> d_;
  mutable Eigen::MatrixXcd M_;  // workspace j w I - H
  mutable Eigen::VectorXcd z_;
};

/// Polynomial with coefficients in descending powers, by Horner's rule.
std::complex<double> polyval(const std::vector<std::complex<double>>& c, std::complex<double> s);

/// Builds mag_db and the unwrapped phase_deg from w and value (sizes must match).
FrequencyResponse make_frequency_response(std::vector<double> w, std::vector<std::complex<double>> value);

/// SISO channel (input -> output) of a real state space. Throws InputError when sys is invalid,
/// an index is out of range, w is empty or non-finite, or j w is an eigenvalue of A (exact zero
/// pivot or a non-finite result: a pole on the imaginary axis at a grid frequency).
FrequencyResponse frequency_response(const RealStateSpace& sys, const std::vector<double>& w, int input = 0,
                                     int output = 0);
/// Same for complex coefficients (G(-j w) is then not conj(G(j w)): evaluate negative w too).
FrequencyResponse frequency_response(const ComplexStateSpace& sys, const std::vector<double>& w,
                                     int input = 0, int output = 0);
/// G(j w) = N(j w) / D(j w). Throws InputError where D(j w) = 0.
FrequencyResponse frequency_response(const ComplexRational& G, const std::vector<double>& w);
/// Any callable w -> G(j w) (note: takes w, not s). Throws InputError on a non-finite value.
FrequencyResponse frequency_response(const std::function<std::complex<double>(double w)>& G,
                                     const std::vector<double>& w);

}  // namespace obstab::core
