#pragma once
// The same 6-D nearest-neighbour search as ColorPointTree (x, y, z and the weighted colour,
// thesis 5.3.1), on a dense 3-D grid of small cells over the cloud's bounding box instead of a
// k-d tree. Exact: cells are visited in rings of growing Chebyshev distance around the query's
// cell, and the search stops once every unvisited point is farther in space alone than the best
// 6-D distance found (a 6-D distance is never below its 3-D part). A person cloud is a surface
// sampled every 1-3 cm: a query looks at the 27 cells around it and some tens of points, where
// the tree descends and backtracks through 6-D boxes that colour noise keeps wide.
// Rebuilt per frame on reused storage (a counting sort, no hashing): no allocation once the
// buffers have grown.
#include "actiond/core/point_cloud.hpp"
#include "actiond/flow/color_feature.hpp"

#include <cstdint>
#include <vector>

namespace actiond::flow {

class ColorPointGrid {
 public:
  static constexpr int kDim = 6;
  // The grid never has more cells than this (a stray far point would otherwise blow the box
  // up): the cell grows instead, which costs speed, never exactness. 2^18 cells = 1 MB.
  static constexpr size_t kMaxCells = size_t(1) << 18;

  // `cell` (metres, > 0): 2-3 times the point spacing of the clouds (see MatchParams::grid_cell).
  explicit ColorPointGrid(float cell = 0.03f) : cell_(cell) {}
  void set_cell(float cell) { cell_ = cell; }

  // Builds the 6-D points (in cell order) and the cell table. NaN points are not indexed.
  void build(const PointCloud& cloud, ColorSpace space, float color_weight);
  // Room for clouds of up to `points` points and boxes of up to `cells` cells.
  void reserve(size_t points, size_t cells);
  size_t cells() const { return start_.empty() ? 0 : start_.size() - 1; }  // of the last build

  size_t size() const { return slot_of_.size(); }
  // The cloud indices of the valid points, grouped by cell (a good order for queries).
  const std::vector<uint32_t>& order() const { return index_of_; }
  // The 6-D point of cloud point i (all NaN for a NaN point).
  const float* feature(size_t i) const;
  // The nearest indexed point to the 6-D query within sqrt(max_dist2) (6-D metric), or -1.
  int32_t nearest(const float* query, float max_dist2, float* dist2 = nullptr) const;

 private:
  static constexpr uint32_t kNone = ~uint32_t(0);
  float cell_;             // configured cell, metres
  float used_cell_ = 1.f;  // this build's cell (>= cell_, see kMaxCells)
  float origin_[3] = {0, 0, 0};
  int64_t dims_[3] = {0, 0, 0};
  std::vector<uint32_t> start_;     // per cell (x fastest, then y, then z) + 1: range in features_
  std::vector<uint32_t> cell_of_;   // per cloud point: its cell (kNone: NaN point), build scratch
  std::vector<float> features_;     // kDim per valid point, grouped by cell
  std::vector<uint32_t> index_of_;  // position in features_ -> cloud index
  std::vector<uint32_t> slot_of_;   // cloud index -> position in features_ (kNone: NaN point)
};

}  // namespace actiond::flow
