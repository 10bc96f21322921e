#include "actiond/perception/background_model.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "perception/depth_scene.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace actiond;
using namespace actiond::perception;

namespace {
const test::Rgb kShirt{200, 30, 30}, kTrousers{40, 40, 50}, kWood{150, 100, 50}, kWhite{220, 220, 220};

// A QVGA room: a back wall, a table, a 1.6 m shelf and a chair (seat and back), none a person.
test::DepthScene furnished_room() {
  test::DepthScene s(CameraIntrinsics{}.scaled(320, 240), 2.0f, 15.0f);
  s.add_box({-3.0f, 6.0f, 0}, {3.0f, 6.1f, 2.6f}, kWhite);             // back wall
  s.add_box({-1.6f, 2.5f, 0}, {-0.9f, 3.2f, 0.75f}, kWood);            // table
  s.add_box({0.9f, 3.6f, 0}, {1.5f, 4.0f, 1.6f}, kWhite);              // shelf
  s.add_box({-0.5f, 4.2f, 0}, {-0.1f, 4.6f, 0.45f}, kWood);            // chair seat
  s.add_box({-0.5f, 4.55f, 0.45f}, {-0.1f, 4.6f, 0.95f}, kWood);       // chair back
  return s;
}

// Renders of one scene with different noise, played at 30 frames/s.
struct Player {
  std::vector<Frame> frames;
  int64_t next_ns = 0;
  size_t i = 0;
  explicit Player(const test::DepthScene& s, int variants = 4) {
    for (int k = 0; k < variants; ++k) frames.push_back(s.render(uint32_t(17 + k)));
  }
  const Frame& next() {
    Frame& f = frames[i++ % frames.size()];
    f.timestamp_ns = next_ns;
    next_ns += 33'333'333;
    return f;
  }
};

// The stage with a stand-in for the tracker's hints: the floor positions of detections seen in
// the last 3 frames running (a confirmed track; the tracker module is above this one).
struct Tracked {
  PerceptionStage stage;
  std::vector<std::pair<Eigen::Vector2f, int>> seen;  // position, frames running
  std::vector<Eigen::Vector2f> hints;
  Tracked(const CameraIntrinsics& k, const PerceptionParams& p) : stage(k, p) {}
  const std::vector<Detection>& process(const Frame& f) {
    const auto& d = stage.process(f, hints);
    std::vector<std::pair<Eigen::Vector2f, int>> next;
    for (const Detection& x : d) {
      int run = 1;
      for (const auto& [p, n] : seen)
        if ((p - x.centroid.head<2>()).norm() < 0.3f) run = std::max(run, n + 1);
      next.emplace_back(x.centroid.head<2>(), run);
    }
    seen = next;
    hints.clear();
    for (const auto& [p, n] : seen)
      if (n >= 3) hints.push_back(p);
    return d;
  }
  const BackgroundModel& background() const { return stage.background(); }
  const Clusters& clusters() const { return stage.clusters(); }
  const std::vector<Detection>& detections() const { return stage.detections(); }
};

PerceptionParams learning() {
  PerceptionParams p;
  p.background.enabled = true;  // the default too; said here because these tests are about it
  return p;
}
PerceptionParams fast_absorb() {
  PerceptionParams p = learning();
  p.background.absorb_s = 2.0;
  return p;
}
}  // namespace

TEST_CASE("BackgroundModel learns a static room: its furniture is no candidate, a person who comes in is") {
  test::DepthScene room = furnished_room();
  Player empty(room);
  PerceptionStage stage(room.intrinsics(), learning());
  PerceptionParams off;
  off.background.enabled = false;
  PerceptionStage plain(room.intrinsics(), off);
  stage.process(empty.frames[0]);
  REQUIRE(stage.ground().found());
  // Nothing is known yet: the furniture makes clusters (the detector alone decides about them).
  CHECK(stage.clusters().size() >= 3);
  for (int k = 0; k < 45; ++k) {  // 1.5 s
    const Frame& f = empty.next();
    stage.process(f);
    plain.process(f);
  }
  CHECK(stage.clusters().size() == 0);
  CHECK(plain.clusters().size() >= 3);  // without the background the furniture stays
  // Every sample with depth is known (above the wall the camera sees nothing in range).
  const BackgroundModel& bg = stage.background();
  const size_t with_depth = size_t(std::count_if(empty.frames[0].depth.data.begin(), empty.frames[0].depth.data.end(),
                                                 [](uint16_t d) { return d > 0 && d <= 8000; }));
  REQUIRE(bg.stride() == 1);  // QVGA: every pixel is a sample
  CHECK(double(bg.known()) > 0.99 * double(with_depth));

  // Missing depth (0) for a while forgets nothing: when it comes back it is still background.
  Frame holes = empty.frames[0];
  for (int v = 60; v < 180; ++v)
    for (int u = 0; u < 160; ++u) holes.depth.data[size_t(v) * holes.depth.width + u] = 0;
  for (int k = 0; k < 40; ++k) {
    holes.timestamp_ns = empty.next_ns, empty.next_ns += 33'333'333;
    stage.process(holes);
  }
  stage.process(empty.next());
  CHECK(stage.clusters().size() == 0);

  // A person walks in beside the chair: the only cluster, detected, with its own pixels.
  room.add_person(0.4f, 3.5f, 1.80f, 0.3f, kShirt, kTrousers, 1);
  Player in(room, 1);
  in.next_ns = empty.next_ns;
  const Frame& f = in.next();
  const auto& d = stage.process(f);
  REQUIRE(d.size() == 1);
  CHECK(stage.clusters().size() == 1);
  CHECK(std::abs(d[0].height - 1.80f) < 0.06f);
  size_t own = 0;
  for (uint32_t px : d[0].pixels) own += f.truth.instance[px] == 1;
  CHECK(double(own) / double(d[0].pixels.size()) > 0.97);
}

