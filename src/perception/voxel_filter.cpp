#include "actiond/perception/voxel_filter.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::perception {

namespace {
// Largest frustum table of the depth path (cells of 4 bytes): 16 MB. VGA, 6 cm, 0.3-8 m takes
// about 1 M cells; depth limits of 20 m would take 15 M, and get the hash instead.
constexpr size_t kMaxFrustumCells = size_t(1) << 22;
// Largest box table of the cloud paths (16 MB): a room seen by a VGA camera at 6 cm takes ~2 M
// cells, a person at 2 cm ~0.2 M; a cloud with points much farther apart gets the hash.
constexpr size_t kMaxBoxCells = size_t(1) << 22;

// The pixels the depth path samples: every stride-th row and column of the builder's cloud.
size_t depth_samples(const CloudBuilder& builder, int stride) {
  const size_t cols = builder.ray_x().size(), rows = builder.ray_y().size(), s = size_t(stride);
  return ((cols + s - 1) / s) * ((rows + s - 1) / s);
}

// Calls f(i) for the points filter() takes from `in`, in its order: the listed ones (subset), or
// every stride-th row and column of an organised cloud, or all.
template <class F>
void each_point(const PointCloud& in, int stride, const uint32_t* subset, size_t n, F&& f) {
  if (subset) {
    for (size_t j = 0; j < n; ++j) f(subset[j]);
  } else if (!in.organised()) {
    for (uint32_t i = 0; i < uint32_t(in.size()); ++i) f(i);
  } else {
    for (int r = 0; r < in.height; r += stride)
      for (int c = 0; c < in.width; c += stride) f(uint32_t(in.index(r, c)));
  }
}
}  // namespace

VoxelFilter::VoxelFilter(double leaf) : leaf_(leaf), inv_leaf_(float(1.0 / leaf)) {
  if (!(leaf > 0)) throw InputError("VoxelFilter: leaf size must be > 0");
  grid_.leaf = leaf;
}

void VoxelFilter::reserve(size_t points, size_t box_cells) {
  reserve_headroom(src_, points), reserve_headroom(voxel_of_, points);
  reserve_sums(points);
  for (auto* v : {&grid_.cloud.x, &grid_.cloud.y, &grid_.cloud.z}) reserve_headroom(*v, points);
  for (auto* v : {&grid_.cloud.r, &grid_.cloud.g, &grid_.cloud.b}) reserve_headroom(*v, points);
  reserve_headroom(grid_.offsets, points + 1), reserve_headroom(cursor_, points);
  reserve_headroom(grid_.indices, points);
  box_.reserve(std::min(box_cells, kMaxBoxCells));
}

void VoxelFilter::start(size_t n) {
  sums_.clear();
  reserve_headroom(src_, n), reserve_headroom(voxel_of_, n);
  src_.resize(n), voxel_of_.resize(n);
  used_ = 0;
}

// Room for a voxel per point, so that a new voxel never moves the sums (the table paths keep
// plain pointers into them); grown with headroom, so that a growing input (a person coming
// closer) reallocates a few times, not at every new largest size.
void VoxelFilter::reserve_sums(size_t n) { reserve_headroom(sums_, n); }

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

