#include "actiond/flow/color_point_grid.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace actiond::flow {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kNaNFeature[ColorPointGrid::kDim] = {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};

}  // namespace

void ColorPointGrid::build(const PointCloud& cloud, ColorSpace space, float color_weight) {
  const size_t n = cloud.size();
  reserve_headroom(slot_of_, n), reserve_headroom(cell_of_, n);
  slot_of_.assign(n, kNone);
  cell_of_.assign(n, kNone);
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  size_t valid = 0;
  for (size_t i = 0; i < n; ++i) {
    const float p[3] = {cloud.x[i], cloud.y[i], cloud.z[i]};
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    ++valid;
  }
  reserve_headroom(features_, valid * kDim), reserve_headroom(index_of_, valid);
  features_.resize(valid * kDim);
  index_of_.resize(valid);
  if (valid == 0) {
    for (auto& d : dims_) d = 0;
    start_.assign(1, 0);
    return;
  }
  used_cell_ = cell_;
  const auto cell_count = [&](float c) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor(double(hi[a] - lo[a]) / c) + 1;
    return cells;
  };
  while (cell_count(used_cell_) > double(kMaxCells)) used_cell_ *= 1.26f;  // 2^(1/3): half the cells
  const float inv = 1.f / used_cell_;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = lo[a];
    dims_[a] = int64_t(std::floor((hi[a] - lo[a]) * inv)) + 1;
  }
  // Counting sort of the points by cell: start_[c + 1] counts, then prefix sums.
  const size_t cells = size_t(dims_[0] * dims_[1] * dims_[2]);
  reserve_headroom(start_, cells + 1);  // the box, and so the cell count, changes every frame
  start_.assign(cells + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(cloud.x[i]) || !std::isfinite(cloud.y[i]) || !std::isfinite(cloud.z[i])) continue;
    const float p[3] = {cloud.x[i], cloud.y[i], cloud.z[i]};
    int64_t c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(int64_t((p[a] - origin_[a]) * inv), int64_t(0), dims_[a] - 1);
    cell_of_[i] = uint32_t((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
    ++start_[cell_of_[i] + 1];
  }
  for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  // Scatter, using start_[c] as cell c's write cursor; afterwards start_[c] is c's end, which
  // the shift by one turns back into the starts.
  for (size_t i = 0; i < n; ++i) {
    if (cell_of_[i] == kNone) continue;
    const uint32_t p = start_[cell_of_[i]]++;
    float* f = &features_[size_t(p) * kDim];
    f[0] = cloud.x[i], f[1] = cloud.y[i], f[2] = cloud.z[i];
    color_feature(cloud.r[i], cloud.g[i], cloud.b[i], space, f + 3);
    for (int d = 3; d < kDim; ++d) f[d] *= color_weight;
    index_of_[p] = uint32_t(i);
    slot_of_[i] = p;
  }
  for (size_t c = start_.size() - 1; c > 0; --c) start_[c] = start_[c - 1];
  start_[0] = 0;
}

void ColorPointGrid::reserve(size_t points, size_t cells) {
  slot_of_.reserve(points), cell_of_.reserve(points), index_of_.reserve(points);
  features_.reserve(points * kDim);
  start_.reserve(std::min(cells, kMaxCells) + 1);
}

const float* ColorPointGrid::feature(size_t i) const {
  return slot_of_[i] == kNone ? kNaNFeature : &features_[size_t(slot_of_[i]) * kDim];
}

int32_t ColorPointGrid::nearest(const float* q, float max_dist2, float* dist2) const {
  if (index_of_.empty() || !std::isfinite(q[0] + q[1] + q[2])) return -1;
  const float inv = 1.f / used_cell_;
  // In cell units: the query's cell (possibly outside the grid), its offset in that cell, and
  // its distance to the cell's nearest face.
  int64_t c[3];
  float off[3], face = 0.5f;
  for (int a = 0; a < 3; ++a) {
    const float f = std::clamp((q[a] - origin_[a]) * inv, -1e6f, 1e6f);
    c[a] = int64_t(std::floor(f));
    off[a] = f - float(c[a]);
    face = std::min({face, off[a], 1.f - off[a]});
  }
  face = std::max(face, 0.f);
  // Lower bound (cell units) of the distance along one axis from the query to the cells at
  // offset d: 0 for its own cell, else the gap to the near face.
  const auto gap = [](float o, int64_t d) { return d > 0 ? float(d) - o : d < 0 ? o - float(d + 1) : 0.f; };
  const float cell2 = used_cell_ * used_cell_;
  float best = max_dist2;
  uint32_t best_pos = kNone;
  // Past this ring every grid cell has been visited.
  int64_t last_ring = 0;
  for (int a = 0; a < 3; ++a) last_ring = std::max({last_ring, c[a], dims_[a] - 1 - c[a]});
  for (int64_t k = 0;; ++k) {
    // Ring k: the cells at Chebyshev distance exactly k from the query's cell, clipped to the grid.
    const int64_t x0 = std::max(-k, -c[0]), x1 = std::min(k, dims_[0] - 1 - c[0]);
    const int64_t y0 = std::max(-k, -c[1]), y1 = std::min(k, dims_[1] - 1 - c[1]);
    const int64_t z0 = std::max(-k, -c[2]), z1 = std::min(k, dims_[2] - 1 - c[2]);
    for (int64_t dx = x0; dx <= x1; ++dx) {
      const float gx = gap(off[0], dx);
      for (int64_t dy = y0; dy <= y1; ++dy) {
        const float gy = gap(off[1], dy), gxy = gx * gx + gy * gy;
        if (gxy * cell2 >= best) continue;
        const int64_t row = ((c[2] * dims_[1]) + c[1] + dy) * dims_[0] + c[0] + dx;  // cell (dx, dy, 0)
        const auto scan = [&](int64_t dz) {
          const float gz = gap(off[2], dz);
          if ((gxy + gz * gz) * cell2 >= best) return;
          const size_t cell = size_t(row + dz * dims_[1] * dims_[0]);
          for (uint32_t p = start_[cell], e = start_[cell + 1]; p < e; ++p) {
            // Branch-free over all six dimensions: an early exit on the spatial half was slower
            // (mispredicted branches) on person clouds.
            const float* f = &features_[size_t(p) * kDim];
            float d2 = 0;
            for (int d = 0; d < kDim; ++d) d2 += (q[d] - f[d]) * (q[d] - f[d]);
            if (d2 < best) best = d2, best_pos = p;
          }
        };
        if (std::abs(dx) == k || std::abs(dy) == k) {
          for (int64_t dz = z0; dz <= z1; ++dz) scan(dz);
        } else if (z0 <= z1) {  // inside the ring's x-y square: only its two z faces, if in the grid
          if (z0 == -k) scan(-k);
          if (z1 == k) scan(k);
        }
      }
    }
    // Every point outside rings 0..k is farther than (k + face) cells in space alone.
    const float reach = (float(k) + face) * used_cell_;
    if (reach * reach >= best || k >= last_ring) break;
  }
  if (best_pos == kNone) return -1;
  if (dist2) *dist2 = best;
  return int32_t(index_of_[best_pos]);
}

}  // namespace actiond::flow
