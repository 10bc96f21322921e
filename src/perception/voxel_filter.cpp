#include "actiond/perception/voxel_filter.hpp"

#include "actiond/core/error.hpp"

#include <cmath>

namespace actiond::perception {

VoxelFilter::VoxelFilter(double leaf) : leaf_(leaf), inv_leaf_(float(1.0 / leaf)) {
  if (!(leaf > 0)) throw InputError("VoxelFilter: leaf size must be > 0");
  grid_.leaf = leaf;
}

inline void VoxelFilter::add(const PointCloud& in, uint32_t i) {
  const float x = in.x[i], y = in.y[i], z = in.z[i];
  if (!std::isfinite(z) || !std::isfinite(x) || !std::isfinite(y)) return;
  const int32_t ix = int32_t(std::floor(x * inv_leaf_)), iy = int32_t(std::floor(y * inv_leaf_)),
                iz = int32_t(std::floor(z * inv_leaf_));
  int32_t id;
  if (last_id_ >= 0 && ix == last_ix_ && iy == last_iy_ && iz == last_iz_) {
    id = last_id_;  // neighbouring pixels mostly fall into the same voxel: skip the hash
  } else {
    id = cells_.insert(ix, iy, iz);
    last_ix_ = ix, last_iy_ = iy, last_iz_ = iz, last_id_ = id;
    if (size_t(id) == count_.size()) {
      count_.push_back(0);
      sx_.push_back(0), sy_.push_back(0), sz_.push_back(0);
      sr_.push_back(0), sg_.push_back(0), sb_.push_back(0);
    }
  }
  src_.push_back(i);
  voxel_of_.push_back(uint32_t(id));
  ++count_[id];
  sx_[id] += x, sy_[id] += y, sz_[id] += z;
  sr_[id] += in.r[i], sg_[id] += in.g[i], sb_[id] += in.b[i];
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, int stride) {
  stride = std::max(1, stride);
  const bool strided = in.organised() && stride > 1;
  const size_t n =
      strided ? size_t((in.width + stride - 1) / stride) * ((in.height + stride - 1) / stride) : in.size();
  cells_.reset(n / 2 + 16);
  src_.clear(), voxel_of_.clear(), count_.clear();
  sx_.clear(), sy_.clear(), sz_.clear(), sr_.clear(), sg_.clear(), sb_.clear();
  last_id_ = -1;
  if (strided) {
    for (int r = 0; r < in.height; r += stride)
      for (int c = 0; c < in.width; c += stride) add(in, uint32_t(in.index(r, c)));
  } else {
    for (uint32_t i = 0; i < in.size(); ++i) add(in, i);
  }
  finish(in);
  return grid_;
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, std::span<const uint32_t> subset) {
  cells_.reset(subset.size() / 2 + 16);
  src_.clear(), voxel_of_.clear(), count_.clear();
  sx_.clear(), sy_.clear(), sz_.clear(), sr_.clear(), sg_.clear(), sb_.clear();
  last_id_ = -1;
  for (uint32_t i : subset) add(in, i);
  finish(in);
  return grid_;
}

void VoxelFilter::finish(const PointCloud&) {
  const size_t nv = count_.size();
  grid_.cloud.resize(nv);
  grid_.cloud.width = int(nv), grid_.cloud.height = 1;
  grid_.offsets.resize(nv + 1);
  grid_.offsets[0] = 0;
  for (size_t v = 0; v < nv; ++v) {
    const uint32_t c = count_[v];
    const float inv = 1.0f / float(c);
    grid_.cloud.set(v, sx_[v] * inv, sy_[v] * inv, sz_[v] * inv, uint8_t(sr_[v] / c), uint8_t(sg_[v] / c),
                    uint8_t(sb_[v] / c));
    grid_.offsets[v + 1] = grid_.offsets[v] + c;
  }
  // Counting sort of the sources by voxel (count_ becomes the write cursor).
  grid_.indices.resize(src_.size());
  for (size_t v = 0; v < nv; ++v) count_[v] = grid_.offsets[v];
  for (size_t k = 0; k < src_.size(); ++k) grid_.indices[count_[voxel_of_[k]]++] = src_[k];
}

}  // namespace actiond::perception
