// Pole locus, stability boundary and margins of a parameterised loop with the core layer.
// Loop L(s) = K / (s (s + 1) (s + 2)) under unity negative feedback; parameter p = K.
#include <cstdio>

#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/core/sweep.hpp"

int main() {
  using namespace obstab::core;
  // Closed-loop state matrix: companion form of s^3 + 3 s^2 + 2 s + K.
  const MatrixBuilder A_of_K = [](double K) {
    Eigen::MatrixXd A(3, 3);
    A << 0, 1, 0, 0, 0, 1, -K, -2, -3;
    return A;
  };
  const std::vector<double> K = linspace(0.5, 10.0, 20);
  const PoleLocus locus = pole_locus(A_of_K, K);
  std::printf("K, then the three branches (re, im)\n");
  for (Eigen::Index i = 0; i < locus.eigenvalues.rows(); i += 5) {
    std::printf("%5.2f", locus.parameter[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < locus.branches(); ++j)
      std::printf("  (%8.4f, %8.4f)", locus.eigenvalues(i, j).real(), locus.eigenvalues(i, j).imag());
    std::printf("\n");
  }
  const StabilityReport r = stability_intervals(A_of_K, K);
  for (const Interval& u : r.unstable) std::printf("unstable for K in [%.10f, %.2f]\n", u.lo, u.hi);
  const Margins m = margins(
      [](double w) {
        const std::complex<double> s(0.0, w);
        return 2.0 / (s * (s + 1.0) * (s + 2.0));
      },
      1e-3, 1e3);
  std::printf("K = 2: GM = %.4f dB at %.4f rad/s, PM = %.4f deg at %.4f rad/s\n", m.gain_margin_db,
              m.phase_crossover_w, m.phase_margin_deg, m.gain_crossover_w);
  // The boundary is K = 6 (Routh); a smoke test that fails loudly if the library disagrees.
  return (r.unstable.size() == 1 && std::abs(r.unstable[0].lo - 6.0) < 1e-8) ? 0 : 1;
}
