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

}  // namespace actiond::perception
