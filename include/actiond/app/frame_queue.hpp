#pragma once
// The small bounded queue between the capture thread and the pipeline thread (DESIGN.md:
// Threads). When the pipeline falls behind, the oldest frame is dropped and counted, never
// silently. A recording is never dropped from: it waits for room instead (back-pressure), so
// --fast processes every frame. Frames are recycled through a free list, and the queue is a ring
// of `capacity` slots (a std::deque allocates a block every few frames as it cycles), so that
// steady state allocates nothing.
#include "actiond/core/frame.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

namespace actiond::app {

class FrameQueue {
 public:
  // `wait_when_full`: push() waits for room (recordings) instead of dropping (live cameras).
  explicit FrameQueue(size_t capacity, bool wait_when_full = false)
      : capacity_(capacity ? capacity : 1), wait_when_full_(wait_when_full), ring_(capacity_) {
    free_.reserve(capacity_ + 2);
  }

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
    keep_free(std::move(f));
  }

  // Live: never blocks the producer, a full queue drops its oldest frame. Recording: waits for
  // room (or close()).
  void push(Frame&& f) {
    {
      std::unique_lock lock(mutex_);
      if (wait_when_full_) room_.wait(lock, [&] { return count_ < capacity_ || closed_; });
      if (closed_) return;
      if (count_ >= capacity_) {
        keep_free(std::move(ring_[head_]));
        head_ = (head_ + 1) % capacity_, --count_;
        ++dropped_;
      }
      ring_[(head_ + count_) % capacity_] = std::move(f);
      ++count_;
    }
    cv_.notify_one();
  }

  // Waits up to `timeout` for a frame; nullopt on timeout. Once closed and empty it still waits
  // the whole timeout (nothing can come any more), so a consumer that keeps polling does not spin.
  std::optional<Frame> pop(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return count_ > 0; });
    if (count_ == 0) return std::nullopt;
    Frame f = std::move(ring_[head_]);
    head_ = (head_ + 1) % capacity_, --count_;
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
    return closed_ && count_ == 0;
  }
  uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

 private:
  void keep_free(Frame&& f) {  // under the lock; a few spares are enough
    if (free_.size() < capacity_ + 2) free_.push_back(std::move(f));
  }

  size_t capacity_;
  bool wait_when_full_;
  mutable std::mutex mutex_;
  std::condition_variable cv_, room_;
  std::vector<Frame> ring_;  // capacity_ slots: the queue is ring_[head_ .. head_ + count_)
  size_t head_ = 0, count_ = 0;
  std::vector<Frame> free_;
  uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace actiond::app
