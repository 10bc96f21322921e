// The depth sensor model against its documented formulas: noise on a flat wall, quantisation,
// range limits, the projector shadow.
#include "actiond/sim/renderer.hpp"
#include "actiond/sim/scene_builder.hpp"
#include "actiond/sim/sensor.hpp"
#include "actiond/sim/synthetic_camera.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

using namespace actiond::sim;

namespace {

// A room whose back wall is fronto-parallel at distance z from a level camera.
Scene wall_scene(float z, const actiond::CameraIntrinsics& k) {
  Scene sc;
  sc.camera.intrinsics = k;
  sc.camera.height = 1.5f;
  sc.camera.tilt = sc.camera.roll = sc.camera.yaw = 0;
  sc.room.x_min = -20, sc.room.x_max = 20, sc.room.y_min = -1, sc.room.y_max = z, sc.room.height = 40;
  sc.duration = 1.0;
  return sc;
}

struct Stats {
  double mean = 0, sd = 0;
  size_t n = 0;
};
Stats central_stats(const actiond::Frame& f, int half) {
  const int W = f.depth.width, H = f.depth.height;
  double s = 0, s2 = 0;
  size_t n = 0;
  for (int v = H / 2 - half; v < H / 2 + half; ++v)
    for (int u = W / 2 - half; u < W / 2 + half; ++u) {
      const uint16_t d = f.depth.at(v, u);
      if (!d) continue;
      s += d * 1e-3, s2 += d * 1e-3 * d * 1e-3, ++n;
    }
  Stats st;
  st.n = n;
  st.mean = s / n;
  st.sd = std::sqrt(std::max(0.0, s2 / n - st.mean * st.mean));
  return st;
}

}  // namespace

TEST_CASE("depth noise on a flat wall follows sigma_z = z^2 / (f b) * sqrt(sigma_d^2 + q^2 / 12)") {
  const actiond::CameraIntrinsics k;
  SensorParams sp;
  for (float z : {1.0f, 2.0f, 4.0f}) {
    // The wall lands exactly on one disparity level or between two; average over several offsets
    // so the statistics measure the model rather than one lucky distance.
    double var = 0, bias = 0;
    const float offs[] = {0.0f, 0.011f, 0.023f, 0.037f};
    for (float off : offs) {
      SyntheticCamera cam(wall_scene(z + off, k), sp, 42);
      actiond::Frame f;
      REQUIRE(cam.next(f));
      const Stats st = central_stats(f, 60);
      REQUIRE(st.n > 12000);
      var += st.sd * st.sd / 4;
      bias = std::max(bias, std::abs(st.mean - (z + off)));
    }
    const double expected = depth_sigma_model(sp, 525.0, z);
    INFO("z = ", z, " measured sd = ", std::sqrt(var), " model = ", expected);
    CHECK(std::sqrt(var) == doctest::Approx(expected).epsilon(0.15));
    CHECK(bias < 0.6 * expected + 0.001);
  }
  // The model itself: 1.6 mm at 1 m, 6.3 mm at 2 m, 25 mm at 4 m (Kinect-like, cf. Khoshelham 2012).
  CHECK(depth_sigma_model(sp, 525.0, 1.0) == doctest::Approx(0.00157).epsilon(0.05));
  CHECK(depth_sigma_model(sp, 525.0, 4.0) == doctest::Approx(0.0250).epsilon(0.05));
}

TEST_CASE("without noise the depth is quantised to 1/8-pixel disparity steps") {
  const actiond::CameraIntrinsics k;
  SensorParams sp = SensorParams::ideal();
  sp.disparity_step_px = 0.125f;
  const double fb = 525.0 * 0.075;
  for (float z : {1.3f, 3.7f}) {
    SyntheticCamera cam(wall_scene(z, k), sp, 1);
    actiond::Frame f;
    REQUIRE(cam.next(f));
    std::set<uint16_t> levels;
    for (int u = 200; u < 440; ++u) levels.insert(f.depth.at(240, u));
    CHECK(levels.size() == 1);
    const double d = std::round(fb / z * 8) / 8;
    CHECK(*levels.begin() == std::lround(fb / d * 1000));
  }
}

TEST_CASE("range limits: nothing beyond 5 m or nearer than 0.5 m") {
  const actiond::CameraIntrinsics k;
  SensorParams sp;
  for (float z : {0.4f, 5.3f}) {
    SyntheticCamera cam(wall_scene(z, k), sp, 1);
    actiond::Frame f;
    REQUIRE(cam.next(f));
    CHECK(central_stats(f, 50).n == 0);
  }
}

TEST_CASE("the projector shadow is a band left of a person, as wide as the disparity difference") {
  const actiond::CameraIntrinsics k;
  Scene sc = wall_scene(3.5f, k);
  Rng rng(9);
  Person p;
  p.id = 1;
  p.actor = random_actor(rng, "a");
  p.actor.hair.ir_dropout = 0;
  p.style = random_style(rng, p.actor);
  ActionSegment seg;
  seg.params = random_action_params(Action::Standing, rng, p.style, p.actor);
  seg.origin = {0, 2.0f};
  seg.heading = -1.5708f;  // facing the camera
  p.timeline.push_back(seg);
  sc.people.push_back(p);
  SensorParams sp = SensorParams::ideal();
  sp.projector_shadow = true;
  SyntheticCamera cam(sc, sp, 1);
  actiond::Frame f;
  REQUIRE(cam.next(f));
  const int W = f.depth.width;
  int rows = 0;
  for (int v = 200; v < 300; v += 10) {
    int left = -1, right = -1;
    for (int u = 0; u < W; ++u)
      if (f.truth.instance[size_t(v) * W + u] == 1) {
        if (left < 0) left = u;
        right = u;
      }
    if (left < 0) continue;
    const float zp = f.depth.at(v, left + 2) * 1e-3f;
    const float zw = f.depth.at(v, 5) * 1e-3f;
    REQUIRE(zp > 0);
    const double expected = 525.0 * 0.075 * (1.0 / zp - 1.0 / zw);  // ~6 px
    int band = 0;
    for (int u = left - 1; u >= 0 && f.depth.at(v, u) == 0; --u) ++band;
    CHECK(band == doctest::Approx(expected).epsilon(0.3));
    CHECK(f.depth.at(v, right + 1) != 0);  // no shadow on the right side
    ++rows;
  }
  CHECK(rows >= 5);
}
