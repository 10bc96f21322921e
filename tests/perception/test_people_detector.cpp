#include "actiond/perception/clusterer.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "perception/depth_scene.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace actiond;
using namespace actiond::perception;

namespace {
const test::Rgb kRed{200, 30, 30}, kBlue{30, 60, 200}, kGreen{40, 180, 60}, kDark{40, 40, 50};

PerceptionParams seeded(float h, float tilt) {
  PerceptionParams p;
  p.ground.camera_height = h, p.ground.camera_tilt_deg = tilt;
  return p;
}
// Detections sorted by floor x, for stable checks.
std::vector<Detection> run(const test::DepthScene& s, const PerceptionParams& p, uint32_t seed = 1,
                           std::vector<Eigen::Vector2f> hints = {}) {
  PerceptionStage stage(s.intrinsics(), p);
  std::vector<Detection> d = stage.process(s.render(seed), hints);
  std::sort(d.begin(), d.end(),
            [](const Detection& a, const Detection& b) { return a.centroid.x() < b.centroid.x(); });
  return d;
}
}  // namespace

TEST_CASE("Clusterer: connected components with tolerance 2 x leaf, size limits") {
  PointCloud pts;
  auto blob = [&](float x0, float y0, int nx, int nz, float step) {
    for (int i = 0; i < nx; ++i)
      for (int k = 0; k < nz; ++k) pts.push_back(x0 + i * step, y0, 0.2f + k * step, 1, 1, 1);
  };
  blob(0.0f, 0.0f, 10, 10, 0.06f);            // 100 points, x 0..0.54
  blob(0.64f, 0.0f, 5, 10, 0.06f);            // 10 cm gap: < 12 cm tolerance, joins the first
  blob(2.0f, 0.0f, 10, 10, 0.06f);            // far away: its own cluster
  blob(4.0f, 0.0f, 2, 2, 0.06f);              // 4 points: below min_points
  pts.push_back(5.0f, 0.0f, 0.05f, 1, 1, 1);  // below min_height: floor
  ClusterParams cp;
  cp.min_points = 10;
  Clusterer cl(cp, 0.06);
  const Clusters& c = cl.cluster(pts);
  REQUIRE(c.size() == 2);
  CHECK(c[0].size() == 150);
  CHECK(c[1].size() == 100);
  for (uint32_t i : c[1]) CHECK(pts.x[i] >= 2.0f);
  // A gap just over the tolerance splits.
  PointCloud two;
  for (int i = 0; i < 20; ++i) two.push_back(i * 0.06f, 0, 0.5f, 1, 1, 1);
  for (int i = 0; i < 20; ++i) two.push_back(1.14f + 0.13f + i * 0.06f, 0, 0.5f, 1, 1, 1);
  CHECK(cl.cluster(two).size() == 2);
  cp.max_points = 30;
  Clusterer small(cp, 0.06);
  CHECK(small.cluster(pts).size() == 0);
}

TEST_CASE("PeopleDetector finds one standing person with the right height, position and cloud") {
  test::DepthScene s(CameraIntrinsics{}, 2.0f, 15.0f);
  s.add_person(0.4f, 3.5f, 1.80f, 0.3f, kRed, kDark, 1);
  s.add_box({-1.6f, 2.5f, 0}, {-0.9f, 3.2f, 0.75f}, {150, 100, 50});  // a table: not a person
  s.add_box({1.5f, 5.0f, 0}, {2.4f, 5.5f, 2.1f}, {220, 220, 220});    // a cupboard: flat top
  for (const PerceptionParams& p : {PerceptionParams{}, seeded(2.0f, 15.0f)}) {
    const auto d = run(s, p);
    REQUIRE(d.size() == 1);
    CHECK(std::abs(d[0].height - 1.80f) < 0.05f);
    // The visible surface's centroid is in front of the body axis (towards the camera).
    CHECK(std::abs(d[0].centroid.x() - 0.4f) < 0.12f);
    CHECK(std::abs(d[0].centroid.y() - 3.5f) < 0.2f);
    CHECK(d[0].confidence > 0.8f);
    CHECK(d[0].box.min().z() < 0.15f);
    // The flow-resolution cloud: 2 cm voxels of the person, in the ground frame.
    CHECK(d[0].cloud.size() > 800);
    const Eigen::AlignedBox3f box = d[0].box;
    int outside = 0;
    for (size_t i = 0; i < d[0].cloud.size(); ++i)
      outside += box.exteriorDistance(d[0].cloud.point(i)) > 0.05f;
    CHECK(outside == 0);
    // The pixels are the person's (instance 1) almost only.
    const Frame f = s.render(1);
    size_t own = 0;
    for (uint32_t px : d[0].pixels) own += f.truth.instance[px] == 1;
    CHECK(double(own) / double(d[0].pixels.size()) > 0.97);
    size_t visible = std::count(f.truth.instance.begin(), f.truth.instance.end(), uint16_t(1));
    // Each source pixel stands for its stride x stride block; at the silhouette a block whose
    // source lies on the background is lost: over 90 % of the visible pixels at stride 2, 87 % at 3
    // (the default, auto, for this VGA camera).
    CHECK(double(d[0].pixels.size()) / double(visible) > 0.85);
  }
}