// The box of the points' cells, for the table; false when it is too large for it. `widen` adds a
// margin of an eighth of the box on each side (within the table's limit), so that the next
// organised cloud of the same camera fits it too.
bool VoxelFilter::measure_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n, bool widen) {
  // The box in metres first (floor(v / leaf) is monotonic, so the extreme cells are those of the
  // extreme coordinates). A NaN fails both comparisons and leaves the box as it is; over a whole
  // cloud the loop is contiguous.
  float lo_m[3] = {INFINITY, INFINITY, INFINITY}, hi_m[3] = {-INFINITY, -INFINITY, -INFINITY};
  const auto extend = [&](uint32_t i) {
    const float v[3] = {in.x[i], in.y[i], in.z[i]};
    for (int a = 0; a < 3; ++a) {
      lo_m[a] = v[a] < lo_m[a] ? v[a] : lo_m[a];
      hi_m[a] = v[a] > hi_m[a] ? v[a] : hi_m[a];
    }
  };
  if (!subset && (stride == 1 || !in.organised()))
    for (uint32_t i = 0; i < uint32_t(in.size()); ++i) extend(i);
  else
    each_point(in, stride, subset, n, extend);
  if (!(lo_m[0] <= hi_m[0])) {  // no valid point: any box will do
    const int32_t zero[3] = {0, 0, 0};
    return box_.configure(zero, zero, kMaxBoxCells);
  }
  int32_t lo[3], hi[3], margin[3];
  for (int a = 0; a < 3; ++a) {
    // Beyond +-2^23 cells (170 km at 2 cm; or infinite): not for the table, whose box test
    // (scan_box) needs cell numbers that are exact floats.
    constexpr float kLimit = float(1 << 23);
    if (!(std::abs(lo_m[a] * inv_leaf_) < kLimit && std::abs(hi_m[a] * inv_leaf_) < kLimit)) return false;
    lo[a] = floor_to_int(lo_m[a] * inv_leaf_), hi[a] = floor_to_int(hi_m[a] * inv_leaf_);
    margin[a] = widen ? std::max(2, (hi[a] - lo[a]) / 8) : 0;
  }
  if (widen) {
    int32_t wlo[3], whi[3];
    for (int a = 0; a < 3; ++a) wlo[a] = lo[a] - margin[a], whi[a] = hi[a] + margin[a];
    if (box_.configure(wlo, whi, kMaxBoxCells)) return true;
  }
  return box_.configure(lo, hi, kMaxBoxCells);
}

// Adds the points to the configured box table; false (and nothing added) when a valid point falls
// outside the box.
bool VoxelFilter::scan_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n) {
  // Plain local pointers, as in scan_depth (kept in registers across the stores).
  const BoxCells::Lookup cells = box_.lookup();
  const float *px = in.x.data(), *py = in.y.data(), *pz = in.z.data(), inv = inv_leaf_;
  const uint8_t *pr = in.r.data(), *pg = in.g.data(), *pb = in.b.data();
  uint32_t* src = src_.data();
  uint32_t* voxel_of = voxel_of_.data();
  size_t used = 0;
  const auto add = [&](uint32_t i, uint32_t cell) {
    int32_t& id = cells.ids[cell];
    if (id < 0) {
      id = int32_t(sums_.size());
      sums_.emplace_back().cell = cell;  // within the reserved room
    }
    src[used] = i, voxel_of[used++] = uint32_t(id);
    Sum& s = sums_.data()[id];
    s.x += px[i], s.y += py[i], s.z += pz[i];
    s.r += pr[i], s.g += pg[i], s.b += pb[i];
    ++s.count;
  };
  // The box in cell units as floats: floor(v) is in [x0, x0 + nx) exactly when v is (x0 is an
  // integer), and a NaN is in no box.
  const float fx0 = float(cells.x0), fy0 = float(cells.y0), fz0 = float(cells.z0);
  const float fx1 = fx0 + float(cells.nx), fy1 = fy0 + float(cells.ny), fz1 = fz0 + float(cells.nz);
  constexpr uint32_t kOut = UINT32_MAX;
  bool inside = true;
  if (!subset && (stride == 1 || !in.organised())) {
    // Contiguous points in blocks: the cells of a block in a loop without branches (it
    // vectorises: the floors, the box test and the cell arithmetic of 4 points at a time), then
    // the table and the sums point by point.
    constexpr size_t kBlock = 64;
    uint32_t cell_of[kBlock];
    const size_t total = in.size();
    for (size_t b0 = 0; b0 < total && inside; b0 += kBlock) {
      const size_t m = std::min(kBlock, total - b0);
      const float *bx = px + b0, *by = py + b0, *bz = pz + b0;
      for (size_t k = 0; k < m; ++k) {
        const float vx = bx[k] * inv, vy = by[k] * inv, vz = bz[k] * inv;
        // & rather than &&: no branch, so the loop vectorises.
        const bool ok = (vx >= fx0) & (vx < fx1) & (vy >= fy0) & (vy < fy1) & (vz >= fz0) & (vz < fz1);
        const int32_t ix = floor_to_int(ok ? vx : fx0), iy = floor_to_int(ok ? vy : fy0),
                      iz = floor_to_int(ok ? vz : fz0);
        const uint32_t c = cells.cell(ix, iy, iz);
        cell_of[k] = ok ? c : kOut;
      }
      for (size_t k = 0; k < m; ++k) {
        const uint32_t i = uint32_t(b0 + k);
        if (cell_of[k] != kOut) {
          add(i, cell_of[k]);
        } else if (std::isfinite(px[i]) && std::isfinite(py[i]) && std::isfinite(pz[i])) {
          inside = false;
          break;
        }
      }
    }
  } else {
    each_point(in, stride, subset, n, [&](uint32_t i) {
      if (!inside) return;
      const float vx = px[i] * inv, vy = py[i] * inv, vz = pz[i] * inv;
      if (vx >= fx0 && vx < fx1 && vy >= fy0 && vy < fy1 && vz >= fz0 && vz < fz1)
        add(i, cells.cell(floor_to_int(vx), floor_to_int(vy), floor_to_int(vz)));
      else if (std::isfinite(px[i]) && std::isfinite(py[i]) && std::isfinite(pz[i]))
        inside = false;
    });
  }
  for (const Sum& s : sums_) box_.id(s.cell) = -1;  // empty again for the next call
  if (!inside) {
    sums_.clear();
    return false;
  }
  used_ = used;
  return true;
}

