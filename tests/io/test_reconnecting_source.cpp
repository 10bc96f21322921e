// ReconnectingSource against a fault-injecting fake source and a virtual clock: reporting, the
// backoff schedule, resuming, stall detection, and interrupt() ending a wait.
#include "actiond/io/reconnecting_source.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <condition_variable>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace actiond;
using namespace actiond::io;

namespace {

// Virtual time: wait_for() advances it at once, so a 10 s backoff costs nothing.
class FakeClock : public ReconnectClock {
 public:
  int64_t now_ns() override { return t; }
  void wait_for(int64_t ns) override { t += ns; }
  void wake() override {}
  int64_t t = 1'000'000'000;
};

// What the fake camera does, shared by every instance the factory makes.
struct Script {
  FakeClock* clock = nullptr;
  int fail_opens = 0;            // this many next open attempts throw
  int frames_before_fault = -1;  // after this many frames: error (or stall); -1 = never
  bool fault_is_stall = false;   // stall (Timeout forever) instead of Error
  std::vector<int64_t> open_attempt_ns;
  int opened = 0;
};

class FaultySource : public FrameSource {
 public:
  explicit FaultySource(Script& s) : s_(s) {}
  ReadStatus next(Frame& out) override {
    s_.clock->wait_for(33'000'000);  // one frame period of virtual time
    if (s_.frames_before_fault >= 0 && sent_ >= uint64_t(s_.frames_before_fault)) {
      if (s_.fault_is_stall) return ReadStatus::Timeout;
      error_ = "fake camera: USB transfer failed";
      return ReadStatus::Error;
    }
    out.index = sent_++;  // restarts at 0 for each instance; the wrapper must renumber
    out.timestamp_ns = s_.clock->t;
    out.depth.resize(4, 3);
    return ReadStatus::Frame;
  }
  CameraIntrinsics intrinsics() const override { return {}; }
  double nominal_fps() const override { return 30; }
  bool is_live() const override { return true; }
  std::string describe() const override { return "fake camera"; }

 private:
  Script& s_;
  uint64_t sent_ = 0;
};

ReconnectingSource::Factory factory_for(Script& s) {
  return [&s]() -> std::unique_ptr<FrameSource> {
    s.open_attempt_ns.push_back(s.clock->t);
    if (s.fail_opens > 0) {
      --s.fail_opens;
      throw std::runtime_error("fake camera: no device");
    }
    ++s.opened;
    return std::make_unique<FaultySource>(s);
  };
}

// Calls next() until `pred` holds or `max_calls` calls were made; returns the statuses seen.
template <class Pred>
std::vector<ReadStatus> pump(ReconnectingSource& src, Frame& f, Pred pred, int max_calls = 100000) {
  std::vector<ReadStatus> seen;
  for (int i = 0; i < max_calls && !pred(); ++i) seen.push_back(src.next(f));
  return seen;
}

int count(const std::vector<ReadStatus>& v, ReadStatus s) { return int(std::count(v.begin(), v.end(), s)); }

}  // namespace

TEST_CASE("reconnecting source: unplug is reported, reopened with doubling capped backoff, and resumes") {
  auto clock = std::make_unique<FakeClock>();
  Script s;
  s.clock = clock.get();
  s.frames_before_fault = 3;
  ReconnectParams p;  // 0.5 s initial, x2, 10 s cap
  ReconnectingSource src("fake://cam", factory_for(s), p, std::move(clock));
  REQUIRE(src.connected());
  Frame f;
  for (uint64_t i = 0; i < 3; ++i) {
    REQUIRE(src.next(f) == ReadStatus::Frame);
    CHECK(f.index == i);
  }
  // The fault after 3 frames: reported once as Error, with the camera's own message.
  s.fail_opens = 6;  // then the camera stays away for six attempts
  CHECK(src.next(f) == ReadStatus::Error);
  s.frames_before_fault = -1;  // the instance that finally opens is healthy
  CHECK_FALSE(src.connected());
  CHECK(src.error().find("fake://cam") != std::string::npos);
  CHECK(src.error().find("USB transfer failed") != std::string::npos);
  const int64_t lost_at = s.clock->t;

  auto seen = pump(src, f, [&] { return src.connected(); });
  REQUIRE(src.connected());
  CHECK(count(seen, ReadStatus::Error) == 6);  // each failed attempt is reported
  CHECK(count(seen, ReadStatus::Frame) == 0);
  CHECK(src.error().find("no device") != std::string::npos);
  // Attempts after the loss: +0.5, then gaps 1, 2, 4, 8, 10 (cap), 10.
  REQUIRE(s.open_attempt_ns.size() == 8);  // first open + 6 failures + success
  const std::vector<double> expected_gaps = {0.5, 1, 2, 4, 8, 10, 10};
  int64_t prev = lost_at;
  for (size_t i = 0; i < expected_gaps.size(); ++i) {
    const double gap = (s.open_attempt_ns[i + 1] - prev) * 1e-9;
    CHECK(gap == doctest::Approx(expected_gaps[i]).epsilon(0.01));
    prev = s.open_attempt_ns[i + 1];
  }
  CHECK(src.reconnects() == 1);

  // Capture resumes; indices continue from the wrapper's own count.
  REQUIRE(src.next(f) == ReadStatus::Frame);
  CHECK(f.index == 3);
  REQUIRE(src.next(f) == ReadStatus::Frame);
  CHECK(f.index == 4);
  // A healthy source resets the schedule: the next loss reopens after 0.5 s again.
  CHECK(src.current_backoff_s() == doctest::Approx(0.5));
}

