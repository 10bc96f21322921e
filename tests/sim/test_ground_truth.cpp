// The ground truth agrees with the rendered data: scene flow moves points of frame t onto the
// surface of frame t+1, joints project onto their own person, every frame carries its label, and
// the same seed gives the same bytes.
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/synthetic_camera.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

using namespace actiond::sim;
using actiond::Frame;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, size_t(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

struct FlowCheck {
  std::vector<double> depth_error;              // |z_b(project(X + v dt)) - (X + v dt).z|
  std::vector<double> color_with, color_without;  // colour change at the moved / unmoved pixel
  double z_sum = 0;
};

// Moving person pixels of frame a, carried by their true flow into frame b. Depth checks the
// motion along the ray; the texture (attached to the body) checks the motion across it.
void check_flow(const Frame& a, const Frame& b, const actiond::CameraIntrinsics& k, FlowCheck& fc) {
  const double dt = (b.timestamp_ns - a.timestamp_ns) * 1e-9;
  const int W = a.depth.width, H = a.depth.height;
  auto color_diff = [&](size_t i, size_t j) {
    double d = 0;
    for (int c = 0; c < 3; ++c) d += std::abs(int(a.color.data[3 * i + c]) - int(b.color.data[3 * j + c]));
    return d / 3;
  };
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = size_t(v) * W + u;
      const uint16_t id = a.truth.instance[i];
      if (!id || !a.depth.data[i]) continue;
      const float* f = &a.truth.flow[3 * i];
      REQUIRE(std::isfinite(f[0]));
      const Eigen::Vector3f vel(f[0], f[1], f[2]);
      if (vel.norm() < 0.3f) continue;  // only points that really move
      const Eigen::Vector3f X = k.unproject(float(u), float(v), a.depth.data[i] * 1e-3f);
      const Eigen::Vector3f Y = X + vel * float(dt);
      const Eigen::Vector2f px = k.project(Y);
      const int u2 = int(std::lround(px.x())), v2 = int(std::lround(px.y()));
      if (u2 < 0 || v2 < 0 || u2 >= W || v2 >= H) continue;
      const size_t j = size_t(v2) * W + u2;
      if (b.truth.instance[j] != id || !b.depth.data[j]) continue;
      fc.depth_error.push_back(std::abs(b.depth.data[j] * 1e-3 - Y.z()));
      fc.z_sum += Y.z();
      fc.color_with.push_back(color_diff(i, j));
      fc.color_without.push_back(color_diff(i, i));
    }
}

Scene clip(Action a, uint64_t seed, int actor = 0) {
  const Session s = make_session(seed, actor, actiond::CameraIntrinsics{}.scaled(320, 240));
  return make_clip(s, a, mix_seed(seed, 99));
}

}  // namespace

TEST_CASE("true scene flow carries frame t onto the surface of frame t+1") {
  // Fast rotations (a kick's foot, ~10 rad/s) bend away from the straight step X + v dt by
  // several cm in 1/30 s, so this checks actions with moderate limb speeds; the flow of all
  // actions is the same code.
  for (bool noisy : {false, true}) {
    for (Action a : {Action::Walking, Action::HandWaving, Action::SittingDown}) {
      SensorParams sp = noisy ? SensorParams{} : SensorParams::ideal();
      sp.drop_probability = 0;
      Scene sc = clip(a, 3);
      const auto k = sc.camera.intrinsics;
      SyntheticCamera cam(sc, sp, 5);
      Frame f0, f1;
      FlowCheck fc;
      int pairs = 0;
      REQUIRE(cam.next(f0));
      const long n = cam.frame_budget();
      while (cam.next(f1)) {
        if (long(f1.index) > n / 4 && long(f1.index) < 3 * n / 4 && (f1.index % 3) == 0) {
          check_flow(f0, f1, k, fc);
          ++pairs;
        }
        std::swap(f0, f1);
      }
      REQUIRE(pairs > 3);
      REQUIRE(fc.depth_error.size() > 200);
      const double z = fc.z_sum / fc.depth_error.size();
      const double sigma = depth_sigma_model(SensorParams{}, 525.0, z);
      INFO(std::string(action_label(a)), (noisy ? " noisy" : " ideal"), ": median depth error ",
           median(fc.depth_error), " m, z ", z, " sigma ", sigma, ", colour change ", median(fc.color_with),
           " with flow, ", median(fc.color_without), " without");
      if (!noisy) {
        CHECK(median(fc.depth_error) < 0.004);
        CHECK(quantile(fc.depth_error, 0.9) < 0.025);
        CHECK(median(fc.color_with) < 0.6 * median(fc.color_without));
      } else {
        CHECK(median(fc.depth_error) < 1.5 * sigma + 0.004);
        CHECK(median(fc.color_with) <= median(fc.color_without));  // colour noise dominates plain cloth
      }
    }
  }
}

