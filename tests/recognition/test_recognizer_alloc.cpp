// ActionRecognizer in steady state (issue #9): no allocation per frame once its buffers and its
// pool of track states have grown, and a track state taken from the pool behaves as a new one.
#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/sequence_window.hpp"

#include "alloc_count.hpp"  // this binary's counting operator new
#include "synthetic_model.hpp"
#include "test_support.hpp"

using namespace actiond;
using namespace actiond::recognition;

namespace {

// A small model: 2 "actors" x 3 motions.
std::shared_ptr<ActionModel> small_model(const RecognitionParams& params) {
  test::SyntheticModelSpec spec;
  spec.actors = 2, spec.frames = 40, spec.points = 600, spec.yaw_step = 0.9f, spec.phase_step = 0.f;
  return test::synthetic_model(params, spec);
}

// The flow cloud of a waving person at frame f (400 to 900 points, varying).
flow::FlowCloud waving(int f, uint64_t seed) {
  test::PersonPose pose;
  pose.motion = test::Motion::wave, pose.yaw = 1.3f, pose.phase = float(f) / 30.f, pose.noise = 0.05f;
  pose.points = 400 + int((f * 37) % 500);
  return test::make_person(pose, seed + uint64_t(f));
}

}  // namespace

TEST_CASE("ActionRecognizer: no allocation per frame once grown, as people come and go") {
  // Both ways from scores to segments: the counters and the decoder (action_decoder.hpp).
  for (DecoderType decoder : {DecoderType::counters, DecoderType::hsmm}) {
  CAPTURE(decoder);
  RecognitionParams params;
  params.decoder.type = decoder;
  auto model = small_model(params);
  ActionRecognizer rec(params, model);
  constexpr int kFrames = 200;
  std::vector<flow::FlowCloud> a, b;  // made before counting
  for (int f = 0; f < kFrames; ++f) a.push_back(waving(f, 1000)), b.push_back(waving(f + 11, 5000));
  std::vector<TrackInput> in;
  in.reserve(4);
  std::vector<ActionEvent> events;
  events.reserve(16);
  long counted = 0, counted_frames = 0;
  // Frames 0-79: tracks 1 and 2; 80-149: track 2 has left (ended after track_timeout_s); from
  // 150: track 3 arrives and takes track 2's pooled state.
  for (int f = 0; f < kFrames; ++f) {
    const double t = f / 30.0;
    in.clear();
    in.push_back({1, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &a[size_t(f)]});
    if (f < 80) in.push_back({2, {2, 1, 0.9f}, {0.6f, 0.3f, 1.75f}, &b[size_t(f)]});
    if (f >= 150) in.push_back({3, {2, 1, 0.9f}, {0.6f, 0.3f, 1.75f}, &b[size_t(f)]});
    events.clear();
    g_allocations = 0;
    g_counting = f >= 30;
    rec.update(t, in, events);
    g_counting = false;
    // Events may allocate (rare); the frames without one must not.
    if (f >= 30 && events.empty()) counted += g_allocations, ++counted_frames;
  }
  CHECK(counted_frames > 100);
  CHECK(counted == 0);
  CHECK(rec.status_of(3) != nullptr);
  CHECK(rec.status_of(2) == nullptr);
  }
}

