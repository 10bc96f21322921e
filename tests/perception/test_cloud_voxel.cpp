#include "actiond/core/error.hpp"
#include "actiond/perception/cloud_builder.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/perception/voxel_filter.hpp"
#include "perception/depth_scene.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace actiond;
using namespace actiond::perception;

TEST_CASE("CloudBuilder unprojects depth with the intrinsics, NaN where depth is 0") {
  CameraIntrinsics k{64, 48, 50.0, 60.0, 31.5, 23.5};
  Frame f;
  f.depth.resize(64, 48);
  f.depth.unit_m = 0.001f;
  f.color.resize(64, 48);
  for (int r = 0; r < 48; ++r)
    for (int c = 0; c < 64; ++c) {
      f.depth.data[r * 64 + c] = uint16_t(1000 + r * 10 + c);
      uint8_t* p = f.color.at(r, c);
      p[0] = uint8_t(c), p[1] = uint8_t(r), p[2] = 7;
    }
  f.depth.data[5 * 64 + 9] = 0;
  CloudBuilder b(k);
  const PointCloud& pc = b.build(f);
  REQUIRE(pc.width == 64);
  REQUIRE(pc.height == 48);
  const size_t i = pc.index(10, 20);
  const float z = (1000 + 10 * 10 + 20) * 0.001f;
  CHECK(pc.z[i] == doctest::Approx(z));
  CHECK(pc.x[i] == doctest::Approx((20 - 31.5) * z / 50.0));
  CHECK(pc.y[i] == doctest::Approx((10 - 23.5) * z / 60.0));
  CHECK(pc.r[i] == 20);
  CHECK(pc.g[i] == 10);
  CHECK(std::isnan(pc.z[pc.index(5, 9)]));

  CloudParams p;
  p.stride = 2, p.roi_left = 8, p.roi_top = 4, p.roi_width = 20, p.roi_height = 10;
  CloudBuilder sb(k, p);
  const PointCloud& sc = sb.build(f);
  CHECK(sc.width == 10);
  CHECK(sc.height == 5);
  CHECK(sb.pixel_col(sc.index(1, 3)) == 8 + 6);
  CHECK(sb.pixel_row(sc.index(1, 3)) == 4 + 2);
  CHECK(sc.z[sc.index(1, 3)] == doctest::Approx((1000 + 6 * 10 + 14) * 0.001f));

  Frame bad = f;
  bad.depth.resize(32, 24);
  CHECK_THROWS_AS(b.build(bad), InputError);
}

TEST_CASE("CloudBuilder inside image boxes: the full cloud's points there, NaN everywhere else") {
  CameraIntrinsics k{64, 48, 50.0, 60.0, 31.5, 23.5};
  Frame f;
  f.depth.resize(64, 48);
  f.depth.unit_m = 0.001f;
  for (size_t i = 0; i < f.depth.data.size(); ++i) f.depth.data[i] = uint16_t(1500 + i % 97);
  CloudBuilder full(k), part(k);
  const PointCloud& all = full.build(f);
  auto inside = [](const ImageBox& b, int r, int c) { return c >= b.c0 && c <= b.c1 && r >= b.r0 && r <= b.r1; };
  auto check = [&](std::span<const ImageBox> boxes) {
    const PointCloud& pc = part.build(f, boxes);
    int wrong = 0;
    for (int r = 0; r < 48; ++r)
      for (int c = 0; c < 64; ++c) {
        const size_t i = pc.index(r, c);
        bool in = false;
        for (const ImageBox& b : boxes) in = in || inside(b, r, c);
        if (in ? !(pc.z[i] == all.z[i] && pc.x[i] == all.x[i] && pc.y[i] == all.y[i]) : !std::isnan(pc.z[i]))
          ++wrong;
      }
    CHECK(wrong == 0);
  };
  const ImageBox a[] = {{3, 4, 20, 30}, {15, 10, 40, 12}};  // overlapping
  check(a);
  const ImageBox b[] = {{50, 40, 70, 60}};  // the first ones are reset; clamped to the cloud
  check(b);
  check({});
  part.build(f);  // the whole cloud, then boxes again: all else reset
  check(a);
}

