#pragma once
// Euclidean clustering of the voxels above the floor: connected components of the graph "closer
// than tolerance", found with a hash grid of tolerance-sized cells and union-find (PCL's
// EuclideanClusterExtraction, which the thesis' detector uses, does the same with a k-d tree).
#include "actiond/core/point_cloud.hpp"
#include "actiond/perception/cell_index.hpp"
#include "actiond/perception/params.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace actiond::perception {

// Clusters as lists of point indices: cluster c is members[offsets[c] .. offsets[c + 1]).
struct Clusters {
  std::vector<uint32_t> offsets{0};
  std::vector<uint32_t> members;
  size_t size() const { return offsets.size() - 1; }
  std::span<const uint32_t> operator[](size_t c) const {
    return {members.data() + offsets[c], members.data() + offsets[c + 1]};
  }
};

class Clusterer {
 public:
  // `leaf`: the voxel edge of the points (the tolerance is params.tolerance_leaves * leaf).
  Clusterer(const ClusterParams& params, double leaf);

  // `points` in the ground frame (z = height above the floor); points at or below
  // params.min_height are skipped. Clusters outside [min_points, max_points] are dropped.
  const Clusters& cluster(const PointCloud& points);
  const Clusters& clusters() const { return clusters_; }

 private:
  uint32_t root(uint32_t i);

  ClusterParams params_;
  float tolerance_;
  CellIndex cells_;
  std::vector<uint32_t> kept_, cell_of_, cell_start_, cell_points_, parent_, count_, label_;
  Clusters clusters_;
};

}  // namespace actiond::perception
