#include "actiond/recognition/voxel_descriptor.hpp"

#include "synthetic_flow.hpp"
#include "thesis_setting.hpp"
#include "test_support.hpp"

#include <cmath>

using namespace actiond;
using namespace actiond::recognition;

namespace {
DescriptorParams grid(int nx, int ny, int nz, Features features = Features::mean, Facing facing = Facing::none) {
  DescriptorParams p = test::thesis_descriptor();
  p.nx = nx, p.ny = ny, p.nz = nz, p.features = features, p.facing = facing;
  return p;
}
}  // namespace

TEST_CASE("a translating body gives its velocity in every occupied cell and zeros elsewhere") {
  test::PersonPose pose;
  pose.motion = test::Motion::still;
  auto cloud = test::make_person(pose);
  for (size_t i = 0; i < cloud.size(); ++i) cloud.vx[i] = 0.5f, cloud.vy[i] = -0.2f, cloud.vz[i] = 0.1f;
  VoxelDescriptor d(grid(3, 3, 4));
  Eigen::VectorXf out;
  REQUIRE(d.compute(cloud, out));
  CHECK(out.size() == 36 * 3 + 36);
  int occupied = 0;
  float occ_sum = 0;
  for (int c = 0; c < 36; ++c) {
    float occ = out(108 + c);
    occ_sum += occ;
    if (occ > 0) {
      ++occupied;
      CHECK(out(3 * c) == doctest::Approx(0.5).epsilon(1e-5));
      CHECK(out(3 * c + 1) == doctest::Approx(-0.2).epsilon(1e-5));
      CHECK(out(3 * c + 2) == doctest::Approx(0.1).epsilon(1e-5));
    } else {
      CHECK(out.segment(3 * c, 3).norm() == 0.f);
    }
  }
  CHECK(occupied >= 10);
  CHECK(occupied < 36);  // the arm leaves cells empty
  CHECK(occ_sum == doctest::Approx(0.5).epsilon(1e-4));  // occupancy_weight
}

TEST_CASE("points without a correspondence give no velocity but count for occupancy") {
  auto cloud = test::make_person({});
  for (size_t i = 0; i < cloud.size(); ++i) cloud.vx[i] = 1.f, cloud.defined[i] = 0;
  VoxelDescriptor d(grid(2, 2, 2));
  Eigen::VectorXf out;
  REQUIRE(d.compute(cloud, out));
  CHECK(out.head(24).norm() == 0.f);
  CHECK(out.tail(8).sum() == doctest::Approx(0.5).epsilon(1e-4));
}

TEST_CASE("too few points give no descriptor") {
  test::PersonPose pose;
  pose.points = 10;
  auto cloud = test::make_person(pose);
  VoxelDescriptor d(grid(2, 2, 2));
  Eigen::VectorXf out;
  CHECK_FALSE(d.compute(cloud, out));
  CHECK(out.norm() == 0.f);
  flow::FlowCloud empty;
  CHECK_FALSE(d.compute(empty, out));
}

TEST_CASE("a waving arm moves only the arm's cells") {
  test::PersonPose pose;
  pose.motion = test::Motion::wave;
  pose.phase = 0.1f;
  auto cloud = test::make_person(pose);
  VoxelDescriptor d(grid(3, 1, 4, Features::mean, Facing::cloud));
  Eigen::VectorXf out;
  REQUIRE(d.compute(cloud, out));
  // Lateral x: the right arm (u > 0) is in column 2; legs in the bottom row are still.
  float arm = 0, rest = 0;
  for (int iz = 0; iz < 4; ++iz)
    for (int ix = 0; ix < 3; ++ix) {
      float n = out.segment(3 * (iz * 3 + ix), 3).norm();
      (ix == 2 && iz >= 2 ? arm : rest) += n;
    }
  CHECK(arm > 0.5f);
  CHECK(rest < 0.2f * arm);
}

