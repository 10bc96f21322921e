#include "actiond/io/reconnecting_source.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>

namespace actiond::io {
namespace {

class SteadyReconnectClock : public ReconnectClock {
 public:
  int64_t now_ns() override { return monotonic_ns(); }
  void wait_for(int64_t ns) override {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::nanoseconds(ns), [&] { return woken_; });
    woken_ = false;
  }
  void wake() override {
    {
      std::lock_guard lock(mutex_);
      woken_ = true;
    }
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool woken_ = false;
};

int64_t to_ns(double s) { return static_cast<int64_t>(s * 1e9); }

}  // namespace

std::unique_ptr<ReconnectClock> make_steady_reconnect_clock() { return std::make_unique<SteadyReconnectClock>(); }

ReconnectingSource::ReconnectingSource(std::string name, Factory factory, ReconnectParams params,
                                       std::unique_ptr<ReconnectClock> clock)
    : name_(std::move(name)),
      factory_(std::move(factory)),
      params_(params),
      clock_(std::move(clock)),
      backoff_s_(params.initial_backoff_s) {
  next_attempt_ns_ = clock_->now_ns();
  try_open();
}

ReconnectingSource::~ReconnectingSource() = default;

bool ReconnectingSource::try_open() {
  auto log = log::get("io");
  std::unique_ptr<FrameSource> opened;
  std::string failure;
  try {
    opened = factory_();
    if (!opened) failure = "the factory returned no source";
  } catch (const std::exception& e) {
    failure = e.what();
  }
  const int64_t now = clock_->now_ns();
  std::lock_guard lock(mutex_);
  if (!opened) {
    ++failed_attempts_;
    error_ = name_ + ": cannot open (attempt " + std::to_string(failed_attempts_) + "): " + failure;
    log->warn("{}; retrying in {:.1f} s", error_, backoff_s_);
    schedule_attempt(now);
    return false;
  }
  intrinsics_ = opened->intrinsics();
  fps_ = opened->nominal_fps();
  inner_describe_ = opened->describe();
  source_ = std::move(opened);
  if (ever_opened_) {
    ++reconnects_;
    log->info("{}: reconnected ({}), reconnect #{}", name_, inner_describe_, reconnects_);
  } else {
    log->info("{}: connected ({})", name_, inner_describe_);
  }
  ever_opened_ = true;
  got_frame_since_open_ = false;
  failed_attempts_ = 0;
  last_frame_ns_ = now;  // a source that never delivers is stalled stall_timeout_s after opening
  return true;
}

// The delay before attempt k after a loss is initial * factor^(k-1), capped: 0.5, 1, 2, 4, 8, 10, 10 s.
void ReconnectingSource::schedule_attempt(int64_t now) {
  next_attempt_ns_ = now + to_ns(backoff_s_);
  backoff_s_ = std::min(backoff_s_ * params_.backoff_factor, params_.max_backoff_s);
}

void ReconnectingSource::lose(const std::string& why) {
  std::shared_ptr<FrameSource> dropped;
  {
    std::lock_guard lock(mutex_);
    error_ = name_ + ": " + why;
    dropped = std::move(source_);
    // A source that delivered frames was healthy: start the schedule again from the initial delay.
    if (got_frame_since_open_) backoff_s_ = params_.initial_backoff_s;
    log::get("io")->warn("{}; reopening in {:.1f} s", error_, backoff_s_);
    schedule_attempt(clock_->now_ns());
  }
  dropped.reset();  // closes the device outside the lock (may take a while)
}

ReadStatus ReconnectingSource::next(Frame& out) {
  if (interrupted_.exchange(false)) return ReadStatus::Timeout;
  std::shared_ptr<FrameSource> src;
  {
    std::lock_guard lock(mutex_);
    src = source_;
  }
  if (!src) {
    const int64_t now = clock_->now_ns();
    int64_t wait = next_attempt_ns_ - now;
    if (wait > 0) {
      clock_->wait_for(std::min(wait, to_ns(params_.max_block_s)));
      if (interrupted_.exchange(false)) return ReadStatus::Timeout;
      if (clock_->now_ns() < next_attempt_ns_) return ReadStatus::Timeout;
    }
    return try_open() ? ReadStatus::Timeout : ReadStatus::Error;
  }

  const ReadStatus st = src->next(out);
  interrupted_ = false;  // the inner source has honoured it
  const int64_t now = clock_->now_ns();
  switch (st) {
    case ReadStatus::Frame:
      out.index = delivered_++;
      last_frame_ns_ = now;
      if (!got_frame_since_open_) {
        std::lock_guard lock(mutex_);
        got_frame_since_open_ = true;
        backoff_s_ = params_.initial_backoff_s;
      }
      return st;
    case ReadStatus::End:
      return st;  // a file behind the wrapper: its end is not a fault
    case ReadStatus::Error:
      lose("lost (" + src->error() + ")");
      return st;
    case ReadStatus::Timeout:
      if (now - last_frame_ns_ > to_ns(params_.stall_timeout_s)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "stalled: no frame for %.1f s", (now - last_frame_ns_) * 1e-9);
        lose(buf);
        return ReadStatus::Error;
      }
      return st;
  }
  return st;
}

CameraIntrinsics ReconnectingSource::intrinsics() const {
  std::lock_guard lock(mutex_);
  return intrinsics_;
}

double ReconnectingSource::nominal_fps() const {
  std::lock_guard lock(mutex_);
  return fps_;
}

std::string ReconnectingSource::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

std::string ReconnectingSource::describe() const {
  std::lock_guard lock(mutex_);
  std::string d = name_ + " (reconnecting";
  d += source_ ? ", connected: " + inner_describe_ : ", disconnected";
  return d + ")";
}

void ReconnectingSource::interrupt() {
  interrupted_ = true;
  std::shared_ptr<FrameSource> src;
  {
    std::lock_guard lock(mutex_);
    src = source_;
  }
  if (src) src->interrupt();
  clock_->wake();
}

bool ReconnectingSource::connected() const {
  std::lock_guard lock(mutex_);
  return source_ != nullptr;
}
int ReconnectingSource::reconnects() const {
  std::lock_guard lock(mutex_);
  return reconnects_;
}
int ReconnectingSource::failed_attempts() const {
  std::lock_guard lock(mutex_);
  return failed_attempts_;
}
double ReconnectingSource::current_backoff_s() const {
  std::lock_guard lock(mutex_);
  return backoff_s_;
}

}  // namespace actiond::io
