// The one replacement of operator new / malloc in actiond-bench; see alloc_counter.hpp.
#include "bench/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCountsMalloc = false;
#else
constexpr bool kCountsMalloc = true;
#endif

void* operator new(std::size_t n) {
  // When malloc is counted, the std::malloc below counts this allocation (counting it here too
  // counted every operator new twice).
  if (!kCountsMalloc) count_allocation();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// Not inlined: GCC would otherwise see new's pointer reach free() and warn (-Wmismatched-new-delete).
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

#if !defined(__SANITIZE_ADDRESS__)
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  count_allocation();
  return __libc_malloc(n);
}
#endif

namespace actiond::bench {

bool alloc_counter_counts_malloc() { return kCountsMalloc; }

AllocCount::AllocCount() {
  g_allocations = 0;
  g_counting = true;
}
AllocCount::~AllocCount() { g_counting = false; }
long AllocCount::count() const { return g_allocations.load(); }

void alloc_counter_pause() { g_counting = false; }
void alloc_counter_resume() { g_counting = true; }

}  // namespace actiond::bench
