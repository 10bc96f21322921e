#include "actiond/perception/cloud_builder.hpp"
#include "actiond/perception/ground_plane.hpp"
#include "actiond/perception/voxel_filter.hpp"
#include "perception/depth_scene.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace actiond;
using namespace actiond::perception;

namespace {
// Detection voxels of a rendered frame, as PerceptionStage feeds GroundPlane.
PointCloud voxels_of(const Frame& f, const CameraIntrinsics& k) {
  CloudBuilder b(k);
  VoxelFilter vf(0.06);
  return vf.filter(b.build(f), 2).cloud;
}
double tilt_deg_of(const Plane& p) {  // angle of the up normal from the camera's -y, in the y-z plane
  return std::atan2(-p.normal.z(), -p.normal.y()) * 180.0 / M_PI;
}
void furnish(test::DepthScene& s) {
  s.add_box({-1.5f, 3.0f, 0.0f}, {-0.7f, 3.6f, 0.75f}, {150, 90, 40});  // a table
  s.add_box({0.8f, 2.5f, 0.0f}, {1.4f, 2.9f, 1.9f}, {200, 200, 210});   // a cupboard
  s.add_person(0.0f, 3.0f, 1.78f, 0.0f, {200, 30, 30}, {30, 30, 80}, 1);
}
}  // namespace

TEST_CASE("GroundPlane recovers camera height and tilt from a noisy scene (auto and seeded)") {
  const CameraIntrinsics k;
  struct Mount {
    float h, tilt;
  };
  for (Mount m : {Mount{1.2f, 0.0f}, Mount{2.2f, 20.0f}, Mount{2.8f, 35.0f}, Mount{0.6f, -5.0f}}) {
    CAPTURE(m.h);
    CAPTURE(m.tilt);
    test::DepthScene s(k, m.h, m.tilt);
    furnish(s);
    const PointCloud v = voxels_of(s.render(3), k);
    GroundParams gp;  // automatic
    GroundPlane g(gp);
    REQUIRE(g.update(v));
    CHECK(g.source() == GroundPlane::Source::Ransac);
    CHECK(std::abs(g.plane().d - m.h) < 0.02);
    CHECK(std::abs(tilt_deg_of(g.plane()) - m.tilt) < 1.0);
    CHECK(std::abs(g.plane().normal.x()) < std::sin(1.0 * M_PI / 180));
    // Kept over frames: refined, still right.
    for (uint32_t seed = 4; seed < 8; ++seed) {
      REQUIRE(g.update(voxels_of(s.render(seed), k)));
      CHECK(std::abs(g.plane().d - m.h) < 0.02);
      CHECK(std::abs(tilt_deg_of(g.plane()) - m.tilt) < 1.0);
    }
    // The ground frame puts floor points at z = 0 and the camera at z = h.
    const GroundFrame gf = g.frame();
    CHECK(gf.camera_height() == doctest::Approx(g.plane().d));
    const Eigen::Vector3f on_floor = s.camera_to_ground().inverse() * Eigen::Vector3f(0.3f, 2.0f, 0.0f);
    CHECK(std::abs((gf.camera_to_ground * on_floor).z()) < 0.03);
    CHECK(((gf.camera_to_ground * on_floor).head<2>() - Eigen::Vector2f(0.3f, 2.0f)).norm() < 0.05);
  }
}

TEST_CASE("GroundPlane reports no floor when none is in view, a seed is used as fallback") {
  const CameraIntrinsics k;
  test::DepthScene s(k, 1.0f, 0.0f);
  s.floor = false;
  s.add_box({-2, 1.5f, -1}, {2, 1.6f, 3}, {100, 100, 100});  // a wall 1.5 m ahead, no floor
  s.add_person(0.0f, 0.9f, 1.7f, 0.0f, {20, 200, 20}, {20, 20, 20}, 1);
  const PointCloud v = voxels_of(s.render(1), k);
  GroundPlane g;
  CHECK_FALSE(g.update(v));
  CHECK(g.source() == GroundPlane::Source::None);
  CHECK_FALSE(g.frame().from_plane);
  // Fallback frame: up = image up.
  const GroundFrame up = image_up_frame(1.5f);
  CHECK((up.camera_to_ground.linear() * Eigen::Vector3f(0, -1, 0) - Eigen::Vector3f::UnitZ()).norm() < 1e-6);
  CHECK((up.camera_to_ground * Eigen::Vector3f::Zero()).z() == doctest::Approx(1.5f));

  GroundParams seeded;
  seeded.camera_height = 1.3, seeded.camera_tilt_deg = 10;
  GroundPlane gs(seeded);
  CHECK(gs.update(v));
  CHECK(gs.source() == GroundPlane::Source::Seed);
  CHECK(gs.plane().d == doctest::Approx(1.3f));
  CHECK(tilt_deg_of(gs.plane()) == doctest::Approx(10.0).epsilon(1e-4));
}

TEST_CASE("GroundPlane refuses implausible planes: too far from the expected up, camera too high") {
  const CameraIntrinsics k;
  test::DepthScene s(k, 2.5f, 60.0f);  // looking steeply down: the floor normal is 60 deg from -y
  furnish(s);
  const PointCloud v = voxels_of(s.render(2), k);
  GroundPlane g;  // expects up near -y (within 45 deg)
  CHECK_FALSE(g.update(v));
  GroundParams steep;
  steep.camera_tilt_deg = 55;  // the mounting is known to look down
  GroundPlane gs(steep);
  REQUIRE(gs.update(v));
  CHECK(std::abs(gs.plane().d - 2.5f) < 0.02);
  CHECK(std::abs(tilt_deg_of(gs.plane()) - 60.0) < 1.0);
  GroundParams low_ceiling;
  low_ceiling.camera_tilt_deg = 55, low_ceiling.max_camera_height = 2.0;
  GroundPlane gl(low_ceiling);
  CHECK_FALSE(gl.update(v));
}