TEST_CASE("facing is estimated from the cloud and makes the descriptor view invariant") {
  VoxelDescriptor d(grid(3, 3, 4, Features::mean, Facing::cloud));
  Eigen::VectorXf ref, out;
  test::PersonPose pose;
  pose.motion = test::Motion::wave;
  pose.phase = 0.3f;
  pose.yaw = float(M_PI / 2);
  REQUIRE(d.compute(test::make_person(pose, 5), ref));
  CHECK(std::abs(std::remainder(d.facing_yaw() - pose.yaw, float(2 * M_PI))) < 0.2f);
  for (float yaw : {0.3f, 1.2f, 2.5f, -2.0f}) {
    pose.yaw = yaw;
    pose.position = {1.5f, -2.f};
    VoxelDescriptor d2(grid(3, 3, 4, Features::mean, Facing::cloud));
    REQUIRE(d2.compute(test::make_person(pose, 5), out));
    CHECK(std::abs(std::remainder(d2.facing_yaw() - yaw, float(2 * M_PI))) < 0.2f);
    CHECK((out - ref).norm() < 0.1f * ref.norm());
  }
  // Without facing the same motions give different descriptors.
  VoxelDescriptor fixed(grid(3, 3, 4, Features::mean, Facing::none));
  Eigen::VectorXf a, b;
  pose.yaw = float(M_PI / 2);
  fixed.compute(test::make_person(pose, 5), a);
  pose.yaw = 0.f;
  fixed.compute(test::make_person(pose, 5), b);
  CHECK((a - b).norm() > 0.3f * a.norm());
}

TEST_CASE("kinematic features: curl of a rotation and divergence of an expansion") {
  test::PersonPose pose;
  pose.solid = true;
  pose.points = 6000;
  pose.motion = test::Motion::rotate_body;  // omega = 2 rad/s about up: curl z = 4, div = 0
  VoxelDescriptor d(grid(1, 1, 2, Features::kinematic));
  Eigen::VectorXf out;
  REQUIRE(d.compute(test::make_person(pose), out));
  CHECK(out.size() == 2 * 15 + 2);
  for (int c = 0; c < 2; ++c) {
    const float* k = out.data() + 15 * c;
    CHECK(k[5] == doctest::Approx(0.0).epsilon(0.05).scale(1));   // mean divergence
    CHECK(k[14] == doctest::Approx(4.0).epsilon(0.05));             // mean curl z
    CHECK(k[12] <= k[14] + 1e-4f);                                  // min <= mean <= max
    CHECK(k[13] >= k[14] - 1e-4f);
    CHECK(std::abs(k[8]) < 0.1f);  // curl x
  }
  pose.motion = test::Motion::expand;  // v = 0.5 p: divergence 1.5, no curl
  REQUIRE(d.compute(test::make_person(pose), out));
  for (int c = 0; c < 2; ++c) {
    const float* k = out.data() + 15 * c;
    CHECK(k[5] == doctest::Approx(1.5).epsilon(0.05));
    CHECK(std::abs(k[14]) < 0.05f);
  }
}

TEST_CASE("median velocity ignores an outlier that moves the mean") {
  flow::FlowCloud f;
  recognition::SplitMix64 rng(3);
  for (int i = 0; i < 40; ++i) {
    f.points.push_back(float(rng.uniform()), float(rng.uniform()), float(rng.uniform()), 0, 0, 0);
    float v = i == 0 ? 100.f : 1.f;
    f.vx.push_back(v), f.vy.push_back(0), f.vz.push_back(0);
    f.pvx.push_back(0), f.pvy.push_back(0), f.pvz.push_back(0), f.norm.push_back(v), f.defined.push_back(1);
  }
  Eigen::VectorXf med, mean;
  VoxelDescriptor dm(grid(1, 1, 1, Features::median)), da(grid(1, 1, 1, Features::mean));
  REQUIRE(dm.compute(f, med));
  REQUIRE(da.compute(f, mean));
  CHECK(med(0) == doctest::Approx(1.0));
  CHECK(mean(0) == doctest::Approx((100.0 + 39.0) / 40.0).epsilon(1e-4));
}
