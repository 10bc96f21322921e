#include "actiond/core/error.hpp"
#include "actiond/recognition/action_decoder.hpp"
#include "actiond/recognition/timing_priors.hpp"

#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <random>

using namespace actiond::recognition;

namespace {

// Three classes (2 = the transition class: no segment), segments of 30-90 frames.
TimingPriors decoder_test_priors() {
  TimingPriors p = TimingPriors::fallback(3);
  p.short_frames = {30, 30, 1};
  p.mean_frames = {90, 90, 12};
  return p;
}

// Feeds `n` frames whose scores favour `label` with `conf` (the rest shared), at 30 fps; the
// label describes the frame 0.2 s before (the middle of a window).
struct ScoreStream {
  explicit ScoreStream(ActionDecoder& decoder) : d(decoder) {}
  ActionDecoder& d;
  std::vector<SegmentEvent> ev;
  int frame = 0;
  static constexpr double dt = 1.0 / 30;
  void feed(int label, float conf, int n) {
    for (int i = 0; i < n; ++i, ++frame) {
      float s[3];
      for (float& x : s) x = (1 - conf) / 2;
      s[label] = conf;
      d.update(frame * dt, frame * dt - 0.2, s, ev);
    }
  }
};

}  // namespace

TEST_CASE("decoder: a segment starts exactly lag frames after its decoded start, dated at that start") {
  DecoderParams p;
  p.lag_frames = 9, p.min_fraction = 0.5;
  ActionDecoder d(p, decoder_test_priors(), 2);
  CHECK(d.min_frames(0) == 15);
  CHECK(d.min_frames(2) == 1);
  ScoreStream s(d);
  s.feed(0, 0.9f, 60);
  REQUIRE(s.ev.size() == 1);
  CHECK(s.ev[0].started);
  CHECK(s.ev[0].label == 0);
  CHECK(s.ev[0].t == doctest::Approx(9 * ScoreStream::dt));  // frame 0 is final at frame 9
  CHECK(s.ev[0].start_t == doctest::Approx(-0.2));
  s.feed(1, 0.9f, 60);  // class 1 from frame 60
  REQUIRE(s.ev.size() == 3);
  CHECK_FALSE(s.ev[1].started);
  CHECK(s.ev[1].label == 0);
  CHECK(s.ev[1].duration == doctest::Approx(59 * ScoreStream::dt));
  CHECK(s.ev[2].started);
  CHECK(s.ev[2].label == 1);
  CHECK(s.ev[2].t == doctest::Approx(69 * ScoreStream::dt));
  CHECK(s.ev[2].start_t == doctest::Approx(60 * ScoreStream::dt - 0.2));
  CHECK(s.ev[2].confidence == doctest::Approx(0.9));
  CHECK(d.current() == 1);
}

// Fixed-lag decoding commits one frame at a time from each frame's best path; before the
// committed frames constrained the later paths (action_decoder.cpp), these noisy scores gave 10
// segments where 2 are true, some one frame long whatever the minimum length. Now 4, none shorter
// than its class's minimum; agree counters (8 frames) on the same labels give the true 2.
TEST_CASE("decoder: noisy scores: every segment lasts its class's minimum length") {
  DecoderParams p;
  ActionDecoder d(p, decoder_test_priors(), 2);
  ScoreStream s(d);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  // 150 frames of class 0, then 150 of class 1; on a fifth of the frames the other class (or the
  // transition class) wins with a burst of one to three frames.
  std::vector<int> truth;
  for (int a : {0, 1})
    for (int i = 0; i < 150;) {
      if (u(rng) < 0.2f) {
        const int burst = 1 + int(u(rng) * 3), other = u(rng) < 0.5f ? 1 - a : 2;
        for (int k = 0; k < burst && i < 150; ++k, ++i) truth.push_back(other);
      } else {
        truth.push_back(a), ++i;
      }
    }
  for (int l : truth) s.feed(l, 0.7f, 1);
  d.finish(s.frame * ScoreStream::dt, s.ev);
  int started = 0;
  for (const auto& e : s.ev) {
    started += e.started;
    if (!e.started) CHECK(e.duration >= (d.min_frames(e.label) - 1) * ScoreStream::dt - 1e-9);
  }
  CHECK(started <= 4);
  REQUIRE(!s.ev.empty());
  CHECK(s.ev[0].label == 0);
  CHECK(s.ev.back().label == 1);
}

