#pragma once
// Voxel-grid downsampling: one point per occupied voxel at the centroid of its points, with
// their mean colour, in O(n). The voxel of a point is found in a dense table (of the camera's view
// frustum for depth images, of the cloud's bounding box for clouds; cell_index.hpp) and, where
// that table would be too large, in a hash. Each voxel keeps the range of its source points (CSR layout), so
// that a person's full-resolution points can be found again from its voxels.
#include "actiond/core/frame.hpp"
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/cell_index.hpp"
#include "actiond/perception/cloud_builder.hpp"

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
  // The grid of filter(builder.build(frame), stride), computed straight from the depth image
  // (the detection path; the cloud need not be built): the same voxels in the same order, the
  // same sources (indices into the builder's cloud), centroids and colours. The cells come from
  // a dense table of the camera's view frustum (FrustumCells) instead of the hash, which is what
  // makes it fast; a frustum too large for the table (depth limits far beyond 8 m at 6 cm, tiny
  // leaves) uses the hash.
  // Throws InputError when the frame does not fit the builder's intrinsics.
  const VoxelGrid& filter(const Frame& frame, const CloudBuilder& builder, int stride = 1);
  const VoxelGrid& grid() const { return grid_; }
  double leaf() const { return leaf_; }
  // Room for inputs of up to `points` points whose cells' box has up to `box_cells` cells, so
  // that such calls allocate nothing (warm capacity, core/headroom.hpp).
  void reserve(size_t points, size_t box_cells);

 private:
  struct Key {
    int32_t ix, iy, iz, id;
    bool same_cell(const Key& o) const { return ix == o.ix && iy == o.iy && iz == o.iz; }
  };
  struct Sum {  // one voxel's running sums, half a cache line
    float x = 0, y = 0, z = 0;
    uint32_t r = 0, g = 0, b = 0, count = 0;
    uint32_t cell = 0;  // its FrustumCells or BoxCells cell, reset after the call
  };
  void start(size_t n);
  void reserve_sums(size_t n);
  bool key_of(const PointCloud& in, uint32_t i, Key& k) const;
  int32_t new_or_found(const Key& k);
  void accumulate(const PointCloud& in, uint32_t i, int32_t id);
  template <class CellId>
  void scan_depth(const Frame& frame, const CloudBuilder& builder, int stride, CellId&& cell_id);
  bool frustum_ready(const Frame& frame, const CloudBuilder& builder);
  bool filter_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n);
  bool measure_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n, bool widen);
  bool scan_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n);
  void filter_hash(const PointCloud& in, int stride, const uint32_t* subset, size_t n);
  void finish();

  double leaf_;
  float inv_leaf_;
  CellIndex cells_;
  FrustumCells frustum_;
  BoxCells box_;
  bool frustum_too_large_ = false;  // for frustum_.config()
  bool box_kept_ = false;           // box_ holds the widened box of the last organised cloud
  std::vector<Sum> sums_;
  std::vector<uint32_t> src_, voxel_of_;  // per point added: its index and its voxel
  std::vector<uint32_t> cursor_;          // finish(): per voxel, where its next source goes
  size_t used_ = 0;
  VoxelGrid grid_;
};

}  // namespace actiond::perception
