#pragma once
// A live source that survives its camera: when the wrapped source reports an error (unplugged) or
// sends nothing for `stall_timeout_s` (stalled), the wrapper reports it (log + error()), drops the
// source and reopens it through a factory with exponential backoff (0.5 s, 1 s, 2 s, ... capped),
// so capture resumes without a restart of the daemon. Camera-independent: the factory may open any
// FrameSource, which makes the logic testable with a fault-injecting fake.
#include "actiond/io/frame_source.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

namespace actiond::io {

struct ReconnectParams {
  double stall_timeout_s = 2.0;     // no frame for this long = stalled (SourceOptions::stall_timeout_s)
  double initial_backoff_s = 0.5;   // first reopen attempt after a loss
  double max_backoff_s = 10.0;      // cap of the doubling delay between failed attempts
  double backoff_factor = 2.0;
  double max_block_s = 0.1;         // next() never waits longer than this (about one frame period)
};

// Time and waiting, injectable so that tests run the backoff schedule on a virtual clock.
class ReconnectClock {
 public:
  virtual ~ReconnectClock() = default;
  virtual int64_t now_ns() = 0;
  // Waits up to `ns` nanoseconds, or less when wake() is called from another thread.
  virtual void wait_for(int64_t ns) = 0;
  virtual void wake() = 0;
};
// The real clock: steady_clock and a condition variable.
std::unique_ptr<ReconnectClock> make_steady_reconnect_clock();

class ReconnectingSource : public FrameSource {
 public:
  // Opens a source; throws (any std::exception) when it cannot. Called again for every reopen.
  using Factory = std::function<std::unique_ptr<FrameSource>()>;

  // `name` is what logs and errors call the camera ("openni://"). The first open is attempted
  // here; if it fails the failure is reported and retried by next(), never thrown.
  ReconnectingSource(std::string name, Factory factory, ReconnectParams params = {},
                     std::unique_ptr<ReconnectClock> clock = make_steady_reconnect_clock());
  ~ReconnectingSource() override;

  // Frame: a frame (indices run on across reconnects). Timeout: nothing yet (waiting for a frame
  // or for the next reopen attempt). Error: a loss or a failed reopen just happened; see error().
  ReadStatus next(Frame& out) override;
  CameraIntrinsics intrinsics() const override;
  double nominal_fps() const override;
  bool is_live() const override { return true; }
  std::string error() const override;
  std::string describe() const override;
  void interrupt() override;

  bool connected() const;
  int reconnects() const;        // successful reopens after the first open
  int failed_attempts() const;   // consecutive opens that threw (0 once one succeeds)
  double current_backoff_s() const;  // the delay the next scheduling will use

 private:
  bool try_open();  // under no lock; returns true when a source is now open
  void lose(const std::string& why);
  void schedule_attempt(int64_t now);  // under mutex_

  std::string name_;
  Factory factory_;
  ReconnectParams params_;
  std::unique_ptr<ReconnectClock> clock_;

  mutable std::mutex mutex_;  // guards source_, error_, cached description
  std::shared_ptr<FrameSource> source_;
  CameraIntrinsics intrinsics_;
  double fps_ = 30.0;
  std::string inner_describe_;

  bool ever_opened_ = false;
  bool got_frame_since_open_ = false;
  int reconnects_ = 0;
  int failed_attempts_ = 0;
  double backoff_s_;
  int64_t next_attempt_ns_ = 0;
  int64_t last_frame_ns_ = 0;
  uint64_t delivered_ = 0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace actiond::io
