#include "actiond/flow/voxel_hash.hpp"

#include "actiond/core/headroom.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace actiond::flow {

namespace {
inline uint64_t mix(uint64_t k) {  // splitmix64 finaliser: cell keys are very regular
  k ^= k >> 31, k *= 0x7fb5d329728ea185ULL, k ^= k >> 27, k *= 0x81dadef4bc2dd44dULL, k ^= k >> 33;
  return k;
}
}  // namespace

int64_t VoxelHash::coord(float v) const { return int64_t(std::floor(v * inv_cell_)); }

uint64_t VoxelHash::key(int64_t cx, int64_t cy, int64_t cz) {
  // 21 bits per axis: +-1e6 cells, far beyond any room at centimetre cells.
  constexpr int64_t off = int64_t(1) << 20, mask = (int64_t(1) << 21) - 1;
  return (uint64_t((cx + off) & mask) << 42) | (uint64_t((cy + off) & mask) << 21) | uint64_t((cz + off) & mask);
}

const VoxelHash::Slot* VoxelHash::find(uint64_t k) const {
  const size_t m = table_.size() - 1;
  for (size_t h = mix(k) & m;; h = (h + 1) & m) {
    const Slot& s = table_[h];
    if (s.key == k) return &s;
    if (s.key == kEmpty) return nullptr;
  }
}

void VoxelHash::build(const float* x, const float* y, const float* z, size_t n, float cell) {
  cell_ = cell, inv_cell_ = 1.f / cell;
  keyed_.clear();
  reserve_headroom(keyed_, n), reserve_headroom(order_, n);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i])) continue;
    keyed_.emplace_back(key(coord(x[i]), coord(y[i]), coord(z[i])), uint32_t(i));
  }
  std::sort(keyed_.begin(), keyed_.end());
  order_.resize(keyed_.size());
  size_t cells = 0;
  for (size_t k = 0; k < keyed_.size(); ++k) {
    order_[k] = keyed_[k].second;
    cells += (k == 0 || keyed_[k].first != keyed_[k - 1].first);
  }
  // Load factor <= 0.5 keeps probe chains short.
  const size_t slots = std::bit_ceil(std::max<size_t>(2 * cells, 16));
  if (slots > table_.capacity()) table_.reserve(2 * slots);  // one size ahead: no regrowth at each new size
  table_.assign(slots, Slot{kEmpty, 0, 0});
  const size_t m = table_.size() - 1;
  for (size_t k = 0; k < keyed_.size();) {
    size_t e = k + 1;
    while (e < keyed_.size() && keyed_[e].first == keyed_[k].first) ++e;
    size_t h = mix(keyed_[k].first) & m;
    while (table_[h].key != kEmpty) h = (h + 1) & m;
    table_[h] = Slot{keyed_[k].first, uint32_t(k), uint32_t(e)};
    k = e;
  }
}

void VoxelHash::reserve(size_t n) {
  keyed_.reserve(n), order_.reserve(n);
  table_.reserve(2 * std::bit_ceil(std::max<size_t>(2 * n, 16)));  // as build() would for n cells
}

bool VoxelHash::occupied(float x, float y, float z) const {
  if (order_.empty()) return false;
  return find(key(coord(x), coord(y), coord(z))) != nullptr;
}

}  // namespace actiond::flow
