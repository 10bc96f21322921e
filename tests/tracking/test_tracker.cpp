#include "actiond/perception/perception_stage.hpp"
#include "actiond/tracking/tracker.hpp"
#include "perception/depth_scene.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <map>

using namespace actiond;
using namespace actiond::perception;
using namespace actiond::tracking;

namespace {
Detection det(float x, float y, float h, const ColorHistogram& hist) {
  Detection d;
  d.centroid = {x, y, h * 0.55f};
  d.box =
      Eigen::AlignedBox3f(Eigen::Vector3f(x - 0.2f, y - 0.15f, 0), Eigen::Vector3f(x + 0.2f, y + 0.15f, h));
  d.height = h;
  d.confidence = 1;
  d.histogram = hist;
  d.cloud.push_back(x, y, 1.0f, 1, 2, 3);
  return d;
}
ColorHistogram colour(uint8_t r, uint8_t g, uint8_t b) {
  ColorHistogram h;
  h.add(r, g, b, 3), h.add(40, 40, 50, 1);
  h.normalise();
  return h;
}
const Track* find(const std::vector<Track>& ts, uint64_t id) {
  for (const Track& t : ts)
    if (t.id == id) return &t;
  return nullptr;
}
}  // namespace

TEST_CASE("Tracker: states tentative -> confirmed -> lost -> deleted, stable ids, history") {
  TrackingParams p;
  Tracker tr(p);
  const ColorHistogram red = colour(200, 30, 30);
  double t = 0;
  auto step = [&](std::vector<Detection> d) {
    t += 1.0 / 30;
    return tr.update(d, t);
  };
  CHECK(step({det(0, 3, 1.8f, red)})[0].state == TrackState::Tentative);
  step({det(0.03f, 3, 1.8f, red)});
  const auto& ts = step({det(0.06f, 3, 1.8f, red)});
  REQUIRE(ts.size() == 1);
  CHECK(ts[0].state == TrackState::Confirmed);
  const uint64_t id = ts[0].id;
  CHECK(ts[0].history.size() == 3);
  CHECK(ts[0].previous_cloud.size() == 1);
  CHECK(tr.hints().size() == 1);
  CHECK(step({})[0].state == TrackState::Lost);
  // Back after a short gap, same id.
  const auto& back = step({det(0.15f, 3, 1.8f, red)});
  REQUIRE(back.size() == 1);
  CHECK(back[0].id == id);
  CHECK(back[0].state == TrackState::Confirmed);
  // Lost for longer than lost_timeout: deleted (reported once), then gone.
  bool deleted = false;
  for (int i = 0; i < 70 && !deleted; ++i) deleted = step({})[0].state == TrackState::Deleted;
  CHECK(deleted);
  CHECK(step({}).empty());
  // A spurious single detection never becomes confirmed and is removed.
  step({det(2, 4, 1.7f, red)});
  step({});
  step({});
  CHECK(step({}).empty());
  // New ids are never reused.
  step({det(0, 3, 1.8f, red)});
  CHECK(tr.tracks()[0].id > id + 1);
}

TEST_CASE("Tracker keeps ids through a crossing of two people (detections with noise)") {
  Tracker tr;
  const ColorHistogram red = colour(200, 30, 30), blue = colour(30, 60, 200);
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0, 0.04f);
  uint64_t id_a = 0, id_b = 0;
  int switches = 0;
  for (int i = 0; i <= 120; ++i) {
    const double t = i / 30.0;
    // A walks +x, B walks -x, 0.3 m apart in y at the crossing (t = 2 s).
    const float xa = -1.4f + 0.7f * float(t), xb = 1.4f - 0.7f * float(t);
    const auto& ts = tr.update(
        {det(xa + n(rng), 3.0f + n(rng), 1.8f, red), det(xb + n(rng), 3.3f + n(rng), 1.7f, blue)}, t);
    if (i == 10) {
      REQUIRE(ts.size() == 2);
      id_a = ts[tr.track_of_detection(0)].id, id_b = ts[tr.track_of_detection(1)].id;
    }
    if (i > 10) {
      REQUIRE(tr.track_of_detection(0) >= 0);
      REQUIRE(tr.track_of_detection(1) >= 0);
      switches += ts[tr.track_of_detection(0)].id != id_a;
      switches += ts[tr.track_of_detection(1)].id != id_b;
    }
  }
  CHECK(switches == 0);
  CHECK(tr.tracks().size() == 2);
  const Track* a = find(tr.tracks(), id_a);
  REQUIRE(a);
  CHECK(std::abs(a->velocity().x() - 0.7f) < 0.15f);
  CHECK(std::abs(a->velocity().y()) < 0.15f);
}

