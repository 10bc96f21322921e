// Allocation counter for actiond-bench (issue #9: no allocation per frame in steady state).
// alloc_counter.cpp replaces operator new (and, outside AddressSanitizer, glibc's malloc) for the
// whole actiond-bench binary; calls are counted only inside an AllocCount scope.
#pragma once

namespace actiond::bench {

// True when malloc itself is counted (nanoflann's node pool calls ::malloc); false under ASan,
// which owns malloc, so there only operator new is counted.
bool alloc_counter_counts_malloc();

// Counts the allocations made on any thread while it is alive; not nestable.
class AllocCount {
 public:
  AllocCount();
  ~AllocCount();
  AllocCount(const AllocCount&) = delete;
  AllocCount& operator=(const AllocCount&) = delete;
  long count() const;  // allocations so far in this scope
};

// Pause / resume counting around work that should not be counted (e.g. the bench's own bookkeeping).
void alloc_counter_pause();
void alloc_counter_resume();

}  // namespace actiond::bench
