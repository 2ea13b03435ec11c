#pragma once
// Counts every global operator new and every malloc of a test binary, for the "hot path allocates nothing" tests.
// Replacing operator new is once per program: include this header in exactly one source file of a
// test binary.

#include <atomic>
#include <cstdlib>
#include <new>

/// Number of global operator new calls so far.
inline std::atomic<long> g_allocations{0};

// Eigen's dynamic vectors take their memory from malloc, not operator new: malloc is counted too
// (glibc: a program's malloc replaces the library's for every shared object).
extern "C" void* __libc_malloc(std::size_t n);
/// Number of malloc calls so far.
inline std::atomic<long> g_mallocs{0};
extern "C" void* malloc(std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}

// Not inlined: GCC 12 at -O3 otherwise sees std::free of memory from operator new once both are
// inlined into one function and reports -Wmismatched-new-delete.
[[gnu::noinline]] void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