TEST_CASE("PeopleDetector splits two people 0.5 m apart by their heads") {
  test::DepthScene s(CameraIntrinsics{}, 2.2f, 20.0f);
  s.add_person(-0.25f, 3.2f, 1.75f, 0.0f, kRed, kDark, 1);
  s.add_person(0.25f, 3.2f, 1.85f, 0.0f, kBlue, kDark, 2);
  // Holding hands: one Euclidean cluster, to be split by heads.
  s.add_box({-0.1f, 3.05f, 0.85f}, {0.1f, 3.15f, 0.95f}, {220, 180, 150}, 0);
  PerceptionStage stage(s.intrinsics(), PerceptionParams{});
  const Frame f = s.render(2);
  const auto& d = stage.process(f);
  size_t big = 0;
  for (size_t c = 0; c < stage.clusters().size(); ++c) big += stage.clusters()[c].size() > 100;
  CHECK(big == 1);
  REQUIRE(d.size() == 2);
  std::vector<Detection> v(d.begin(), d.end());
  std::sort(v.begin(), v.end(),
            [](const Detection& a, const Detection& b) { return a.centroid.x() < b.centroid.x(); });
  CHECK(std::abs(v[0].head.x() + 0.25f) < 0.1f);
  CHECK(std::abs(v[1].head.x() - 0.25f) < 0.1f);
  CHECK(std::abs(v[0].height - 1.75f) < 0.05f);
  CHECK(std::abs(v[1].height - 1.85f) < 0.05f);
  CHECK(histogram_distance(v[0].histogram, v[1].histogram) > 0.3f);
  // Pixels go to the right person.
  for (int k = 0; k < 2; ++k) {
    size_t own = 0;
    for (uint32_t px : v[k].pixels) own += f.truth.instance[px] == k + 1;
    CHECK(double(own) / double(v[k].pixels.size()) > 0.9);
  }
}

TEST_CASE("PeopleDetector merges one person's fragments: occluded legs, a vertical occluder") {
  test::DepthScene s(CameraIntrinsics{}, 1.6f, 10.0f);
  s.add_person(0.0f, 4.0f, 1.75f, 0.0f, kGreen, kDark, 1);
  // A horizontal board in front hides 0.51-0.74 m of the person: legs and body are two clusters.
  s.add_box({-0.6f, 3.5f, 0.65f}, {0.6f, 3.55f, 0.85f}, {90, 90, 90});
  PerceptionStage stage(s.intrinsics(), PerceptionParams{});
  const auto& d = stage.process(s.render(5));
  CHECK(stage.clusters().size() == 3);
  REQUIRE(d.size() == 1);
  CHECK(d[0].box.min().z() < 0.2f);  // the legs were merged in
  CHECK(std::abs(d[0].height - 1.75f) < 0.05f);

  // A thin pole in front.
  test::DepthScene p(CameraIntrinsics{}, 1.6f, 10.0f);
  p.add_person(0.0f, 4.0f, 1.75f, 0.0f, kGreen, kDark, 1);
  p.add_cylinder(0.0f, 2.5f, 0.0f, 2.6f, 0.025f, {90, 90, 90});
  PerceptionStage stage2(p.intrinsics(), PerceptionParams{});
  const auto& d2 = stage2.process(p.render(6));
  CHECK(d2.size() == 1);

  // A raised hand, apart from the body (an arm gap): its own cluster, merged into the person;
  // the height stays the head's.
  test::DepthScene h(CameraIntrinsics{}, 1.6f, 10.0f);
  h.add_person(0.0f, 4.0f, 1.75f, 0.0f, kGreen, kDark, 1);
  h.add_cylinder(0.42f, 4.0f, 1.5f, 2.0f, 0.04f, {220, 180, 150}, 1);
  PerceptionStage stage3(h.intrinsics(), PerceptionParams{});
  const auto& d3 = stage3.process(h.render(7));
  CHECK(stage3.clusters().size() == 2);
  REQUIRE(d3.size() == 1);
  CHECK(std::abs(d3[0].height - 1.75f) < 0.05f);
  CHECK(d3[0].box.max().z() > 1.95f);
  CHECK(d3[0].box.max().x() > 0.4f);
}

