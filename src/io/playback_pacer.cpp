#include "actiond/io/playback_pacer.hpp"

#include "actiond/core/clock.hpp"

#include <algorithm>
#include <chrono>

namespace actiond::io {

bool PlaybackPacer::wait_until(int64_t t_ns, int64_t max_wait_ns) {
  std::unique_lock lock(mutex_);
  if (interrupted_) {
    interrupted_ = false;
    return false;
  }
  const int64_t now = monotonic_ns();
  if (!started_) {
    started_ = true, origin_wall_ns_ = now, origin_source_ns_ = t_ns;
    return true;
  }
  const int64_t due = origin_wall_ns_ + (t_ns - origin_source_ns_);
  if (due <= now) return true;
  const int64_t wait = std::min(due - now, max_wait_ns);
  wake_.wait_for(lock, std::chrono::nanoseconds(wait), [&] { return interrupted_; });
  if (interrupted_) {
    interrupted_ = false;
    return false;
  }
  return monotonic_ns() >= due;
}

void PlaybackPacer::interrupt() {
  {
    std::lock_guard lock(mutex_);
    interrupted_ = true;
  }
  wake_.notify_all();
}

void PlaybackPacer::reset() {
  std::lock_guard lock(mutex_);
  started_ = false;
}

}  // namespace actiond::io
