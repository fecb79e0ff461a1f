#pragma once
// Entry-wise comparison of two Eigen matrices (real or complex) with a diagnostic on failure:
//
//   CHECK(compare_matrices(A, B, 1e-12));                              // |a_ij - b_ij| <= tol
//   CHECK(compare_matrices(A, B, 1e-9, MatrixCompareType::relative));  // <= tol max(|a_ij|, |b_ij|)
//
// The result converts to bool; Catch2 prints its message when the check fails: the sizes when
// they differ, else the worst entry (the largest |a_ij - b_ij| / allowed, a NaN or an infinity on
// one side counting as worst), its index, both values, and both matrices in full precision.
// Entries that are both NaN, or the same infinity, are equal.
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <catch2/catch.hpp>

namespace obstab::test_support {

enum class MatrixCompareType {
  absolute,  ///< |a - b| <= tol
  relative,  ///< |a - b| <= tol max(|a|, |b|)
};

struct MatrixComparison {
  bool ok = false;
  std::string message;  ///< why not (empty when ok)
  explicit operator bool() const { return ok; }
};

namespace detail {

inline bool same_special(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || (std::isinf(a) && a == b);
}
inline bool same_special(const std::complex<double>& a, const std::complex<double>& b) {
  return same_special(a.real(), b.real()) && same_special(a.imag(), b.imag());
}

}  // namespace detail

template <class DA, class DB>
MatrixComparison compare_matrices(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b,
                                  double tolerance, MatrixCompareType type = MatrixCompareType::absolute) {
  std::ostringstream os;
  os.precision(17);
  const Eigen::IOFormat full(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "\n", "  [", "]");
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    os << "sizes differ: " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
    return {false, os.str()};
  }
  // Worst failing entry: the largest ratio |a - b| / allowed (infinite for a NaN on one side only
  // or a zero allowance).
  bool failed = false;
  double worst = -1.0, worst_diff = 0.0, worst_allowed = 0.0;
  Eigen::Index wi = 0, wj = 0;
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const auto x = a(i, j);
      const auto y = b(i, j);
      if (detail::same_special(x, y)) continue;
      const double diff = std::abs(x - y);
      const double allowed =
          type == MatrixCompareType::relative ? tolerance * std::max(std::abs(x), std::abs(y)) : tolerance;
      if (std::isfinite(diff) && diff <= allowed) continue;  // NaN or an infinity on one side fails
      const double ratio =
          allowed > 0.0 && std::isfinite(diff) ? diff / allowed : std::numeric_limits<double>::infinity();
      if (!failed || ratio > worst) worst = ratio, worst_diff = diff, worst_allowed = allowed, wi = i, wj = j;
      failed = true;
    }
  if (!failed) return {true, ""};
  os << "matrices differ at (" << wi << ", " << wj << "): " << a(wi, wj) << " vs " << b(wi, wj)
     << ", |difference| " << worst_diff << " > " << worst_allowed << " ("
     << (type == MatrixCompareType::absolute ? "absolute" : "relative") << " tolerance " << tolerance << ")\n"
     << "first =\n"
     << a.format(full) << "\nsecond =\n"
     << b.format(full);
  return {false, os.str()};
}

}  // namespace obstab::test_support

namespace Catch {
template <>
struct StringMaker<obstab::test_support::MatrixComparison> {
  static std::string convert(const obstab::test_support::MatrixComparison& c) {
    return c.ok ? std::string("matrices agree") : c.message;
  }
};
}  // namespace Catch
