// The Routh-Hurwitz verdicts of include/obstab/core/routh_hurwitz.hpp, compiled for N = 1 ... 6
// (the state dimensions of the PMSM and IM closed loops are 4 to 6).
#include "core/routh_hurwitz_kernels.hpp"

namespace obstab::core {

#define OBSTAB_ROUTH_HURWITZ_INSTANTIATE(N)                                                             \
  template CharacteristicPolynomial<N> hessenberg_characteristic_polynomial<N>(                         \
      const Eigen::Matrix<double, N, N>&);                                                              \
  template void elimination_hessenberg<N>(Eigen::Matrix<double, N, N>&);                                \
  template CharacteristicPolynomial<N> characteristic_polynomial<N>(const Eigen::Matrix<double, N, N>&, \
                                                                    double);                            \
  template RouthHurwitzResult routh_hurwitz<N>(const CharacteristicPolynomial<N>&, double);             \
  template bool roots_at_least<N>(const CharacteristicPolynomial<N>&, double);                          \
  template FastVerdict stability_verdict<N>(const Eigen::Matrix<double, N, N>&, double);                \
  template std::array<FastVerdict, 2> stability_verdict_pair<N>(const Eigen::Matrix<double, N, N>&,     \
                                                                const Eigen::Matrix<double, N, N>&, double);

OBSTAB_ROUTH_HURWITZ_INSTANTIATE(1)
OBSTAB_ROUTH_HURWITZ_INSTANTIATE(2)
OBSTAB_ROUTH_HURWITZ_INSTANTIATE(3)
OBSTAB_ROUTH_HURWITZ_INSTANTIATE(4)
OBSTAB_ROUTH_HURWITZ_INSTANTIATE(5)
OBSTAB_ROUTH_HURWITZ_INSTANTIATE(6)

#undef OBSTAB_ROUTH_HURWITZ_INSTANTIATE

}  // namespace obstab::core
