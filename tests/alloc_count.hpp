#pragma once
// A counting replacement of the global operator new for the steady-state allocation tests
// (issue #9). It defines operator new and delete, so include it in ONE source file of a test
// binary. Counting is on while g_counting is set; g_allocations is the count.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

static std::atomic<bool> g_counting{false};
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// Not inlined: GCC would otherwise see new's pointer reach free() and warn (-Wmismatched-new-delete).
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
