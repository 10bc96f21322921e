#include "actiond/perception/voxel_filter.hpp"

#include "actiond/core/error.hpp"

#include <cmath>

namespace actiond::perception {

VoxelFilter::VoxelFilter(double leaf) : leaf_(leaf), inv_leaf_(float(1.0 / leaf)) {
  if (!(leaf > 0)) throw InputError("VoxelFilter: leaf size must be > 0");
  grid_.leaf = leaf;
}

void VoxelFilter::start(size_t n) {
  cells_.reset(n / 4 + 16);
  sums_.clear();
  src_.resize(n), voxel_of_.resize(n);
  used_ = 0;
}

inline int32_t VoxelFilter::new_or_found(const Key& k) {
  const int32_t id = cells_.insert(k.ix, k.iy, k.iz);
  if (size_t(id) == sums_.size()) sums_.emplace_back();
  return id;
}

inline void VoxelFilter::accumulate(const PointCloud& in, uint32_t i, int32_t id) {
  src_[used_] = i, voxel_of_[used_++] = uint32_t(id);
  Sum& s = sums_[size_t(id)];
  s.x += in.x[i], s.y += in.y[i], s.z += in.z[i];
  s.r += in.r[i], s.g += in.g[i], s.b += in.b[i];
  ++s.count;
}

// The voxel of point i, or false when the point is invalid.
inline bool VoxelFilter::key_of(const PointCloud& in, uint32_t i, Key& k) const {
  const float x = in.x[i], y = in.y[i], z = in.z[i];
  if (!std::isfinite(z) || !std::isfinite(x) || !std::isfinite(y)) return false;
  k = {int32_t(std::floor(x * inv_leaf_)), int32_t(std::floor(y * inv_leaf_)), int32_t(std::floor(z * inv_leaf_)),
       -1};
  return true;
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, int stride) {
  stride = std::max(1, stride);
  if (!in.organised()) {
    start(in.size());
    Key last{0, 0, 0, -1}, k;
    for (uint32_t i = 0; i < in.size(); ++i)
      if (key_of(in, i, k)) add(in, i, k, last);
    finish();
    return grid_;
  }
  // Image order: a pixel's voxel is most often its left or its upper neighbour's (a 6 cm voxel
  // spans several pixels up to ~8 m), so both are tried before the hash.
  const int cols = (in.width + stride - 1) / stride, rows = (in.height + stride - 1) / stride;
  start(size_t(cols) * size_t(rows));
  above_.assign(size_t(cols), Key{0, 0, 0, -1});
  Key k;
  for (int r = 0; r < in.height; r += stride) {
    Key left{0, 0, 0, -1};
    for (int c = 0, col = 0; c < in.width; c += stride, ++col) {
      const uint32_t i = uint32_t(in.index(r, c));
      Key& up = above_[size_t(col)];
      if (!key_of(in, i, k)) {
        left.id = up.id = -1;
        continue;
      }
      k.id = left.id >= 0 && left.same_cell(k) ? left.id
             : up.id >= 0 && up.same_cell(k)   ? up.id
                                               : new_or_found(k);
      left = up = k;
      accumulate(in, i, k.id);
    }
  }
  finish();
  return grid_;
}

inline void VoxelFilter::add(const PointCloud& in, uint32_t i, Key k, Key& last) {
  // Neighbouring points mostly fall into the same voxel: skip the hash.
  k.id = last.id >= 0 && last.same_cell(k) ? last.id : new_or_found(k);
  last = k;
  accumulate(in, i, k.id);
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, std::span<const uint32_t> subset) {
  start(subset.size());
  Key last{0, 0, 0, -1}, k;
  for (uint32_t i : subset)
    if (key_of(in, i, k)) add(in, i, k, last);
  finish();
  return grid_;
}

void VoxelFilter::finish() {
  const size_t nv = sums_.size();
  grid_.cloud.resize(nv);
  grid_.cloud.width = int(nv), grid_.cloud.height = 1;
  grid_.offsets.resize(nv + 1);
  grid_.offsets[0] = 0;
  for (size_t v = 0; v < nv; ++v) {
    const Sum& s = sums_[v];
    const float inv = 1.0f / float(s.count);
    grid_.cloud.set(v, s.x * inv, s.y * inv, s.z * inv, uint8_t(s.r / s.count), uint8_t(s.g / s.count),
                    uint8_t(s.b / s.count));
    grid_.offsets[v + 1] = grid_.offsets[v] + s.count;
  }
  // Counting sort of the sources by voxel (the counts become the write cursors).
  grid_.indices.resize(used_);
  for (size_t v = 0; v < nv; ++v) sums_[v].count = grid_.offsets[v];
  for (size_t k = 0; k < used_; ++k) grid_.indices[sums_[voxel_of_[k]].count++] = src_[k];
}

}  // namespace actiond::perception
