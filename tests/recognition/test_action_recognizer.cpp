#include "actiond/recognition/action_recognizer.hpp"
#include "actiond/recognition/sequence_window.hpp"

#include "synthetic_model.hpp"
#include <cmath>
#include "test_support.hpp"

using namespace actiond;
using namespace actiond::recognition;

namespace {

// Trains on synthetic clips: 4 "actors" (yaw, phase and noise vary) x 3 motions.
std::shared_ptr<ActionModel> train_model(const RecognitionParams& params,
                                         std::vector<std::string> classes = {"standing", "hand_waving", "walking"}) {
  test::SyntheticModelSpec spec;
  spec.classes = std::move(classes);
  return test::synthetic_model(params, spec);
}

}  // namespace

TEST_CASE("two people at once: each track gets its own action, and an ended track ends its action") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::off;
  auto model = train_model(params);
  ActionRecognizer rec(params, model);
  std::vector<ActionEvent> events;
  const double fps = 30;
  // Track 7 waves, track 9 stands still; new yaws and seeds (unseen "actors").
  for (int f = 0; f < 90; ++f) {
    double t = f / fps;
    test::PersonPose a, b;
    a.motion = test::Motion::wave, a.yaw = 2.0f, a.phase = float(t) + 0.4f, a.noise = 0.05f, a.points = 800;
    b.motion = test::Motion::still, b.yaw = -1.0f, b.position = {2.f, 1.f}, b.noise = 0.05f, b.points = 800;
    auto fa = test::make_person(a, uint64_t(5000 + f)), fb = test::make_person(b, uint64_t(9000 + f));
    std::vector<TrackInput> in = {{7, {0, 0, 0.9f}, {0.6f, 0.3f, 1.75f}, &fa}, {9, {2, 1, 0.9f}, {0.5f, 0.3f, 1.75f}, &fb}};
    if (f >= 40) in.pop_back();  // track 9 leaves
    rec.update(t, in, events);
  }
  auto first = [&](uint32_t track, const std::string& type) -> const ActionEvent* {
    for (const auto& e : events)
      if (e.track == track && e.type == type) return &e;
    return nullptr;
  };
  const ActionEvent* s7 = first(7, "action_started");
  const ActionEvent* s9 = first(9, "action_started");
  REQUIRE(s7);
  REQUIRE(s9);
  CHECK(s7->action == "hand_waving");
  CHECK(s9->action == "standing");
  // The window fills after 10 frames, then agree_frames more.
  CHECK(s7->t <= (params.window.length + params.segmenter.agree_frames + 3) / fps);
  const ActionEvent* e9 = first(9, "action_ended");
  REQUIRE(e9);
  CHECK(e9->action == "standing");
  CHECK(e9->t > 40 / fps + params.segmenter.track_timeout_s - 0.05);
  CHECK(e9->duration > 0.5);
  CHECK_FALSE(first(7, "action_ended"));  // one segment, no flicker
  auto st = rec.status();
  REQUIRE(st.size() == 1);
  CHECK(st[0].track == 7);
  CHECK(st[0].action == "hand_waving");
  rec.finish(3.0, events);
  REQUIRE(first(7, "action_ended"));
  CHECK(first(7, "action_ended")->duration > 2.0);
}

