#pragma once
// Mathematical constants of obstab: obstab::pi<T> (as std::numbers::pi_v of C++20).
namespace obstab {

/// pi in the type T (a floating-point type): pi<double> is the double nearest to pi.
template <class T>
inline constexpr T pi = static_cast<T>(3.141592653589793238462643383279502884L);

}  // namespace obstab