TEST_CASE("projected joints land on their own instance; every frame carries the clip's label") {
  for (Action a : {Action::Standing, Action::HandWaving, Action::Pointing, Action::Walking}) {
    Scene sc = clip(a, 8, 2);
    const auto k = sc.camera.intrinsics;
    SyntheticCamera cam(sc, SensorParams::ideal(), 2);
    Frame f;
    int frames = 0, inside = 0, hits = 0, labelled = 0;
    while (cam.next(f)) {
      ++frames;
      bool has = false;
      for (const auto& p : f.truth.people) {
        if (p.id != 1) continue;
        has = p.action == action_label(a);
        REQUIRE(p.joints.size() == size_t(kJointCount));
        for (const auto& j : p.joints) {
          const Eigen::Vector2f px = k.project(j);
          const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
          if (u < 0 || v < 0 || u >= k.width || v >= k.height) continue;
          ++inside;
          hits += f.truth.instance[size_t(v) * k.width + u] == 1;
        }
      }
      labelled += has;
    }
    INFO(std::string(action_label(a)), ": ", hits, " of ", inside, " joints on their instance");
    CHECK(frames > 25);
    if (a != Action::Walking) CHECK(labelled == frames);  // a walker may leave the view
    else CHECK(labelled > frames / 2);
    CHECK(hits >= 0.9 * inside);
    CHECK(inside > 15 * frames / 2);
  }
}

TEST_CASE("flow is NaN where depth is invalid and zero on static scenery") {
  Scene sc = clip(Action::HandWaving, 4);
  SyntheticCamera cam(sc, SensorParams{}, 4);
  Frame f;
  REQUIRE(cam.next(f));
  size_t invalid = 0, scenery = 0, person = 0;
  for (size_t i = 0; i < f.depth.data.size(); ++i) {
    const float* v = &f.truth.flow[3 * i];
    if (!f.depth.data[i]) {
      CHECK(std::isnan(v[0]));
      ++invalid;
    } else if (!f.truth.instance[i]) {
      CHECK(v[0] == 0.0f);
      CHECK(v[2] == 0.0f);
      ++scenery;
    } else {
      CHECK(std::isfinite(v[1]));
      ++person;
    }
  }
  CHECK(invalid > 0);
  CHECK(scenery > 10000);
  CHECK(person > 300);
}

TEST_CASE("the same seed gives identical frames; another seed does not") {
  auto run = [](uint64_t seed) {
    ScenePlanner planner(seed, 3, action_set("thesis6"), actiond::CameraIntrinsics{}.scaled(320, 240));
    planner.plan_until(3);
    Scene sc = planner.scene();
    sc.duration = 0.5;
    SyntheticCamera cam(sc, SensorParams{}, seed);
    std::vector<Frame> out;
    Frame f;
    while (cam.next(f)) out.push_back(f);
    return out;
  };
  const auto a = run(17), b = run(17), c = run(18);
  REQUIRE(a.size() >= 13);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].depth == b[i].depth);
    CHECK(a[i].color == b[i].color);
    CHECK(a[i].timestamp_ns == b[i].timestamp_ns);
    CHECK(a[i].truth.instance == b[i].truth.instance);
    CHECK(a[i].truth.people == b[i].truth.people);
    // Flow holds NaN (never == itself): compare its bytes.
    REQUIRE(a[i].truth.flow.size() == b[i].truth.flow.size());
    CHECK(std::memcmp(a[i].truth.flow.data(), b[i].truth.flow.data(), a[i].truth.flow.size() * sizeof(float)) == 0);
  }
  CHECK(!(a[0] == c[0]));
}

TEST_CASE("multi-person scenes: several people with stable ids, crossing and leaving the view") {
  ScenePlanner planner(21, 4, action_set("thesis6"), actiond::CameraIntrinsics{}.scaled(320, 240));
  planner.plan_until(21);
  Scene sc = planner.scene();
  sc.duration = 20;
  SyntheticCamera cam(sc, SensorParams{}, 21);
  Frame f;
  int max_visible = 0, frames = 0, changes = 0;
  size_t prev_count = 0;
  while (cam.next(f)) {
    ++frames;
    if (frames % 2) continue;  // sample every other frame to keep the test fast
    max_visible = std::max<int>(max_visible, int(f.truth.people.size()));
    for (const auto& p : f.truth.people) {
      CHECK(p.id >= 1);
      CHECK(p.id <= 4);
      CHECK(!p.action.empty());
    }
    if (f.truth.people.size() != prev_count) ++changes;
    prev_count = f.truth.people.size();
  }
  CHECK(frames >= 580);
  CHECK(max_visible >= 2);
  CHECK(changes >= 1);  // people enter or leave the view
}