TEST_CASE("detection_stride: as configured, or (0) the largest that samples every voxel in range") {
  PerceptionParams p;
  p.voxel.detection_stride = 2;
  CHECK(detection_stride(p, CameraIntrinsics{}) == 2);
  p.voxel.detection_stride = 0;
  CHECK(detection_stride(p, CameraIntrinsics{}) == 3);  // 0.06 m * 525 px / 8 m = 3.9
  CHECK(detection_stride(p, CameraIntrinsics{}.scaled(320, 240)) == 1);
  p.cloud.max_depth = 4.0;
  CHECK(detection_stride(p, CameraIntrinsics{}) == 7);
  p.cloud.max_depth = 1.0;
  CHECK(detection_stride(p, CameraIntrinsics{}) == 8);  // at most 8
}

TEST_CASE("VoxelFilter: centroid and mean colour per voxel, source ranges, O(n) over a grid") {
  PointCloud in;
  // Two points in voxel [0, 0.1)^3, one in [0.1, 0.2) x [0,0.1)^2, one NaN.
  in.push_back(0.01f, 0.02f, 0.03f, 10, 20, 30);
  in.push_back(0.05f, 0.04f, 0.07f, 30, 40, 50);
  in.push_back(0.15f, 0.05f, 0.05f, 100, 100, 100);
  in.push_back(NAN, NAN, NAN, 0, 0, 0);
  in.push_back(-0.01f, 0.02f, 0.03f, 1, 1, 1);  // negative side: its own voxel
  VoxelFilter vf(0.1);
  const VoxelGrid& g = vf.filter(in);
  REQUIRE(g.size() == 3);
  // Voxels are numbered in order of first appearance.
  CHECK(g.cloud.x[0] == doctest::Approx(0.03f));
  CHECK(g.cloud.y[0] == doctest::Approx(0.03f));
  CHECK(g.cloud.z[0] == doctest::Approx(0.05f));
  CHECK(g.cloud.r[0] == 20);
  CHECK(g.cloud.b[0] == 40);
  REQUIRE(g.sources(0).size() == 2);
  CHECK(g.sources(0)[0] == 0);
  CHECK(g.sources(0)[1] == 1);
  CHECK(g.sources(1).size() == 1);
  CHECK(g.sources(1)[0] == 2);
  CHECK(g.sources(2)[0] == 4);

  // A dense organised 100x100 cloud on the plane z = 1 spanning 1 m: 10 x 10 voxels of 0.1 m,
  // every source accounted once; with stride 2 a quarter of the sources.
  PointCloud grid;
  grid.resize(100 * 100);
  grid.width = 100, grid.height = 100;
  for (int r = 0; r < 100; ++r)
    for (int c = 0; c < 100; ++c)
      grid.set(grid.index(r, c), c * 0.01f + 0.005f, r * 0.01f + 0.005f, 1.05f, 1, 2, 3);
  const VoxelGrid& g2 = vf.filter(grid);
  CHECK(g2.size() == 100);
  CHECK(g2.indices.size() == 10000);
  for (size_t v = 0; v < g2.size(); ++v) CHECK(g2.sources(v).size() == 100);
  const VoxelGrid& g3 = vf.filter(grid, 2);
  CHECK(g3.size() == 100);
  CHECK(g3.indices.size() == 2500);
  const uint32_t subset[] = {0, 1, 2, 9999};
  CHECK(vf.filter(grid, subset).size() == 2);
}

