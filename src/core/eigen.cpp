#include "obstab/core/eigen.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "obstab/core/state_space.hpp"

namespace obstab::core {

namespace {

template <class Matrix>
void check_square_finite(const Matrix& A, const char* who) {
  if (A.rows() == 0 || A.cols() == 0)
    throw InputError(std::string(who) + ": A is empty: must be a non-empty square matrix");
  if (A.rows() != A.cols())
    throw InputError(std::string(who) + ": A = " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()) +
                     ": must be square");
  if (!detail::all_finite(A))
    throw InputError(std::string(who) + ": A has a non-finite entry: every entry must be finite");
}

std::vector<Pole> sorted_poles(const Eigen::VectorXcd& lambda) {
  std::vector<Pole> out;
  out.reserve(static_cast<std::size_t>(lambda.size()));
  for (Eigen::Index i = 0; i < lambda.size(); ++i) out.push_back(make_pole(lambda(i)));
  std::sort(out.begin(), out.end(), [](const Pole& a, const Pole& b) {
    if (a.value.real() != b.value.real()) return a.value.real() < b.value.real();
    return a.value.imag() < b.value.imag();
  });
  return out;
}

}  // namespace

Pole make_pole(std::complex<double> p) {
  const double wn = std::abs(p);
  const double zeta = wn > 0.0 ? -p.real() / wn : 1.0;  // convention for p = 0: zeta = 1
  return Pole{p, zeta, wn};
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A) {
  check_square_finite(A, "eigenvalues");
  if (A.rows() == 1) return Eigen::VectorXcd::Constant(1, std::complex<double>(A(0, 0), 0.0));
  Eigen::MatrixXd balanced = A;  // same eigenvalues, smaller rounding errors (small_eigen.hpp)
  detail::balance(balanced);
  Eigen::EigenSolver<Eigen::MatrixXd> solver(balanced, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success)
    throw std::runtime_error(
        "the eigenvalues could not be computed (QR iteration did not converge; are the parameters in "
        "range?)");
  return solver.eigenvalues();
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXcd& A) {
  check_square_finite(A, "eigenvalues");
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> solver(A, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success)
    throw std::runtime_error(
        "the eigenvalues could not be computed (QR iteration did not converge; are the parameters in "
        "range?)");
  return solver.eigenvalues();
}

std::vector<Pole> poles(const Eigen::MatrixXd& A) { return sorted_poles(eigenvalues(A)); }
std::vector<Pole> poles(const Eigen::MatrixXcd& A) { return sorted_poles(eigenvalues(A)); }

double spectral_abscissa(const Eigen::VectorXcd& lambda) {
  if (lambda.size() == 0) throw InputError("spectral_abscissa: no eigenvalues: need at least one");
  return lambda.real().maxCoeff();
}
double spectral_abscissa(const Eigen::MatrixXd& A) { return spectral_abscissa(eigenvalues(A)); }
double spectral_abscissa(const Eigen::MatrixXcd& A) { return spectral_abscissa(eigenvalues(A)); }

}  // namespace obstab::core