TEST_CASE("Tracker on rendered frames: ids survive a crossing and a short occlusion") {
  // Two people rendered at QVGA (fast), walking across each other; a pillar hides B for 0.3 s.
  CameraIntrinsics k = CameraIntrinsics{}.scaled(320, 240);
  PerceptionParams pp;
  pp.voxel.detection_stride = 1;
  PerceptionStage stage(k, pp);
  Tracker tr;
  std::map<uint16_t, uint64_t> id_of;  // truth instance -> track id
  int switches = 0, missed = 0;
  for (int i = 0; i <= 75; ++i) {
    const double t = i / 15.0;  // 15 fps, 5 s
    const float xa = -1.2f + 0.5f * float(t), xb = 1.3f - 0.5f * float(t);
    test::DepthScene s(k, 2.2f, 20.0f);
    s.add_person(xa, 3.4f, 1.80f, 0.0f, {200, 30, 30}, {40, 40, 50}, 1);
    s.add_person(xb, 3.9f, 1.70f, 0.0f, {30, 60, 200}, {40, 40, 50}, 2);
    if (i >= 60 && i < 65)
      s.add_box({xb - 0.5f, 2.3f, 0}, {xb + 0.5f, 2.4f, 2.2f}, {90, 90, 90});  // occluder
    const Frame f = s.render(uint32_t(i));
    const auto& d = stage.process(f, tr.hints());
    const auto& ts = tr.update(d, t);
    for (size_t j = 0; j < d.size(); ++j) {
      // The detection's person: the majority instance of its pixels.
      std::map<uint16_t, int> votes;
      for (uint32_t px : d[j].pixels) ++votes[f.truth.instance[px]];
      uint16_t inst = 0;
      int best = 0;
      for (auto [k2, v] : votes)
        if (v > best) best = v, inst = k2;
      const int ti = tr.track_of_detection(j);
      if (inst == 0 || ti < 0 || ts[ti].state != TrackState::Confirmed) continue;
      auto [it, fresh] = id_of.emplace(inst, ts[ti].id);
      if (!fresh && it->second != ts[ti].id) ++switches, it->second = ts[ti].id;
    }
    // Both detected except while A passes in front of B (t = 2.5 s) and behind the occluder.
    if (i > 5 && (i < 32 || i > 43) && (i < 60 || i >= 67)) missed += d.size() != 2;
  }
  CHECK(id_of.size() == 2);
  CHECK(switches == 0);
  CHECK(missed <= 2);
  int confirmed = 0;
  for (const Track& t : tr.tracks()) confirmed += t.state == TrackState::Confirmed;
  CHECK(confirmed == 2);
}

TEST_CASE("Tracker gives a hidden person their id back (second round), not to someone else") {
  Tracker tr;
  const ColorHistogram red = colour(200, 30, 30), blue = colour(30, 60, 200);
  double t = 0;
  auto step = [&](std::vector<Detection> d) {
    t += 1.0 / 30;
    return tr.update(d, t);
  };
  for (int i = 0; i < 10; ++i) step({det(0, 3, 1.8f, red)});
  REQUIRE(tr.tracks().size() == 1);
  const uint64_t id = tr.tracks()[0].id;
  for (int i = 0; i < 30; ++i) step({});  // hidden for 1 s (walked on behind something)
  CHECK(tr.tracks()[0].state == TrackState::Lost);
  // Back 1.5 m from where it was last seen: beyond round 1's 1.2 m gate, within round 2's
  // 0.5 m + 1.5 m/s x 1 s.
  const auto& back = step({det(1.5f, 3, 1.8f, red)});
  REQUIRE(back.size() == 1);
  CHECK(back[0].id == id);
  CHECK(back[0].state == TrackState::Confirmed);
  CHECK(back[0].velocity().norm() < 0.5f);  // motion restarted, not a 45 m/s jump
  // Someone in other colours there after another second is a new person.
  for (int i = 0; i < 30; ++i) step({});
  const auto& other = step({det(2.5f, 3, 1.7f, blue)});
  REQUIRE(other.size() == 2);
  CHECK(tr.track_of_detection(0) >= 0);
  CHECK(other[size_t(tr.track_of_detection(0))].id != id);
}

