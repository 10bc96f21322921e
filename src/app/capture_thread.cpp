#include "actiond/app/capture_thread.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/log.hpp"

#include <string>

namespace actiond::app {

CaptureThread::CaptureThread(io::FrameSource& source, bool wait_when_full)
    : source_(source), live_(source.is_live()), queue_(4, wait_when_full) {}

CaptureThread::~CaptureThread() { stop(); }

void CaptureThread::start(const std::atomic<bool>& stop) {
  thread_ = std::thread([this, &stop] { run(stop); });
}

void CaptureThread::stop() {
  if (!thread_.joinable()) return;  // never started, or stopped already
  stopping_ = true;
  source_.interrupt();
  queue_.close();
  if (thread_.joinable()) thread_.join();
}

void CaptureThread::run(const std::atomic<bool>& stop) {
  auto logger = log::get("app");
  std::string last_error;
  while (!stop && !stopping_) {
    Frame f = queue_.take_free();
    io::ReadStatus st = source_.next(f);
    if (st == io::ReadStatus::Frame) {
      arrival_ns_[f.index % arrival_ns_.size()] = monotonic_ns();
      last_frame_ns_ = monotonic_ns();
      if (error_since_frame_.exchange(false)) {
        logger->info("input: frames again");
        last_error.clear();
      }
      queue_.push(std::move(f));
      continue;
    }
    queue_.recycle(std::move(f));
    if (st == io::ReadStatus::Timeout) continue;
    if (st == io::ReadStatus::Error && live_) {
      error_since_frame_ = true;
      if (std::string e = source_.error(); e != last_error) {
        logger->warn("input: {}; reconnecting", e);
        last_error = e;
      }
      continue;  // the reconnecting source reopens it with backoff
    }
    if (st == io::ReadStatus::Error) {
      logger->error("input: {}", source_.error());
      failed_ = true;
    }
    break;  // End, or an error in a recording
  }
  queue_.close();
}

}  // namespace actiond::app