TEST_CASE("VoxelFilter on clouds: the box table and the hash (a box too large) give the same voxels") {
  // A person-like blob at 2 cm, unorganised; then the same with one far point at the end, which
  // makes the cells' box too large for the table (the hash is used): the same voxels, plus one.
  PointCloud blob;
  uint32_t seed = 7;
  auto rnd = [&] { return float((seed = seed * 1664525u + 1013904223u) >> 8) / float(1 << 24); };
  for (int i = 0; i < 5000; ++i)
    blob.push_back(rnd() * 0.5f - 0.25f, rnd() * 0.3f, 1.0f + rnd() * 1.8f, uint8_t(i), uint8_t(i / 3), 9);
  PointCloud far = blob;
  far.push_back(4.0e4f, 0.0f, 1.0f, 1, 2, 3);
  VoxelFilter a(0.02), b(0.02);
  const VoxelGrid& ga = a.filter(blob);
  const VoxelGrid& gb = b.filter(far);
  const size_t all = ga.size();  // ga and gb are the filters' own grids: the next call replaces them
  REQUIRE(gb.size() == all + 1);
  CHECK(std::equal(ga.cloud.x.begin(), ga.cloud.x.end(), gb.cloud.x.begin()));
  CHECK(std::equal(ga.cloud.z.begin(), ga.cloud.z.end(), gb.cloud.z.begin()));
  CHECK(std::equal(ga.cloud.g.begin(), ga.cloud.g.end(), gb.cloud.g.begin()));
  CHECK(std::equal(ga.offsets.begin(), ga.offsets.end(), gb.offsets.begin()));
  CHECK(std::equal(ga.indices.begin(), ga.indices.end(), gb.indices.begin()));
  CHECK(gb.sources(gb.size() - 1)[0] == 5000);
  // Subsets the same way; and the table is clean after each call (the same call twice agrees).
  std::vector<uint32_t> odd, odd_far;
  for (uint32_t i = 1; i < 5000; i += 2) odd.push_back(i);
  odd_far = odd;
  odd_far.push_back(5000);
  const size_t na = a.filter(blob, odd).size();
  CHECK(b.filter(far, odd_far).size() == na + 1);
  CHECK(a.filter(blob, odd).size() == na);
  CHECK(a.filter(blob).size() == all);

  // Organised, at strides 1 and 2: the last pixel far away (the hash) or invalid (the table).
  PointCloud img;
  img.resize(60 * 40);
  img.width = 60, img.height = 40;
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 60; ++c) img.set(img.index(r, c), c * 0.01f, r * 0.01f, 2.0f + 0.002f * c, 5, 6, 7);
  img.set(img.index(39, 59), NAN, NAN, NAN, 0, 0, 0);
  PointCloud img_far = img;
  img_far.set(img_far.index(39, 59), 4.0e4f, 0.0f, 1.0f, 1, 2, 3);
  for (int stride : {1, 2}) {
    CAPTURE(stride);
    const VoxelGrid& gi = a.filter(img, stride);
    const VoxelGrid& gf = b.filter(img_far, stride);
    const size_t n = gi.size();
    REQUIRE(gf.size() == n + (stride == 1 ? 1 : 0));  // stride 2 skips the last column
    CHECK(std::equal(gi.cloud.x.begin(), gi.cloud.x.end(), gf.cloud.x.begin()));
    CHECK(std::equal(gi.offsets.begin(), gi.offsets.end(), gf.offsets.begin()));
    CHECK(std::equal(gi.indices.begin(), gi.indices.end(), gf.indices.begin()));
  }
}

namespace {
// Exactly the same grid: voxels in the same order, sources, centroids and colours to the bit.
void check_same_grid(const VoxelGrid& a, const VoxelGrid& b) {
  REQUIRE(a.size() == b.size());
  CHECK(a.offsets == b.offsets);
  CHECK(a.indices == b.indices);
  CHECK(a.cloud.x == b.cloud.x);
  CHECK(a.cloud.y == b.cloud.y);
  CHECK(a.cloud.z == b.cloud.z);
  CHECK(a.cloud.r == b.cloud.r);
  CHECK(a.cloud.g == b.cloud.g);
  CHECK(a.cloud.b == b.cloud.b);
}
}  // namespace