TEST_CASE("BackgroundModel: a person standing still is never absorbed, a chair left in the room is") {
  test::DepthScene room = furnished_room();
  Player empty(room);
  Tracked stage(room.intrinsics(), fast_absorb());
  for (int k = 0; k < 45; ++k) stage.process(empty.next());
  REQUIRE(stage.clusters().size() == 0);

  // Someone comes in and stands still; a chair is put down at the other side of the room.
  room.add_person(0.3f, 3.2f, 1.75f, 0.0f, kShirt, kTrousers, 1);
  room.add_box({-2.0f, 4.5f, 0}, {-1.6f, 4.9f, 0.45f}, kWood);
  room.add_box({-2.0f, 4.85f, 0.45f}, {-1.6f, 4.9f, 0.95f}, kWood);
  Player still(room);
  still.next_ns = empty.next_ns;
  for (int k = 0; k < 30; ++k) stage.process(still.next());  // 1 s: the chair is still new
  CHECK(stage.clusters().size() == 2);
  CHECK(stage.detections().size() == 1);
  for (int k = 0; k < 120; ++k) stage.process(still.next());  // 5 s in all, absorb_s = 2 s
  CHECK(stage.clusters().size() == 1);  // the chair is part of the room now ...
  REQUIRE(stage.detections().size() == 1);  // ... the person is not
  CHECK(std::abs(stage.detections()[0].height - 1.75f) < 0.06f);
}

TEST_CASE("BackgroundModel: a person there from the first frame is not learned; the room behind is once they leave") {
  test::DepthScene room = furnished_room();
  test::DepthScene with = room;
  with.add_person(0.4f, 3.5f, 1.80f, 0.3f, kShirt, kTrousers, 1);
  Player there(with);
  Tracked stage(with.intrinsics(), fast_absorb());
  for (int k = 0; k < 150; ++k) stage.process(there.next());  // 5 s, absorb_s = 2 s
  REQUIRE(stage.detections().size() == 1);
  CHECK(stage.clusters().size() == 1);  // the furniture was learned meanwhile
  // The samples of the person's pixels are not background ...
  const BackgroundModel& bg = stage.background();
  const Frame& f = there.frames[0];
  const int s = bg.stride(), w = f.depth.width;
  size_t person = 0, unknown = 0;
  for (int v = 0; v < f.depth.height; v += s)
    for (int u = 0; u < w; u += s)
      if (f.truth.instance[size_t(v) * w + u] == 1)
        ++person, unknown += bg.depth()[size_t(v / s) * bg.cols() + u / s] == 0;
  REQUIRE(person > 50);
  CHECK(double(unknown) > 0.95 * double(person));  // (the feet below the detection's 0.1 m are learned)
  // ... until they leave: then the floor and wall behind them are learned (reveal_s, 1 s).
  Player gone(room);
  gone.next_ns = there.next_ns;
  for (int k = 0; k < 45; ++k) stage.process(gone.next());
  CHECK(stage.clusters().size() == 0);
  size_t learned = 0;
  for (int v = 0; v < f.depth.height; v += s)
    for (int u = 0; u < w; u += s) {
      const size_t i = size_t(v) * w + u;
      if (f.truth.instance[i] != 1) continue;
      const float behind = gone.frames[0].depth.data[i] * 0.001f;
      const float margin = float(BackgroundParams{}.margin + BackgroundParams{}.margin_z2 * behind * behind);
      learned += std::abs(bg.depth()[size_t(v / s) * bg.cols() + u / s] - behind) < margin;
    }
  CHECK(double(learned) > 0.95 * double(person));
}

// Selection scene 801 (docs/background.md): a person stood behind another, seen merged with
// them; when the one in front walked away, what appeared behind was learned as the room at once,
// and the person standing there was never detected again.
TEST_CASE("BackgroundModel: a person revealed behind one who leaves is not learned as the room") {
  test::DepthScene room = furnished_room();
  test::DepthScene behind = room;
  behind.add_person(0.4f, 3.7f, 1.60f, 0.3f, kWhite, kTrousers, 2);
  test::DepthScene both = behind;
  both.add_person(0.4f, 3.3f, 1.80f, 0.3f, kShirt, kTrousers, 1);
  Player there(both);
  Tracked stage(room.intrinsics(), learning());
  // Both there from the first frame, seen as one person (the one behind hidden but for a rim).
  for (int k = 0; k < 90; ++k) REQUIRE(stage.process(there.next()).size() == 1);
  Player left(behind);  // the one in front leaves
  left.next_ns = there.next_ns;
  int seen = 0;
  for (int k = 0; k < 150; ++k) {
    const auto& d = stage.process(left.next());
    if (k >= 30)
      for (const Detection& x : d) seen += std::abs(x.centroid.y() - 3.7f) < 0.3f && x.height > 1.4f;
  }
  CHECK(seen >= 110);  // of 120 frames
}

TEST_CASE("BackgroundModel::restore takes only a background of its own size") {
  test::DepthScene room = furnished_room();
  Player empty(room);
  PerceptionStage stage(room.intrinsics(), learning());
  for (int k = 0; k < 45; ++k) stage.process(empty.next());
  const std::vector<float> saved(stage.background().depth().begin(), stage.background().depth().end());
  PerceptionStage fresh(room.intrinsics(), learning());
  CHECK_FALSE(fresh.background().restore(std::span(saved).first(saved.size() - 1)));
  CHECK(fresh.background().known() == 0);
  REQUIRE(fresh.background().restore(saved));
  CHECK(fresh.background().known() == stage.background().known());
  fresh.process(empty.next());  // the first frame already knows the room
  CHECK(fresh.clusters().size() == 0);
}
