#include "actiond/flow/color_feature.hpp"
#include "actiond/flow/color_point_grid.hpp"
#include "actiond/flow/color_point_tree.hpp"
#include "actiond/flow/masked_cloud.hpp"
#include "actiond/flow/person_flow.hpp"
#include "actiond/flow/rigid_motion_fit.hpp"
#include "actiond/flow/scene_flow.hpp"
#include "actiond/flow/voxel_hash.hpp"
#include "alloc_count.hpp"  // this binary's counting operator new
#include "flow_test_clouds.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <set>

using namespace actiond;
using namespace actiond::flow;

TEST_CASE("VoxelHash visits every point within one cell and finds occupancy") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<float> x(3000), y(3000), z(3000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = u(rng), y[i] = u(rng), z[i] = u(rng);
  x[7] = std::nanf("");
  VoxelHash h;
  const float r = 0.07f;
  h.build(x.data(), y.data(), z.data(), x.size(), r);
  for (int q = 0; q < 50; ++q) {
    const float qx = u(rng), qy = u(rng), qz = u(rng);
    std::set<uint32_t> found, truth;
    h.for_each_near(qx, qy, qz, [&](uint32_t i) {
      if (std::pow(x[i] - qx, 2) + std::pow(y[i] - qy, 2) + std::pow(z[i] - qz, 2) <= r * r) found.insert(i);
    });
    for (uint32_t i = 0; i < x.size(); ++i)
      if (i != 7 && std::pow(x[i] - qx, 2) + std::pow(y[i] - qy, 2) + std::pow(z[i] - qz, 2) <= r * r) truth.insert(i);
    CHECK(found == truth);
  }
  // Half-cell visits: every point within r / 2, and early exit.
  for (int q = 0; q < 50; ++q) {
    const float qx = u(rng), qy = u(rng), qz = u(rng), hr = r / 2;
    std::set<uint32_t> found, truth;
    h.visit_within_half_cell(qx, qy, qz, [&](uint32_t i) {
      if (std::pow(x[i] - qx, 2) + std::pow(y[i] - qy, 2) + std::pow(z[i] - qz, 2) <= hr * hr) found.insert(i);
      return true;
    });
    for (uint32_t i = 0; i < x.size(); ++i)
      if (i != 7 && std::pow(x[i] - qx, 2) + std::pow(y[i] - qy, 2) + std::pow(z[i] - qz, 2) <= hr * hr) truth.insert(i);
    CHECK(found == truth);
  }
  int visits = 0;
  h.visit_near(0, 0, 0, [&](uint32_t) { return ++visits < 3; });
  CHECK(visits == 3);
  CHECK(h.occupied(x[0], y[0], z[0]));
  CHECK_FALSE(h.occupied(5.f, 5.f, 5.f));
  CHECK_FALSE(h.occupied(-3.f, 0.f, 0.f));
}

TEST_CASE("ColorPointGrid finds exactly the k-d tree's nearest neighbour, for any cell size") {
  // A noisy curved surface (as a person cloud) with random colours and some NaN points; queries
  // on, near and off it, many outside the grid's box on every side. Then the same with one stray
  // point far away, which makes the grid grow its cells to stay within kMaxCells.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, 0.003f);
  PointCloud cloud;
  for (int i = 0; i < 3000; ++i) {
    const float a = 3.1416f * u(rng), z = 1.7f * u(rng);
    cloud.push_back(0.2f * std::cos(a) + noise(rng), 2.f - 0.12f * std::sin(a) + noise(rng), z,
                    uint8_t(255 * u(rng)), uint8_t(255 * u(rng)), uint8_t(255 * u(rng)));
  }
  cloud.x[10] = std::nanf(""), cloud.z[20] = std::nanf("");
  for (const bool stray : {false, true}) {
    CAPTURE(stray);
    if (stray) cloud.push_back(500.f, -300.f, 40.f, 1, 2, 3);
    ColorPointTree tree;
    tree.build(cloud, ColorSpace::Rgb, 0.3f);
    for (const float cell : {0.005f, 0.02f, 0.06f, 0.5f}) {
      CAPTURE(cell);
      ColorPointGrid grid(cell);
      grid.build(cloud, ColorSpace::Rgb, 0.3f);
      CHECK(grid.size() == cloud.size());
      CHECK(grid.order().size() == cloud.size() - 2);
      CHECK(std::isnan(grid.feature(10)[0]));
      CHECK(grid.feature(7)[4] == doctest::Approx(tree.feature(7)[4]));
      int found = 0;
      for (int k = 0; k < 600; ++k) {
        float q[6] = {0.8f * u(rng) - 0.4f, 1.7f + 0.5f * u(rng), 2.1f * u(rng) - 0.2f, 0.3f * u(rng), 0.3f * u(rng),
                      0.3f * u(rng)};
        const float r2 = k % 2 ? 0.15f * 0.15f : 0.04f * 0.04f;
        float dg = -1, dt = -1;
        const int32_t ig = grid.nearest(q, r2, &dg), it = tree.nearest(q, r2, &dt);
        CHECK(ig == it);
        if (ig >= 0 && ig == it) {
          CHECK(dg == doctest::Approx(dt));
          ++found;
        }
      }
      CHECK(found > 100);
      if (stray) {
        const float far[6] = {500.f, -300.f, 40.1f, 0, 0, 0};
        CHECK(grid.nearest(far, 1.f) == int32_t(cloud.size() - 1));
      }
      const float nan_query[6] = {std::nanf(""), 2, 1, 0, 0, 0};
      CHECK(grid.nearest(nan_query, 1.f) == -1);
    }
  }
  ColorPointGrid empty;
  empty.build(PointCloud{}, ColorSpace::Rgb, 0.3f);
  const float q[6] = {0, 0, 0, 0, 0, 0};
  CHECK(empty.nearest(q, 1.f) == -1);
}

