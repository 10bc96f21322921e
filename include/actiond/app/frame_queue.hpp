#pragma once
// The small bounded queue between the capture thread and the pipeline thread (DESIGN.md:
// Threads). When the pipeline falls behind, the oldest frame is dropped and counted, never
// silently. A recording is never dropped from: it waits for room instead (back-pressure), so
// --fast processes every frame. Frames are recycled through a free list so that steady state
// allocates nothing.
#include "actiond/core/frame.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace actiond::app {

class FrameQueue {
 public:
  // `wait_when_full`: push() waits for room (recordings) instead of dropping (live cameras).
  explicit FrameQueue(size_t capacity, bool wait_when_full = false)
      : capacity_(capacity ? capacity : 1), wait_when_full_(wait_when_full) {}

  // A frame to fill (recycled when possible); give it back with push() or recycle().
  Frame take_free() {
    std::lock_guard lock(mutex_);
    if (free_.empty()) return Frame{};
    Frame f = std::move(free_.back());
    free_.pop_back();
    return f;
  }
  void recycle(Frame&& f) {
    std::lock_guard lock(mutex_);
    if (free_.size() < capacity_ + 2) free_.push_back(std::move(f));
  }

  // Live: never blocks the producer, a full queue drops its oldest frame. Recording: waits for
  // room (or close()).
  void push(Frame&& f) {
    {
      std::unique_lock lock(mutex_);
      if (wait_when_full_) room_.wait(lock, [&] { return queue_.size() < capacity_ || closed_; });
      if (closed_) return;
      if (queue_.size() >= capacity_) {
        free_.push_back(std::move(queue_.front()));
        queue_.pop_front();
        ++dropped_;
      }
      queue_.push_back(std::move(f));
    }
    cv_.notify_one();
  }

  // Waits up to `timeout` for a frame; nullopt on timeout or once closed and empty.
  std::optional<Frame> pop(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return !queue_.empty() || closed_; });
    if (queue_.empty()) return std::nullopt;
    Frame f = std::move(queue_.front());
    queue_.pop_front();
    room_.notify_one();
    return f;
  }

  // The producer is done (end of file or shutdown): pop() drains what is left, then ends.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
    room_.notify_all();
  }
  bool closed_and_empty() const {
    std::lock_guard lock(mutex_);
    return closed_ && queue_.empty();
  }
  uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

 private:
  size_t capacity_;
  bool wait_when_full_;
  mutable std::mutex mutex_;
  std::condition_variable cv_, room_;
  std::deque<Frame> queue_, free_;
  uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace actiond::app