TEST_CASE("Tracker merges two tracks that follow one person") {
  TrackingParams p;
  p.min_new_separation = 0.1;  // let a duplicate start (a person detected twice for a while)
  Tracker tr(p);
  const ColorHistogram red = colour(200, 30, 30);
  double t = 0;
  for (int i = 0; i < 5; ++i) tr.update({det(0, 3, 1.8f, red)}, t += 1.0 / 30);
  bool merged = false, kept = true;
  for (int i = 0; i < 20; ++i) {
    const auto& ts = tr.update({det(0, 3, 1.8f, red), det(0.15f, 3, 1.8f, red)}, t += 1.0 / 30);
    kept &= ts[0].id == 1 && ts[0].state == TrackState::Confirmed;
    for (const Track& k : ts) merged |= k.id == 2 && k.state == TrackState::Deleted;
  }
  CHECK(kept);
  CHECK(merged);  // confirmed after 3 frames, deleted after 10 more next to track 1
}

TEST_CASE("Tracker: a track made from a retired one's buffers starts clean") {
  // Deleted tracks (and all tracks on reset) go to a pool; a new track reuses their history and
  // person-cloud buffers, but nothing of what they held.
  Tracker tr;
  const ColorHistogram red = colour(200, 30, 30), blue = colour(30, 60, 200);
  double t = 0;
  for (int i = 0; i < 10; ++i) tr.update({det(0, 3, 1.8f, red)}, t += 1.0 / 30);
  REQUIRE(tr.tracks().size() == 1);
  const uint64_t first = tr.tracks()[0].id;
  for (int i = 0; i < 80 && !tr.tracks().empty(); ++i) tr.update({}, t += 1.0 / 30);  // deleted, retired
  REQUIRE(tr.tracks().empty());
  Detection d = det(2, 4, 1.6f, blue);
  d.cloud.push_back(2.1f, 4, 1.1f, 4, 5, 6);
  const auto& ts = tr.update({d}, t += 1.0 / 30);
  REQUIRE(ts.size() == 1);
  CHECK(ts[0].id > first);
  CHECK(ts[0].state == TrackState::Tentative);
  CHECK(ts[0].history.size() == 1);
  CHECK(ts[0].history.capacity() == size_t(TrackingParams{}.history_length));
  CHECK(ts[0].history.back().height == doctest::Approx(1.6f));
  CHECK(ts[0].cloud.size() == 2);
  CHECK(ts[0].previous_cloud.empty());
  CHECK(ts[0].hits == 1);
  CHECK(ts[0].misses == 0);
  CHECK(ts[0].close_frames == 0);
  CHECK(ts[0].first_seen == doctest::Approx(t));
  CHECK(histogram_distance(ts[0].histogram, blue) < 1e-4f);
  // After reset every track is in the pool; the next ones still get new ids and empty pasts.
  tr.reset();
  const auto& after = tr.update({det(0, 3, 1.8f, red), det(1, 3, 1.7f, blue)}, t += 1.0 / 30);
  REQUIRE(after.size() == 2);
  CHECK(after[0].id != after[1].id);
  for (const Track& k : after) {
    CHECK(k.history.size() == 1);
    CHECK(k.previous_cloud.empty());
  }
}

TEST_CASE("Tracker: a merged detection does not blend into its track's appearance (merged_margin)") {
  // Two people standing side by side, red and blue, then detected as one for a while (their
  // pixels in one segment: the box spans both, the colours mix). The track that takes the merged
  // detection keeps its own colours while the other, unmatched, is predicted inside that box.
  const ColorHistogram red = colour(200, 30, 30), blue = colour(30, 30, 200);
  ColorHistogram mixed;
  mixed.add(200, 30, 30, 1), mixed.add(30, 30, 200, 1), mixed.add(40, 40, 50, 0.5f);
  mixed.normalise();
  auto run = [&](double margin) {
    TrackingParams p;
    p.association.merged_margin = margin;
    Tracker tr(p);
    double t = 0;
    for (int i = 0; i < 10; ++i) tr.update({det(0, 3, 1.8f, red), det(0.5f, 3, 1.8f, blue)}, t += 1.0 / 30);
    Detection merged = det(0.25f, 3, 1.8f, mixed);
    merged.box = Eigen::AlignedBox3f(Eigen::Vector3f(-0.2f, 2.85f, 0), Eigen::Vector3f(0.7f, 3.15f, 1.8f));
    std::vector<Track> ts;
    for (int i = 0; i < 8; ++i) ts = tr.update({merged}, t += 1.0 / 30);
    float drift = 0;  // how far the matched track's colours moved from its own
    int matched = 0;
    for (const Track& k : ts)
      if (k.state == TrackState::Confirmed && k.misses == 0) {
        ++matched;
        drift = std::min(histogram_distance(k.histogram, red), histogram_distance(k.histogram, blue));
      }
    REQUIRE(matched == 1);
    return drift;
  };
  const float kept = run(0.1), blended = run(-1.0);
  CHECK(kept < 0.05f);
  CHECK(blended > kept + 0.05f);
}
