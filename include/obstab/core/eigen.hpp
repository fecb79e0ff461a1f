#pragma once
// Eigenvalues, poles with damping ratio and natural frequency, spectral abscissa.
//
// Poles are the eigenvalues of the state matrix A of x' = A x (continuous time, 1/s = rad/s).
// Real matrices use Eigen::EigenSolver (real Schur form, LAPACK dhseqr-style QR iteration);
// complex matrices use Eigen::ComplexEigenSolver. Eigenvectors are never computed here.
// Accuracy: backward stable, so a simple eigenvalue is accurate to ~eps*||A||*cond(lambda);
// a defective (Jordan) eigenvalue of multiplicity k only to ~(eps*||A||)^(1/k).
#include <complex>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "obstab/error.hpp"

namespace obstab::core {

/// One pole p = sigma + j omega_d of a continuous-time system.
struct Pole {
  std::complex<double> value;  ///< the eigenvalue (1/s)
  /// damping ratio zeta = -Re(p)/|p| (dimensionless; < 0 for an unstable pole).
  /// Convention: zeta = 1 for p = 0 (a pure integrator is treated as non-oscillatory).
  double damping;
  double natural_frequency;    ///< omega_n = |p| (rad/s)
};

/// Damping ratio and natural frequency of a single pole (conventions as in Pole).
Pole make_pole(std::complex<double> p);

/// Eigenvalues of a square real matrix, in the order the QR iteration returns them (unsorted).
/// Throws InputError if A is empty, not square, or has a non-finite entry.
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A);
/// Eigenvalues of a square complex matrix (unsorted). Same checks as the real version.
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXcd& A);

/// Poles of x' = A x sorted by (Re, Im) ascending, each with damping ratio and natural frequency.
std::vector<Pole> poles(const Eigen::MatrixXd& A);
std::vector<Pole> poles(const Eigen::MatrixXcd& A);

/// Spectral abscissa max_i Re(lambda_i(A)) (1/s): < 0 iff x' = A x is asymptotically stable.
double spectral_abscissa(const Eigen::MatrixXd& A);
double spectral_abscissa(const Eigen::MatrixXcd& A);
/// Spectral abscissa of a list of eigenvalues (throws InputError when empty).
double spectral_abscissa(const Eigen::VectorXcd& lambda);

/// Fixed-size fast path: no heap allocation for N known at compile time (N >= 1).
/// No input checks beyond Eigen's own (the caller owns the matrix).
template <int N>
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues(const Eigen::Matrix<double, N, N>& A) {
  static_assert(N > 0, "eigenvalues<N>: N must be a positive compile-time size");
  if constexpr (N == 1) {
    return Eigen::Matrix<std::complex<double>, 1, 1>(std::complex<double>(A(0, 0), 0.0));
  } else {
    Eigen::EigenSolver<Eigen::Matrix<double, N, N>> solver(A, /*computeEigenvectors=*/false);
    return solver.eigenvalues();
  }
}

/// Fixed-size spectral abscissa (max real part, 1/s).
template <int N>
double spectral_abscissa(const Eigen::Matrix<double, N, N>& A) {
  return eigenvalues<N>(A).real().maxCoeff();
}

}  // namespace obstab::core
