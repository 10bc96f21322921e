#include "actiond/perception/cell_index.hpp"

#include <algorithm>
#include <bit>

namespace actiond::perception {

void CellIndex::reset(size_t expected) {
  const size_t want = std::bit_ceil(std::max<size_t>(64, expected * 2));  // load factor <= 0.5
  if (want > capacity_) {
    capacity_ = want;
    keys_.assign(capacity_, 0);
    ids_.assign(capacity_, -1);
    stamps_.assign(capacity_, 0);
    stamp_ = 0;
    mask_ = capacity_ - 1;
    shift_ = 64 - std::countr_zero(capacity_);
  }
  if (++stamp_ == 0) {  // wrapped after 2^32 frames: clear for real once
    std::fill(stamps_.begin(), stamps_.end(), 0u);
    stamp_ = 1;
  }
  count_ = 0;
}

int32_t CellIndex::insert(int32_t ix, int32_t iy, int32_t iz) {
  if (count_ * 2 >= capacity_) {  // more cells than announced: grow and rehash
    std::vector<uint64_t> keys;
    std::vector<int32_t> ids;
    keys.reserve(count_), ids.reserve(count_);
    for (size_t s = 0; s < capacity_; ++s)
      if (stamps_[s] == stamp_) keys.push_back(keys_[s]), ids.push_back(ids_[s]);
    capacity_ *= 2, mask_ = capacity_ - 1, --shift_;
    keys_.assign(capacity_, 0), ids_.assign(capacity_, -1), stamps_.assign(capacity_, 0);
    stamp_ = 1;
    for (size_t j = 0; j < keys.size(); ++j) {
      size_t s = slot(keys[j]);
      while (stamps_[s] == stamp_) s = (s + 1) & mask_;
      keys_[s] = keys[j], ids_[s] = ids[j], stamps_[s] = stamp_;
    }
  }
  const uint64_t k = key(ix, iy, iz);
  size_t s = slot(k);
  while (stamps_[s] == stamp_) {
    if (keys_[s] == k) return ids_[s];
    s = (s + 1) & mask_;
  }
  keys_[s] = k, stamps_[s] = stamp_, ids_[s] = int32_t(count_);
  return int32_t(count_++);
}

int32_t CellIndex::find(int32_t ix, int32_t iy, int32_t iz) const {
  if (capacity_ == 0) return -1;
  const uint64_t k = key(ix, iy, iz);
  size_t s = slot(k);
  while (stamps_[s] == stamp_) {
    if (keys_[s] == k) return ids_[s];
    s = (s + 1) & mask_;
  }
  return -1;
}

}  // namespace actiond::perception
