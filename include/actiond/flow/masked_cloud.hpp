#pragma once
// A person cloud straight from a depth image and a person mask (camera frame, metres), voxel
// filtered by centroid: the path of the evaluation tools and `--masks` views, which compare with
// per-pixel truth and so need to know which pixels went into which point. The daemon's person
// clouds come from perception (CloudBuilder, ground frame); this is not a replacement for it.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/image.hpp"
#include "actiond/core/point_cloud.hpp"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace actiond::flow {

class MaskedCloudBuilder {
 public:
  // Unprojects the pixels with mask[pixel] != 0 and a valid depth within [min_z, max_z],
  // averages them per voxel of `leaf` metres (leaf <= 0: one point per pixel) and writes the
  // unorganised cloud (camera frame, colour averaged) to `out`. `color` may be empty (grey 128).
  void build(const DepthImage& depth, const ColorImage& color, const CameraIntrinsics& intrinsics,
             const uint8_t* mask, float leaf, PointCloud& out, float min_z = 0.2f, float max_z = 8.f);
  // For each output point, the pixels that went into it: pixels()[offsets()[i] .. offsets()[i+1]).
  const std::vector<uint32_t>& offsets() const { return offsets_; }
  const std::vector<uint32_t>& pixels() const { return pixels_; }

 private:
  std::vector<std::pair<uint64_t, uint32_t>> keyed_;  // (voxel key, pixel)
  std::vector<uint32_t> offsets_, pixels_;
};

// Camera frame (x right, y down, z forward) to the "image up" frame used when no ground plane is
// known: X = x, Y = z (forward), Z = -y (up). Right-handed, z up like the ground frame.
void camera_to_up_frame(PointCloud& cloud);
inline Eigen::Vector3f up_to_camera(const Eigen::Vector3f& p) { return {p.x(), -p.z(), p.y()}; }

}  // namespace actiond::flow
