#pragma once
// Pacing of a file source at its recorded rate (SourceOptions::paced), in waits that are short and
// interruptible, so that a paced source never holds up the daemon's shutdown.
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace actiond::io {

class PlaybackPacer {
 public:
  // Waits until source time `t_ns` is due: the first call fixes the origin (that frame is due at
  // once), later frames are due at origin + (t_ns - first t_ns) on the monotonic clock. Waits at
  // most `max_wait_ns`; returns true when the frame is due, false when the wait was cut short
  // (interrupt(), or `max_wait_ns` elapsed): the caller returns ReadStatus::Timeout and asks again.
  bool wait_until(int64_t t_ns, int64_t max_wait_ns);
  // Cuts the current (or the next) wait short; safe from another thread.
  void interrupt();
  // Forgets the origin (after a seek or a loop restart the next frame is due at once).
  void reset();

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
  bool interrupted_ = false;
  bool started_ = false;
  int64_t origin_wall_ns_ = 0, origin_source_ns_ = 0;
};

}  // namespace actiond::io
