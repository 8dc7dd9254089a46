// Counts heap allocations in a test binary by interposing malloc, calloc and
// realloc (glibc's __libc_* entry points do the work). Eigen allocates with
// malloc, not operator new, so counting operator new alone would miss it.
// Arm the counter only around the measured code. Sanitizer builds own
// malloc: there SAFEPRIO_COUNT_ALLOCATIONS is 0 and tests should skip.
//
// Defines functions: include from exactly one source file per test binary.
#pragma once

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SAFEPRIO_COUNT_ALLOCATIONS 0
#else
#define SAFEPRIO_COUNT_ALLOCATIONS 1
#endif

namespace safeprio::test {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};

/// Allocations made while `body` runs.
template <class Body>
long allocations_during(Body&& body) {
  g_allocations = 0;
  g_counting = true;
  body();
  g_counting = false;
  return g_allocations.load();
}
}  // namespace safeprio::test

#if SAFEPRIO_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t size) {
  if (safeprio::test::g_counting.load(std::memory_order_relaxed))
    safeprio::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  if (safeprio::test::g_counting.load(std::memory_order_relaxed))
    safeprio::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  if (safeprio::test::g_counting.load(std::memory_order_relaxed))
    safeprio::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
}
#endif
