#include "actiond/recognition/action_segmenter.hpp"

#include "test_support.hpp"

using namespace actiond::recognition;

TEST_CASE("segments start after N agreeing confident frames and end on a change or a lapse") {
  SegmenterParams p;
  p.agree_frames = 3, p.min_confidence = 0.5, p.release_frames = 4;
  ActionSegmenter s(p);
  std::vector<SegmentEvent> ev;
  const double dt = 0.1;
  int frame = 0;
  auto feed = [&](int label, float conf, int n) {
    for (int i = 0; i < n; ++i, ++frame) s.update(frame * dt, label, conf, ev);
  };
  feed(0, 0.9f, 2);   // too short
  feed(1, 0.9f, 1);
  feed(0, 0.3f, 5);   // not confident
  CHECK(ev.empty());
  feed(0, 0.8f, 3);   // frames 8..10: starts at frame 10, start 0.8
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].started);
  CHECK(ev[0].label == 0);
  CHECK(ev[0].t == doctest::Approx(1.0));
  CHECK(ev[0].start_t == doctest::Approx(0.8));
  CHECK(ev[0].confidence == doctest::Approx(0.8));
  feed(0, 0.6f, 5);   // frames 11..15
  feed(2, 0.9f, 3);   // frames 16..18: class 2 takes over at 18
  REQUIRE(ev.size() == 3);
  CHECK_FALSE(ev[1].started);
  CHECK(ev[1].label == 0);
  CHECK(ev[1].duration == doctest::Approx(1.5 - 0.8));
  CHECK(ev[1].confidence == doctest::Approx((3 * 0.8 + 5 * 0.6) / 8).epsilon(1e-4));
  CHECK(ev[2].started);
  CHECK(ev[2].label == 2);
  CHECK(ev[2].start_t == doctest::Approx(1.6));
  feed(-1, 0.f, 3);
  CHECK(ev.size() == 3);  // a short lapse keeps the segment
  feed(2, 0.9f, 1);
  feed(-1, 0.f, 4);       // release_frames misses end it
  REQUIRE(ev.size() == 4);
  CHECK_FALSE(ev[3].started);
  CHECK(ev[3].duration == doctest::Approx(2.2 - 1.6));
  s.finish(10.0, ev);
  CHECK(ev.size() == 4);  // nothing open
}

TEST_CASE("label times: segments start and end when the labels say, events are emitted at the frame") {
  SegmenterParams p;
  p.agree_frames = 3, p.min_confidence = 0.5, p.release_frames = 2;
  ActionSegmenter s(p);
  std::vector<SegmentEvent> ev;
  // Each label describes the middle of a window half a second back.
  for (int f = 0; f < 10; ++f) s.update(f * 0.1, f * 0.1 - 0.5, f < 6 ? 1 : -1, 0.9f, ev);
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].started);
  CHECK(ev[0].t == doctest::Approx(0.2));
  CHECK(ev[0].start_t == doctest::Approx(-0.5));
  CHECK(s.current() == -1);
  CHECK_FALSE(ev[1].started);
  CHECK(ev[1].t == doctest::Approx(0.7));          // the second frame without the label
  CHECK(ev[1].duration == doctest::Approx(0.5));   // label times -0.5 .. 0.0
}
