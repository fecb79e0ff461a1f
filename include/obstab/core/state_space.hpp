#pragma once
// State-space models x' = A x + B u, y = C x + D u with real or complex coefficients.
//
// Conventions: time in s, frequencies in rad/s. Complex coefficients arise from complex space
// vectors (x = x_alpha + j x_beta), where a rotation by omega appears as j*omega on the diagonal.
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace obstab::core {

namespace detail {
inline bool is_finite(double v) { return std::isfinite(v); }
inline bool is_finite(const std::complex<double>& v) {
  return std::isfinite(v.real()) && std::isfinite(v.imag());
}
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!is_finite(m(i, j))) return false;
  return true;
}
}  // namespace detail

/// A linear time-invariant model x' = A x + B u, y = C x + D u.
///
/// Dimensions: A is n x n, B is n x m, C is p x n, D is p x m (n states, m inputs, p outputs).
/// A model with no direct feedthrough still needs D (zeros, p x m). The name vectors are optional:
/// each is either empty or has exactly one name per state / input / output.
template <class Scalar>
struct StateSpace {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  Matrix A, B, C, D;
  std::vector<std::string> state_names, input_names, output_names;  ///< may be empty

  Eigen::Index n_states() const { return A.rows(); }
  Eigen::Index n_inputs() const { return B.cols(); }
  Eigen::Index n_outputs() const { return C.rows(); }

  /// "" when valid; otherwise a one-line reason naming the field, its value and the rule:
  /// A square and non-empty, B rows = n, C cols = n, D = p x m, name counts 0 or matching,
  /// every coefficient finite.
  std::string validate() const {
    const auto s = [](Eigen::Index v) { return std::to_string(v); };
    if (A.rows() == 0) return "state_space.A rows = 0: must be >= 1 (a model needs a state)";
    if (A.rows() != A.cols())
      return "state_space.A = " + s(A.rows()) + "x" + s(A.cols()) + ": must be square";
    const Eigen::Index n = A.rows();
    if (B.rows() != n)
      return "state_space.B rows = " + s(B.rows()) + ": must equal the number of states " + s(n);
    if (C.cols() != n)
      return "state_space.C cols = " + s(C.cols()) + ": must equal the number of states " + s(n);
    if (D.rows() != C.rows() || D.cols() != B.cols())
      return "state_space.D = " + s(D.rows()) + "x" + s(D.cols()) + ": must be " + s(C.rows()) + "x" +
             s(B.cols()) + " (outputs x inputs)";
    const auto names_ok = [](const std::vector<std::string>& v, Eigen::Index k) {
      return v.empty() || static_cast<Eigen::Index>(v.size()) == k;
    };
    if (!names_ok(state_names, n))
      return "state_space.state_names count = " + std::to_string(state_names.size()) + ": must be 0 or " +
             s(n);
    if (!names_ok(input_names, B.cols()))
      return "state_space.input_names count = " + std::to_string(input_names.size()) + ": must be 0 or " +
             s(B.cols());
    if (!names_ok(output_names, C.rows()))
      return "state_space.output_names count = " + std::to_string(output_names.size()) + ": must be 0 or " +
             s(C.rows());
    if (!detail::all_finite(A)) return "state_space.A: every entry must be finite";
    if (!detail::all_finite(B)) return "state_space.B: every entry must be finite";
    if (!detail::all_finite(C)) return "state_space.C: every entry must be finite";
    if (!detail::all_finite(D)) return "state_space.D: every entry must be finite";
    return "";
  }
};

using RealStateSpace = StateSpace<double>;
using ComplexStateSpace = StateSpace<std::complex<double>>;

/// Fixed-size state space for hot paths where the dimensions are known at compile time
/// (no heap allocation). Convert with to_dynamic() for the general API.
template <class Scalar, int N, int M, int P>
struct FixedStateSpace {
  Eigen::Matrix<Scalar, N, N> A;
  Eigen::Matrix<Scalar, N, M> B;
  Eigen::Matrix<Scalar, P, N> C;
  Eigen::Matrix<Scalar, P, M> D;
  StateSpace<Scalar> to_dynamic() const { return StateSpace<Scalar>{A, B, C, D, {}, {}, {}}; }
};

/// Lifts a real model to complex coefficients (same A, B, C, D and names).
inline ComplexStateSpace to_complex(const RealStateSpace& sys) {
  ComplexStateSpace out;
  out.A = sys.A.cast<std::complex<double>>();
  out.B = sys.B.cast<std::complex<double>>();
  out.C = sys.C.cast<std::complex<double>>();
  out.D = sys.D.cast<std::complex<double>>();
  out.state_names = sys.state_names;
  out.input_names = sys.input_names;
  out.output_names = sys.output_names;
  return out;
}

}  // namespace obstab::core