TEST_CASE("decoder: the transition class ends a segment and starts none; finish decides the lag's frames") {
  DecoderParams p;
  p.lag_frames = 9;
  ActionDecoder d(p, decoder_test_priors(), 2);
  ScoreStream s(d);
  s.feed(0, 0.9f, 40);
  s.feed(2, 0.9f, 12);
  s.feed(1, 0.9f, 20);  // frames 52..71: class 1 is final from frame 61 on
  REQUIRE(s.ev.size() == 3);
  CHECK_FALSE(s.ev[1].started);
  CHECK(s.ev[1].duration == doctest::Approx(39 * ScoreStream::dt));
  CHECK(s.ev[2].label == 1);
  CHECK(s.ev[2].start_t == doctest::Approx(52 * ScoreStream::dt - 0.2));
  s.feed(0, 0.9f, 5);  // within the lag when the stream ends, and shorter than class 0's minimum
  d.finish(s.frame * ScoreStream::dt, s.ev);
  REQUIRE(s.ev.size() == 4);
  CHECK_FALSE(s.ev[3].started);
  CHECK(s.ev[3].label == 1);
  CHECK(s.ev[3].duration == doctest::Approx(24 * ScoreStream::dt));  // through the last frame
  CHECK(d.current() == -1);
  s.ev.clear();
  s.feed(1, 0.9f, 20);  // a decoder starts afresh after finish; frames without scores are skipped
  d.update(1e3, 1e3, nullptr, s.ev);
  d.finish(1e3, s.ev);
  REQUIRE(s.ev.size() == 2);
  CHECK(s.ev[0].label == 1);
}

TEST_CASE("timing priors: learned from label tracks; JSON round trip; the fallback") {
  // Track 1: 0 x10 (cut by the birth: no length), 1 x20, -1 x2 (bridged), 1 x10, 0 x40, 1 x5 (cut by the end).
  std::vector<int> a(10, 0);
  a.insert(a.end(), 20, 1), a.insert(a.end(), 2, -1), a.insert(a.end(), 10, 1), a.insert(a.end(), 40, 0), a.insert(a.end(), 5, 1);
  std::vector<int> b(30, 1);
  b.insert(b.end(), 60, 0), b.insert(b.end(), 3, 1);
  const TimingPriors p = TimingPriors::learn({&a, &b}, 3, 2, 12);
  CHECK(p.learned);
  CHECK(p.mean_frames[0] == doctest::Approx(50));   // 40 and 60
  CHECK(p.short_frames[0] == doctest::Approx(40));
  CHECK(p.mean_frames[1] == doctest::Approx(30));   // 30 (20 + 10 across the unknown frames)
  CHECK(p.mean_frames[2] == doctest::Approx(12));   // the transition class: a window
  CHECK(p.short_frames[2] == doctest::Approx(1));
  // 0 -> 1 three times, 1 -> 0 twice (plus one pseudo-count each); half of the changes go through
  // the transition class.
  CHECK(p.next[0][1] == doctest::Approx(0.5));
  CHECK(p.next[0][2] == doctest::Approx(0.5));
  CHECK(p.next[2][0] + p.next[2][1] == doctest::Approx(1));
  for (const auto& row : p.next) {
    double sum = 0;
    for (double x : row) sum += x;
    CHECK(sum == doctest::Approx(1));
  }
  const TimingPriors q = TimingPriors::from_json(nlohmann::json::parse(p.json().dump()), 3);
  CHECK(q.mean_frames == p.mean_frames);
  CHECK(q.next == p.next);
  CHECK_THROWS_WITH_AS(TimingPriors::from_json(p.json(), 4), doctest::Contains("expected 4 classes"), actiond::InputError);
  const TimingPriors f = TimingPriors::fallback(2);
  CHECK_FALSE(f.learned);
  CHECK(f.short_frames[1] == TimingPriors::kFallbackShort);
  CHECK(f.next[0][1] == doctest::Approx(1));
  // No scene tracks: the fallback.
  CHECK_FALSE(TimingPriors::learn({}, 3, 2, 12).learned);
}
