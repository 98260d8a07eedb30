// A counting replacement of the global allocation functions, for a test binary of its own
// (include it from exactly one file). operator new counts an allocation whenever the
// including test's armlab::test::counting_now() says so.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace armlab::test {
// Whether an allocation now counts (thread-local rules of the test); defined by the test.
bool counting_now() noexcept;
inline std::atomic<std::uint64_t> g_allocations{0};
}  // namespace armlab::test

void* operator new(std::size_t n) {
  if (armlab::test::counting_now()) ++armlab::test::g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (armlab::test::counting_now()) ++armlab::test::g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
