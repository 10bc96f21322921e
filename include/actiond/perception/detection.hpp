#pragma once
// One detected person in one frame (the cluster the thesis' recogniser takes as raw data, thesis
// 3.1), in the ground frame.
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/color_histogram.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace actiond::perception {

struct Detection {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // ground frame, metres (mean of the voxels)
  Eigen::AlignedBox3f box;                             // ground frame, axis-aligned
  float height = 0;                                    // top of the head above the floor (metres)
  Eigen::Vector2f head = Eigen::Vector2f::Zero();      // floor position of the head (highest point)
  float confidence = 0;      // 0..1: the fraction of the height covered by points (DetectorParams)
  int voxels = 0;            // detection voxels
  bool truncated = false;    // cut by the top of the image: height is the visible top, not the head
  ColorHistogram histogram;  // appearance (normalised)
  // The person's points at flow resolution (VoxelParams::flow_leaf), ground frame, unorganised.
  PointCloud cloud;
  // The person's points of the organised cloud (row * cloud width + col; the pixels of the
  // depth image when the cloud covers the whole image at stride 1).
  std::vector<uint32_t> pixels;
  int image_box[4] = {0, 0, 0, 0};  // col0, row0, col1, row1 (inclusive) in the cloud
};

}  // namespace actiond::perception