TEST_CASE("VoxelFilter from the depth image = VoxelFilter on the built cloud (frustum table and hash)") {
  const CameraIntrinsics k;
  test::DepthScene s(k, 2.2f, 20.0f);
  s.add_box({-3.5f, 6.5f, 0}, {3.5f, 6.6f, 2.8f}, {200, 200, 190});  // a far wall: beyond max_depth in part
  s.add_box({-1.0f, 1.0f, 0}, {-0.4f, 1.6f, 0.8f}, {140, 90, 50});
  s.add_person(0.5f, 3.0f, 1.8f, 0.3f, {200, 30, 30}, {30, 30, 80}, 1);
  Frame f = s.render(5);
  f.depth.data[1000] = 0;  // a few invalid and out-of-range readings
  f.depth.data[2000] = 65535;
  f.depth.data[3000] = 100;

  CloudParams roi;  // a region of interest and a coarser cloud
  roi.roi_left = 37, roi.roi_top = 21, roi.roi_width = 500, roi.roi_height = 400, roi.stride = 2;
  CloudParams far;  // depth limits this far make the frustum table too large: the hash is used
  far.max_depth = 30.0;
  CloudParams near;
  near.max_depth = 4.0;
  for (const CloudParams& p : {CloudParams{}, roi, far, near}) {
    CloudBuilder builder(k, p);
    VoxelFilter from_cloud(0.06), from_depth(0.06);
    for (int stride : {1, 2, 3}) {
      CAPTURE(p.max_depth);
      CAPTURE(p.roi_width);
      CAPTURE(stride);
      const VoxelGrid& b = from_depth.filter(f, builder, stride);  // before build(): needs no cloud
      check_same_grid(from_cloud.filter(builder.build(f), stride), b);
      CHECK(b.size() > 100);
    }
  }
  // Without colour: grey, as the cloud.
  Frame grey = f;
  grey.color = {};
  CloudBuilder builder(k);
  VoxelFilter a(0.06), b(0.06);
  check_same_grid(a.filter(builder.build(grey), 2), b.filter(grey, builder, 2));
  CHECK(b.grid().cloud.r[0] == 128);
  // A frame that does not fit the intrinsics is refused, as build() refuses it.
  Frame bad = f;
  bad.depth.resize(320, 240);
  CHECK_THROWS_AS(b.filter(bad, builder, 2), InputError);
}

TEST_CASE("VoxelFilter on organised clouds keeps the box: frames inside it, beyond it, and empty") {
  // Frames of one camera through one filter (which keeps the widened box of the first) against a
  // fresh filter per frame (which measures each): the same grids, whether a frame lies inside the
  // kept box, reaches beyond it (a person walking in, a far reading) or has no valid point.
  const CameraIntrinsics k;
  CloudBuilder builder(k);
  VoxelFilter kept(0.06);
  for (int frame = 0; frame < 5; ++frame) {
    CAPTURE(frame);
    test::DepthScene s(k, 2.2f, 20.0f);
    s.add_box({-1.0f, 1.0f, 0}, {-0.4f, 1.6f, 0.8f}, {140, 90, 50});
    if (frame != 1) s.add_person(0.5f - 0.4f * float(frame), 3.0f, 1.8f, 0.3f, {200, 30, 30}, {30, 30, 80}, 1);
    if (frame == 3) s.add_box({-3.5f, 6.5f, 0}, {3.5f, 6.6f, 2.8f}, {200, 200, 190});  // far beyond the kept box
    Frame f = s.render(uint64_t(5 + frame));
    // The top row sees above the floor: a reading there at 7.9 m is high above everything before.
    if (frame == 3) f.depth.data[size_t(k.width / 2)] = uint16_t(std::lround(7.9 / f.depth.unit_m));
    if (frame == 4) std::fill(f.depth.data.begin(), f.depth.data.end(), uint16_t(0));  // nothing valid
    const PointCloud& cloud = builder.build(f);
    VoxelFilter fresh(0.06);
    for (int stride : {1, 2}) {
      CAPTURE(stride);
      check_same_grid(kept.filter(cloud, stride), fresh.filter(cloud, stride));
    }
  }
}