TEST_CASE("ActionRecognizer: a dmm-hog model (lda; kelm with the block kernel) allocates nothing per frame, also with three test views") {
  std::vector<flow::FlowCloud> a, b;
  for (int f = 0; f < 120; ++f) a.push_back(waving(f, 1000)), b.push_back(waving(f + 7, 3000));
  // lda, and kelm with the block kernel and the motion profile (config/msr3d.toml's kind).
  for (const bool blocks : {false, true})
  for (const bool turns : {false, true}) {
    CAPTURE(blocks);
    CAPTURE(turns);
    RecognitionParams params;
    params.descriptor.features = Features::dmm, params.descriptor.facing = Facing::none, params.descriptor.occupancy = false;
    params.descriptor.nx = 18, params.descriptor.ny = 12, params.descriptor.nz = 24;
    params.window.pooling = Pooling::hog, params.window.pyramid_levels = 2;
    params.classifier.type = ClassifierType::lda;
    if (blocks) {
      params.window.hog_profile = true;
      params.classifier.type = ClassifierType::kelm, params.classifier.kelm_kernel = KelmKernel::blocks, params.classifier.pca_variance = 0;
      params.classifier.kelm_block_components = 16;
    }
    params.classifier.augment_turn_deg = turns ? 15.0 : 0.0, params.classifier.test_turns = turns;
    auto model = small_model(params);
    ActionRecognizer rec(params, model);
    std::vector<TrackInput> in;
    in.reserve(2);
    std::vector<ActionEvent> events;
    events.reserve(16);
    long counted = 0, counted_frames = 0;
    for (int f = 0; f < 120; ++f) {
      in.clear();
      in.push_back({1, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &a[size_t(f)]});
      // A second person from frame 60: a track state from the pool, whose descriptor has never
      // seen a cloud (its maps and point buffers were reserved when the pool was made).
      if (f >= 60) in.push_back({2, {2, 1, 0.9f}, {0.6f, 0.3f, 1.75f}, &b[size_t(f)]});
      events.clear();
      g_allocations = 0;
      g_counting = f >= 30;  // after the first full window (the pooling's buffers are made then)
      rec.update(f / 30.0, in, events);
      g_counting = false;
      if (f >= 30 && events.empty()) counted += g_allocations, ++counted_frames;
    }
    CHECK(counted_frames > 60);
    CHECK(counted == 0);
    CHECK(!rec.status_of(1)->classifier_label.empty());
    CHECK(!rec.status_of(2)->classifier_label.empty());
  }
}

TEST_CASE("ActionRecognizer: a track state from the pool behaves as a new one") {
  RecognitionParams params;
  auto model = small_model(params);
  ActionRecognizer reused(params, model), fresh(params, model);
  std::vector<ActionEvent> ev_reused, ev_fresh;
  for (int f = 0; f < 200; ++f) {
    const double t = f / 30.0;
    const flow::FlowCloud c1 = waving(f, 1000), c2 = waving(f + 5, 7000);
    std::vector<TrackInput> in;
    // `reused` sees track 1 until frame 60 (it is ended and pooled after track_timeout_s), then
    // track 2 from frame 100; `fresh` sees only track 2.
    if (f < 60) in.push_back({1, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &c1});
    if (f >= 100) in.push_back({2, {0.01f * f, 1, 0.9f}, {0.6f, 0.3f, 1.7f}, &c2});
    reused.update(t, in, ev_reused);
    if (f >= 100) {
      fresh.update(t, in, ev_fresh);
      const TrackStatus* r = reused.status_of(2);
      const TrackStatus* n = fresh.status_of(2);
      REQUIRE(r);
      REQUIRE(n);
      CHECK(r->frame_label == n->frame_label);
      CHECK(r->frame_confidence == n->frame_confidence);
      CHECK(r->classifier_label == n->classifier_label);
      CHECK(r->cue_label == n->cue_label);
      CHECK(r->action == n->action);
      CHECK(r->action_start == n->action_start);
    }
  }
  std::vector<ActionEvent> of2;
  for (const auto& e : ev_reused)
    if (e.track == 2) of2.push_back(e);
  REQUIRE(of2.size() == ev_fresh.size());
  CHECK(!ev_fresh.empty());
  for (size_t i = 0; i < of2.size(); ++i) {
    CHECK(of2[i].type == ev_fresh[i].type);
    CHECK(of2[i].action == ev_fresh[i].action);
    CHECK(of2[i].t == ev_fresh[i].t);
    CHECK(of2[i].confidence == ev_fresh[i].confidence);
  }
}
