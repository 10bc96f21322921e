#pragma once
#include <chrono>
#include <cstdint>

namespace actiond {

// Monotonic time in nanoseconds, for pacing and latency (never for event timestamps).
inline int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
// Wall-clock time in seconds since the Unix epoch, for event timestamps.
inline double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace actiond
