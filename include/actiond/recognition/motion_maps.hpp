#pragma once
// Per-frame depth motion maps (Yang, Zhang and Tian 2012, "Recognizing actions using depth motion
// maps-based histograms of oriented gradients"; Chen, Liu and Kehtarnavaz 2013), computed from
// the person's point cloud so that the daemon can use them on its rolling window.
//
// Each frame the cloud is projected onto three planes of a person-centred box: front (lateral x
// up, nx x nz cells), side (depth x up, ny x nz) and top (lateral x depth, nx x ny). A cell holds
// a z-buffer value in [0, 1]: how far the nearest point along the projection ray is from the far
// side of the box (front: towards the camera; side: towards +x; top: upwards); 0 = empty. This
// is the coarse version of the papers' projected depth maps. The frame descriptor is
// |map_t - map_{t-1}| for the three maps (0 below motion_threshold; the per-frame term of the DMM; summed over a window by
// the temporal pyramid, see temporal_pyramid.hpp, it is the DMM of that window), followed, with
// occupancy on, by the maps themselves x occupancy_weight (the posture, which the DMM lacks).
//
// The box: axes are the voxel descriptor's (ground axes, or turned to the facing when facing =
// "cloud"); centred on the per-axis median of the points (the torso holds most points, so an
// arm stretched out does not move the box as it moves the centroid); metric half extents
// kHalfWidth x kHalfDepth x kHalfHeight, so that a moving arm is not rescaled away. Points outside
// fall into the border cells. The first frame of a track has no previous maps: zero motion.
#include "actiond/flow/flow_cloud.hpp"
#include "actiond/recognition/params.hpp"

#include <Eigen/Core>

#include <vector>

namespace actiond::recognition {

class MotionMapDescriptor {
 public:
  // Half extents of the box (m): an adult with the arms up or out fits (1.2 m around the median,
  // which is near the hips, spans the feet to above the raised hands).
  static constexpr float kHalfWidth = 0.9f, kHalfDepth = 0.6f, kHalfHeight = 1.2f;

  explicit MotionMapDescriptor(const DescriptorParams& params);

  int map_cells() const { return nx_ * nz_ + ny_ * nz_ + nx_ * ny_; }
  int size() const { return map_cells() * (occupancy_ ? 2 : 1); }

  // `fwd`: the unit forward axis in the ground plane (x lateral = forward x up). Writes size()
  // values; false (zeros) when fewer than min_points valid points.
  bool compute(const flow::FlowCloud& cloud, const Eigen::Vector2f& fwd, float* out);
  void reset() { have_prev_ = false; }
  // Room for clouds of `points` points and for the maps, so that a track state made before its
  // person appears allocates nothing on its first frames (issue #9; VoxelDescriptor::reserve).
  void reserve(size_t points);

 private:
  int nx_, ny_, nz_, min_points_;
  bool occupancy_;
  float occupancy_weight_;
  float motion_threshold_;  // smaller differences are sensor noise, as in Yang et al.'s thresholded DMM
  bool have_prev_ = false;
  std::vector<float> maps_, prev_;   // front | side | top
  std::vector<float> x_, y_, z_;     // valid points in the box frame
  std::vector<float> scratch_;
};

}  // namespace actiond::recognition
