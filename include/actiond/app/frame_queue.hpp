#pragma once
// The small bounded queue between the capture thread and the pipeline thread (DESIGN.md:
// Threads). When the pipeline falls behind, the oldest frame is dropped and counted, never
// silently. Frames are recycled through a free list so that steady state allocates nothing.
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
  explicit FrameQueue(size_t capacity) : capacity_(capacity ? capacity : 1) {}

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

  // Never blocks the producer: a full queue drops its oldest frame.
  void push(Frame&& f) {
    {
      std::lock_guard lock(mutex_);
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
    return f;
  }

  // The producer is done (end of file or shutdown): pop() drains what is left, then ends.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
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
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Frame> queue_, free_;
  uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace actiond::app
