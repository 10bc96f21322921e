#include "actiond/recognition/action_segmenter.hpp"

#include "test_support.hpp"

using namespace actiond::recognition;

TEST_CASE("segments start after N agreeing confident frames and end on a change or a lapse") {
  SegmenterParams p;
  p.agree_frames = 3, p.min_confidence = 0.5, p.release_frames = 4;
  p.start_from = StartFrom::run;  // the segment starts at its first agreeing frame (the other starts: below)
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

TEST_CASE("start_from: a segment may start where its label became the best class, or across the unlabelled frames before") {
  // Frames (0.1 s apart): 0-2 class 1 (a segment), 3-6 no label (between two actions), 7-8 class 0
  // unconfident, 9-11 class 0 confident: class 0 starts at frame 11.
  auto start_of_class0 = [](StartFrom from) {
    SegmenterParams p;
    p.agree_frames = 3, p.min_confidence = 0.5, p.release_frames = 2, p.start_from = from;
    ActionSegmenter s(p);
    std::vector<SegmentEvent> ev;
    const int labels[] = {1, 1, 1, -1, -1, -1, -1, 0, 0, 0, 0, 0};
    const float confs[] = {0.9f, 0.9f, 0.9f, 0.f, 0.f, 0.f, 0.f, 0.4f, 0.4f, 0.9f, 0.9f, 0.9f};
    for (int f = 0; f < 12; ++f) s.update(f * 0.1, labels[f], confs[f], ev);
    REQUIRE(ev.size() == 3);  // class 1 started and ended, class 0 started
    CHECK(ev[1].duration == doctest::Approx(0.2));  // class 1 ends at its last frame, whatever comes after
    CHECK(ev[2].label == 0);
    CHECK(ev[2].t == doctest::Approx(1.1));
    return ev[2].start_t;
  };
  CHECK(start_of_class0(StartFrom::run) == doctest::Approx(0.9));     // the first agreeing frame
  CHECK(start_of_class0(StartFrom::argmax) == doctest::Approx(0.7));  // the first frame it was the best class
  CHECK(start_of_class0(StartFrom::gap) == doctest::Approx(0.3));     // and the unlabelled frames before it

  // Never before the previous segment's end: class 0 right after class 1, across no gap.
  SegmenterParams p;
  p.agree_frames = 2, p.min_confidence = 0.5, p.release_frames = 5, p.start_from = StartFrom::gap;
  ActionSegmenter s(p);
  std::vector<SegmentEvent> ev;
  const int labels[] = {1, 1, 1, 0, 0};
  for (int f = 0; f < 5; ++f) s.update(f * 0.1, labels[f], 0.9f, ev);
  REQUIRE(ev.size() == 3);
  CHECK(ev[2].start_t == doctest::Approx(0.3));
  // A track's first frames without a label belong to its first segment.
  ActionSegmenter fresh(p);
  ev.clear();
  const int first[] = {-1, -1, 2, 2};
  for (int f = 0; f < 4; ++f) fresh.update(f * 0.1, first[f], first[f] < 0 ? 0.f : 0.9f, ev);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].start_t == doctest::Approx(0.0));
}

TEST_CASE("with agree_window, a label that flickers with another starts once it holds agree_frames of the window") {
  SegmenterParams p;
  p.agree_frames = 4, p.min_confidence = 0.5, p.release_frames = 10, p.start_from = StartFrom::run;
  std::vector<SegmentEvent> consecutive, voted;
  for (int window : {0, 6}) {
    p.agree_window = window;
    ActionSegmenter s(p);
    auto& ev = window ? voted : consecutive;
    // 1 1 0 1 1 0 1 1 ...: never 4 in a row, but 4 of any 6.
    for (int f = 0; f < 12; ++f) s.update(f * 0.1, f % 3 == 2 ? 0 : 1, 0.9f, ev);
  }
  CHECK(consecutive.empty());
  REQUIRE(voted.size() == 1);
  CHECK(voted[0].label == 1);
  CHECK(voted[0].t == doctest::Approx(0.4));        // frames 0 1 3 4: the fourth vote at frame 4
  CHECK(voted[0].start_t == doctest::Approx(0.0));  // its first frame in the window
}

TEST_CASE("agree_window equal to agree_frames is the consecutive rule") {
  SegmenterParams p;
  p.agree_frames = 3, p.min_confidence = 0.5, p.release_frames = 3;
  std::vector<int> labels = {0, 0, 1, 1, 1, 1, 2, 1, 1, 1, 0, 0, 0, 0, 2, 2};
  std::vector<SegmentEvent> a, b;
  ActionSegmenter s0(p);
  p.agree_window = 3;
  ActionSegmenter s1(p);
  for (size_t f = 0; f < labels.size(); ++f) s0.update(f * 0.1, labels[f], 0.9f, a), s1.update(f * 0.1, labels[f], 0.9f, b);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) CHECK((a[i].label == b[i].label && a[i].t == b[i].t && a[i].start_t == b[i].start_t));
}
