#pragma once
// An open-addressing hash from integer grid cells (ix, iy, iz) to dense ids 0..n-1, reused from
// frame to frame without clearing (a generation stamp marks the live entries). The hash grid
// under VoxelFilter: O(1) per point, no allocation after warm-up. Key, id and stamp share one
// 16-byte slot, so a probe touches one cache line.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace actiond::perception {

class CellIndex {
 public:
  // Empties the index and makes room for `expected` cells (grows, never shrinks).
  void reset(size_t expected);
  // The id of the cell, inserted as size() when it is new.
  int32_t insert(int32_t ix, int32_t iy, int32_t iz);
  // The id of the cell, or -1.
  int32_t find(int32_t ix, int32_t iy, int32_t iz) const;
  size_t size() const { return count_; }

 private:
  static uint64_t key(int32_t ix, int32_t iy, int32_t iz) {
    // 21 bits per axis around 2^20: +-1e6 cells (20 km at 2 cm); farther cells wrap, harmlessly.
    return (uint64_t(uint32_t(ix + (1 << 20)) & 0x1FFFFF) << 42) |
           (uint64_t(uint32_t(iy + (1 << 20)) & 0x1FFFFF) << 21) |
           (uint64_t(uint32_t(iz + (1 << 20)) & 0x1FFFFF));
  }
  size_t slot(uint64_t k) const { return size_t((k * 0x9E3779B97F4A7C15ull) >> shift_); }

  struct Slot {
    uint64_t key = 0;
    int32_t id = -1;
    uint32_t stamp = 0;  // live when equal to stamp_
  };
  void grow();

  std::vector<Slot> slots_;
  uint32_t stamp_ = 0;
  size_t count_ = 0, mask_ = 0;
  int shift_ = 64;
};

}  // namespace actiond::perception