TEST_CASE("reconnecting source: a stall is detected after stall_timeout_s and the camera reopened") {
  auto clock = std::make_unique<FakeClock>();
  Script s;
  s.clock = clock.get();
  s.frames_before_fault = 2;
  s.fault_is_stall = true;
  ReconnectParams p;
  p.stall_timeout_s = 2.0;
  ReconnectingSource src("fake://cam", factory_for(s), p, std::move(clock));
  Frame f;
  REQUIRE(src.next(f) == ReadStatus::Frame);
  REQUIRE(src.next(f) == ReadStatus::Frame);
  const int64_t last_frame = s.clock->t;
  auto seen = pump(src, f, [&] { return !src.connected(); });
  CHECK(count(seen, ReadStatus::Timeout) > 0);    // quiet frames first: no false alarm
  CHECK(seen.back() == ReadStatus::Error);        // then the stall, once
  const double stalled_after = (s.clock->t - last_frame) * 1e-9;
  CHECK(stalled_after == doctest::Approx(2.0).epsilon(0.03));
  CHECK(src.error().find("stalled") != std::string::npos);

  s.fault_is_stall = false;
  s.frames_before_fault = -1;
  const int64_t lost_at = s.clock->t;
  pump(src, f, [&] { return src.connected(); });
  CHECK((s.open_attempt_ns.back() - lost_at) * 1e-9 == doctest::Approx(0.5).epsilon(0.01));
  REQUIRE(src.next(f) == ReadStatus::Frame);
  CHECK(f.index == 2);
}

TEST_CASE("reconnecting source: a camera absent at start is retried, never thrown") {
  auto clock = std::make_unique<FakeClock>();
  Script s;
  s.clock = clock.get();
  s.fail_opens = 2;
  ReconnectingSource src("fake://cam", factory_for(s), {}, std::move(clock));
  CHECK_FALSE(src.connected());
  CHECK(src.failed_attempts() == 1);
  Frame f;
  auto seen = pump(src, f, [&] { return src.connected(); });
  CHECK(count(seen, ReadStatus::Error) == 1);
  REQUIRE(s.open_attempt_ns.size() == 3);
  CHECK((s.open_attempt_ns[1] - s.open_attempt_ns[0]) * 1e-9 == doctest::Approx(0.5).epsilon(0.01));
  CHECK((s.open_attempt_ns[2] - s.open_attempt_ns[1]) * 1e-9 == doctest::Approx(1.0).epsilon(0.01));
  CHECK(src.reconnects() == 0);  // the first successful open is a connect, not a reconnect
  CHECK(src.next(f) == ReadStatus::Frame);
}

TEST_CASE("reconnecting source: next() never blocks longer than max_block_s while backing off") {
  auto clock = std::make_unique<FakeClock>();
  Script s;
  s.clock = clock.get();
  s.fail_opens = 1000;
  ReconnectParams p;
  p.max_block_s = 0.1;
  ReconnectingSource src("fake://cam", factory_for(s), p, std::move(clock));
  Frame f;
  for (int i = 0; i < 200; ++i) {
    const int64_t before = s.clock->t;
    src.next(f);
    CHECK((s.clock->t - before) * 1e-9 <= 0.1 + 1e-9);
  }
}

namespace {
// Blocks in next() until interrupted (a camera that sends nothing), on real time.
class BlockingSource : public FrameSource {
 public:
  ReadStatus next(Frame&) override {
    std::unique_lock lock(m_);
    cv_.wait_for(lock, std::chrono::seconds(20), [&] { return woken_; });
    woken_ = false;
    return ReadStatus::Timeout;
  }
  void interrupt() override {
    {
      std::lock_guard lock(m_);
      woken_ = true;
    }
    cv_.notify_all();
  }
  CameraIntrinsics intrinsics() const override { return {}; }
  double nominal_fps() const override { return 30; }
  bool is_live() const override { return true; }
  std::string describe() const override { return "blocking"; }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  bool woken_ = false;
};

}  // namespace

TEST_CASE("reconnecting source: interrupt() ends a backoff wait and reaches the inner source") {
  SUBCASE("during a long backoff wait") {
    ReconnectParams p;
    p.initial_backoff_s = 30, p.max_block_s = 30;  // without interrupt next() would sleep 30 s
    ReconnectingSource src(
        "fake://cam", []() -> std::unique_ptr<FrameSource> { throw std::runtime_error("absent"); }, p);
    Frame f;
    auto t0 = std::chrono::steady_clock::now();
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      src.interrupt();
    });
    CHECK(src.next(f) == ReadStatus::Timeout);
    stopper.join();
    CHECK(test::seconds_since(t0) < 5.0);
  }
  SUBCASE("while the inner source blocks") {
    ReconnectingSource src("fake://cam", [] { return std::make_unique<BlockingSource>(); });
    REQUIRE(src.connected());
    Frame f;
    auto t0 = std::chrono::steady_clock::now();
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      src.interrupt();
    });
    CHECK(src.next(f) == ReadStatus::Timeout);
    stopper.join();
    CHECK(test::seconds_since(t0) < 5.0);
  }
}
