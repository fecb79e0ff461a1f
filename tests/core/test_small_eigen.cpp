// core/small_eigen.hpp: the hqr eigenvalues (core::eigenvalues<N>) equal Eigen::EigenSolver's (the
// dynamic-size core::eigenvalues) as sets, cold and warm-started, on fixed-seed random matrices of
// sizes 1..8 over scales 1e-3..1e4, and on structured cases.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "obstab/core/eigen.hpp"

using namespace obstab::core;

namespace {
// max over lambda in a of the distance to its greedily matched partner in b, over ||A||.
template <int N>
double set_distance(const Eigen::Matrix<std::complex<double>, N, 1>& a,
                    const Eigen::Matrix<std::complex<double>, N, 1>& b) {
  std::vector<std::complex<double>> rest(b.data(), b.data() + N);
  double worst = 0.0;
  for (int i = 0; i < N; ++i) {
    std::size_t k = 0;
    for (std::size_t j = 1; j < rest.size(); ++j)
      if (std::abs(rest[j] - a(i)) < std::abs(rest[k] - a(i))) k = j;
    worst = std::max(worst, std::abs(rest[k] - a(i)));
    rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(k));
  }
  return worst;
}

template <int N>
void check_random(std::mt19937& rng) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> e(-3.0, 4.0);
  for (int s = 0; s < 500; ++s) {
    Eigen::Matrix<double, N, N> A;
    for (int i = 0; i < N * N; ++i) A.data()[i] = g(rng);
    if (s % 4 == 0) A.template triangularView<Eigen::StrictlyLower>().setZero();  // real spectrum, deflation
    if (s % 4 == 1) A.row(N / 2).setZero();                                       // a zero eigenvalue
    A *= std::pow(10.0, e(rng));
    const double scale = A.cwiseAbs().maxCoeff();
    INFO("N = " << N << ", sample " << s);
    // both backward stable: ~eps ||A|| cond(lambda); 1e-10 ||A|| leaves room for cond ~ 1e5
    const Eigen::Matrix<std::complex<double>, N, 1> ref =
        eigenvalues(Eigen::MatrixXd(A));  // Eigen::EigenSolver
    CHECK(set_distance<N>(eigenvalues<N>(A), ref) <= 1e-10 * scale);
    // warm-started: from near hints (the answer perturbed by 1e-6 relative), from bad hints (the
    // answer negated, all zero, one non-finite) the same set: hints change the steps, not the result
    std::normal_distribution<double> pert;
    Eigen::Matrix<std::complex<double>, N, 1> near = ref;
    for (int i = 0; i < N; ++i)
      near(i) += 1e-6 * scale * std::complex<double>(pert(rng), ref(i).imag() != 0.0 ? pert(rng) : 0.0);
    CHECK(set_distance<N>(eigenvalues<N>(A, near), ref) <= 1e-10 * scale);
    CHECK(set_distance<N>(eigenvalues<N>(A, Eigen::Matrix<std::complex<double>, N, 1>(-ref)), ref) <=
          1e-10 * scale);
    CHECK(set_distance<N>(eigenvalues<N>(A, Eigen::Matrix<std::complex<double>, N, 1>::Zero()), ref) <=
          1e-10 * scale);
    Eigen::Matrix<std::complex<double>, N, 1> with_nan = near;
    with_nan(0) = std::complex<double>(NAN, 0.0);
    CHECK(set_distance<N>(eigenvalues<N>(A, with_nan), ref) <= 1e-10 * scale);
  }
}
}  // namespace

TEST_CASE("hqr eigenvalues of small matrices equal Eigen's real Schur eigenvalues, cold and warm-started",
          "[core][eigen][fast]") {
  std::mt19937 rng{5};
  check_random<1>(rng);
  check_random<2>(rng);
  check_random<3>(rng);
  check_random<4>(rng);
  check_random<5>(rng);
  check_random<6>(rng);
  check_random<8>(rng);
  // structured: a lossless oscillator pair with a real pole, the zero matrix, a diagonal
  Eigen::Matrix3d osc;
  osc << 0, 500, 0, -500, 0, 0, 0, 0, -3;
  const Eigen::Vector3cd e = eigenvalues<3>(osc);
  CHECK(set_distance<3>(e, Eigen::Vector3cd(std::complex<double>(0, 500), std::complex<double>(0, -500),
                                            -3.0)) <= 1e-12 * 500);
  CHECK(eigenvalues<4>(Eigen::Matrix4d::Zero()).cwiseAbs().maxCoeff() == 0.0);
  const Eigen::Vector4d d(-1, 2, -3, 4);
  CHECK(set_distance<4>(eigenvalues<4>(Eigen::Matrix4d(d.asDiagonal())),
                        Eigen::Vector4cd(d.cast<std::complex<double>>())) == 0.0);
  // a defective (Jordan) triple eigenvalue: both solvers only to ~(eps ||A||)^(1/3) (eigen.hpp)
  Eigen::Matrix3d jordan;
  jordan << -2, 1, 0, 0, -2, 1, 0, 0, -2;
  CHECK(set_distance<3>(eigenvalues<3>(jordan), Eigen::Vector3cd::Constant(-2.0)) <= 1e-4);
}
