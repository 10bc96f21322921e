#include "actiond/app/frame_queue.hpp"

#include <doctest/doctest.h>

#include <chrono>
#include <thread>

using namespace actiond;
using namespace std::chrono_literals;

TEST_CASE("a full queue drops the oldest frame and counts it") {
  app::FrameQueue q(2);
  for (uint64_t i = 0; i < 5; ++i) {
    Frame f = q.take_free();
    f.index = i;
    q.push(std::move(f));
  }
  CHECK(q.dropped() == 3);
  CHECK(q.pop(0ms)->index == 3);
  CHECK(q.pop(0ms)->index == 4);
  CHECK_FALSE(q.pop(1ms).has_value());
}

TEST_CASE("close drains what is queued, then pop ends") {
  app::FrameQueue q(4);
  Frame f;
  f.index = 7;
  q.push(std::move(f));
  q.close();
  CHECK_FALSE(q.closed_and_empty());
  CHECK(q.pop(0ms)->index == 7);
  CHECK(q.closed_and_empty());
  CHECK_FALSE(q.pop(100ms).has_value());
}

TEST_CASE("a waiting consumer wakes on push from another thread") {
  app::FrameQueue q(1);
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    Frame f;
    f.index = 42;
    q.push(std::move(f));
  });
  auto got = q.pop(5000ms);
  producer.join();
  REQUIRE(got.has_value());
  CHECK(got->index == 42);
}

TEST_CASE("recycled frames keep their buffers") {
  app::FrameQueue q(2);
  Frame f;
  f.depth.resize(64, 48);
  const uint16_t* data = f.depth.data.data();
  q.recycle(std::move(f));
  Frame g = q.take_free();
  CHECK(g.depth.data.data() == data);
}

TEST_CASE("a recording's queue waits for room instead of dropping") {
  app::FrameQueue q(2, true);
  std::thread producer([&] {
    for (uint64_t i = 0; i < 50; ++i) {
      Frame f = q.take_free();
      f.index = i;
      q.push(std::move(f));
    }
    q.close();
  });
  uint64_t expected = 0;
  while (auto f = q.pop(5000ms)) CHECK(f->index == expected++);
  producer.join();
  CHECK(expected == 50);
  CHECK(q.dropped() == 0);
}

TEST_CASE("close releases a producer waiting for room") {
  app::FrameQueue q(1, true);
  q.push(Frame{});
  std::thread producer([&] { q.push(Frame{}); });  // waits: the queue is full
  std::this_thread::sleep_for(20ms);
  q.close();
  producer.join();
  CHECK(q.dropped() == 0);
}

TEST_CASE("pop on a closed, empty queue waits its timeout instead of returning at once (no busy loop)") {
  app::FrameQueue q(4);
  q.close();
  // 20 polls of 50 ms: about a second of waiting, not 20 immediate returns.
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) CHECK_FALSE(q.pop(50ms).has_value());
  CHECK(std::chrono::steady_clock::now() - t0 >= 900ms);
  CHECK(q.closed_and_empty());
}
