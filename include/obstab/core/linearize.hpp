#pragma once
// Linearisation without symbolic algebra.
//
// A model is written once as a callable templated on the scalar type (a generic lambda or a
// functor with a template operator()):
//   template <class T> Eigen::Matrix<T, -1, 1> f(const Eigen::Matrix<T, -1, 1>& x,
//                                                const Eigen::Matrix<T, -1, 1>& u);   // x' = f(x, u)
// linearize() evaluates it with T = Eigen::AutoDiffScalar<Eigen::VectorXd> (forward mode, one
// derivative direction per state and input), which gives the Jacobians exactly up to rounding;
// linearize_numeric() evaluates it with T = double and central differences.
//
// Central-difference step (documented): h_i = cbrt(eps) * max(1, |z_i|) ~ 6.1e-6 * max(1, |z_i|),
// the step that balances the O(h^2) truncation error against the O(eps/h) rounding error; the
// resulting Jacobian error is ~ eps^(2/3) ~ 4e-11 relative to the size of f and its third
// derivative (about 1e-7 relative is a safe test tolerance).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "obstab/error.hpp"

namespace obstab::core {

/// x' ~ f0 + A (x - x0) + B (u - u0).
struct Linearization {
  Eigen::MatrixXd A;   ///< df/dx at (x0, u0), n x n
  Eigen::MatrixXd B;   ///< df/du at (x0, u0), n x m (n x 0 when there is no input)
  Eigen::VectorXd f0;  ///< f(x0, u0); zero at an equilibrium
};

/// The AutoDiff scalar used by linearize() and jacobian().
using AutoDiff = Eigen::AutoDiffScalar<Eigen::VectorXd>;

namespace detail {

inline void check_vector(const Eigen::VectorXd& v, const char* who, const char* name) {
  if (!v.allFinite())
    throw InputError(std::string(who) + ": " + name + " has a non-finite entry: must be finite");
}

// Copies the value and gradient of the AutoDiff result into f0 and rows of J. A component that
// does not depend on any variable has an empty derivative vector: its Jacobian row is zero.
template <class ResultVector>
void unpack(const ResultVector& y, Eigen::Index nz, Eigen::VectorXd& f0, Eigen::MatrixXd& J,
            const char* who) {
  f0.resize(y.size());
  J.setZero(y.size(), nz);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    f0(i) = y(i).value();
    const auto& d = y(i).derivatives();
    if (d.size() == nz) {
      J.row(i) = d.transpose();
    } else if (d.size() != 0) {
      throw InputError(std::string(who) + ": derivative of output " + std::to_string(i) + " has size " +
                       std::to_string(d.size()) + ": expected " + std::to_string(nz));
    }
  }
  if (!f0.allFinite() || !J.allFinite())
    throw InputError(std::string(who) + ": f or its Jacobian is not finite at the given point");
}

// Step for coordinate z, rounded so that z + h and z - h are exact machine numbers apart.
inline double fd_step(double z) {
  const double h = std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(z));
  const volatile double zp = z + h;  // volatile: keep the rounding of z + h
  return zp - z;
}

}  // namespace detail

/// Exact (AutoDiff) linearisation of x' = f(x, u) at (x0, u0). f must return n = x0.size()
/// components. Throws InputError on non-finite input, a wrong output size or a non-finite result.
template <class F>
Linearization linearize(F&& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0) {
  detail::check_vector(x0, "linearize", "x0");
  detail::check_vector(u0, "linearize", "u0");
  const Eigen::Index n = x0.size(), m = u0.size(), nz = n + m;
  using VecAD = Eigen::Matrix<AutoDiff, Eigen::Dynamic, 1>;
  VecAD x(n), u(m);
  for (Eigen::Index i = 0; i < n; ++i) x(i) = AutoDiff(x0(i), nz, i);
  for (Eigen::Index i = 0; i < m; ++i) u(i) = AutoDiff(u0(i), nz, n + i);
  const VecAD y = f(x, u);
  if (y.size() != n)
    throw InputError("linearize: f returned " + std::to_string(y.size()) +
                     " components: must return one per state (" + std::to_string(n) + ")");
  Linearization out;
  Eigen::MatrixXd J;
  detail::unpack(y, nz, out.f0, J, "linearize");
  out.A = J.leftCols(n);
  out.B = J.rightCols(m);
  return out;
}