// The cloud paths through the box table. An organised cloud (a camera's frame) first tries the
// box kept from the last one: the room stays where it is, and testing each point against the box
// costs less than a pass to measure it; a point outside undoes the scan, and the box is measured
// (widened, for the next frames). Other clouds (a person's points, which move) measure their box.
// False (nothing done) when the box is too large for the table.
bool VoxelFilter::filter_box(const PointCloud& in, int stride, const uint32_t* subset, size_t n) {
  start(n);
  reserve_sums(n);
  const bool keep = !subset && in.organised();
  if (!(keep && box_kept_ && scan_box(in, stride, subset, n))) {
    box_kept_ = false;
    if (!measure_box(in, stride, subset, n, keep)) return false;
    // Every point is inside the measured box; should one not be, the hash takes the cloud.
    if (!scan_box(in, stride, subset, n)) return false;
    box_kept_ = keep;
  }
  finish();
  return true;
}

// The cloud paths through the hash, when the box is too large for the table (far outliers, huge
// depth limits): the same voxels in the same order, only slower. Neighbouring points mostly fall
// into the same voxel, so the last one is tried before the hash.
void VoxelFilter::filter_hash(const PointCloud& in, int stride, const uint32_t* subset, size_t n) {
  start(n);
  cells_.reset(n / 4 + 16);
  Key last{0, 0, 0, -1}, k;
  each_point(in, stride, subset, n, [&](uint32_t i) {
    if (!key_of(in, i, k)) return;
    k.id = last.id >= 0 && last.same_cell(k) ? last.id : new_or_found(k);
    last = k;
    accumulate(in, i, k.id);
  });
  finish();
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, int stride) {
  stride = std::max(1, stride);
  if (!filter_box(in, stride, nullptr, in.size())) filter_hash(in, stride, nullptr, in.size());
  return grid_;
}

const VoxelGrid& VoxelFilter::filter(const PointCloud& in, std::span<const uint32_t> subset) {
  if (!filter_box(in, 1, subset.data(), subset.size())) filter_hash(in, 1, subset.data(), subset.size());
  return grid_;
}