TEST_CASE("HSV cone: hue wraps at red, grey has no hue, RGB is the plain unit cube") {
  float a[3], b[3], g1[3], g2[3], c[3];
  color_feature(255, 0, 6, ColorSpace::Hsv, a);   // hue just below 360 degrees
  color_feature(255, 6, 0, ColorSpace::Hsv, b);   // hue just above 0
  const auto dist = [](const float* p, const float* q) {
    return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  };
  CHECK(dist(a, b) < 0.05f);
  color_feature(128, 128, 128, ColorSpace::Hsv, g1);
  color_feature(128, 124, 132, ColorSpace::Hsv, g2);  // nearly grey, another hue
  CHECK(std::abs(g1[0]) + std::abs(g1[1]) == 0.f);
  CHECK(dist(g1, g2) < 0.05f);
  color_feature(0, 255, 255, ColorSpace::Hsv, c);  // cyan is opposite red
  CHECK(dist(a, c) > 1.9f);
  color_feature(255, 128, 0, ColorSpace::Rgb, c);
  CHECK(c[0] == 1.f);
  CHECK(c[1] == doctest::Approx(128 / 255.f));
  CHECK(c[2] == 0.f);
}

TEST_CASE("rigid motion fit recovers a rotation about a tilted axis and reports the residual") {
  FlowCloud f;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  const Eigen::Vector3d w = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, 1.5);
  const Eigen::Vector3d t(0.1, -0.2, 0.05), c0(0.5, 2, 1);
  f.resize(400);
  for (size_t i = 0; i < 400; ++i) {
    const Eigen::Vector3d p = c0 + Eigen::Vector3d(u(rng), u(rng), 3 * u(rng));
    f.points.set(i, float(p.x()), float(p.y()), float(p.z()), 0, 0, 0);
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < 400; ++i) c += f.points.point(i).cast<double>();
  c /= 400;
  for (size_t i = 0; i < 400; ++i) {
    const Eigen::Vector3d v = w.cross(f.points.point(i).cast<double>() - c) + t;
    f.vx[i] = float(v.x()), f.vy[i] = float(v.y()), f.vz[i] = float(v.z()), f.defined[i] = 1;
  }
  f.defined[3] = 0, f.vx[3] = 100;  // undefined vectors do not count
  RigidMotion m = fit_rigid_motion(f);
  CHECK(m.points == 399);
  CHECK((m.w - w).norm() < 1e-4);
  CHECK((m.t - (t + w.cross(m.c - c))).norm() < 1e-5);  // c here includes the undefined point
  CHECK(m.rms_residual < 1e-5);
  // Noise raises the residual to about its size.
  std::normal_distribution<float> n(0.f, 0.05f);
  for (size_t i = 0; i < 400; ++i) f.vx[i] += n(rng), f.vy[i] += n(rng), f.vz[i] += n(rng);
  m = fit_rigid_motion(f);
  CHECK((m.w - w).norm() < 0.1);
  CHECK(m.rms_residual == doctest::Approx(0.05 * std::sqrt(3.0)).epsilon(0.15));
}