/// Same as linearize() with fixed-size derivative vectors (N states, M inputs known at compile
/// time): AutoDiffScalar<Matrix<double, N + M, 1>> allocates nothing per arithmetic operation,
/// which makes it several times faster inside sweeps. Throws InputError when x0.size() != N or
/// u0.size() != M. Results are identical to linearize() up to rounding.
template <int N, int M, class F>
Linearization linearize_fixed(F&& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0) {
  static_assert(N > 0 && M >= 0, "linearize_fixed: N must be > 0 and M >= 0");
  if (x0.size() != N || u0.size() != M)
    throw InputError("linearize_fixed: x0 size = " + std::to_string(x0.size()) +
                     ", u0 size = " + std::to_string(u0.size()) + ": must be " + std::to_string(N) + " and " +
                     std::to_string(M));
  detail::check_vector(x0, "linearize_fixed", "x0");
  detail::check_vector(u0, "linearize_fixed", "u0");
  constexpr int NZ = N + M;
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, NZ, 1>>;
  using VecAD = Eigen::Matrix<AD, Eigen::Dynamic, 1>;
  VecAD x(N), u(M);
  for (int i = 0; i < N; ++i) x(i) = AD(x0(i), NZ, i);
  for (int i = 0; i < M; ++i) u(i) = AD(u0(i), NZ, N + i);
  const VecAD y = f(x, u);
  if (y.size() != N)
    throw InputError("linearize_fixed: f returned " + std::to_string(y.size()) +
                     " components: must return one per state (" + std::to_string(N) + ")");
  Linearization out;
  Eigen::MatrixXd J;
  detail::unpack(y, NZ, out.f0, J, "linearize_fixed");
  out.A = J.leftCols(N);
  out.B = J.rightCols(M);
  return out;
}

/// Central-difference linearisation (fallback for callables that only accept double).
/// Step and accuracy: see the file comment. Costs 2 (n + m) + 1 evaluations of f.
template <class F>
Linearization linearize_numeric(F&& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0) {
  detail::check_vector(x0, "linearize_numeric", "x0");
  detail::check_vector(u0, "linearize_numeric", "u0");
  const Eigen::Index n = x0.size(), m = u0.size();
  Linearization out;
  out.f0 = f(x0, u0);
  if (out.f0.size() != n)
    throw InputError("linearize_numeric: f returned " + std::to_string(out.f0.size()) +
                     " components: must return one per state (" + std::to_string(n) + ")");
  out.A.resize(n, n);
  out.B.resize(n, m);
  Eigen::VectorXd x = x0, u = u0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = detail::fd_step(x0(j));
    x(j) = x0(j) + h;
    const Eigen::VectorXd fp = f(x, u0);
    x(j) = x0(j) - h;
    const Eigen::VectorXd fm = f(x, u0);
    x(j) = x0(j);
    out.A.col(j) = (fp - fm) / (2.0 * h);
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    const double h = detail::fd_step(u0(j));
    u(j) = u0(j) + h;
    const Eigen::VectorXd fp = f(x0, u);
    u(j) = u0(j) - h;
    const Eigen::VectorXd fm = f(x0, u);
    u(j) = u0(j);
    out.B.col(j) = (fp - fm) / (2.0 * h);
  }
  if (!out.f0.allFinite() || !out.A.allFinite() || !out.B.allFinite())
    throw InputError("linearize_numeric: f or its differences are not finite at the given point");
  return out;
}

/// Exact Jacobian df/dx of f: VectorX<T> -> VectorX<T> at x (any output size), via AutoDiff.
template <class F>
Eigen::MatrixXd jacobian(F&& f, const Eigen::VectorXd& x) {
  detail::check_vector(x, "jacobian", "x");
  const Eigen::Index n = x.size();
  using VecAD = Eigen::Matrix<AutoDiff, Eigen::Dynamic, 1>;
  VecAD xa(n);
  for (Eigen::Index i = 0; i < n; ++i) xa(i) = AutoDiff(x(i), n, i);
  const VecAD y = f(xa);
  Eigen::VectorXd f0;
  Eigen::MatrixXd J;
  detail::unpack(y, n, f0, J, "jacobian");
  return J;
}

/// Central-difference Jacobian of f: VectorXd -> VectorXd (step as in linearize_numeric).
template <class F>
Eigen::MatrixXd jacobian_numeric(F&& f, const Eigen::VectorXd& x) {
  detail::check_vector(x, "jacobian_numeric", "x");
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  Eigen::VectorXd z = x;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = detail::fd_step(x(j));
    z(j) = x(j) + h;
    const Eigen::VectorXd fp = f(z);
    z(j) = x(j) - h;
    const Eigen::VectorXd fm = f(z);
    z(j) = x(j);
    J.col(j) = (fp - fm) / (2.0 * h);
  }
  if (!J.allFinite()) throw InputError("jacobian_numeric: f is not finite near the given point");
  return J;
}

}  // namespace obstab::core
