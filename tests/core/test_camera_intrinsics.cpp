#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/point_cloud.hpp"

#include <doctest/doctest.h>

using actiond::CameraIntrinsics;

TEST_CASE("unproject then project returns the pixel") {
  CameraIntrinsics k;
  for (float u : {0.f, 100.5f, 639.f})
    for (float v : {0.f, 239.5f, 479.f}) {
      auto p = k.unproject(u, v, 2.5f);
      CHECK(p.z() == doctest::Approx(2.5));
      auto px = k.project(p);
      CHECK(px.x() == doctest::Approx(u).epsilon(1e-5));
      CHECK(px.y() == doctest::Approx(v).epsilon(1e-5));
    }
}

TEST_CASE("the principal point unprojects onto the optical axis") {
  CameraIntrinsics k;
  auto p = k.unproject(float(k.cx), float(k.cy), 3.f);
  CHECK(p.x() == doctest::Approx(0.0));
  CHECK(p.y() == doctest::Approx(0.0));
}

TEST_CASE("scaling to QVGA keeps rays through pixel centres") {
  CameraIntrinsics k;
  auto q = k.scaled(320, 240);
  CHECK(q.width == 320);
  CHECK(q.fx == doctest::Approx(262.5));
  CHECK(q.cx == doctest::Approx(159.5));
  // The centre of QVGA pixel (10, 20) covers VGA pixels 20..21 x 40..41: same ray as VGA (20.5, 40.5).
  auto a = q.unproject(10, 20, 1.f), b = k.unproject(20.5f, 40.5f, 1.f);
  CHECK(a.x() == doctest::Approx(b.x()));
  CHECK(a.y() == doctest::Approx(b.y()));
}

TEST_CASE("organised point cloud indexing") {
  actiond::PointCloud c;
  c.width = 4, c.height = 3;
  c.resize(12);
  CHECK(c.organised());
  CHECK(c.index(2, 1) == 9);
  c.set(9, 1, 2, std::numeric_limits<float>::quiet_NaN(), 0, 0, 0);
  CHECK_FALSE(c.valid(9));
  actiond::PointCloud u;
  u.push_back(1, 2, 3, 4, 5, 6);
  CHECK_FALSE(u.organised());
  CHECK(u.width == 1);
  CHECK(u.point(0).y() == 2.f);
}