TEST_CASE("masked cloud: voxel centroids of the masked pixels, with their pixel lists") {
  DepthImage depth;
  depth.resize(8, 6);
  ColorImage color;
  color.resize(8, 6);
  std::vector<uint8_t> mask(48, 0);
  for (int r = 1; r < 5; ++r)
    for (int c = 2; c < 6; ++c) {
      depth.data[size_t(r * 8 + c)] = 1000, mask[size_t(r * 8 + c)] = 1;
      color.at(r, c)[0] = 200;
    }
  depth.data[0] = 1000;      // not in the mask
  mask[9] = 1;               // in the mask, no depth
  CameraIntrinsics k{8, 6, 10, 10, 3.5, 2.5};
  MaskedCloudBuilder b;
  PointCloud cloud;
  b.build(depth, color, k, mask.data(), 0.f, cloud);
  CHECK(cloud.size() == 16);
  CHECK(cloud.r[0] == 200);
  b.build(depth, color, k, mask.data(), 1.0f, cloud);  // metre voxels: pixels at |x| < 0.25 m
  size_t pixels = 0;
  for (size_t i = 0; i < cloud.size(); ++i) pixels += b.offsets()[i + 1] - b.offsets()[i];
  CHECK(pixels == 16);
  CHECK(cloud.size() <= 4);
  CHECK(cloud.z[0] == doctest::Approx(1.0f));
  camera_to_up_frame(cloud);
  CHECK(cloud.y[0] == doctest::Approx(1.0f));  // depth is forward
}

TEST_CASE("PersonFlow allocates nothing per frame in steady state") {
  FlowParams p;
  p.change.enabled = true;
  p.reference = "median";
  p.rejection.one_to_one = true;
  PersonFlow pf(p);
  PointCloud a = actiond::flow::test::textured_patch(40, 40, 0.01f, 3);
  PointCloud b = actiond::flow::test::jittered(actiond::flow::test::moved(a, {0.01f, 0, 0}), 0.002f, 4);
  for (int i = 0; i < 4; ++i) pf.compute(i % 2 ? b : a, 0.1 * i);  // warm-up: buffers grow
  g_allocations = 0;
  g_counting = true;
  for (int i = 4; i < 10; ++i) pf.compute(i % 2 ? b : a, 0.1 * i);
  g_counting = false;
  CHECK(g_allocations == 0);
}

TEST_CASE("SceneFlow allocates nothing once grown, while cloud sizes vary and people come and go") {
  // Person clouds of 600 to 1,600 points (sizes in no order, as a person turns and walks), each
  // frame's moved a little; made before counting (the test's own clouds allocate).
  constexpr int kFrames = 150;
  std::vector<PointCloud> a, b;
  std::mt19937 rng(5);
  for (int i = 0; i < kFrames; ++i) {
    const int w1 = 20 + int(rng() % 21), w2 = 20 + int(rng() % 21);
    a.push_back(actiond::flow::test::moved(actiond::flow::test::textured_patch(w1, 40, 0.01f, 7), {0.005f * i, 0, 0}));
    b.push_back(actiond::flow::test::moved(actiond::flow::test::textured_patch(w2, 40, 0.01f, 8, {1, 3, 0}),
                                           {0, 0.004f * i, 0}));
  }
  // The largest clouds first, so that the counted frames stay within the sizes seen (as after a
  // warm-up); the cell tables are bounded by the boxes of the same frames.
  a[0] = actiond::flow::test::textured_patch(40, 40, 0.01f, 7), b[0] = actiond::flow::test::textured_patch(40, 40, 0.01f, 8, {1, 3, 0});
  SceneFlow sf;
  long counted = 0;
  // Frames 0-59: people 1 and 2. 60-124: person 2 has left (forgotten forget_after = 2 s after
  // frame 59); 125-149: person 3 arrives and takes the pooled storage of person 2.
  for (int i = 0; i < kFrames; ++i) {
    const double t = i / 30.0;
    const bool count = i >= 30;
    g_allocations = 0;
    g_counting = count;
    sf.compute(1, a[size_t(i)], t);
    if (i < 60) sf.compute(2, b[size_t(i)], t);
    if (i >= 125) sf.compute(3, b[size_t(i)], t);
    sf.forget_stale(t);
    g_counting = false;
    if (count) counted += g_allocations;
    if (i == 124) CHECK(sf.tracks() == 1);
  }
  CHECK(sf.tracks() == 2);
  CHECK(counted == 0);
}
