// People detection on real Kinect clouds: the PCL desk scene (../shared/data/pcd-desk, three
// organised 640x480 frames, no people, the camera looking about 45 degrees down at a desk)
// must give no detection. The dominant horizontal plane there is the desk top, 0.7 m below the
// camera: GroundPlane takes it for the floor, as it should, and nothing on it is a person.
// (Forcing the image-up fallback frame on this tilted view is not a fair test: it stands the
// desk up as a 1 m high wall, and its clutter then does look like people.)
#include "actiond/io/pcd_reader.hpp"
#include "actiond/perception/clusterer.hpp"
#include "actiond/perception/ground_plane.hpp"
#include "actiond/perception/people_detector.hpp"
#include "actiond/perception/perception_stage.hpp"
#include "actiond/perception/voxel_filter.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace actiond;
using namespace actiond::perception;

TEST_CASE("No person is detected in the real pcd-desk frames") {
  ACTIOND_REQUIRE_DATA("pcd-desk");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(test::shared_data("pcd-desk")))
    if (e.path().extension() == ".pcd") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() == 3);

  const PerceptionParams p;
  const int stride = detection_stride(p, CameraIntrinsics{});  // the Kinect's VGA intrinsics
  VoxelFilter voxels(p.voxel.detection_leaf);
  GroundPlane ground(p.ground);
  Clusterer clusterer(p.cluster, p.voxel.detection_leaf);
  PeopleDetector detector(p);
  PointCloud gv;
  for (const auto& f : files) {
    CAPTURE(f.string());
    const PointCloud cloud = io::read_pcd(f.string());
    REQUIRE(cloud.organised());
    const VoxelGrid& grid = voxels.filter(cloud, stride);
    REQUIRE(grid.size() > 500);  // a real scene, not an empty read (the desk frames give ~750 voxels)
    ground.update(grid.cloud);
    REQUIRE(ground.found());
    const GroundFrame g = ground.frame();
    CHECK(g.camera_height() == doctest::Approx(0.70).epsilon(0.05));
    const double tilt = std::atan2(-ground.plane().normal.z(), -ground.plane().normal.y()) * 180 / M_PI;
    CHECK(tilt == doctest::Approx(44.6).epsilon(0.05));
    transform_cloud(grid.cloud, g.camera_to_ground, gv);
    const Clusters& cl = clusterer.cluster(gv);
    CHECK(cl.size() >= 1);  // the objects on the desk
    const auto& d = detector.detect(cloud, grid, gv, cl, g.camera_to_ground, stride);
    CHECK(d.empty());
    // Also when every cluster counts as "near a tracked person" (the lowest height limit).
    std::vector<Eigen::Vector2f> hints;
    for (size_t c = 0; c < cl.size(); ++c) hints.push_back(gv.point(cl[c][0]).head<2>());
    CHECK(detector.detect(cloud, grid, gv, cl, g.camera_to_ground, stride, hints).empty());
  }
}
