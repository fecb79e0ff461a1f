#pragma once
// Eigenvalues, poles with damping ratio and natural frequency, spectral abscissa.
//
// Poles are the eigenvalues of the state matrix A of x' = A x (continuous time, 1/s = rad/s).
// Dynamic-size real matrices use Eigen::EigenSolver (real Schur form, LAPACK dhseqr-style QR
// iteration); fixed-size real matrices (eigenvalues<N>) the small-matrix Francis QR of
// small_eigen.hpp (hqr), with an optional warm start from shift hints; complex matrices use
// Eigen::ComplexEigenSolver. Eigenvectors are never computed here. Real matrices are balanced
// first (small_eigen.hpp, balance(): an exact diagonal similarity by powers of 2, as LAPACK's dgeev).
// Accuracy: backward stable, so a simple eigenvalue is accurate to ~eps*||D^-1 A D||*cond(lambda)
// (D the balancing); a defective (Jordan) eigenvalue of multiplicity k only to ~(eps*||A||)^(1/k).
#include <complex>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "obstab/core/small_eigen.hpp"
#include "obstab/error.hpp"

namespace obstab::core {

/// One pole p = sigma + j omega_d of a continuous-time system.
struct Pole {
  std::complex<double> value;  ///< the eigenvalue (1/s)
  /// damping ratio zeta = -Re(p)/|p| (dimensionless; < 0 for an unstable pole).
  /// Convention: zeta = 1 for p = 0 (a pure integrator is treated as non-oscillatory).
  double damping;
  double natural_frequency;  ///< omega_n = |p| (rad/s)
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

/// Fixed-size fast path: no heap allocation for N known at compile time (N >= 1): Hessenberg
/// reduction + hqr (small_eigen.hpp), falling back to the dynamic-size Eigen::EigenSolver above
/// when hqr does not converge (never seen on the drive models). No input checks beyond that
/// fallback's (the caller owns the matrix and checks it is finite).
template <int N>
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues(const Eigen::Matrix<double, N, N>& A) {
  static_assert(N > 0, "eigenvalues<N>: N must be a positive compile-time size");
  Eigen::Matrix<std::complex<double>, N, 1> out;
  if (detail::small_eigenvalues<N>(A, out)) return out;
  return eigenvalues(Eigen::MatrixXd(A));
}

/// As above, warm-started from N shift hints (predicted eigenvalues, e.g. extrapolated along a
/// sweep; small_eigen.hpp, warm start): the same eigenvalues to rounding, in fewer QR steps when
/// the hints are close. Non-finite hints are ignored.
template <int N>
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues(const Eigen::Matrix<double, N, N>& A,
                                                      const Eigen::Matrix<std::complex<double>, N, 1>& hint) {
  static_assert(N > 0, "eigenvalues<N>: N must be a positive compile-time size");
  Eigen::Matrix<std::complex<double>, N, 1> out;
  if (detail::small_eigenvalues<N>(A, out, hint.data())) return out;
  return eigenvalues(Eigen::MatrixXd(A));
}

/// Fixed-size spectral abscissa (max real part, 1/s).
template <int N>
double spectral_abscissa(const Eigen::Matrix<double, N, N>& A) {
  return eigenvalues<N>(A).real().maxCoeff();
}

}  // namespace obstab::core
