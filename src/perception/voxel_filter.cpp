#include "actiond/perception/voxel_filter.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::perception {

namespace {
// Largest frustum table of the depth path (cells of 4 bytes): 16 MB. VGA, 6 cm, 0.3-8 m takes
// about 1 M cells; depth limits of 20 m would take 15 M, and get the hash instead.
constexpr size_t kMaxFrustumCells = size_t(1) << 22;
}  // namespace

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
  k = {floor_to_int(x * inv_leaf_), floor_to_int(y * inv_leaf_), floor_to_int(z * inv_leaf_), -1};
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

// The depth path: every stride-th point of the builder's cloud, unprojected as build() does it
// (so the sums match the cloud path's to the bit), its voxel id from `cell_id(raw, x, y, z)`.
template <class CellId>
void VoxelFilter::scan_depth(const Frame& frame, const CloudBuilder& builder, int stride, CellId&& cell_id) {
  const DepthImage& depth = frame.depth;
  const CloudBuilder::RawRange raw = builder.raw_range(depth.unit_m);
  const float unit = depth.unit_m;
  const std::span<const float> ray_x = builder.ray_x(), ray_y = builder.ray_y();
  const int cols = int(ray_x.size()), rows = int(ray_y.size()), step = builder.stride();
  const bool has_color = !frame.color.empty();
  start(size_t((cols + stride - 1) / stride) * size_t((rows + stride - 1) / stride));
  for (int r = 0; r < rows; r += stride) {
    const size_t row = size_t(builder.first_row() + r * step) * size_t(depth.width);
    const uint16_t* drow = depth.data.data() + row;
    const uint8_t* crow = has_color ? frame.color.data.data() + row * 3 : nullptr;
    const float ry = ray_y[size_t(r)];
    for (int c = 0; c < cols; c += stride) {
      const int u = builder.first_col() + c * step;
      const uint32_t d = drow[u];
      if (d < raw.min || d > raw.max) continue;
      const float z = float(d) * unit, x = ray_x[size_t(c)] * z, y = ry * z;
      const int32_t id = cell_id(d, x, y, z);
      src_[used_] = uint32_t(r * cols + c), voxel_of_[used_++] = uint32_t(id);
      Sum& s = sums_[size_t(id)];
      s.x += x, s.y += y, s.z += z;
      if (crow) {
        const uint8_t* p = crow + u * 3;
        s.r += p[0], s.g += p[1], s.b += p[2];
      } else {
        s.r += 128, s.g += 128, s.b += 128;
      }
      ++s.count;
    }
  }
}

// Sizes the frustum table for this builder and depth unit, once; false when it would be too large.
bool VoxelFilter::frustum_ready(const Frame& frame, const CloudBuilder& builder) {
  const CloudBuilder::RawRange raw = builder.raw_range(frame.depth.unit_m);
  const auto [rx_lo, rx_hi] = std::minmax_element(builder.ray_x().begin(), builder.ray_x().end());
  const auto [ry_lo, ry_hi] = std::minmax_element(builder.ray_y().begin(), builder.ray_y().end());
  const FrustumCells::Config c{inv_leaf_,          *rx_lo,  *rx_hi, *ry_lo, *ry_hi,
                               frame.depth.unit_m, raw.min, raw.max};
  if (c == frustum_.config() && (frustum_too_large_ || !frustum_.empty())) return !frustum_too_large_;
  frustum_too_large_ = !frustum_.configure(c, kMaxFrustumCells);
  return !frustum_too_large_;
}

const VoxelGrid& VoxelFilter::filter(const Frame& frame, const CloudBuilder& builder, int stride) {
  builder.check(frame);
  stride = std::max(1, stride);
  if (frustum_ready(frame, builder)) {
    scan_depth(frame, builder, stride, [&](uint32_t raw, float x, float y, float) {
      const uint32_t cell = frustum_.cell(raw, x, y);
      int32_t& id = frustum_.id(cell);
      if (id < 0) {
        id = int32_t(sums_.size());
        sums_.emplace_back().cell = cell;
      }
      return id;
    });
    for (const Sum& s : sums_) frustum_.id(s.cell) = -1;  // empty again for the next frame
  } else {
    scan_depth(frame, builder, stride, [&](uint32_t, float x, float y, float z) {
      return new_or_found(
          {floor_to_int(x * inv_leaf_), floor_to_int(y * inv_leaf_), floor_to_int(z * inv_leaf_), -1});
    });
  }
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
