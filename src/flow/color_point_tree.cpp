#include "actiond/flow/color_point_tree.hpp"

#include <cmath>
#include <limits>

namespace actiond::flow {

namespace {
// nanoflann result set for k = 1 with an initial search radius: branches further than the best so
// far (or than the radius) are never visited.
struct NearestWithin {
  float best;
  uint32_t index = std::numeric_limits<uint32_t>::max();
  explicit NearestWithin(float radius2) : best(radius2) {}
  float worstDist() const { return best; }
  bool full() const { return true; }
  bool addPoint(float dist, uint32_t i) {
    if (dist < best) best = dist, index = i;
    return true;
  }
};
}  // namespace

ColorPointTree::ColorPointTree()
    : tree_(std::make_unique<Tree>(kDim, adaptor_,
                                   nanoflann::KDTreeSingleIndexAdaptorParams(
                                       16, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex))) {}

ColorPointTree::~ColorPointTree() = default;

void ColorPointTree::build(const PointCloud& cloud, ColorSpace space, float color_weight) {
  n_ = cloud.size();
  features_.resize(n_ * kDim);
  indexed_.clear();
  for (size_t i = 0; i < n_; ++i) {
    float* f = &features_[i * kDim];
    f[0] = cloud.x[i], f[1] = cloud.y[i], f[2] = cloud.z[i];
    color_feature(cloud.r[i], cloud.g[i], cloud.b[i], space, f + 3);
    for (int d = 3; d < kDim; ++d) f[d] *= color_weight;
    if (std::isfinite(f[0]) && std::isfinite(f[1]) && std::isfinite(f[2])) indexed_.push_back(uint32_t(i));
  }
  tree_->buildIndex();
}

int32_t ColorPointTree::nearest(const float* query, float max_dist2, float* dist2) const {
  if (indexed_.empty()) return -1;
  NearestWithin result(max_dist2);
  tree_->findNeighbors(result, query, nanoflann::SearchParams(32, 0.f, false));
  if (result.index == std::numeric_limits<uint32_t>::max()) return -1;
  if (dist2) *dist2 = result.best;
  return int32_t(indexed_[result.index]);
}

}  // namespace actiond::flow
