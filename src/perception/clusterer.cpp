#include "actiond/perception/clusterer.hpp"

#include <cmath>

namespace actiond::perception {

Clusterer::Clusterer(const ClusterParams& params, double leaf)
    : params_(params), tolerance_(float(params.tolerance_leaves * leaf)) {}

uint32_t Clusterer::root(uint32_t i) {
  while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];  // path halving
  return i;
}

const Clusters& Clusterer::cluster(const PointCloud& points) {
  // Points above the floor, bucketed into cells of the tolerance's size: every neighbour of a
  // point is then in its own cell or one of the 26 around it.
  kept_.clear();
  const float zmin = float(params_.min_height);
  for (uint32_t i = 0; i < points.size(); ++i)
    if (points.z[i] > zmin && std::isfinite(points.x[i])) kept_.push_back(i);
  const size_t n = kept_.size();
  const float inv = 1.0f / tolerance_;
  cells_.reset(n);
  cell_of_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = kept_[k];
    cell_of_[k] =
        uint32_t(cells_.insert(int32_t(std::floor(points.x[i] * inv)), int32_t(std::floor(points.y[i] * inv)),
                               int32_t(std::floor(points.z[i] * inv))));
  }
  const size_t nc = cells_.size();
  cell_start_.assign(nc + 1, 0);
  for (size_t k = 0; k < n; ++k) ++cell_start_[cell_of_[k] + 1];
  for (size_t c = 0; c < nc; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_points_.resize(n);
  count_.assign(cell_start_.begin(), cell_start_.end() - 1);  // write cursors
  for (size_t k = 0; k < n; ++k) cell_points_[count_[cell_of_[k]]++] = uint32_t(k);

  parent_.resize(n);
  for (size_t k = 0; k < n; ++k) parent_[k] = uint32_t(k);
  const float tol2 = tolerance_ * tolerance_;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = kept_[k];
    const float x = points.x[i], y = points.y[i], z = points.z[i];
    const int32_t cx = int32_t(std::floor(x * inv)), cy = int32_t(std::floor(y * inv)),
                  cz = int32_t(std::floor(z * inv));
    // Own cell (pairs with later points) and the 13 "forward" neighbour cells (all points):
    // every pair of neighbouring points is looked at exactly once.
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = dz ? -1 : 0; dy <= 1; ++dy)
        for (int dx = (dz || dy) ? -1 : 0; dx <= 1; ++dx) {
          const bool own = dx == 0 && dy == 0 && dz == 0;
          const int32_t c = own ? int32_t(cell_of_[k]) : cells_.find(cx + dx, cy + dy, cz + dz);
          if (c < 0) continue;
          for (uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
            const uint32_t m = cell_points_[s];
            if (own && m <= k) continue;
            const uint32_t j = kept_[m];
            const float ex = points.x[j] - x, ey = points.y[j] - y, ez = points.z[j] - z;
            if (ex * ex + ey * ey + ez * ez > tol2) continue;
            const uint32_t a = root(uint32_t(k)), b = root(m);
            if (a != b) parent_[a < b ? b : a] = a < b ? a : b;
          }
        }
  }

  // Components with their sizes; keep those within the limits, in order of first point.
  count_.assign(n, 0);
  for (size_t k = 0; k < n; ++k) ++count_[root(uint32_t(k))];
  label_.assign(n, UINT32_MAX);
  clusters_.offsets.assign(1, 0);
  uint32_t next = 0;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t r = root(uint32_t(k));
    if (r == k && count_[r] >= uint32_t(params_.min_points) && count_[r] <= uint32_t(params_.max_points)) {
      label_[r] = next++;
      clusters_.offsets.push_back(clusters_.offsets.back() + count_[r]);
    }
  }
  clusters_.members.resize(clusters_.offsets.back());
  std::vector<uint32_t>& cursor = cell_start_;  // reuse as write cursors
  cursor.assign(clusters_.offsets.begin(), clusters_.offsets.end());
  for (size_t k = 0; k < n; ++k) {
    const uint32_t l = label_[root(uint32_t(k))];
    if (l != UINT32_MAX) clusters_.members[cursor[l]++] = kept_[k];
  }
  return clusters_;
}

}  // namespace actiond::perception