TEST_CASE("A seated person is detected only near a tracked person (lower height limit)") {
  test::DepthScene s(CameraIntrinsics{}, 2.0f, 20.0f);
  s.add_seated_person(0.2f, 3.0f, kRed, kDark, 1);
  CHECK(run(s, PerceptionParams{}).empty());  // head at 1.26 m < 1.3 m: not a new person
  const auto d = run(s, PerceptionParams{}, 1, {Eigen::Vector2f(0.25f, 2.9f)});
  REQUIRE(d.size() == 1);
  CHECK(std::abs(d[0].height - 1.26f) < 0.05f);
  // A tracked position far away does not help.
  CHECK(run(s, PerceptionParams{}, 1, {Eigen::Vector2f(2.0f, 2.9f)}).empty());
}

// A person lying on the floor after a fall (body along x, 1.7 m, 0.35 m high): a person only
// next to a track that no upright person takes (issue #20, falls).
TEST_CASE("A person lying on the floor is detected only next to a track no upright person takes") {
  const test::Rgb skin{220, 180, 150};
  test::DepthScene s(CameraIntrinsics{}, 2.0f, 20.0f);
  s.add_box({-0.6f, 3.0f, 0.0f}, {0.5f, 3.35f, 0.3f}, kRed, 1);   // trunk and legs
  s.add_box({0.5f, 3.05f, 0.0f}, {1.1f, 3.3f, 0.2f}, kDark, 1);   // legs
  s.add_sphere({-0.75f, 3.17f, 0.12f}, 0.11f, skin, 1);           // head
  PerceptionParams p;
  p.background.enabled = false;  // one frame: nothing to learn
  CHECK(run(s, p).empty());      // no track: a low object, nobody
  const auto d = run(s, p, 1, {Eigen::Vector2f(-0.9f, 3.8f)});  // where they stood, mid-fall
  REQUIRE(d.size() == 1);
  CHECK(d[0].height < 0.45f);
  CHECK(std::abs(d[0].centroid.y() - 3.17f) < 0.15f);
  CHECK(run(s, p, 1, {Eigen::Vector2f(-0.9f, 6.0f)}).empty());  // a track too far away
  // A person standing at the track takes it: the low thing beside them is not a second person.
  test::DepthScene t = s;
  t.add_person(-0.9f, 3.9f, 1.75f, 0.0f, kBlue, kDark, 2);
  const auto e = run(t, p, 1, {Eigen::Vector2f(-0.9f, 3.9f)});
  REQUIRE(e.size() == 1);
  CHECK(e[0].height > 1.6f);
}

TEST_CASE("No people on a scene with furniture only; nothing without a floor") {
  test::DepthScene s(CameraIntrinsics{}, 2.0f, 15.0f);
  s.add_box({-1.6f, 2.5f, 0}, {-0.9f, 3.2f, 0.75f}, {150, 100, 50});
  s.add_box({0.5f, 3.0f, 0}, {1.1f, 3.4f, 1.6f}, {220, 220, 220});  // a shelf, 1.6 m
  // (A free-standing person-sized cylinder, 0.3 m wide and 1.9 m tall, IS taken for a person:
  // a depth-only detector cannot tell; PCL's adds an image classifier.)
  s.add_box({-3.0f, 6.0f, 0}, {3.0f, 6.1f, 2.0f}, {200, 200, 180});  // a 2 m partition wall
  CHECK(run(s, PerceptionParams{}).size() == 0);
  test::DepthScene close(CameraIntrinsics{}, 1.0f, 0.0f);
  close.floor = false;
  close.add_person(0.0f, 0.9f, 1.75f, 0.0f, kRed, kDark, 1);
  PerceptionStage stage(close.intrinsics(), PerceptionParams{});
  CHECK(stage.process(close.render(1)).empty());
  CHECK_FALSE(stage.ground().found());
}

