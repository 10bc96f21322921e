#include "actiond/perception/cell_index.hpp"

#include <algorithm>
#include <bit>

namespace actiond::perception {

void CellIndex::reset(size_t expected) {
  const size_t want = std::bit_ceil(std::max<size_t>(64, expected * 2));  // load factor <= 0.5
  if (want > slots_.size()) {
    slots_.assign(want, Slot{});
    stamp_ = 0;
    mask_ = want - 1;
    shift_ = 64 - std::countr_zero(want);
  }
  if (++stamp_ == 0) {  // wrapped after 2^32 frames: clear for real once
    for (Slot& s : slots_) s.stamp = 0;
    stamp_ = 1;
  }
  count_ = 0;
}

void CellIndex::grow() {
  std::vector<Slot> live;
  live.reserve(count_);
  for (const Slot& s : slots_)
    if (s.stamp == stamp_) live.push_back(s);
  const size_t capacity = slots_.size() * 2;
  slots_.assign(capacity, Slot{});
  mask_ = capacity - 1, --shift_;
  stamp_ = 1;
  for (Slot s : live) {
    size_t i = slot(s.key);
    while (slots_[i].stamp == stamp_) i = (i + 1) & mask_;
    s.stamp = stamp_;
    slots_[i] = s;
  }
}

int32_t CellIndex::insert(int32_t ix, int32_t iy, int32_t iz) {
  if (count_ * 2 >= slots_.size()) grow();  // more cells than announced
  const uint64_t k = key(ix, iy, iz);
  size_t i = slot(k);
  while (slots_[i].stamp == stamp_) {
    if (slots_[i].key == k) return slots_[i].id;
    i = (i + 1) & mask_;
  }
  slots_[i] = Slot{k, int32_t(count_), stamp_};
  return int32_t(count_++);
}

int32_t CellIndex::find(int32_t ix, int32_t iy, int32_t iz) const {
  if (slots_.empty()) return -1;
  const uint64_t k = key(ix, iy, iz);
  size_t i = slot(k);
  while (slots_[i].stamp == stamp_) {
    if (slots_[i].key == k) return slots_[i].id;
    i = (i + 1) & mask_;
  }
  return -1;
}

bool FrustumCells::configure(const Config& c, size_t max_cells) {
  config_ = c;
  slice_of_raw_.clear(), slices_.clear(), ids_.clear();
  if (!(c.inv_leaf > 0) || c.raw_max < c.raw_min || !(c.rx_lo <= c.rx_hi) || !(c.ry_lo <= c.ry_hi))
    return false;
  inv_leaf_ = c.inv_leaf;
  // Per slice the extreme cells of its depth readings, computed with the very expressions the
  // lookups use (x = ray * z, then floor(x / leaf)): exact bounds, no margin to guess.
  struct Extent {
    int32_t iz, x0, x1, y0, y1;
  };
  std::vector<Extent> ext;
  slice_of_raw_.resize(size_t(c.raw_max - c.raw_min) + 1);
  for (uint32_t raw = c.raw_min; raw <= c.raw_max; ++raw) {
    const float z = float(raw) * c.unit;
    const int32_t iz = floor_to_int(z * inv_leaf_);
    if (ext.empty() || ext.back().iz != iz) {
      if (ext.size() == 65535) return slice_of_raw_.clear(), false;
      ext.push_back({iz, INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN});
    }
    Extent& e = ext.back();
    for (float rx : {c.rx_lo, c.rx_hi}) {
      const int32_t ix = floor_to_int((rx * z) * inv_leaf_);
      e.x0 = std::min(e.x0, ix), e.x1 = std::max(e.x1, ix);
    }
    for (float ry : {c.ry_lo, c.ry_hi}) {
      const int32_t iy = floor_to_int((ry * z) * inv_leaf_);
      e.y0 = std::min(e.y0, iy), e.y1 = std::max(e.y1, iy);
    }
    slice_of_raw_[raw - c.raw_min] = uint16_t(ext.size() - 1);
  }
  size_t cells = 0;
  for (const Extent& e : ext) {
    Slice s;
    s.base = int32_t(cells), s.ox = e.x0, s.oy = e.y0, s.nx = e.x1 - e.x0 + 1;
    slices_.push_back(s);
    cells += size_t(s.nx) * size_t(e.y1 - e.y0 + 1);
    if (cells > max_cells) return slice_of_raw_.clear(), slices_.clear(), false;
  }
  ids_.assign(cells, -1);
  return true;
}

bool BoxCells::configure(const int32_t lo[3], const int32_t hi[3], size_t max_cells) {
  int64_t n[3];
  for (int a = 0; a < 3; ++a) {
    n[a] = int64_t(hi[a]) - int64_t(lo[a]) + 1;
    if (n[a] <= 0 || n[a] > int64_t(max_cells)) return false;
  }
  if (n[0] * n[1] > int64_t(max_cells) || n[0] * n[1] * n[2] > int64_t(max_cells)) return false;
  const size_t cells = size_t(n[0] * n[1] * n[2]);
  // All -1 between uses; grown with headroom (a person's box grows as they come closer).
  if (ids_.size() < cells) ids_.assign(std::min(max_cells, cells + cells / 2), -1);
  for (int a = 0; a < 3; ++a) lo_[a] = lo[a];
  nx_ = int32_t(n[0]), nxy_ = int32_t(n[0] * n[1]), ny_ = int32_t(n[1]), nz_ = int32_t(n[2]);
  return true;
}

}  // namespace actiond::perception
