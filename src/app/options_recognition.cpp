#include "actiond/app/config.hpp"

namespace actiond::app {

namespace {

// A params struct's settings (its `fields` list, recognition/params.hpp) as options of the
// current section: the list gives key, member, range and comment, the option table its overload.
template <class P>
void add_fields(OptionTable& t, P& p) {
  P::fields([&](const char* key, auto member, const auto&... range_and_comment) { t.add(key, p.*member, range_and_comment...); });
}

}  // namespace

void bind_recognition_options(OptionTable& t, recognition::RecognitionParams& p) {
  t.section("recognition", "Action recognition (thesis chapters 4, 6 and 7)");
  t.add("enabled", p.enabled, "run the flow classifier and the global cues on every track");
  t.add("person_down_s", p.person_down.seconds, 0.1, 600.0,
        "a person lying on the floor this many seconds raises person_down (an alert; person_up ends it)");
  t.section("recognition.descriptor", "per-frame descriptor: voxel-grid flow (thesis 6.1) or depth motion maps; must match the model");
  add_fields(t, p.descriptor);
  t.section("recognition.window", "sequence of frame descriptors (thesis 6.2.2); must match the model");
  add_fields(t, p.window);
  t.section("recognition.classifier", "classifier fitted by actiond-train (the model file records what was used)");
  add_fields(t, p.classifier);
  t.section("recognition.segmenter", "continuous recognition: per-frame predictions to action events");
  add_fields(t, p.segmenter);
  t.section("recognition.decoder", "continuous recognition: the per-frame class scores decoded with a model of time "
            "(durations and which action follows which, learned by actiond-train from the training scenes)");
  add_fields(t, p.decoder);
  t.section("recognition.global_cues", "rules on centroid speed and box (thesis chapter 4), per second");
  add_fields(t, p.global_cues);
  t.section("recognition.person_down", "the person_down alert: on the floor is a low box (recognition.person_down_s sets the time)");
  add_fields(t, p.person_down);
}

}  // namespace actiond::app