TEST_CASE("A person close to the camera with the head above the image is detected (truncated)") {
  // A low camera (1.2 m, 15 deg down): at 1.3 m the view's top is 1.42 m above the floor, so
  // the head (1.53-1.75 m) is out of the image (and the feet below it); the cluster is cut, not
  // short. At 3.5 m the view reaches 1.79 m.
  test::DepthScene s(CameraIntrinsics{}, 1.2f, 15.0f);
  s.add_person(0.2f, 1.3f, 1.75f, 0.0f, kRed, kDark, 1);
  s.add_person(-0.6f, 3.5f, 1.70f, 0.0f, kBlue, kDark, 2);  // farther: whole, head in view
  const PerceptionParams p = seeded(1.2f, 15.0f);
  PerceptionStage stage(s.intrinsics(), p);
  const Frame f = s.render(3);
  std::vector<Detection> d(stage.process(f).begin(), stage.process(f).end());
  REQUIRE(d.size() == 2);
  std::sort(d.begin(), d.end(), [](const Detection& a, const Detection& b) { return a.centroid.y() < b.centroid.y(); });
  CHECK(d[0].truncated);
  CHECK_FALSE(d[1].truncated);
  CHECK(std::abs(d[0].centroid.x() - 0.2f) < 0.15f);
  CHECK(d[0].height < 1.7f);  // only the visible top
  CHECK(std::abs(d[1].height - 1.70f) < 0.05f);
  size_t own = 0;
  for (uint32_t px : d[0].pixels) own += f.truth.instance[px] == 1;
  CHECK(double(own) / double(d[0].pixels.size()) > 0.95);

  // A wide wall cut by the top of the image, and a low cut object (a table edge), are not people.
  test::DepthScene w(CameraIntrinsics{}, 1.2f, 15.0f);
  w.add_box({-2.0f, 1.6f, 0}, {2.0f, 1.7f, 2.6f}, {200, 200, 190});
  w.add_box({-0.4f, 1.1f, 0}, {0.4f, 1.4f, 0.75f}, {150, 100, 50});
  PerceptionStage ws(w.intrinsics(), p);
  CHECK(ws.process(w.render(4)).empty());
}

TEST_CASE("PeopleDetector reuses its detections' buffers: 2 -> 1 -> 2 people as a fresh detector sees them") {
  // The detections not needed in a frame wait in a pool with their buffers (pixels, cloud); a
  // frame with more people takes them back. What they hold must be this frame's, nothing older.
  test::DepthScene two(CameraIntrinsics{}, 2.2f, 20.0f), one(CameraIntrinsics{}, 2.2f, 20.0f);
  two.add_person(-0.6f, 3.2f, 1.75f, 0.0f, kRed, kDark, 1);
  two.add_person(0.6f, 3.6f, 1.85f, 0.0f, kBlue, kDark, 2);
  one.add_person(0.1f, 3.0f, 1.70f, 0.0f, kGreen, kDark, 1);
  const PerceptionParams p;
  struct Inputs {  // one frame's detector inputs, copied out of a stage
    PointCloud cloud, ground;
    VoxelGrid voxels;
    Clusters clusters;
    Eigen::Isometry3f to_ground;
  };
  auto inputs = [&](const test::DepthScene& s, uint32_t seed) {
    PerceptionStage stage(s.intrinsics(), p);
    stage.process(s.render(seed));
    return Inputs{stage.cloud(), stage.ground_voxels(), stage.voxels(), stage.clusters(),
                  stage.ground_frame().camera_to_ground};
  };
  const Inputs a = inputs(two, 3), b = inputs(one, 4);
  auto detect = [&](PeopleDetector& d, const Inputs& in) -> const std::vector<Detection>& {
    return d.detect(in.cloud, in.voxels, in.ground, in.clusters, in.to_ground,
                    detection_stride(p, CameraIntrinsics{}));
  };
  PeopleDetector reused(p), fresh(p);
  detect(reused, a);
  REQUIRE(detect(reused, b).size() == 1);
  const auto& again = detect(reused, a);
  const auto& want = detect(fresh, a);
  REQUIRE(want.size() == 2);
  REQUIRE(again.size() == 2);
  for (size_t k = 0; k < 2; ++k) {
    CHECK(again[k].pixels == want[k].pixels);
    CHECK(again[k].cloud.x == want[k].cloud.x);
    CHECK(again[k].cloud.r == want[k].cloud.r);
    CHECK(again[k].voxels == want[k].voxels);
    CHECK(again[k].height == want[k].height);
    CHECK(again[k].centroid == want[k].centroid);
    CHECK(histogram_distance(again[k].histogram, want[k].histogram) < 1e-3f);
  }
}

TEST_CASE("PeopleDetector finds people seen from the side close to the camera (shoulders under the head window)") {
  // Close to a high camera, a person seen from the side shows little beyond 0.15 m of the head
  // on the floor. A guard only: these cylinder people keep their arms in the ring and pass the
  // shoulder rule too; the side-view rule is measured on actiond-synth scenes (README).
  int found = 0, total = 0;
  for (float y : {1.7f, 1.9f, 2.1f})
    for (float facing : {0.0f, 3.1416f}) {
      test::DepthScene s(CameraIntrinsics{}, 2.4f, 35.0f);
      s.add_person(0.2f, y, 1.72f, facing, kRed, kDark, 1);
      const auto d = run(s, PerceptionParams{}, 7);
      ++total;
      found += d.size() == 1 && std::abs(d[0].height - 1.72f) < 0.08f;
    }
  CHECK(found == total);
}