// The depth path: every stride-th point of the builder's cloud, unprojected as build() does it
// (so the sums match the cloud path's to the bit), its voxel id from `cell_id(raw, x, y, z)`.
// The buffers are used through local pointers (kept in registers; see FrustumCells::Lookup), and
// sums_ has room for a voxel per point, so that a new voxel never moves it.
template <class CellId>
void VoxelFilter::scan_depth(const Frame& frame, const CloudBuilder& builder, int stride, CellId&& cell_id) {
  const DepthImage& depth = frame.depth;
  const CloudBuilder::RawRange raw = builder.raw_range(depth.unit_m);
  const float unit = depth.unit_m;
  const std::span<const float> ray_x = builder.ray_x(), ray_y = builder.ray_y();
  const int cols = int(ray_x.size()), rows = int(ray_y.size()), step = builder.stride();
  const size_t n = depth_samples(builder, stride);
  start(n);
  reserve_sums(n);
  // Without colour every point reads the same grey pixel (no branch in the loop).
  static constexpr uint8_t grey[3] = {128, 128, 128};
  const bool has_color = !frame.color.empty();
  const int color_step = has_color ? 3 * step : 0;
  uint32_t* src = src_.data();
  uint32_t* voxel_of = voxel_of_.data();
  size_t used = 0;
  for (int r = 0; r < rows; r += stride) {
    const size_t row = size_t(builder.first_row() + r * step) * size_t(depth.width);
    const uint16_t* drow = depth.data.data() + row + builder.first_col();
    const uint8_t* crow = has_color ? frame.color.data.data() + (row + size_t(builder.first_col())) * 3 : grey;
    const float ry = ray_y[size_t(r)];
    for (int c = 0; c < cols; c += stride) {
      const uint32_t d = drow[c * step];
      if (d < raw.min || d > raw.max) continue;
      const float z = float(d) * unit, x = ray_x[size_t(c)] * z, y = ry * z;
      const int32_t id = cell_id(d, x, y, z);
      src[used] = uint32_t(r * cols + c), voxel_of[used++] = uint32_t(id);
      Sum& s = sums_.data()[id];
      s.x += x, s.y += y, s.z += z;
      const uint8_t* p = crow + c * color_step;
      s.r += p[0], s.g += p[1], s.b += p[2];
      ++s.count;
    }
  }
  used_ = used;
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
    const FrustumCells::Lookup cells = frustum_.lookup();
    scan_depth(frame, builder, stride, [&, cells](uint32_t raw, float x, float y, float) {
      const uint32_t cell = cells.cell(raw, x, y);
      int32_t& id = cells.ids[cell];
      if (id < 0) {
        id = int32_t(sums_.size());
        sums_.emplace_back().cell = cell;  // within the reserved room
      }
      return id;
    });
    for (const Sum& s : sums_) frustum_.id(s.cell) = -1;  // empty again for the next frame
  } else {
    cells_.reset(depth_samples(builder, stride) / 4 + 16);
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
  // The outputs grow with headroom (voxel and point counts change every frame).
  for (auto* v : {&grid_.cloud.x, &grid_.cloud.y, &grid_.cloud.z}) reserve_headroom(*v, nv);
  for (auto* v : {&grid_.cloud.r, &grid_.cloud.g, &grid_.cloud.b}) reserve_headroom(*v, nv);
  reserve_headroom(grid_.offsets, nv + 1), reserve_headroom(cursor_, nv);
  reserve_headroom(grid_.indices, used_);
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
  // Counting sort of the sources by voxel, the write cursors in a compact array of their own
  // (4 bytes a voxel: it stays in cache, where the sums would not).
  grid_.indices.resize(used_);
  cursor_.assign(grid_.offsets.begin(), grid_.offsets.end() - 1);
  uint32_t* cursor = cursor_.data();
  uint32_t* out = grid_.indices.data();
  for (size_t k = 0; k < used_; ++k) out[cursor[voxel_of_[k]]++] = src_[k];
}

}  // namespace actiond::perception
