#pragma once
// Counts every global operator new and every malloc of a test binary, for the "hot path allocates
// nothing" tests. Replacing operator new is once per program: include this header in exactly one
// source file of a test binary.

#include <atomic>
#include <cstdlib>
#include <new>

/// Number of global operator new calls so far.
inline std::atomic<long> g_allocations{0};

// Eigen's dynamic vectors take their memory from malloc, not operator new: malloc is counted too
// (glibc: a program's malloc replaces the library's for every shared object).
/// Number of malloc calls so far.
inline std::atomic<long> g_mallocs{0};
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define ARMKIT_TEST_SANITIZED_ALLOCATOR 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ARMKIT_TEST_SANITIZED_ALLOCATOR 1
#endif
#ifdef ARMKIT_TEST_SANITIZED_ALLOCATOR
// A sanitizer owns malloc and free (replacing malloc would hand it blocks it never made): its
// allocator's hook counts every allocation instead, those of operator new included.
#include <sanitizer/allocator_interface.h>
inline void count_malloc(const volatile void*, std::size_t) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
inline void ignore_free(const volatile void*) {}
inline const int g_malloc_hook =
    __sanitizer_install_malloc_and_free_hooks(count_malloc, ignore_free);
#else
extern "C" void* __libc_malloc(std::size_t n);
extern "C" void* malloc(std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
#endif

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
