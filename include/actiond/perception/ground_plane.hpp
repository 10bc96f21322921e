#pragma once
// The floor: RANSAC over the detection voxels, then least squares on the inliers; kept from frame
// to frame, refined while enough inliers agree, searched again now and then. Gives the ground
// frame in which people are detected and tracked (PCL people, which the thesis' tracker uses,
// needs the same plane; it takes it from the user's clicks, we find it).
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/params.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <random>
#include <vector>

namespace actiond::perception {

// n . p + d = 0 in the camera frame; n is the unit up normal, so n . p + d is the height of p
// above the floor and d the camera's height.
struct Plane {
  Eigen::Vector3f normal{0, -1, 0};
  float d = 0;
  float height(const Eigen::Vector3f& p) const { return normal.dot(p) + d; }
};

// A rigid transform camera -> ground: z up (metres above the floor), x the camera's right
// projected on the floor, y forward; the origin is the camera's foot on the floor.
struct GroundFrame {
  Eigen::Isometry3f camera_to_ground = Eigen::Isometry3f::Identity();
  bool from_plane = false;  // false: the image-up fallback (heights are guesses)
  Eigen::Vector3f up_camera() const { return camera_to_ground.linear().row(2).transpose(); }
  float camera_height() const { return camera_to_ground.translation().z(); }
};

GroundFrame ground_frame_from_plane(const Plane& plane);
// Fallback when no floor is in view: up = the camera's image up (-y), the camera at
// `camera_height` metres (0 = heights relative to the camera).
GroundFrame image_up_frame(float camera_height = 0.0f);
// The plane a camera at `height` metres tilted down by `tilt_deg` sees.
Plane plane_from_mounting(double height, double tilt_deg);
// Least-squares plane through the points (normal oriented towards `up`); false if degenerate.
bool fit_plane(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& up, Plane& out);

class GroundPlane {
 public:
  enum class Source : uint8_t { None, Seed, Ransac, Refined };

  explicit GroundPlane(const GroundParams& params = {}, uint32_t seed = 1);

  // One frame's points in the camera frame (the detection voxels). Returns found().
  bool update(const PointCloud& points);
  bool found() const { return source_ != Source::None; }
  // Where this frame's plane came from: None (no floor: use image_up_frame), Seed (the mounting
  // in config, no floor seen), Ransac (searched this frame), Refined (kept and refined).
  Source source() const { return source_; }
  const Plane& plane() const { return plane_; }
  GroundFrame frame() const { return found() ? ground_frame_from_plane(plane_) : image_up_frame(); }
  int inliers() const { return inliers_; }
  void reset();

 private:
  bool plausible(const Plane& p) const;
  bool ransac(const PointCloud& points, size_t valid, Plane& best, int& best_inliers);
  int gather_inliers(const PointCloud& points, const Plane& p, float dist);

  GroundParams params_;
  Eigen::Vector3f expected_up_;
  float cos_max_angle_;
  bool seeded_;
  Plane seed_;
  Plane plane_;
  Source source_ = Source::None;
  bool estimated_ = false;  // plane_ comes from data (not only the seed)
  int inliers_ = 0;
  int frames_since_search_ = 0;
  std::mt19937 rng_;
  std::vector<float> sample_x_, sample_y_, sample_z_;  // RANSAC's subsample of the points
  std::vector<Eigen::Vector3f> inlier_points_;
};

}  // namespace actiond::perception
