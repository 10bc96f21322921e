#pragma once
// The capture thread (DESIGN.md "Threads"): owns the FrameSource's reading and never blocks the
// pipeline. It pushes frames into a small FrameQueue and tells the pipeline thread when the last
// frame arrived and whether the source failed since, which is what the status reports (a stall
// is no frame for stall_timeout_s; an error of a live source is a reconnect).
#include "actiond/app/frame_queue.hpp"
#include "actiond/io/frame_source.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

namespace actiond::app {

class CaptureThread {
 public:
  // `wait_when_full`: the queue waits for room (a recording played as fast as it goes) instead
  // of dropping its oldest frame (a live camera, or a paced recording that drops when behind).
  CaptureThread(io::FrameSource& source, bool wait_when_full);
  ~CaptureThread();  // stop()
  CaptureThread(const CaptureThread&) = delete;
  CaptureThread& operator=(const CaptureThread&) = delete;

  // Reads until the source ends, a recording fails, `stop` is set or stop() is called; then
  // closes the queue.
  void start(const std::atomic<bool>& stop);
  // Interrupts the source, closes the queue and joins the thread. Idempotent.
  void stop();

  FrameQueue& queue() { return queue_; }
  const FrameQueue& queue() const { return queue_; }
  int64_t last_frame_ns() const { return last_frame_ns_; }  // monotonic; 0 = none yet
  bool reconnecting() const { return error_since_frame_; }  // a live source failed since its last frame
  bool failed() const { return failed_; }                   // an error ended the input
  // When frame `index` left the source (a ring longer than the queue): the summary's frame
  // latency runs from there to the end of its processing, queueing included.
  int64_t arrival_ns(uint64_t index) const { return arrival_ns_[index % arrival_ns_.size()]; }

 private:
  void run(const std::atomic<bool>& stop);

  io::FrameSource& source_;
  const bool live_;
  FrameQueue queue_;
  std::atomic<bool> stopping_{false}, failed_{false}, error_since_frame_{false};
  std::atomic<int64_t> last_frame_ns_{0};
  std::array<std::atomic<int64_t>, 64> arrival_ns_{};
  std::thread thread_;
};

}  // namespace actiond::app