TEST_CASE("fusion: centroid speed decides locomotion, a still centroid vetoes it") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::locomotion;
  auto model = train_model(params);
  ActionRecognizer rec(params, model);
  std::vector<ActionEvent> events;
  // Flow of a person waving, but the centroid moves at 4 km/h: the cues say walking.
  for (int f = 0; f < 45; ++f) {
    double t = f / 30.0;
    test::PersonPose a;
    a.motion = test::Motion::wave, a.phase = float(t), a.points = 800;
    auto fa = test::make_person(a, uint64_t(f));
    rec.update(t, {{1, {float(t) * 1.1f, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
  }
  REQUIRE(!rec.status().empty());
  CHECK(rec.status()[0].cue_label == "walking");
  CHECK(rec.status()[0].frame_label == "walking");
  // Walking flow with a centroid that stays put: walking is vetoed.
  ActionRecognizer rec2(params, model);
  for (int f = 0; f < 45; ++f) {
    double t = f / 30.0;
    test::PersonPose a;
    a.motion = test::Motion::walk, a.phase = float(t), a.points = 800;
    auto fa = test::make_person(a, uint64_t(f));
    rec2.update(t, {{1, {0, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
  }
  CHECK(rec2.status()[0].classifier_label == "walking");
  CHECK(rec2.status()[0].frame_label != "walking");
}

TEST_CASE("fusion locomotion_cue speed: a walker whose centroid bobs is walking, whatever the cues' label") {
  // The centroid moves at 4 km/h and bobs 10 cm at 1 Hz: the cues' vertical-velocity rules
  // call it crouching / standing_up, so with locomotion_cue = label the waving flow wins.
  auto walking_frames = [](LocomotionCue cue) {
    RecognitionParams params = test::thesis_params();
    params.segmenter.fusion = Fusion::locomotion;
    params.segmenter.locomotion_cue = cue;
    ActionRecognizer rec(params, train_model(params));
    std::vector<ActionEvent> events;
    int walking = 0;
    for (int f = 0; f < 90; ++f) {
      double t = f / 30.0;
      test::PersonPose a;
      a.motion = test::Motion::wave, a.phase = float(t), a.points = 800;
      auto fa = test::make_person(a, uint64_t(f));
      const float z = 0.9f + 0.1f * float(std::sin(2 * 3.14159265 * t));
      rec.update(t, {{1, {float(t) * 1.1f, 0, z}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
      walking += f >= 60 && rec.status()[0].frame_label == "walking";
    }
    return walking;
  };
  CHECK(walking_frames(LocomotionCue::speed) == 30);
  CHECK(walking_frames(LocomotionCue::label) < 15);
}

TEST_CASE("fusion posture: the vertical velocity decides between sitting_down and getting_up") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::posture;
  // A model whose "getting_up" class is the arm motion: the classifier says getting_up here.
  auto model = train_model(params, {"sitting_down", "getting_up", "walking"});
  for (float vz : {-0.3f, 0.3f}) {
    ActionRecognizer rec(params, model);
    std::vector<ActionEvent> events;
    for (int f = 0; f < 45; ++f) {
      double t = f / 30.0;
      test::PersonPose a;
      a.motion = test::Motion::wave, a.phase = float(t), a.points = 800;
      auto fa = test::make_person(a, uint64_t(f));
      rec.update(t, {{1, {0, 0, 0.9f + vz * float(t)}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
    }
    CHECK(rec.status()[0].classifier_label == "getting_up");
    CHECK(rec.status()[0].frame_label == (vz < 0 ? "sitting_down" : "getting_up"));
  }
}

TEST_CASE("score smoothing: the label follows a change of motion later, but it follows") {
  auto first_standing = [](double smoothing_s) {
    RecognitionParams params = test::thesis_params();
    params.segmenter.fusion = Fusion::off;
    params.segmenter.smoothing_s = smoothing_s;
    ActionRecognizer rec(params, train_model(params));
    std::vector<ActionEvent> events;
    for (int f = 0; f < 120; ++f) {
      double t = f / 30.0;
      test::PersonPose a;
      a.motion = f < 60 ? test::Motion::wave : test::Motion::still, a.phase = float(t), a.points = 800;
      auto fa = test::make_person(a, uint64_t(f));
      rec.update(t, {{1, {0, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
      if (f >= 60 && rec.status()[0].frame_label == "standing") return f;
    }
    return -1;
  };
  const int raw = first_standing(0), smoothed = first_standing(0.3);
  REQUIRE(raw > 0);
  REQUIRE(smoothed > 0);
  CHECK(smoothed > raw);
  CHECK(smoothed < raw + 30);
}

TEST_CASE("without a model the global cues drive the segments") {
  ActionRecognizer rec(RecognitionParams{}, nullptr);
  std::vector<ActionEvent> events;
  for (int f = 0; f < 60; ++f) {
    double t = f / 30.0;
    rec.update(t, {{3, {float(t) * 1.2f, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, nullptr}}, events);
  }
  REQUIRE(!events.empty());
  CHECK(events[0].type == "action_started");
  CHECK(events[0].action == "walking");
}

TEST_CASE("a transition class is no action: it never starts a segment and ends the current one") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::off;
  // The arm motion is the transition class here.
  auto model = train_model(params, {"standing", kTransitionClass, "walking"});
  ActionRecognizer rec(params, model);
  std::vector<ActionEvent> events;
  for (int f = 0; f < 150; ++f) {
    double t = f / 30.0;
    test::PersonPose a;
    a.motion = f < 60 ? test::Motion::still : test::Motion::wave, a.phase = float(t), a.points = 800;
    auto fa = test::make_person(a, uint64_t(f));
    rec.update(t, {{1, {0, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
  }
  CHECK(rec.status()[0].classifier_label == kTransitionClass);
  CHECK(rec.status()[0].frame_label.empty());
  CHECK(rec.status()[0].action.empty());
  REQUIRE(events.size() == 2);  // standing started and ended; no transition segment
  CHECK(events[0].action == "standing");
  CHECK(events[1].type == "action_ended");
}

TEST_CASE("fusion state: a still seated person keeps the last vertical motion; one standing tall does neither") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::state;
  // The arm motion is "getting_up" to this model: the classifier says getting_up throughout.
  auto model = train_model(params, {"sitting_down", "getting_up", "standing"});
  auto run = [&](bool sit_first) {
    ActionRecognizer rec(params, model);
    std::vector<ActionEvent> events;
    float z = 0.9f, h = 1.75f;
    for (int f = 0; f < 120; ++f) {
      double t = f / 30.0;
      if (sit_first && f < 30) z -= 0.4f / 30, h -= 0.6f / 30;  // 1 s of lowering, then still
      test::PersonPose a;
      a.motion = test::Motion::wave, a.phase = float(t), a.points = 800;
      auto fa = test::make_person(a, uint64_t(f));
      rec.update(t, {{1, {0, 0, z}, {0.5f, 0.3f, h}, &fa}}, events);
    }
    return rec.status()[0];
  };
  const TrackStatus seated = run(true), tall = run(false);
  CHECK(seated.classifier_label == "getting_up");
  CHECK(seated.frame_label == "sitting_down");
  CHECK(tall.classifier_label == "getting_up");
  CHECK(tall.frame_label != "getting_up");
  CHECK(tall.frame_label != "sitting_down");
}

TEST_CASE("a window's label dates its segment at the middle of the window, not at the newest frame") {
  RecognitionParams params = test::thesis_params();
  params.segmenter.fusion = Fusion::off;
  auto model = train_model(params);
  auto first_start = [&](LabelTime when) {
    RecognitionParams p = params;
    p.segmenter.label_time = when;
    ActionRecognizer rec(p, model);
    std::vector<ActionEvent> events;
    for (int f = 0; f < 90 && events.empty(); ++f) {
      test::PersonPose a;
      a.motion = test::Motion::wave, a.phase = float(f) / 30.f, a.points = 800;
      auto fa = test::make_person(a, uint64_t(f));
      rec.update(f / 30.0, {{1, {0, 0, 0.9f}, {0.5f, 0.3f, 1.75f}, &fa}}, events);
    }
    REQUIRE(!events.empty());
    CHECK(events[0].type == "action_started");
    return events[0];
  };
  const ActionEvent window = first_start(LabelTime::window), frame = first_start(LabelTime::frame);
  // The same labels: emitted on the same frame, but dated half a window (of frames 1/30 s apart) earlier.
  CHECK(window.t == doctest::Approx(frame.t));
  CHECK(frame.start_t - window.start_t == doctest::Approx((params.window.length - 1) / 60.0));
}
