#pragma once
// Euclidean clustering of the voxels above the floor: connected components of the graph "closer
// than tolerance", found with a dense grid of tolerance-sized cells over the points' bounding box
// and union-find (PCL's EuclideanClusterExtraction, which the thesis' detector uses, does the
// same with a k-d tree). A cell whose points are already one component is joined to a neighbour
// cell by the first close pair, so a wall costs about one distance test per neighbouring cell.
#include "actiond/core/point_cloud.hpp"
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
  // params.min_height or above params.max_height are skipped. Clusters outside [min_points, max_points] are
  // dropped.
  const Clusters& cluster(const PointCloud& points);
  const Clusters& clusters() const { return clusters_; }

 private:
  uint32_t root(uint32_t i);
  void unite(uint32_t a, uint32_t b);
  bool join_within(uint32_t c);
  void join_cells(uint32_t a, uint32_t b, bool whole);

  ClusterParams params_;
  float tolerance_;
  std::vector<int32_t> grid_;  // dense cell -> rank among occupied_, -1 when empty
  std::vector<uint32_t> occupied_, kept_, cell_of_, cell_start_, count_, order_, parent_, label_, first_,
      comp_, cursor_;
  std::vector<float> px_, py_, pz_;  // kept points sorted by cell
  std::vector<char> whole_;          // the cell's points are one component
  Clusters clusters_;
};

}  // namespace actiond::perception
