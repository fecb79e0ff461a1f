#pragma once
// Counting heap allocations in a scope, for tests of "no allocation per point" claims:
//
//   if (!AllocationCounter::available()) { WARN(AllocationCounter::unavailable_reason()); return; }
//   AllocationCounter count;
//   work();
//   CHECK(count.allocations() == 0);
//
// The test executable replaces malloc, calloc, realloc and the aligned allocators
// (allocation_counter.cpp) with counting forwarders to glibc's allocator; operator new and Eigen's
// aligned_malloc go through them. Every thread's allocations count. Sanitizers replace malloc
// themselves, so in a sanitizer build (and off glibc) counting is unavailable and the tests that
// need it skip with a warning instead of failing.
#include <cstddef>
#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define OBSTAB_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define OBSTAB_TEST_SANITIZED 1
#endif
#endif

#if defined(__GLIBC__) && !defined(OBSTAB_TEST_SANITIZED)
#define OBSTAB_TEST_COUNTS_ALLOCATIONS 1
#else
#define OBSTAB_TEST_COUNTS_ALLOCATIONS 0
#endif

namespace obstab::test_support {

/// Heap allocations (malloc, calloc, realloc, aligned allocations, hence operator new) made by
/// any thread since construction.
class AllocationCounter {
 public:
  static constexpr bool available() { return OBSTAB_TEST_COUNTS_ALLOCATIONS != 0; }
  static const char* unavailable_reason() {
    return "allocation counting unavailable (sanitizer build or not glibc): test skipped";
  }
  AllocationCounter() : start_(total()) {}
  long allocations() const { return total() - start_; }

  /// Allocations counted since the process started.
  static long total();

 private:
  long start_;
};

}  // namespace obstab::test_support
