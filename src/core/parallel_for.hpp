#pragma once
// The thread loop of the library's maps and scans (core::stability_map, core::stability_scan,
// pmsm::speed_current_map, ...): private to the library, defined in src/core/stability.cpp.
#include <cstddef>
#include <functional>

namespace obstab::core::detail {

/// Runs body(i) for i = 0 .. n-1 on `threads` std::threads (0 = hardware_concurrency, at most n),
/// handing out blocks of consecutive indices dynamically (guided: 1/16 of the remaining items per
/// thread, at least n / (64 threads); neighbouring items, whose results usually share cache lines,
/// stay on one thread instead of bouncing lines between cores, and the last blocks are small);
/// the first exception thrown by a body is rethrown after all workers stopped. threads <= 1 or
/// n <= 1: a plain loop on the calling thread.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& body);

}  // namespace obstab::core::detail
