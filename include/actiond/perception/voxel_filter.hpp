#pragma once
// Hash-grid voxel downsampling: one point per occupied voxel at the centroid of its points, with
// their mean colour, in O(n). Each voxel keeps the range of its source points (CSR layout), so
// that a person's full-resolution points can be found again from its voxels.
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/cell_index.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace actiond::perception {

struct VoxelGrid {
  PointCloud cloud;  // unorganised: one point per voxel
  // Sources of voxel v: indices[offsets[v] .. offsets[v + 1]) into the filtered cloud.
  std::vector<uint32_t> offsets;
  std::vector<uint32_t> indices;
  double leaf = 0;

  size_t size() const { return cloud.size(); }
  std::span<const uint32_t> sources(size_t v) const {
    return {indices.data() + offsets[v], indices.data() + offsets[v + 1]};
  }
};

class VoxelFilter {
 public:
  explicit VoxelFilter(double leaf);

  // All valid points; of an organised cloud only every `stride`-th row and column.
  const VoxelGrid& filter(const PointCloud& in, int stride = 1);
  // Only the listed points of `in`.
  const VoxelGrid& filter(const PointCloud& in, std::span<const uint32_t> subset);
  const VoxelGrid& grid() const { return grid_; }
  double leaf() const { return leaf_; }

 private:
  void add(const PointCloud& in, uint32_t i);
  void finish(const PointCloud& in);

  double leaf_;
  float inv_leaf_;
  CellIndex cells_;
  std::vector<uint32_t> src_, voxel_of_, count_;
  std::vector<float> sx_, sy_, sz_;
  std::vector<uint32_t> sr_, sg_, sb_;
  int32_t last_ix_ = 0, last_iy_ = 0, last_iz_ = 0, last_id_ = -1;  // scan-order locality
  VoxelGrid grid_;
};

}  // namespace actiond::perception
